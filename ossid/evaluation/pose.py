"""BOP 2019 pose evaluation: greedy matching, recalls and average recalls (the results CSV
format: :mod:`ossid.evaluation.results_csv`).

Follows the BOP toolkit's ``eval_bop19_pose.py`` (``eval_calc_errors.py``,
``eval_calc_scores.py``, ``pose_matching.py``, ``score.py``) for the 6D localisation task:

* Targets: ``test_targets_bop19.json``; in each image, the ``inst_count`` most visible GT
  instances (``visib_fract``) of each target object are the valid GT (BOP's
  ``visib_gt_min = -1``). Only the ``inst_count`` top-scored estimates of each target count.
* Errors of each estimate against every GT instance of its object in the image: VSD (delta
  15 mm, taus 0.05..0.5 x diameter), MSSD (/ diameter), MSPD (x 640 / image width), with
  bop_toolkit's shortcuts (VSD = 1 when the bounding spheres' projections do not overlap,
  MSSD = inf when their centres are a diameter or more apart).
* Per error type, threshold (and tau for VSD), estimates in decreasing score order take the
  unmatched valid GT with the lowest error below the threshold (strictly); recall = matched
  GT / valid GT over all targets. AR_VSD averages 10 taus x 10 thresholds, AR_MSSD and
  AR_MSPD 10 thresholds each, AR is their mean. Missing estimates are misses.

Percentages in the returned dictionaries; poses model-to-camera, OpenCV camera, mm.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ossid.evaluation.pose_errors import (
    DepthRenderer,
    mspd,
    mssd,
    symmetry_transforms,
    vsd_from_depths,
)
from ossid.evaluation.results_csv import ResultRow, ResultsFormatError, read_results_csv
from sim.bop import BopFormatError, open_bop
from sim.render_depth import PyrenderDepthRenderer

logger = logging.getLogger(__name__)

VSD_DELTA_MM = 15.0
VSD_TAUS = np.arange(0.05, 0.51, 0.05)  # fractions of the diameter (bop_toolkit's values)
VSD_THRESHOLDS = np.arange(0.05, 0.51, 0.05)
MSSD_THRESHOLDS = np.arange(0.05, 0.51, 0.05)  # fractions of the diameter
MSPD_THRESHOLDS = np.arange(5, 51, 5).astype(np.float64)  # pixels at 640 px image width


def match_poses(scores, errors, threshold: float, gt_valid=None, max_ests: int | None = None):
    """Greedy BOP matching of estimates to GT instances of one object in one image.

    ``scores`` (E,), ``errors`` (E, G) (already normalised like the threshold), ``gt_valid``
    (G,) bool (None: all valid). Estimates in decreasing score order (ties: input order), the
    first ``max_ests`` only, each take the unmatched valid GT with the lowest error that is
    strictly below ``threshold`` (ties: the lowest GT index). Returns (E,) int: the matched
    GT index of each estimate, -1 for none.
    """
    errors = np.asarray(errors, dtype=np.float64)
    if errors.ndim != 2 or len(errors) != len(scores):
        raise ValueError(f"errors must be (E, G) with E = {len(scores)}, got {errors.shape}")
    n_gt = errors.shape[1]
    valid = np.ones(n_gt, bool) if gt_valid is None else np.asarray(gt_valid, bool)
    order = sorted(range(len(scores)), key=lambda i: scores[i], reverse=True)
    if max_ests is not None and max_ests > 0:
        order = order[:max_ests]
    out = np.full(len(scores), -1, dtype=np.int64)
    free = valid.copy()
    for e in order:
        cand = np.where(free & (errors[e] < threshold), errors[e], np.inf)
        if n_gt and np.isfinite(cand).any():
            g = int(np.argmin(cand))  # argmin returns the first of equal minima
            out[e], free[g] = g, False
    return out


@dataclass
class _TargetErrors:
    """Errors of one target's considered estimates: vsd (E, G, taus), mssd, mspd (E, G),
    already normalised (by diameter, 640 / width); ``valid`` (G,) over the object's GT."""

    obj_id: int
    scores: list[float]
    vsd: np.ndarray
    mssd: np.ndarray
    mspd: np.ndarray
    valid: np.ndarray
    scene_id: int = 0


