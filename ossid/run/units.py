"""95% bootstrap intervals over scenes (each scene is one independent stream) for the bench's
figures: detection mAP@0.5 and pose AR per variant, and paired differences between variants
(every draw resamples the same scenes for both, so stream-to-stream swings cancel).

A draw picks as many scenes as the run has, with replacement; a scene drawn k times counts
its targets k times. mAP is recomputed from per-target units (score, correct at IoU >= 0.5)
and AR from per-scene matched counts (:func:`ossid.evaluation.scene_counts`), so no draw
re-runs the evaluation. Percentile intervals; the seed is fixed (same run, same intervals).
The draws and percentiles are :mod:`ossid.common.bootstrap`' (the project's one bootstrap).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ossid.common.bootstrap import N_BOOT, draw_indices, percentile_ci
from ossid.evaluation import VISIB_GT_MIN, ar_from_counts, box_iou, gt_boxes_masks, object_ap


@dataclass(frozen=True)
class DetectionUnits:
    """One variant's top-1 detections, one entry per target: ``scene`` (T,) int, ``obj``
    (T,) int, ``score`` (T,) float (-inf without a box), ``tp`` (T,) bool (IoU >= 0.5).

    ``n_gt`` (T,) float: the ground-truth instances each entry's query counts (None: one
    each, the listed setting, where every target is a visible object); with false positives
    counted an absent object's query counts 0. ``interp``: the AP's interpolation, ``voc``
    (all-point, the listed setting's figures) or ``coco`` (101 points, as pycocotools and
    BOP 2024 compute it)."""

    scene: np.ndarray
    obj: np.ndarray
    score: np.ndarray
    tp: np.ndarray
    n_gt: np.ndarray | None = None
    interp: str = "voc"

    def to_dict(self) -> dict:
        """JSON-ready lists (a missing box's -inf score as None)."""
        d = {
            "scene": self.scene.tolist(),
            "obj": self.obj.tolist(),
            "score": [x if np.isfinite(x) else None for x in self.score.tolist()],
            "tp": self.tp.tolist(),
        }
        if self.n_gt is not None:
            d["n_gt"], d["interp"] = self.n_gt.tolist(), self.interp
        return d

    @classmethod
    def from_dict(cls, d: dict) -> DetectionUnits:
        return cls(
            np.asarray(d["scene"], int),
            np.asarray(d["obj"], int),
            np.array([-np.inf if x is None else x for x in d["score"]], float),
            np.asarray(d["tp"], bool),
            np.asarray(d["n_gt"], float) if "n_gt" in d else None,
            d.get("interp", "voc"),
        )


def detection_units(
    records, gt, iou_threshold: float = 0.5, false_positives: bool = False
) -> DetectionUnits:
    """The units of recorded detections against the ground truth.

    Listed setting (``false_positives`` False): targets without a visible instance are
    skipped, as in :func:`ossid.run.metrics.detection_metrics`. With
    ``false_positives`` (the inventory and library settings: a query per object, present or
    not): a query's ground truth is its object's instances visible at least
    :data:`ossid.evaluation.VISIB_GT_MIN`; a box that matches none of them is a false
    positive, except one that matches a barely visible instance (ignored, as COCO and the
    BOP toolkit ignore such ground truth); AP with COCO's interpolation."""
    rows = []
    for r in records:
        inst, boxes, _ = gt_boxes_masks(gt, r.scene_id, r.im_id, r.obj_id)
        box, score = r.detection.box, r.detection.score
        if not false_positives:
            if not boxes:
                continue
            if box is None:
                rows.append((r.scene_id, r.obj_id, -np.inf, False, 1))
                continue
            best = max(box_iou(box, b) for b in boxes)
            rows.append((r.scene_id, r.obj_id, score, best >= iou_threshold, 1))
            continue
        seen = [g.visib_fract is None or g.visib_fract >= VISIB_GT_MIN for g in inst]
        valid = [b for b, v in zip(boxes, seen) if v and b[2] > b[0]]
        faint = [b for b, v in zip(boxes, seen) if not v and b[2] > b[0]]
        if box is None:
            if valid:
                rows.append((r.scene_id, r.obj_id, -np.inf, False, len(valid)))
            continue
        hit = bool(valid) and max(box_iou(box, b) for b in valid) >= iou_threshold
        if not hit and faint and max(box_iou(box, b) for b in faint) >= iou_threshold:
            if valid:  # the box ignored, the query's ground truth still counted
                rows.append((r.scene_id, r.obj_id, -np.inf, False, len(valid)))
            continue
        rows.append((r.scene_id, r.obj_id, score, hit, len(valid)))
    a = np.array(rows, dtype=object).reshape(-1, 5)
    return DetectionUnits(
        a[:, 0].astype(int),
        a[:, 1].astype(int),
        a[:, 2].astype(float),
        a[:, 3].astype(bool),
        a[:, 4].astype(float) if false_positives else None,
        "coco" if false_positives else "voc",
    )


def unit_aps(u: DetectionUnits, scene_weight: dict[int, float]) -> dict[int, float]:
    """Per object, AP@0.5 (fraction) with each target weighted by its scene's count in the
    draw (objects without ground truth in the draw are left out)."""
    w = np.array([scene_weight.get(s, 0.0) for s in u.scene])
    n_gt = np.ones(len(w)) if u.n_gt is None else u.n_gt
    aps = {}
    for o in np.unique(u.obj[w > 0]):
        sel = (u.obj == o) & (w > 0)
        total = float((w[sel] * n_gt[sel]).sum())
        if total <= 0:
            continue
        det = sel & np.isfinite(u.score)
        if u.interp == "coco":
            aps[int(o)] = object_ap(u.score[det], u.tp[det], total, w[det])
            continue
        order = np.argsort(-u.score[det], kind="stable")
        wd, tp = w[det][order], u.tp[det][order]
        ctp, cfp = np.cumsum(wd * tp), np.cumsum(wd * ~tp)
        if len(ctp) == 0:
            aps[int(o)] = 0.0
            continue
        rec = np.concatenate([[0.0], ctp / total, [1.0]])
        prec = np.concatenate([[0.0], ctp / np.maximum(ctp + cfp, 1e-12), [0.0]])
        prec = np.maximum.accumulate(prec[::-1])[::-1]
        steps = np.nonzero(rec[1:] != rec[:-1])[0]
        aps[int(o)] = float(np.sum((rec[steps + 1] - rec[steps]) * prec[steps + 1]))
    return aps


def weighted_map(u: DetectionUnits, scene_weight: dict[int, float]) -> float:
    """mAP@0.5 (percent) with each target weighted by its scene's count in the draw; equal
    to :func:`ossid.evaluation.mean_ap` when every weight is 1 (listed setting)."""
    aps = list(unit_aps(u, scene_weight).values())
    return 100.0 * float(np.mean(aps)) if aps else float("nan")


def scene_draws(scenes, n_boot: int = N_BOOT, seed: int = 0) -> list[dict[int, float]]:
    """``n_boot`` draws of the scenes with replacement, each {scene: times drawn}."""
    scenes = sorted(scenes)
    out = []
    for idx in draw_indices(len(scenes), n_boot, np.random.default_rng(seed)):
        counts = np.bincount(idx, minlength=len(scenes))
        out.append({s: float(c) for s, c in zip(scenes, counts) if c})
    return out


def _summary(point: float, values: np.ndarray, n_targets: int, n_scenes: int) -> dict:
    lo, hi = percentile_ci(values)
    return {
        "value": point,
        "ci95": [lo, hi],
        "targets": n_targets,
        "scenes": n_scenes,
    }


def bench_intervals(
    units: dict[str, DetectionUnits],
    pose_counts: dict[str, dict[int, dict]],
    pairs: list[tuple[str, str, str]],
    shares: list[tuple[str, str, str]] = (),
    n_boot: int = N_BOOT,
    seed: int = 0,
) -> dict:
    """Intervals of ``map50`` and ``ar`` per variant (``units``, ``pose_counts``: per
    variant) and of each ``(metric, a, b)`` difference a - b in ``pairs`` (metric ``map50``
    or ``ar``), all over the same scene draws; ``shares`` (a, base, top): the share of the
    base-to-top mAP gap that a closes, (a - base) / (top - base), in percent. Returns
    {"variants": {v: {metric: summary}}, "differences": {"metric: a - b": summary},
    "shares": {"a of base..top": summary}}, a summary being value, ci95, targets, scenes."""
    scenes = set()
    for u in units.values():
        scenes |= set(u.scene.tolist())
    for c in pose_counts.values():
        scenes |= set(c)
    draws = scene_draws(scenes, n_boot, seed)
    ones = {s: 1.0 for s in scenes}

    def ar_of(v, wmap):
        c = pose_counts[v]
        keys = sorted(c)
        return ar_from_counts([c[k] for k in keys], [wmap.get(k, 0.0) for k in keys])

    fns = {
        "map50": lambda v, wmap: weighted_map(units[v], wmap),
        "ar": ar_of,
    }
    have = {"map50": set(units), "ar": set(pose_counts)}
    n_t = {v: len(u.scene) for v, u in units.items()}
    boot: dict[tuple[str, str], np.ndarray] = {}
    out: dict = {"variants": {}, "differences": {}, "shares": {}}
    for metric, fn in fns.items():
        for v in sorted(have[metric]):
            vals = np.array([fn(v, d) for d in draws])
            boot[(metric, v)] = vals
            n = n_t.get(v, 0) if metric == "map50" else sum(c["n"] for c in pose_counts[v].values())
            out["variants"].setdefault(v, {})[metric] = _summary(fn(v, ones), vals, n, len(scenes))
    for metric, a, b in pairs:
        if (metric, a) not in boot or (metric, b) not in boot:
            continue
        diff = boot[(metric, a)] - boot[(metric, b)]
        point = out["variants"][a][metric]["value"] - out["variants"][b][metric]["value"]
        n = out["variants"][a][metric]["targets"]
        out["differences"][f"{metric}: {a} - {b}"] = _summary(point, diff, n, len(scenes))
    for a, base, top in shares:
        keys = [("map50", v) for v in (a, base, top)]
        if not all(k in boot for k in keys):
            continue
        va, vb, vt = (boot[k] for k in keys)
        with np.errstate(divide="ignore", invalid="ignore"):
            share = 100.0 * (va - vb) / (vt - vb)
        p = [out["variants"][v]["map50"]["value"] for v in (a, base, top)]
        point = 100.0 * (p[0] - p[1]) / (p[2] - p[1]) if p[2] != p[1] else float("nan")
        share = share[np.isfinite(share)]
        out["shares"][f"{a} of {base}..{top}"] = _summary(
            point, share if len(share) else np.array([np.nan]), n_t.get(a, 0), len(scenes)
        )
    return out
