"""``python -m tools.experiment {run,report,status} ...``: the paper's experiment (§6, Table 2).

``run`` trains TCFPP and plans both baselines on every case (resuming: runs already in the
CSV are skipped), in ``--jobs`` parallel processes with a progress bar, then writes the
report. ``report`` rewrites ``table2.md`` (and ``table3.md``/``targets.txt``) and the
Fig. 6-style PNGs from the CSV. ``status`` prints what is done as JSON. ``guide-rows``
adds the guide's row (tracked alone, no learning) to the runs recorded before it had one.

Example (the full experiment, one seed): ``python -m tools.experiment run --jobs 2``
(``./dev experiment run --jobs 2``). Bad arguments exit with code 2 and one line on
stderr naming the field.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover
    from tools.experiment.cases import RunSpec


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Register the command's arguments."""
    parser.add_argument("action", choices=["run", "report", "status", "guide-rows"])
    parser.add_argument(
        "--groups",
        nargs="+",
        default=["s1-dots", "s1-two-bars", "s2-dots", "s2-complex"],
        help="case groups (default: all four)",
    )
    parser.add_argument(
        "--collection",
        choices=["frozen", "heldout", "hard"],
        default=None,
        help="all groups of a collection instead of --groups (heldout/..., hard/...)",
    )
    parser.add_argument(
        "--learners",
        nargs="+",
        default=["tcfpp"],
        help="tcfpp (Table 1 on the guide), tcfpp-paper (on Algorithm 2's path), tcfpp-fast",
    )
    parser.add_argument(
        "--sensitivity",
        action="store_true",
        help="also the link-length, guide-margin and deviation-threshold variants",
    )
    parser.add_argument("--maps", nargs="+", default=None, help="only these problem names")
    parser.add_argument("--seeds", nargs="+", type=int, default=[0], help="training seeds")
    parser.add_argument("--timesteps", type=int, default=300_000, help="budget per run")
    parser.add_argument(
        "--variants",
        nargs="+",
        default=["default"],
        help="reward variants: default, pcr-0.0, pcr-1.0 (Table 3), no-ref (ablation)",
    )
    parser.add_argument(
        "--table3", action="store_true", help="also p_cr = 0 and 1.0 on Scenario 2 Dots"
    )
    parser.add_argument(
        "--ablation", action="store_true", help="also the no-reference-term ablation (§6.3.4)"
    )
    parser.add_argument("--jobs", type=int, default=1, help="parallel processes (default 1)")
    parser.add_argument("--out", default="docs/results", help="results directory (CSV, paths)")
    parser.add_argument("--img", default="docs/img", help="directory of the Fig. 6 PNGs")
    parser.add_argument(
        "--policies", default="experiment-policies", help="directory of the policy zips"
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def _specs(args: argparse.Namespace) -> list[RunSpec]:
    from tcfpp_core.exceptions import InvalidOption
    from tcfpp_core.learning.params import DQNParams
    from tools.experiment.cases import (
        ALL_GROUPS,
        COLLECTIONS,
        LEARNERS,
        SENSITIVITY,
        VARIANTS,
        build_specs,
    )

    if args.collection is not None:
        groups = list(COLLECTIONS[args.collection])
        args.groups = (
            groups if args.collection == "frozen" else [f"{args.collection}/{g}" for g in groups]
        )
    for g in args.groups:
        if g not in ALL_GROUPS:
            raise InvalidOption(f"unknown group; known: {sorted(ALL_GROUPS)}", "groups")
    for learner in args.learners:
        if learner not in LEARNERS:
            raise InvalidOption(f"unknown learner; known: {list(LEARNERS)}", "learners")
    for v in args.variants:
        if v not in VARIANTS:
            raise InvalidOption(f"unknown variant; known: {list(VARIANTS)}", "variants")
    if not 1 <= args.jobs <= 64:
        raise InvalidOption("must be between 1 and 64", "jobs")
    DQNParams(total_timesteps=args.timesteps)  # validates the budget
    specs = build_specs(
        args.groups, args.seeds, args.variants, args.timesteps, args.maps, args.learners
    )
    if args.sensitivity:
        sens = [v for vs in SENSITIVITY.values() for v in vs]
        specs += build_specs(
            args.groups, args.seeds, sens, args.timesteps, args.maps, args.learners
        )
    if args.table3:
        specs += build_specs(
            ["s2-dots"], args.seeds, ("pcr-0.0", "pcr-1.0"), args.timesteps, args.maps
        )
    if args.ablation:
        specs += build_specs(args.groups, args.seeds, ("no-ref",), args.timesteps, args.maps)
    return specs


def _report(args: argparse.Namespace) -> dict[str, object]:
    from pathlib import Path

    from tools.experiment.cases import VARIANTS
    from tools.experiment.harness import read_rows
    from tools.experiment.report import (
        check_targets,
        plot_fig6,
        runs_markdown,
        table2_markdown,
        table3_markdown,
    )

    out = Path(args.out)
    rows = read_rows(out / "runs.csv")
    table = table2_markdown(rows)
    (out / "table2.md").write_text(table + "\n", encoding="utf-8")
    targets = check_targets(rows)
    (out / "targets.txt").write_text("\n".join(targets) + "\n", encoding="utf-8")
    (out / "runs.md").write_text(runs_markdown(rows) + "\n", encoding="utf-8")
    if any(r.get("variant", "").startswith("pcr-") for r in rows):
        (out / "table3.md").write_text(table3_markdown(rows) + "\n", encoding="utf-8")
    figs = plot_fig6(rows, out, Path(args.img))
    # Every other variant present (the ablation, Table 3's) gets its own Table 2, targets
    # and figures; the p_cr variants are Table 3's.
    others = sorted(
        {r.get("variant", "") for r in rows}
        - {"default", ""}
        - {v for v in VARIANTS if v.startswith(("pcr-", "link-", "margin-", "dev-"))}
    )
    for variant in others:
        (out / f"table2-{variant}.md").write_text(
            table2_markdown(rows, variant) + "\n", encoding="utf-8"
        )
        (out / f"targets-{variant}.txt").write_text(
            "\n".join(check_targets(rows, variant)) + "\n", encoding="utf-8"
        )
        if variant != "no-ref":
            figs += plot_fig6(rows, out, Path(args.img), variant=variant)
    # The complete Table 2 (every row, intervals), the paired comparisons and the
    # sensitivity table, per collection present in the CSV.
    from tools.experiment.cases import ALL_GROUPS, COLLECTIONS, SENSITIVITY
    from tools.experiment.stats import (
        paired_markdown,
        sensitivity_markdown,
        table2_complete_markdown,
    )

    complete = []
    present = {r.get("group", "") for r in rows}
    for coll in COLLECTIONS:
        names = [
            g
            for g in ALL_GROUPS
            if (g.startswith(f"{coll}/") or (coll == "frozen" and "/" not in g))
        ]
        if not present & set(names):
            continue
        for name, text in (
            (f"table2-complete-{coll}.md", table2_complete_markdown(rows, coll)),
            (f"paired-{coll}.md", paired_markdown(rows, coll)),
        ):
            (out / name).write_text(text, encoding="utf-8")
            complete.append(str(out / name))
        sens = sorted(
            {r.get("variant", "") for r in rows if r.get("group") in names}
            & {v for vs in SENSITIVITY.values() for v in vs}
        )
        if sens:
            # each variant's paired comparisons follow its means
            paired = [paired_markdown(rows, coll, v) for v in sens]
            (out / f"sensitivity-{coll}.md").write_text(
                "\n\n".join([sensitivity_markdown(rows, coll).rstrip(), *paired]),
                encoding="utf-8",
            )
            complete.append(str(out / f"sensitivity-{coll}.md"))
    return {
        "complete": complete,
        "table2": str(out / "table2.md"),
        "runs": str(out / "runs.md"),
        "targets": targets,
        "figures": [str(f) for f in figs],
    }


def run(args: argparse.Namespace) -> int:
    """Run, report or show status."""
    from pathlib import Path

    from tools.experiment.harness import pending_specs, read_rows, run_experiment

    out = Path(args.out)
    csv_path = out / "runs.csv"
    if args.action == "report":
        print_json(_report(args))
        return 0
    if args.action == "guide-rows":
        from tools.experiment.harness import add_guide_rows

        print_json({"added": add_guide_rows(csv_path)})
        return 0
    specs = _specs(args)
    if args.action == "status":
        todo = pending_specs(specs, csv_path)
        print_json(
            {
                "total": len(specs),
                "done": len(specs) - len(todo),
                "pending": [s.key for s in todo],
                "rows": len(read_rows(csv_path)),
            }
        )
        return 0
    todo = pending_specs(specs, csv_path)
    bar = None
    if not args.quiet:
        from tqdm import tqdm

        bar = tqdm(total=len(specs), initial=len(specs) - len(todo), unit="run", desc="runs")

    def on_start(spec: object) -> None:
        if bar is not None:
            bar.set_postfix_str(f"started {getattr(spec, 'key', '')}")

    def on_done(spec: object, rows: list[dict[str, object]]) -> None:
        if bar is None:
            return
        tc = next((r for r in rows if r.get("method") == "tcfpp"), {})
        status = "error" if tc.get("error") else f"goal={tc.get('tracking_reached_goal')}"
        bar.set_postfix_str(f"{getattr(spec, 'key', '')} {status}")
        bar.update(1)

    try:
        ran = run_experiment(
            specs,
            csv_path,
            out,
            Path(args.policies),
            jobs=args.jobs,
            on_start=on_start,
            on_done=on_done,
        )
    finally:
        if bar is not None:
            bar.close()
    report = _report(args)
    print_json({"ran": ran, "total": len(specs), **report})
    return 0


def print_json(obj: object) -> None:
    """Pretty JSON on stdout."""
    print(json.dumps(obj, indent=2))


def main(argv: Sequence[str] | None = None) -> int:
    """Parse the arguments and run; bad input exits with code 2 and one line on stderr."""
    from tcfpp_core.exceptions import TcfppError

    parser = argparse.ArgumentParser(prog="python -m tools.experiment", description=__doc__)
    add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        return run(args)
    except TcfppError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # stdout closed early (| head): end quietly, as the CLI does
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 128 + signal.SIGPIPE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