def _sphere_projections_overlap(radius: float, t1: np.ndarray, t2: np.ndarray) -> bool:
    if t1[2] == 0 or t2[2] == 0:
        return False
    dist = np.linalg.norm(t1[:2] / t1[2] - t2[:2] / t2[2])
    return bool(dist < radius * (1.0 / t1[2] + 1.0 / t2[2]))


def _valid_gt(instances, im_targets: dict[int, int]) -> np.ndarray:
    """The ``inst_count`` most visible GT instances of each target object (stable order)."""
    vis = [-math.inf if g.visib_fract is None else g.visib_fract for g in instances]
    order = sorted(range(len(instances)), key=lambda i: vis[i], reverse=True)
    left = dict(im_targets)
    valid = np.zeros(len(instances), bool)
    for i in order:
        obj = instances[i].obj_id
        if left.get(obj, 0) > 0:
            valid[i], left[obj] = True, left[obj] - 1
    return valid


def _image_errors(obs, gt, scene_id, im_id, im_targets, ests, models, syms, ren, delta_mm):
    o = obs.observation(scene_id, im_id)
    shape, K = o.depth_mm.shape, o.K
    width_scale = 640.0 / shape[1]
    instances = gt.instances(scene_id, im_id)
    valid_all = _valid_gt(instances, im_targets)
    gt_depth: dict[int, np.ndarray] = {}
    out = []
    for obj_id, inst_count in im_targets.items():
        if obj_id not in models:
            raise BopFormatError(
                obs.root / "models" / "models_info.json",
                f"target object {obj_id} (scene {scene_id}, im {im_id}) has no model",
            )
        model, diameter = models[obj_id], float(models[obj_id].info["diameter"])
        gts = [(i, g) for i, g in enumerate(instances) if g.obj_id == obj_id]
        cands = sorted(ests.get(obj_id, []), key=lambda e: e.score, reverse=True)[:inst_count]
        n_e, n_g = len(cands), len(gts)
        v = np.ones((n_e, n_g, len(VSD_TAUS)))
        s, p = np.full((n_e, n_g), np.inf), np.full((n_e, n_g), np.inf)
        for a, est in enumerate(cands):
            depth_est = None
            for b, (gi, g) in enumerate(gts):
                if np.linalg.norm(est.t_mm - g.t_mm) < diameter:
                    s[a, b] = mssd(est.R, est.t_mm, g.R, g.t_mm, model.vertices_mm, syms[obj_id])
                s[a, b] /= diameter
                p[a, b] = width_scale * mspd(
                    est.R, est.t_mm, g.R, g.t_mm, K, model.vertices_mm, syms[obj_id]
                )
                if _sphere_projections_overlap(0.5 * diameter, est.t_mm, g.t_mm):
                    if depth_est is None:
                        depth_est = ren.render(obj_id, est.R, est.t_mm, K, shape)
                    if gi not in gt_depth:
                        gt_depth[gi] = ren.render(obj_id, g.R, g.t_mm, K, shape)
                    v[a, b] = vsd_from_depths(
                        depth_est, gt_depth[gi], o.depth_mm, K, delta_mm, VSD_TAUS, diameter
                    )
        valid = valid_all[[gi for gi, _ in gts]] if gts else np.zeros(0, bool)
        out.append(_TargetErrors(obj_id, [e.score for e in cands], v, s, p, valid, scene_id))
    return out


def _recalls(errs: list[_TargetErrors], kind: str, thresholds, tau_index=None):
    """(total recall, {obj_id: recall}) per threshold, as lists over ``thresholds``."""
    total, per_obj = [], []
    for th in thresholds:
        tp, tars = 0, 0
        obj_tp: dict[int, int] = {}
        obj_tars: dict[int, int] = {}
        for te in errs:
            e = getattr(te, kind)
            e = e[..., tau_index] if tau_index is not None else e
            matched = int(np.count_nonzero(match_poses(te.scores, e, th, te.valid) >= 0))
            n_valid = int(np.count_nonzero(te.valid))
            tp, tars = tp + matched, tars + n_valid
            obj_tp[te.obj_id] = obj_tp.get(te.obj_id, 0) + matched
            obj_tars[te.obj_id] = obj_tars.get(te.obj_id, 0) + n_valid
        total.append(tp / tars if tars else 0.0)
        per_obj.append({o: (obj_tp[o] / n if n else 0.0) for o, n in obj_tars.items()})
    return total, per_obj


