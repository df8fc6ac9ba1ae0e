"""``ossid demo``: the main job. OSSID and its baselines on a few short held-out streams of
the novel objects with the shipped weights (the shipped experiment ``demo``,
``scenes/experiments/demo.yaml``),
then one table: detection mAP, pose AR, pseudo-labels and time per frame, with 95% bootstrap
intervals over the streams, and the paired differences; then two figures: the online learning
curve (mAP@0.5 against frames seen, a line per method with its band over the streams) and
one frame's detections before and after adaptation."""

from __future__ import annotations

import json
import os
from pathlib import Path

from ossid.cli.common import config_error

DEMO_EXPERIMENT = "demo"
WEIGHTS = ("weights/detector_pretrain.pt", "weights/scorer_pretrain.pt")
# the rows of the demo's table: variant, what it is
ROWS = (
    ("baseline", "pretrained detector, pose in its crop"),
    ("zephyr", "full-frame pose (ZePHyR-like)"),
    ("ossid", "OSSID (pseudo-labels, online)"),
    ("oracle", "oracle (ground-truth labels)"),
)


def demo_overrides(args, base_scene_overrides: tuple[str, ...]) -> list[str]:
    """Experiment-file overrides from the demo's flags (the stream length is a scene
    override, appended to the file's own ``base_scene_overrides`` so that it wins)."""
    extra = []
    if args.streams is not None:
        extra.append(f"streams={args.streams}")
    if args.seed is not None:
        extra.append(f"seed={args.seed}")
    if args.frames is not None:
        extra.append(
            f"scene_overrides={json.dumps([*base_scene_overrides, f'frames={args.frames}'])}"
        )
    return extra


def demo_table(results: dict) -> str:
    """The demo's table (Markdown) from an experiment's ``results.json`` content: one row per
    method, then the paired differences, then whether OSSID's gain's interval lies above 0."""
    from ossid.experiment import format_interval

    cell = results["cells"][0]
    var = cell["variants"]
    shown = [(v, what) for v, what in ROWS if v in var]
    n = var[shown[0][0]]["targets"]
    seeds = results["seeds"]
    lines = [
        f"{results['streams']} held-out stream(s) (seeds {seeds[0]}..{seeds[-1]}), {n} targets; "
        "mean over the streams [95% bootstrap interval over the streams]",
        "",
        "| method | det mAP@0.5 | pose AR | pseudo-labels per stream | label precision (%) | ms / frame (median) |",
        "|---|---|---|---|---|---|",
    ]
    for v, what in shown:
        m = var[v]
        labels = "-" if v in ("baseline", "zephyr") else f"{m['labels']['mean']:.0f}"
        lines.append(
            f"| {what} | {format_interval(m['det_map50'])} | {format_interval(m['pose_ar'])} | {labels} | "
            f"{format_interval(m['label_precision'])} | {m['ms_per_frame']['median']:.0f} |"
        )
    diffs = cell["differences"]
    names = [d.partition(":")[0] for d in diffs if d.endswith(":det_map50")]
    if names:
        lines += ["", "| paired difference | det mAP@0.5 | pose AR |", "|---|---|---|"]
        for d in names:
            lines.append(
                f"| {d} | {format_interval(diffs[f'{d}:det_map50'], signed=True)} | "
                f"{format_interval(diffs.get(f'{d}:pose_ar'), signed=True)} |"
            )
    gain = diffs.get("ossid-baseline:det_map50")
    if gain is not None and gain["mean"] is not None:
        lo, hi = gain["ci95"]
        if lo > 0:
            verdict = "lies above 0: OSSID gained on these streams"
        elif hi < 0:
            verdict = "lies below 0: OSSID lost on these streams"
        else:
            verdict = "includes 0: these streams do NOT show a gain"
        lines += [
            "",
            f"OSSID - pretrained: {gain['mean']:+.1f} mAP; its 95% interval [{lo:+.1f}, {hi:+.1f}] "
            f"over {results['streams']} streams {verdict}.",
        ]
    return "\n".join(lines) + "\n"


