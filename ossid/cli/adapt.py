"""``ossid adapt`` (the experiment harness) and ``ossid compare``."""

from __future__ import annotations

import json
import sys
from dataclasses import replace
from pathlib import Path


def cmd_adapt(args) -> int:
    from ossid.cli.common import progress_bar
    from ossid.configs import load_named
    from ossid.run import RunConfig, run_experiment

    exp = load_named(RunConfig, args.config, "recipes", args.overrides)
    if args.data:
        exp = replace(exp, data=args.data)
    out = Path(args.out)
    metrics = run_experiment(exp, out, lambda v: progress_bar(f"adapt {v}"), echo=print)
    print((out / "table.md").read_text(), end="")
    print()
    print(f"wrote {out} ({metrics['_total_wall_s']:.0f} s)")
    return 0


def cmd_evaluate(args) -> int:
    from ossid.run import evaluate_run

    out = Path(args.run)
    evaluate_run(out, args.data, echo=print)
    print((out / "table.md").read_text(), end="")
    return 0


def cmd_compare(args) -> int:
    rows = []
    for run in args.runs:
        f = Path(run) / "metrics.json"
        if not f.exists():
            print(f"error: {f}: no metrics (run `ossid adapt` first)", file=sys.stderr)
            return 2
        for v, m in json.loads(f.read_text()).items():
            if not v.startswith("_"):
                rows.append((run, v, m))
    print(
        f"{'run':30s} {'variant':18s} {'mAP':>6s} {'mIoU':>6s} {'AR':>6s} {'ms/frame':>9s} {'labels':>7s}"
    )
    for run, v, m in rows:
        scores = [
            f"{m[k]:6.1f}" if k in m else f"{'-':>6s}" for k in ("det_map50", "seg_miou", "pose_ar")
        ]
        print(
            f"{run[-30:]:30s} {v:18s} {' '.join(scores)} {m['ms_per_frame']:9.0f} {m['labels']:7d}"
        )
    return 0


def add_adapt_commands(sub) -> None:
    a = sub.add_parser("adapt", help="run OSSID and its variants on a stream (experiment)")
    a.add_argument(
        "config",
        help="recipe: a shipped name (ossid, the default recipe; paper) or a YAML file "
        "(which may start from one: `base: ossid`)",
    )
    a.add_argument("--out", required=True, help="run folder (resumed when re-run)")
    a.add_argument("--data", help="dataset folder (overrides the config's)")
    a.add_argument("overrides", nargs="*", metavar="key=value", help="config overrides")
    a.set_defaults(func=cmd_adapt)
    e = sub.add_parser(
        "evaluate", help="score a run of `ossid adapt` (e.g. on an unlabelled stream) later"
    )
    e.add_argument("run", help="run folder of `ossid adapt`")
    e.add_argument("--data", required=True, help="the run's stream, with ground truth")
    e.set_defaults(func=cmd_evaluate)
    c = sub.add_parser("compare", help="print runs of `ossid adapt` side by side")
    c.add_argument("runs", nargs="+")
    c.set_defaults(func=cmd_compare)
