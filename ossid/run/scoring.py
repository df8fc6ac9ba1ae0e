"""Scoring a variant's outputs against ground truth, the intervals that matter, and the
run's report (``metrics.json``, ``table.md``, figures); also what a run on a stream without
ground truth records instead."""

from __future__ import annotations

import json
from pathlib import Path

from ossid.evaluation import evaluate_pose_detection, evaluate_poses
from ossid.figures import map_vs_images, qualitative_grid, score_vs_error, time_breakdown
from ossid.online import GroundTruthStore
from ossid.run.config import RunConfig, VariantRun
from ossid.run.metrics import (
    detection_metrics,
    label_precision,
    pose_error_vs_score,
    presence_decisions,
    timing,
)
from ossid.run.report import qualitative_panels, table_md, table_unscored
from ossid.run.units import DetectionUnits, bench_intervals, detection_units
from sim.atomic import atomic_write_text

#: variants that read ground truth (refused on a stream without it)
GT_VARIANTS = ("oracle",)


def has_ground_truth(root, split: str) -> bool:
    """Whether every scene folder of ``root/split`` has its ``scene_gt.json`` (and there is
    one): what evaluating a run, and the oracle, need."""
    split_dir = Path(root) / split
    scenes = (
        [p for p in split_dir.iterdir() if p.is_dir() and p.name.isdigit()]
        if split_dir.is_dir()
        else []
    )
    return bool(scenes) and all((p / "scene_gt.json").is_file() for p in scenes)


def run_summary(res: VariantRun) -> dict:
    """What a run measures without ground truth: timings, labels, rounds, thresholds."""
    state, stream = res.state, res.stream
    t = timing(state.records, len(stream.frames()))
    return {
        "evaluated": False,
        "ms_per_frame": t["total"],
        "ms_breakdown": t,
        "frames": len(stream.frames()),
        "targets": len(state.records),
        "labels": len(state.labels),
        "rounds": state.rounds,
        "threshold": res.cfg.accept.threshold,
        "score_threshold": res.cfg.accept.score_threshold,
        "full_frame_threshold": res.cfg.accept.full_frame_threshold,
        "accept_on": res.cfg.accept.quantity,
        "wall_s": res.wall_s,
    }


def evaluate_variant(exp: RunConfig, out: Path, res: VariantRun) -> dict:
    """Metrics of one variant against the ground truth (after its run)."""
    state, stream = res.state, res.stream
    gt = GroundTruthStore(exp.data, exp.split)
    fp = exp.targets != "listed"  # no object list: every query's box counts
    det = detection_metrics(state.records, gt, false_positives=fp)
    units = detection_units(state.records, gt, false_positives=fp)
    frames = set(stream.frames())
    posed = res.cfg.variant != "oracle" or res.cfg.oracle.pose
    if posed:
        pose = evaluate_poses(exp.data, out / "results.csv", exp.split, images=frames)
        # BOP 2024's 6D detection AP (false positives counted), in every setting
        pose_det = evaluate_pose_detection(exp.data, out / "results.csv", exp.split, images=frames)
    else:  # the oracle run for its detector only: no AR (not zero), nothing scored
        nan = float("nan")
        pose = {"ar": nan, "per_scene": None, "ar_vsd": nan, "ar_mssd": nan, "ar_mspd": nan}
        pose_det = {"map": nan, "map_mssd": nan, "map_mspd": nan}
    scored = {
        **run_summary(res),
        "evaluated": True,
        "det_map50": det["map50"],
        "seg_miou": det["miou"],
        "pose_ar": pose["ar"],
        "pose_ar_parts": {k: pose[k] for k in ("ar_vsd", "ar_mssd", "ar_mspd")},
        "targets_setting": exp.targets,
        # detection AP: listed, VOC all-point over the listed targets; scene / library,
        # COCO-interpolated with the boxes of absent objects as false positives
        "det_ap_kind": "coco_fp" if fp else "voc_listed",
        "pose_det_ap": pose_det["map"],
        "pose_det_ap_parts": {k: pose_det[k] for k in ("map_mssd", "map_mspd")},
        "label_rounds": label_precision(state.records, gt, state.round_log),
        # the presence stage's decisions against the ground truth (empty: it was off)
        "presence": presence_decisions(state.records, gt),
        "score_vs_error": pose_error_vs_score(state.records, gt, stream.models()),
        # what the bootstrap over scenes recomputes the figures from (ossid.run.units)
        "det_units": units.to_dict(),
        "pose_scene_counts": pose["per_scene"],
        # each estimate's 6D matches, to pool streams as one test set (ossid.experiment.pooled)
        "pose_det_units": pose_det.get("units"),
    }
    if not posed:
        del scored["pose_scene_counts"], scored["pose_det_units"]
    return scored