def scene_counts(errs: list[_TargetErrors]) -> dict[int, dict]:
    """Per scene: ``n`` valid GT instances and matched counts per threshold (``vsd`` taus x
    thresholds, ``mssd``, ``mspd``), the sums behind the recalls; a bootstrap over scenes
    recomputes AR from them (:func:`ar_from_counts`)."""
    out: dict[int, dict] = {}
    kinds = (("mssd", MSSD_THRESHOLDS), ("mspd", MSPD_THRESHOLDS))
    for te in errs:
        c = out.setdefault(
            te.scene_id,
            {
                "n": 0,
                "vsd": np.zeros((len(VSD_TAUS), len(VSD_THRESHOLDS)), int),
                "mssd": np.zeros(len(MSSD_THRESHOLDS), int),
                "mspd": np.zeros(len(MSPD_THRESHOLDS), int),
            },
        )
        c["n"] += int(np.count_nonzero(te.valid))
        for k in range(len(VSD_TAUS)):
            for j, th in enumerate(VSD_THRESHOLDS):
                c["vsd"][k, j] += np.count_nonzero(
                    match_poses(te.scores, te.vsd[..., k], th, te.valid) >= 0
                )
        for kind, ths in kinds:
            for j, th in enumerate(ths):
                c[kind][j] += np.count_nonzero(
                    match_poses(te.scores, getattr(te, kind), th, te.valid) >= 0
                )
    return {
        s: {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in c.items()}
        for s, c in out.items()
    }


def ar_from_counts(counts: list[dict], weights=None) -> float:
    """BOP AR (percent) of the pooled per-scene counts of :func:`scene_counts`, each scene
    counted ``weights[i]`` times (a bootstrap draw; None: once)."""
    w = np.ones(len(counts)) if weights is None else np.asarray(weights, float)
    n = sum(wi * c["n"] for wi, c in zip(w, counts))
    if n == 0:
        return 0.0
    parts = [
        float(np.mean(sum(wi * np.asarray(c[kind], float) for wi, c in zip(w, counts)) / n))
        for kind in ("vsd", "mssd", "mspd")
    ]
    return 100.0 * float(np.mean(parts))


def _average_time(ests: Sequence[ResultRow], path) -> float:
    """BOP's average time per image: -1 if any estimate's time is unknown (< 0)."""
    times: dict[tuple[int, int], float] = {}
    for e in ests:
        if e.time_s < 0:
            return -1.0
        key = (e.scene_id, e.im_id)
        if key in times and abs(times[key] - e.time_s) > 1e-3:
            raise ResultsFormatError(
                path, None, f"scene {key[0]} image {key[1]}: estimates have different times"
            )
        times.setdefault(key, e.time_s)
    return float(np.mean(list(times.values()))) if times else -1.0


