"""An experiment cell's streams taken as one test set, as BOP scores a dataset of many scenes.

The per-stream figures of :mod:`ossid.experiment.results` average each stream's own AP. A
stream is one static scene, so an object absent from it has no target there and its
estimates count against nothing: in the ``inventory`` and ``library`` settings, where most
queries ask for absent objects, the per-stream AP cannot see the false positives a method
outputs for them. Pooled, an object's AP runs over every stream's frames at once, and its
estimates in the streams that do not show it are its false positives: BOP 2024's 6D
detection AP over a test set, and detection AP@0.5 with false positives alike.

Figures: per variant, ``det_ap_fp`` (detection AP@0.5, boxes of absent objects counted
false, COCO interpolation: :mod:`ossid.run.units`) and ``pose_det_ap`` (BOP 2024 6D
detection AP: :class:`ossid.evaluation.PooledUnits`), each with its 95% percentile interval
over draws of the streams (a stream drawn k times counts k times); per difference ``a-b`` the
paired difference at the same draws. A variant whose runs lack the units (scored before
they were written) gets None.
"""

from __future__ import annotations

import numpy as np

from ossid.common.bootstrap import draw_indices, percentile_ci
from ossid.evaluation import PooledUnits
from ossid.run.units import DetectionUnits, weighted_map

__all__ = ["N_BOOT_POOLED", "POOLED_METRICS", "PooledCell", "pooled_figures"]

#: draws of the pooled intervals (each draw re-ranks every object's estimates)
N_BOOT_POOLED = 500
#: the pooled figures and their titles
POOLED_METRICS = (
    ("det_ap_fp", "Detection AP@0.5 with false positives, streams pooled"),
    ("pose_det_ap", "6D detection AP (BOP 2024), streams pooled"),
)
#: a stream's scene ids are offset by its index times this in the pooled detection units
SCENE_STRIDE = 1_000_000


class PooledCell:
    """One variant's units over a cell's streams (``summaries``: the task summaries of
    :func:`ossid.experiment.run.summary_of`, one a stream, in stream order)."""

    def __init__(self, summaries: list[dict]):
        self.n = len(summaries)
        det = [s.get("_det_units") for s in summaries]
        pose = [s.get("_pose_det_units") for s in summaries]
        self.det = None if any(d is None for d in det) else _joined(det)
        self.pose = None if any(p is None for p in pose) else PooledUnits(pose)

    def figure(self, key: str, counts: np.ndarray) -> float:
        """``key`` (:data:`POOLED_METRICS`) with stream i counted ``counts[i]`` times; NaN
        without the units."""
        if key == "det_ap_fp":
            if self.det is None:
                return float("nan")
            weights = {
                i * SCENE_STRIDE + s: float(c)
                for i, c in enumerate(counts)
                if c
                for s in self.det[1][i]
            }
            return weighted_map(self.det[0], weights)
        if self.pose is None:
            return float("nan")
        return self.pose.ap(counts)["map"]


def _joined(dicts: list[dict]) -> tuple[DetectionUnits, list[list[int]]]:
    """The streams' detection units as one set (scene ids offset by stream) and each
    stream's scene ids as they are in it."""
    units = [DetectionUnits.from_dict(d) for d in dicts]
    scenes = [sorted({int(s) for s in u.scene}) for u in units]
    n_gt = [u.n_gt if u.n_gt is not None else np.ones(len(u.scene)) for u in units]
    joined = DetectionUnits(
        np.concatenate([u.scene + i * SCENE_STRIDE for i, u in enumerate(units)]).astype(int),
        np.concatenate([u.obj for u in units]).astype(int),
        np.concatenate([u.score for u in units]).astype(float),
        np.concatenate([u.tp for u in units]).astype(bool),
        np.concatenate(n_gt).astype(float),
        "coco",
    )
    return joined, scenes


def pooled_figures(
    per_variant: dict[str, list[dict]],
    differences: list[str],
    n_boot: int = N_BOOT_POOLED,
    seed: int = 0,
) -> dict:
    """``{"variants": {v: {key: interval}}, "differences": {"a-b:key": interval}}`` over
    the streams of one cell (``per_variant``: variant -> its task summaries, the same
    streams in the same order for every variant); each interval ``{"mean", "ci95"}`` (the
    pooled figure and its percentile interval; None where undefined)."""
    cells = {v: PooledCell(s) for v, s in per_variant.items()}
    n = len(next(iter(per_variant.values())))
    draws = draw_indices(n, n_boot, np.random.default_rng(seed))
    counts = [np.bincount(d, minlength=n) for d in draws]
    whole = np.ones(n)
    values: dict[str, dict[str, np.ndarray]] = {}
    out = {"variants": {}, "differences": {}, "n_boot": n_boot}
    for v, c in cells.items():
        out["variants"][v], values[v] = {}, {}
        for key, _ in POOLED_METRICS:
            point = c.figure(key, whole)
            drawn = np.array([c.figure(key, k) for k in counts]) if np.isfinite(point) else None
            values[v][key] = drawn
            out["variants"][v][key] = _interval(point, drawn)
    for d in differences:
        a, _, b = d.partition("-")
        if a not in cells or b not in cells:
            continue
        for key, _ in POOLED_METRICS:
            pa, pb = cells[a].figure(key, whole), cells[b].figure(key, whole)
            da, db = values[a][key], values[b][key]
            drawn = None if da is None or db is None else da - db
            out["differences"][f"{d}:{key}"] = _interval(pa - pb, drawn)
    return out


def _interval(point: float, drawn) -> dict:
    if not np.isfinite(point) or drawn is None:
        return {"mean": None, "ci95": [None, None]}
    ok = drawn[np.isfinite(drawn)]
    lo, hi = percentile_ci(ok) if len(ok) else (None, None)
    return {"mean": float(point), "ci95": [lo, hi]}