# the differences that matter, each over the same scene draws (a - b)
PAIRS = [
    ("map50", "ossid", "baseline"),
    ("map50", "ossid", "oracle"),
    ("map50", "oracle", "baseline"),
    ("map50", "ossid_conf_filter", "baseline"),
    ("map50", "transductive", "baseline"),
    ("ar", "ossid", "zephyr"),
    ("ar", "ossid_conf_filter", "zephyr"),
]


def run_intervals(metrics: dict) -> dict:
    """95% bootstrap intervals over scenes of every variant's mAP and AR, of the differences
    in :data:`PAIRS` and of the share of the baseline-to-oracle gap OSSID closes."""
    units, counts = {}, {}
    for v, m in metrics.items():
        if "det_units" in m:  # zephyr's boxes are its projected poses
            units[v] = DetectionUnits.from_dict(m["det_units"])
        if "pose_scene_counts" in m:
            counts[v] = {int(k): c for k, c in m["pose_scene_counts"].items()}
    shares = [("ossid", "baseline", "oracle"), ("ossid_conf_filter", "baseline", "oracle")]
    return bench_intervals(units, counts, PAIRS, shares)


def variant_line(v: str, m: dict) -> str:
    """One line per variant for the console."""
    tail = f"{m['ms_per_frame']:.0f} ms/frame  labels {m['labels']} in {m['rounds']} rounds"
    if not m.get("evaluated", True):
        return f"{v}: (no ground truth: not scored)  {tail}"
    return f"{v}: mAP {m['det_map50']:.1f}  mIoU {m['seg_miou']:.1f}  AR {m['pose_ar']:.1f}  {tail}"


def write_report(exp: RunConfig, out: Path, metrics: dict, curves, scatter, echo) -> dict:
    """``metrics.json``, ``table.md`` and the figures of a run's variants (``intervals.json``
    and the metric figures only when every variant is scored)."""
    var_metrics = {k: v for k, v in metrics.items() if not k.startswith("_")}
    if not all(m.get("evaluated", True) for m in var_metrics.values()):
        atomic_write_text(out / "metrics.json", json.dumps(metrics, indent=1, default=float))
        atomic_write_text(out / "table.md", table_unscored(var_metrics))
        time_breakdown(var_metrics, out / "time_breakdown.png")
        echo(
            f"{exp.data}: no ground truth, so no mAP or AR; detections.json, results.csv, "
            f"labels.json and timings are in {out}/VARIANT. Score them later against a dataset "
            f"with ground truth: ossid evaluate {out} --data DATA"
        )
        return metrics
    intervals = run_intervals(var_metrics)
    metrics["_intervals"] = intervals
    atomic_write_text(out / "metrics.json", json.dumps(metrics, indent=1, default=float))
    atomic_write_text(out / "intervals.json", json.dumps(intervals, indent=1, default=float))
    atomic_write_text(out / "table.md", table_md(var_metrics, intervals))
    for k, s in intervals["differences"].items():
        echo(f"{k}: {s['value']:+.1f} (95% CI {s['ci95'][0]:+.1f} to {s['ci95'][1]:+.1f})")
    map_vs_images(curves, out / "map_vs_images.png")
    thr = next(
        (m["threshold"] for m in var_metrics.values() if m.get("threshold") is not None), None
    )
    shown = "score" if exp.adapt.accept.quantity == "score" else "confidence"  # joint: confidence
    score_vs_error(scatter, thr, out / "score_vs_error.png", shown)
    time_breakdown(var_metrics, out / "time_breakdown.png")
    if "ossid" in exp.variants:
        qualitative_grid(qualitative_panels(exp, out / "ossid"), out / "qualitative.png")
    return metrics