def cmd_demo(args) -> int:
    from ossid.cli.experiment import run_with_bars
    from ossid.experiment import data_id, load_experiment

    if args.workers < 1:
        raise config_error("--workers", args.workers, "must be >= 1")
    from ossid.configs import config_path, shipped_file

    missing = [w for w in WEIGHTS if not shipped_file(w).exists()]
    if missing:
        print(f"demo: no adaptation run: missing shipped weights {', '.join(missing)}")
        return 0
    # the file's own scene overrides (not the tiny's), read only where --frames extends them
    base = () if args.frames is None else load_experiment(DEMO_EXPERIMENT).cfg.scene_overrides
    exp = load_experiment(DEMO_EXPERIMENT, demo_overrides(args, base), args.tiny)
    out = Path(args.out)
    frames = exp.cells[0].scene.frames
    print(
        f"demo: {exp.cfg.streams} held-out stream(s) x {frames} frames of the 21 novel "
        f"YCB-Video objects, {', '.join(exp.cfg.variants)} with the shipped weights "
        f"(experiment {DEMO_EXPERIMENT}: {config_path(DEMO_EXPERIMENT, 'experiments')}, "
        f"{args.workers} worker(s)) -> {out}"
    )
    results, figures = run_with_bars(exp, out, "local", args.workers)
    from sim.preview import write_contact_sheet

    first = out / "data" / data_id(exp.cells[0].scene_for(exp.seeds()[0]))
    sheet = write_contact_sheet(first, out / "contact_sheet.png", split=exp.cells[0].run.split)
    table = demo_table(results)
    print(table, end="")
    curve, frame = demo_figures(out, results, exp.cells[0].run.split)
    print(
        f"demo: {results['wall_s']:.0f} s; wrote {out / 'results.md'} (every metric), "
        f"{len(figures)} figures and the first stream's contact sheet {sheet}"
    )
    print(f"demo: the online learning curve (mAP@0.5 against frames seen): {curve}")
    if frame is not None:
        print(f"demo: one frame before and after adaptation: {frame}")
    return 0


def demo_figures(out: Path, results: dict, split: str) -> tuple[Path, Path | None]:
    """The demo's two figures in ``out``: ``learning_curve.png`` (online mAP@0.5 against
    frames seen, a line per variant named as the table names it, its 95% band over the
    streams) and ``before_after.png`` (the first stream's last frame: the pretrained
    detector's boxes and OSSID's; None when the run lacks either variant)."""
    from ossid.figures.before_after import experiment_before_after, plot_before_after
    from ossid.figures.learning_curve import experiment_learning_curve, plot_learning_curve

    names = dict(ROWS)
    curve = plot_learning_curve(
        experiment_learning_curve(out, results, split), out / "learning_curve.png", names
    )
    variants = results["cells"][0]["variants"]
    if not {"baseline", "ossid"} <= set(variants):
        return curve, None
    frame = plot_before_after(
        experiment_before_after(out, results, split),
        out / "before_after.png",
        ("pretrained detector", "OSSID"),
    )
    return curve, frame


def add_demo_command(sub) -> None:
    d = sub.add_parser(
        "demo", help="the main job: OSSID and its baselines on short held-out streams"
    )
    d.add_argument("--out", default="runs/demo", help="output folder (resumed when re-run)")
    d.add_argument("--streams", type=int, help="independent streams (default: the file's)")
    d.add_argument("--frames", type=int, help="frames per stream (default: the file's)")
    d.add_argument("--seed", type=int, help="first stream's seed (the file's, held out)")
    d.add_argument(
        "--workers",
        type=int,
        default=max(1, min(os.cpu_count() or 1, 8)),
        help="tasks at once (default: the CPUs, at most 8; the numbers do not depend on it)",
    )
    d.add_argument(
        "--tiny", action="store_true", help="the file's tiny version (seconds; what tests run)"
    )
    d.set_defaults(func=cmd_demo)
