"""``tcfpp import-map MAP.yaml|grid.json|map.geojson [--out problem-map.json]``.

Reads a map_server map (the YAML and the image it names, relative to the YAML file), a
nav_msgs/OccupancyGrid as JSON or a GeoJSON FeatureCollection, and prints (or writes to
``--out``) ``{"map": ..., "obstacles": [...], "source": {...}}``: the ``map`` object of a
problem (see ``docs/real-maps.md``), each obstacle's id and anchor in the map frame, and
what was read. ``tcfpp reference-path PROBLEM.json --map problem-map.json`` plans on it.
Bad input: exit 2 and one line on stderr naming the field.
"""

from __future__ import annotations

import argparse

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the command's arguments."""
    parser.add_argument(
        "map", metavar="MAP", help="map_server .yaml, OccupancyGrid .json or .geojson"
    )
    parser.add_argument("--out", metavar="FILE", help="write the result here (default: stdout)")
    parser.add_argument(
        "--unknown-free",
        action="store_true",
        help="count unknown cells as free (default: as obstacles)",
    )
    parser.add_argument(
        "--min-obstacle-area",
        type=float,
        default=0.0,
        metavar="M2",
        help="drop blocked blobs smaller than this [m^2] (default 0: keep every one)",
    )
    parser.add_argument(
        "--simplify-tolerance",
        type=float,
        default=None,
        metavar="M",
        help="polygon simplification tolerance [m] (default: one cell)",
    )


def run(args: argparse.Namespace) -> int:
    """Import the map and print or write it; returns the exit code."""
    import json
    from pathlib import Path

    from cli._io import print_json, read_json
    from services.maps import import_map
    from tcfpp_core.exceptions import InvalidOption

    options = {
        "unknown_is_free": args.unknown_free,
        "min_obstacle_area": args.min_obstacle_area,
        "simplify_tolerance": args.simplify_tolerance,
    }
    path = Path(args.map)
    if path.suffix.lower() in (".pgm", ".png", ".jpg", ".bmp"):
        raise InvalidOption("give the map_server YAML file; it names the image", "map")
    if path.suffix.lower() in (".yaml", ".yml"):
        folder = path.parent
        out = import_map(
            yaml_text=path.read_text(encoding="utf-8"),
            image=lambda name: (folder / name).read_bytes(),
            options=options,
        )
    else:
        out = import_map(doc=read_json(args.map, "map"), options=options)
    if args.out:
        Path(args.out).write_text(json.dumps(out, indent=2, allow_nan=False) + "\n", "utf-8")
    else:
        print_json(out)
    return 0