def evaluate_poses(
    data_root,
    results_csv,
    split: str = "test",
    renderer: DepthRenderer | None = None,
    vsd_delta_mm: float = VSD_DELTA_MM,
    max_sym_disc_step: float = 0.01,
    images: set[tuple[int, int]] | None = None,
) -> dict:
    """BOP 2019 evaluation of a results CSV on ``data_root/split``.

    ``images``: evaluate only the targets of these (scene_id, im_id) (e.g. a run over the
    first N images); None: every target of the split.

    ``renderer``: depth renderer for VSD (None: a :class:`PyrenderDepthRenderer` of the
    dataset's models, closed at the end). Returns ``ar``, ``ar_vsd``, ``ar_mssd``, ``ar_mspd``
    (percent), ``recalls`` (percent per threshold; VSD: taus x thresholds), ``per_object``
    ({obj_id: ar, ar_vsd, ar_mssd, ar_mspd, gt_count}), ``num_targets`` (targets file
    entries), ``num_gt`` (valid GT instances), ``num_estimates`` (CSV rows),
    ``num_estimates_evaluated`` (top ``inst_count`` of targets), ``per_scene`` (the matched
    counts of :func:`scene_counts`, for intervals), ``average_time_per_image_s``
    (-1 unknown) and ``eval_time_s``.
    """

    t0 = time.perf_counter()
    obs, gt = open_bop(data_root, split)
    targets = obs.targets()
    if images is not None:
        targets = [t for t in targets if (t.scene_id, t.im_id) in images]
    ests = read_results_csv(results_csv)
    avg_time = _average_time(ests, results_csv)
    models = obs.models()
    syms = {}
    for obj_id, m in models.items():
        try:
            syms[obj_id] = symmetry_transforms(m.info, max_sym_disc_step)
        except (ValueError, TypeError) as e:
            raise BopFormatError(
                Path(data_root) / "models" / "models_info.json", f"obj {obj_id}: {e}"
            ) from e
    by_image: dict[tuple[int, int], dict[int, list[ResultRow]]] = {}
    for e in ests:
        by_image.setdefault((e.scene_id, e.im_id), {}).setdefault(e.obj_id, []).append(e)
    im_targets: dict[tuple[int, int], dict[int, int]] = {}
    for t in targets:
        im_targets.setdefault((t.scene_id, t.im_id), {})[t.obj_id] = t.inst_count
    own = renderer is None
    ren = PyrenderDepthRenderer(models) if own else renderer
    errs: list[_TargetErrors] = []
    try:
        for (scene_id, im_id), tg in im_targets.items():
            errs += _image_errors(
                obs,
                gt,
                scene_id,
                im_id,
                tg,
                by_image.get((scene_id, im_id), {}),
                models,
                syms,
                ren,
                vsd_delta_mm,
            )
    finally:
        if own:
            ren.close()
    vsd_rec, vsd_obj = [], []
    for k in range(len(VSD_TAUS)):
        r, o = _recalls(errs, "vsd", VSD_THRESHOLDS, k)
        vsd_rec.append(r)
        vsd_obj += o
    mssd_rec, mssd_obj = _recalls(errs, "mssd", MSSD_THRESHOLDS)
    mspd_rec, mspd_obj = _recalls(errs, "mspd", MSPD_THRESHOLDS)
    ar = {"vsd": float(np.mean(vsd_rec)), "mssd": float(np.mean(mssd_rec))}
    ar["mspd"] = float(np.mean(mspd_rec))
    gt_count: dict[int, int] = {}
    for te in errs:
        gt_count[te.obj_id] = gt_count.get(te.obj_id, 0) + int(np.count_nonzero(te.valid))
    per_object = {}
    for o in sorted(gt_count):
        a = {
            k: 100.0 * float(np.mean([d[o] for d in objs]))
            for k, objs in (("ar_vsd", vsd_obj), ("ar_mssd", mssd_obj), ("ar_mspd", mspd_obj))
        }
        a["ar"] = float(np.mean(list(a.values())))
        per_object[o] = {**a, "gt_count": gt_count[o]}
    result = {
        "ar": 100.0 * float(np.mean(list(ar.values()))),
        "ar_vsd": 100.0 * ar["vsd"],
        "ar_mssd": 100.0 * ar["mssd"],
        "ar_mspd": 100.0 * ar["mspd"],
        "recalls": {
            "vsd": [[100.0 * x for x in row] for row in vsd_rec],
            "mssd": [100.0 * x for x in mssd_rec],
            "mspd": [100.0 * x for x in mspd_rec],
        },
        "per_object": per_object,
        "per_scene": scene_counts(errs),
        "num_targets": len(targets),
        "num_gt": int(sum(gt_count.values())),
        "num_estimates": len(ests),
        "num_estimates_evaluated": int(sum(len(te.scores) for te in errs)),
        "average_time_per_image_s": avg_time,
        "eval_time_s": time.perf_counter() - t0,
    }
    logger.info(
        "%s: AR %.2f (VSD %.2f, MSSD %.2f, MSPD %.2f) over %d GT of %d targets, %d estimates",
        results_csv,
        result["ar"],
        result["ar_vsd"],
        result["ar_mssd"],
        result["ar_mspd"],
        result["num_gt"],
        len(targets),
        len(ests),
    )
    return result
