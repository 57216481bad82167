"""``tcfpp mission new|leg|progress|show FILE``: a mission kept in a local file.

The semantics are those of ``/v1/missions`` (both call :mod:`tcfpp_core.mission`), for
field use without the service:

* ``new FILE (--map NAME | --from BODY.json) [--planner JSON] [--force]``: start a
  mission from a bundled map's problem or from a body like ``POST /v1/missions``'s;
* ``leg FILE --goal X Y [--h-signature JSON]``: plan the next leg (the open leg, if not
  reported, is taken as driven first); prints the plan, with the advice when refused;
* ``progress FILE (--poses POSES.json [--cable CABLE.json] [--partial] | --planned)``:
  report driven poses (``{"poses": [[x, y, θ], ...]}`` or a bare list; a measured cable
  ``{"measured_cable": [[x, y], ...]}`` in the same file or in ``--cable``), or that the
  robot drove the open leg's plan; prints the mission's state and history;
* ``show FILE [--png OUT.png]``: print the mission (or draw it).

The file is the mission's stored JSON (``format: tcfpp-mission/1``; its states and legs
in the map's grid frame, see :mod:`tcfpp_core.mission.mission`; ``show`` prints them in
the map frame, as every answer is), rewritten atomically (a
temporary file renamed over it) under an exclusive lock on ``FILE.lock``, so two commands
on one file never interleave. Bad input: exit code 2 and one line on stderr.
"""

from __future__ import annotations

import argparse
import contextlib
import fcntl
import json
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # keep the core off the parser's path
    from tcfpp_core.mission import Mission

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the command's arguments (one sub-command per action)."""
    sub = parser.add_subparsers(dest="action", metavar="ACTION", parser_class=type(parser))
    sub.required = True
    new = sub.add_parser("new", help="start a mission in FILE")
    new.add_argument("file", metavar="FILE", help="the mission file to create")
    src = new.add_mutually_exclusive_group(required=True)
    src.add_argument("--map", help="a bundled map: its map, robot, cable and start")
    src.add_argument("--from", dest="body", help="a mission body JSON file ('-': stdin)")
    new.add_argument("--planner", help="planner options as JSON, e.g. '{\"max_candidates\": 50}'")
    new.add_argument("--force", action="store_true", help="overwrite an existing FILE")
    leg = sub.add_parser("leg", help="plan the next leg")
    leg.add_argument("file", metavar="FILE")
    leg.add_argument("--goal", nargs=2, type=float, required=True, metavar=("X", "Y"))
    leg.add_argument("--h-signature", help="the leg's class as JSON, e.g. '[-6]'")
    prog = sub.add_parser("progress", help="report the robot's progress")
    prog.add_argument("file", metavar="FILE")
    how = prog.add_mutually_exclusive_group(required=True)
    how.add_argument("--poses", help="driven poses JSON file ('-': stdin)")
    how.add_argument("--planned", action="store_true", help="the robot drove the open leg's plan")
    prog.add_argument("--cable", help="measured cable JSON file")
    prog.add_argument("--partial", action="store_true", help="the leg goes on (more reports)")
    show = sub.add_parser("show", help="print the mission, or draw it")
    show.add_argument("file", metavar="FILE")
    show.add_argument("--png", help="write the picture of the whole mission here")


def _json_arg(text: str | None, field: str) -> Any:
    from tcfpp_core.exceptions import InvalidOption

    if text is None:
        return None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise InvalidOption(f"is not JSON: {exc.msg}", field) from None


@contextlib.contextmanager
def _locked(path: Path) -> Iterator[None]:
    with open(f"{path}.lock", "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


def _load(path: Path) -> Mission:
    from cli._io import read_json
    from tcfpp_core.mission import mission_from_dict

    return mission_from_dict(read_json(str(path), "mission"))


def _save(path: Path, mission: Mission) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent or ".", prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            json.dump(mission.to_dict(), f, allow_nan=False)
            f.write("\n")
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _summary(mission: Mission) -> dict[str, Any]:
    open_leg = mission.open_leg
    return {
        "state": mission.state.to_dict(mission.map.frame),
        "open_leg": None if open_leg is None else open_leg.index,
        "legs": len(mission.legs),
        "history": mission.history(),
    }


def _new(args: argparse.Namespace, path: Path) -> Any:
    from cli._io import read_json
    from tcfpp_core.exceptions import InvalidProblem
    from tcfpp_core.maps import load_map_dict
    from tcfpp_core.mission import new_mission

    if path.exists() and not args.force:
        raise FileExistsError(17, "exists (use --force to overwrite)", str(path))
    body: dict[str, Any]
    if args.map is not None:
        d = load_map_dict(args.map)
        body = {k: d[k] for k in ("map", "robot", "cable", "start") if k in d}
    else:
        body = read_json(args.body, "mission body")
        if not isinstance(body, dict):
            raise InvalidProblem("the mission body must be a JSON object", "body")
    planner = _json_arg(args.planner, "planner")
    if planner is not None:
        body = {**body, "planner": planner}
    mission = new_mission(body)
    _save(path, mission)
    return _summary(mission)


def _poses(args: argparse.Namespace) -> tuple[Any, Any]:
    from cli._io import read_json

    data = read_json(args.poses, "poses")
    cable = None
    if isinstance(data, dict):
        cable = data.get("measured_cable")
        data = data.get("poses", data)
    if args.cable is not None:
        c = read_json(args.cable, "cable")
        cable = c.get("measured_cable", c) if isinstance(c, dict) else c
    return data, cable


def run(args: argparse.Namespace) -> int:
    """Run the action; returns the exit code."""
    from cli._io import print_json
    from tcfpp_core.mission import report_progress, request_leg

    path = Path(args.file)
    if args.action == "new":
        with _locked(path):
            print_json(_new(args, path))
        return 0
    if args.action == "show":
        mission = _load(path)
        if args.png:
            from tcfpp_core.viz.mission import render_mission_png

            out = Path(args.png)
            out.write_bytes(render_mission_png(mission))
            print_json({"out": str(out)})
        else:
            print_json({**mission.to_dict(mission.map.frame), "history": mission.history()})
        return 0
    with _locked(path):
        mission = _load(path)
        if args.action == "leg":
            h = _json_arg(args.h_signature, "h_signature")
            goal = {"x": args.goal[0], "y": args.goal[1]}
            after, plan, leg = request_leg(mission, goal, h_signature=h)
            if after is not mission:
                _save(path, after)
            print_json({"leg": None if leg is None else leg.index, **plan.to_dict()})
            return 0
        if args.planned:
            after = report_progress(mission, planned=True)
        else:
            poses, cable = _poses(args)
            after = report_progress(mission, poses, measured_cable=cable, done=not args.partial)
        _save(path, after)
        print_json(_summary(after))
    return 0
