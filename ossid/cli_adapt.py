"""``ossid adapt`` (the experiment harness) and ``ossid compare``."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np


def qualitative_panels(exp, out: Path, n_frames: int = 3):
    """Initial, 1/3, 2/3 and final detectors of the ossid run on a few fixed frames."""
    import torch

    from ossid.detector_infer import ObjectDetector
    from ossid.eval_detection import box_iou, gt_boxes_masks
    from ossid.stream import GroundTruthStore, Stream

    stream = Stream(exp.data, exp.split, exp.max_frames)
    gt = GroundTruthStore(exp.data, exp.split)
    frames = stream.frames()
    picks = [frames[int(k)] for k in np.linspace(0, len(frames) - 1, n_frames)]
    snaps = sorted((out / "snapshots").glob("round_*.pt"))
    chosen = [("initial", None)]
    for frac, label in ((1 / 3, "after 1/3"), (2 / 3, "after 2/3"), (1.0, "after all")):
        if snaps:
            chosen.append((label, snaps[min(len(snaps) - 1, int(round(frac * len(snaps))) - 1)]))
    od = ObjectDetector(exp.detector, exp.adapt.n_templates)
    panels = []
    for title, path in chosen:
        if path is not None:
            od.model.load_state_dict(torch.load(path, weights_only=False)["model"])
            od.refresh()
        cells = []
        for s, i in picks:
            rgb = stream.rgb(s, i)
            dets = []
            for t in [t for t in stream.targets() if (t.scene_id, t.im_id) == (s, i)]:
                d = od.detect(rgb, t.obj_id, stream.names[t.obj_id], 1)
                _, boxes, _ = gt_boxes_masks(gt, s, i, t.obj_id)
                box = [float(v) for v in d.boxes[0]] if len(d.boxes) else None
                best = (
                    max(boxes, key=lambda b: box_iou(box, b))
                    if (boxes and box)
                    else (boxes or [None])[0]
                )
                ok = box is not None and best is not None and box_iou(box, best) >= 0.5
                dets.append((box, best, ok))
            cells.append((rgb, dets))
        panels.append((title, cells))
    return panels


def cmd_adapt(args) -> int:
    from dataclasses import asdict

    from tqdm import tqdm

    from ossid import adapt_figures as figs
    from ossid.adapt import (
        ExperimentConfig,
        evaluate_variant,
        run_variant,
        snapshot_curve,
        table_md,
        write_variant_outputs,
    )
    from ossid.cli_common import bar_progress
    from sim.bop_writer import atomic_write_text
    from sim.configlib import load_config

    exp = load_config(ExperimentConfig, args.config, args.overrides)
    if args.data:
        from dataclasses import replace

        exp = replace(exp, data=args.data)
    try:  # the dataset and both weights files are readable before anything is written
        from ossid.detector_train import load_detector
        from ossid.pose_estimate import load_scorer
        from ossid.stream import Stream

        Stream(exp.data, exp.split, exp.max_frames)
        load_detector(exp.detector)
        scorer_meta = load_scorer(exp.scorer).meta
    except (ValueError, FileNotFoundError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "config_resolved.json", json.dumps(asdict(exp), indent=1))
    metrics, curves, scatter = {}, {}, {}
    t_all = time.perf_counter()
    # a variant finished under the same settings (its VARIANT/metrics.json) is not run again,
    # so variants can run as separate (parallel) commands and a last one assembles the table
    settings = {k: v for k, v in asdict(exp).items() if k not in ("name", "variants")}
    from ossid.online import ACCEPTING
    from ossid.pose_cache import settings_key

    # a recalibrated scorer changes what the variants that accept poses do
    calibrated = [scorer_meta.get(k) for k in ("threshold", "confidence_threshold")]

    def key_of(variant: str) -> str:
        if variant in ACCEPTING:
            return settings_key({**settings, "calibrated": calibrated})
        return settings_key(settings)

    for v in exp.variants:
        done = out / v / "metrics.json"
        if done.is_file():
            m = json.loads(done.read_text())
            if m.get("settings_key") == key_of(v):
                print(f"{v}: finished before ({done}); not run again")
                scatter[v] = m.pop("score_vs_error")
                if "map_curve" in m:
                    curves[v] = m["map_curve"]
                metrics[v] = m
                continue
        bar = tqdm(desc=f"adapt {v}", unit="target")

        try:
            res = run_variant(exp, v, out / v, bar_progress(bar), key_of(v))
        except (ValueError, FileNotFoundError) as err:
            bar.close()
            print(f"error: {err}", file=sys.stderr)
            return 2
        bar.close()
        write_variant_outputs(out / v, res)
        m = evaluate_variant(exp, out / v, res)
        scatter[v] = m.pop("score_vs_error")
        if v != "zephyr":
            curves[v] = snapshot_curve(exp, out / v)
            m["map_curve"] = curves[v]
        m["settings_key"] = key_of(v)
        atomic_write_text(
            done, json.dumps({**m, "score_vs_error": scatter[v]}, indent=1, default=float)
        )
        metrics[v] = m
        print(
            f"{v}: mAP {m['det_map50']:.1f}  mIoU {m['seg_miou']:.1f}  AR {m['pose_ar']:.1f}  "
            f"{m['ms_per_frame']:.0f} ms/frame  labels {m['labels']} in {m['rounds']} rounds"
        )
    metrics["_total_wall_s"] = time.perf_counter() - t_all
    atomic_write_text(out / "metrics.json", json.dumps(metrics, indent=1, default=float))
    var_metrics = {k: v for k, v in metrics.items() if not k.startswith("_")}
    table = table_md(var_metrics)
    atomic_write_text(out / "table.md", table)
    figs.map_vs_images(curves, out / "map_vs_images.png")
    thr = next(
        (m["threshold"] for m in var_metrics.values() if m.get("threshold") is not None), None
    )
    figs.score_vs_error(scatter, thr, out / "score_vs_error.png", exp.adapt.accept_on)
    figs.time_breakdown(var_metrics, out / "time_breakdown.png")
    if "ossid" in exp.variants:
        figs.qualitative_grid(qualitative_panels(exp, out / "ossid"), out / "qualitative.png")
    print(table)
    print(f"wrote {out} ({metrics['_total_wall_s']:.0f} s)")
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
        print(
            f"{run[-30:]:30s} {v:18s} {m['det_map50']:6.1f} {m['seg_miou']:6.1f} "
            f"{m['pose_ar']:6.1f} {m['ms_per_frame']:9.0f} {m['labels']:7d}"
        )
    return 0


def add_adapt_commands(sub) -> None:
    a = sub.add_parser("adapt", help="run OSSID and its variants on a stream (experiment)")
    a.add_argument("config", help="experiment YAML (e.g. scenes/adapt_bench.yaml)")
    a.add_argument("--out", required=True, help="run folder (resumed when re-run)")
    a.add_argument("--data", help="dataset folder (overrides the config's)")
    a.add_argument("overrides", nargs="*", metavar="key=value", help="config overrides")
    a.set_defaults(func=cmd_adapt)
    c = sub.add_parser("compare", help="print runs of `ossid adapt` side by side")
    c.add_argument("runs", nargs="+")
    c.set_defaults(func=cmd_compare)
