"""BOP 2024 6D object detection: average precision of pose estimates over MSSD and MSPD
thresholds, with false positives counted (no per-image object list is given).

Follows the BOP toolkit's ``scripts/eval_bop24_pose.py`` (``eval_calc_errors.py`` and
``eval_calc_scores.py`` in ``--eval_mode=detection``, ``pose_matching.match_poses``,
``score.calc_pose_detection_scores`` and ``score.calc_ap``):

* Every estimate of the results CSV in the evaluated images counts (``n_top = 0``); its
  errors are taken against every GT instance of its object in the image: MSSD / diameter
  (inf when the centres are a diameter or more apart, the toolkit's shortcut) and MSPD
  x 640 / image width.
* Per threshold, estimates in decreasing score order take the unmatched GT with the lowest
  error strictly below it. GT visible less than ``visib_gt_min`` (0.1) is ignored: an estimate
  matched to it is neither a true nor a false positive, and it is not a target. Every other
  unmatched estimate is a false positive.
* Per object and threshold: AP with COCO's 101-point interpolation of the precision envelope
  (:func:`interpolated_ap`, the toolkit's ``calc_ap``); per object the mean over the 10
  thresholds; per error type the mean over objects with at least one target; the BOP 2024
  score is the mean of the MSSD and MSPD figures. Objects without a target are left out.

Percentages in the returned dictionary; poses model-to-camera, OpenCV camera, mm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ossid.evaluation.pose import match_poses
from ossid.evaluation.pose_errors import mspd, mssd, symmetry_transforms
from ossid.evaluation.results_csv import read_results_csv
from sim.bop import open_bop

#: the toolkit's eval_bop24_pose.py thresholds: MSSD in diameters, MSPD in px at 640 wide
DETECTION_MSSD_THRESHOLDS = np.arange(0.05, 0.51, 0.05)
DETECTION_MSPD_THRESHOLDS = np.arange(5, 51, 5).astype(np.float64)
VISIB_GT_MIN = 0.1

__all__ = [
    "DETECTION_MSPD_THRESHOLDS",
    "DETECTION_MSSD_THRESHOLDS",
    "VISIB_GT_MIN",
    "ErrorBlock",
    "PooledUnits",
    "RECALL_POINTS",
    "detection_ap",
    "evaluate_pose_detection",
    "greedy_matches",
    "interpolated_ap",
    "matched_units",
    "object_ap",
    "pooled_detection_ap",
]


def interpolated_ap(recall, precision) -> float:
    """AP (fraction) of a precision/recall curve: the precision envelope (the maximum at any
    recall >= r) read at the 101 recall points 0, 0.01, ..., 1 (0 past the curve's end),
    averaged; as ``bop_toolkit_lib.score.calc_ap`` and pycocotools compute it."""
    rec = np.concatenate([[0.0], np.asarray(recall, float), [1.0]])
    pre = np.concatenate([[0.0], np.asarray(precision, float), [0.0]])
    order = np.argsort(rec, kind="stable")
    rec, pre = rec[order], pre[order]
    envelope = np.maximum.accumulate(pre[::-1])[::-1]  # the maximum at this index or after
    first = np.searchsorted(rec, RECALL_POINTS, side="left")  # the first index at recall >= r
    read = np.where(first < len(rec), envelope[np.minimum(first, len(rec) - 1)], 0.0)
    return float(np.mean(read))


#: the 101 recall points of COCO's interpolation
RECALL_POINTS = np.linspace(0.0, 1.0, 101)


def object_ap(scores, matched, n_gt: float, weights=None) -> float:
    """AP (fraction) of one object's detections: ``scores`` (N,), ``matched`` (N,) bool (a
    true positive), ``n_gt`` its targets; ``weights`` (N,) counts each detection that many
    times (a bootstrap draw; None: once). NaN without targets."""
    if n_gt <= 0:
        return float("nan")
    scores, matched = np.asarray(scores, float), np.asarray(matched, bool)
    w = np.ones(len(scores)) if weights is None else np.asarray(weights, float)
    order = np.argsort(-scores, kind="stable")
    tp, wd = matched[order], w[order]
    ctp, cfp = np.cumsum(wd * tp), np.cumsum(wd * ~tp)
    if len(ctp) == 0:
        return 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        precision = np.nan_to_num(ctp / (ctp + cfp))
    return interpolated_ap(ctp / n_gt, precision)


def greedy_matches(scores, errors: np.ndarray, threshold: float) -> np.ndarray:
    """(N,) int: the GT index each estimate is matched to (-1: none). ``scores`` (N,),
    ``errors`` (N, G) of the estimates against one image's GT of one object. In decreasing
    score order each estimate takes the unmatched GT of lowest error below ``threshold``:
    the BOP 2019 evaluation's :func:`ossid.evaluation.pose.match_poses`, every GT valid."""
    return match_poses(scores, errors, threshold)


@dataclass(frozen=True)
class ErrorBlock:
    """One image's estimates of one object against its GT instances there: ``scores`` (N,),
    ``errors`` (N, G) (one error type), ``gt_visible`` (G,) bool (visible at least
    :data:`VISIB_GT_MIN`: a target; else ignored)."""

    obj_id: int
    scores: np.ndarray
    errors: np.ndarray
    gt_visible: np.ndarray


def matched_units(blocks: list[ErrorBlock], thresholds) -> dict:
    """Every estimate of ``blocks`` once: ``obj`` and ``score`` lists and ``match``, per
    estimate a list over ``thresholds`` of 1 (a true positive), 0 (a false positive) or -1
    (matched to ignored GT: not counted); what :func:`detection_ap` counts, in a JSON-ready
    form that datasets can be pooled in (:func:`pooled_detection_ap`)."""
    obj, score, match = [], [], []
    for b in blocks:
        per_th = [greedy_matches(b.scores, b.errors, th) for th in thresholds]
        for a in range(len(b.scores)):
            obj.append(int(b.obj_id))
            score.append(float(b.scores[a]))
            row = []
            for m in (ms[a] for ms in per_th):
                row.append(-1 if m >= 0 and not b.gt_visible[m] else int(m >= 0))
            match.append(row)
    return {"obj": obj, "score": score, "match": match}


class PooledUnits:
    """The :func:`matched_units` of several evaluated datasets (their ``units``, as
    :func:`evaluate_pose_detection` returns them) as arrays, for the AP of any weighting of
    the datasets (:meth:`ap`); built once, read for every bootstrap draw."""

    def __init__(self, units: list[dict]):
        self.n = len(units)
        self.kinds = {}
        for kind, ths in (("mssd", DETECTION_MSSD_THRESHOLDS), ("mspd", DETECTION_MSPD_THRESHOLDS)):
            obj, score, match, src = [], [], [], []
            for i, u in enumerate(units):
                obj += u[kind]["obj"]
                score += u[kind]["score"]
                match += u[kind]["match"]
                src += [i] * len(u[kind]["obj"])
            obj_a, score_a = np.asarray(obj, int), np.asarray(score, float)
            match_a = np.asarray(match, int).reshape(len(obj), len(ths))
            src_a = np.asarray(src, int)
            per_obj = {}
            for o in np.unique(obj_a):  # each object's estimates, best score first
                sel = np.nonzero(obj_a == o)[0]
                sel = sel[np.argsort(-score_a[sel], kind="stable")]
                per_obj[int(o)] = (match_a[sel], src_a[sel])
            self.kinds[kind] = per_obj
        objs = sorted({int(o) for u in units for o in u["n_targets"]})
        self.objects = objs
        self.targets = np.zeros((self.n, len(objs)))
        for i, u in enumerate(units):
            for o, c in u["n_targets"].items():
                self.targets[i, objs.index(int(o))] = c

    def ap(self, weights=None) -> dict:
        """``map``, ``map_mssd``, ``map_mspd`` (percent) with dataset i counted
        ``weights[i]`` times (None: once each): :func:`pooled_detection_ap`."""
        w = np.ones(self.n) if weights is None else np.asarray(weights, float)
        n_targets = w @ self.targets
        out = {}
        for kind, per_obj in self.kinds.items():
            aps = []
            for j, o in enumerate(self.objects):
                if n_targets[j] <= 0:
                    continue
                if o not in per_obj:
                    aps.append(0.0)
                    continue
                match, src = per_obj[o]
                wd = w[src]
                per_th = []
                for k in range(match.shape[1]):
                    keep = match[:, k] >= 0
                    tp, wk = match[keep, k] == 1, wd[keep]
                    ctp, cfp = np.cumsum(wk * tp), np.cumsum(wk * ~tp)
                    if len(ctp) == 0:
                        per_th.append(0.0)
                        continue
                    with np.errstate(divide="ignore", invalid="ignore"):
                        precision = np.nan_to_num(ctp / (ctp + cfp))
                    per_th.append(interpolated_ap(ctp / n_targets[j], precision))
                aps.append(float(np.mean(per_th)))
            out[f"map_{kind}"] = 100.0 * float(np.mean(aps)) if aps else float("nan")
        out["map"] = float(np.mean([out["map_mssd"], out["map_mspd"]]))
        return out


def pooled_detection_ap(units: list[dict], weights=None) -> dict:
    """BOP 2024 6D detection AP (percent: ``map``, ``map_mssd``, ``map_mspd``) of several
    evaluated datasets taken as one test set: ``units`` the ``units`` of
    :func:`evaluate_pose_detection` of each; ``weights`` how many times each counts (a
    bootstrap draw; None: once). An object's estimates in a dataset that does not show it are
    its false positives, as in a BOP test set of many scenes; objects without a target in the
    pooled set are left out. One dataset at weight 1 gives its own figures exactly."""
    return PooledUnits(units).ap(weights)


def detection_ap(blocks: list[ErrorBlock], thresholds, n_targets: dict[int, int]) -> dict:
    """Per object with targets (``n_targets``: obj_id -> GT visible >= 10% in the evaluated
    images): AP (fraction) averaged over ``thresholds``, each estimate matched within its
    block (:func:`greedy_matches`); an estimate matched to an ignored GT does not count."""
    counted: dict[int, list[list]] = {}
    for b in blocks:
        per_th = counted.setdefault(b.obj_id, [[] for _ in thresholds])
        for k, th in enumerate(thresholds):
            for a, m in enumerate(greedy_matches(b.scores, b.errors, th)):
                if m >= 0 and not b.gt_visible[m]:
                    continue
                per_th[k].append((b.scores[a], m >= 0))
    out = {}
    for obj_id in sorted(o for o, n in n_targets.items() if n > 0):
        aps = []
        for rows in counted.get(obj_id, [[] for _ in thresholds]):
            aps.append(object_ap([r[0] for r in rows], [r[1] for r in rows], n_targets[obj_id]))
        out[obj_id] = float(np.mean(aps))
    return out


def evaluate_pose_detection(
    data_root,
    results_csv,
    split: str = "test",
    images: set[tuple[int, int]] | None = None,
    max_sym_disc_step: float = 0.01,
) -> dict:
    """BOP 2024 6D detection AP of a results CSV on ``data_root/split``; ``images``: the
    (scene_id, im_id) evaluated (None: every image of the split).

    Returns ``map`` (the mean of ``map_mssd`` and ``map_mspd``, percent), ``map_mssd``,
    ``map_mspd``, ``per_object`` ({obj_id: {"mssd", "mspd", "targets"}}), ``num_targets``
    (GT instances visible >= 10%), ``num_estimates`` (evaluated CSV rows) and ``units``: per
    error type the estimates' :func:`matched_units`, and ``n_targets`` per object, from which
    :func:`pooled_detection_ap` recomputes the AP over several datasets at once."""
    obs, gt = open_bop(data_root, split)
    ests = read_results_csv(results_csv)
    if images is None:
        images = {(s, i) for s in obs.scene_ids() for i in obs.image_ids(s)}
    ests = [e for e in ests if (e.scene_id, e.im_id) in images]
    models = obs.models()
    syms = {o: symmetry_transforms(m.info, max_sym_disc_step) for o, m in models.items()}
    blocks: dict[str, list[ErrorBlock]] = {"mssd": [], "mspd": []}
    n_targets: dict[int, int] = {}
    by_image: dict = {}
    for e in ests:
        by_image.setdefault((e.scene_id, e.im_id), {}).setdefault(e.obj_id, []).append(e)
    for scene_id, im_id in sorted(images):
        inst = gt.instances(scene_id, im_id)
        for g in inst:
            if g.visib_fract is None or g.visib_fract >= VISIB_GT_MIN:
                n_targets[g.obj_id] = n_targets.get(g.obj_id, 0) + 1
        mine = by_image.get((scene_id, im_id), {})
        if not mine:
            continue
        o = obs.observation(scene_id, im_id)
        K, width = o.K, o.depth_mm.shape[1]
        for obj_id, es in mine.items():
            gts = [g for g in inst if g.obj_id == obj_id]
            visible = np.array(
                [g.visib_fract is None or g.visib_fract >= VISIB_GT_MIN for g in gts], bool
            )
            diameter = float(models[obj_id].info["diameter"])
            pts = models[obj_id].vertices_mm
            s = np.full((len(es), len(gts)), np.inf)
            p = np.full((len(es), len(gts)), np.inf)
            for a, est in enumerate(es):
                for b, g in enumerate(gts):
                    if np.linalg.norm(est.t_mm - g.t_mm) < diameter:
                        s[a, b] = mssd(est.R, est.t_mm, g.R, g.t_mm, pts, syms[obj_id]) / diameter
                    p[a, b] = (640.0 / width) * mspd(
                        est.R, est.t_mm, g.R, g.t_mm, K, pts, syms[obj_id]
                    )
            scores = np.array([e.score for e in es], float)
            blocks["mssd"].append(ErrorBlock(obj_id, scores, s, visible))
            blocks["mspd"].append(ErrorBlock(obj_id, scores, p, visible))
    ap = {
        "mssd": detection_ap(blocks["mssd"], DETECTION_MSSD_THRESHOLDS, n_targets),
        "mspd": detection_ap(blocks["mspd"], DETECTION_MSPD_THRESHOLDS, n_targets),
    }
    units = {
        "mssd": matched_units(blocks["mssd"], DETECTION_MSSD_THRESHOLDS),
        "mspd": matched_units(blocks["mspd"], DETECTION_MSPD_THRESHOLDS),
        "n_targets": {int(o): int(n) for o, n in n_targets.items()},
    }
    per_object = {
        o: {"mssd": 100.0 * ap["mssd"][o], "mspd": 100.0 * ap["mspd"][o], "targets": n}
        for o, n in sorted(n_targets.items())
        if n > 0
    }
    m = {k: 100.0 * float(np.mean(list(v.values()))) if v else float("nan") for k, v in ap.items()}
    return {
        "map": float(np.mean([m["mssd"], m["mspd"]])),
        "map_mssd": m["mssd"],
        "map_mspd": m["mspd"],
        "per_object": per_object,
        "num_targets": int(sum(n_targets.values())),
        "num_estimates": len(ests),
        "units": units,
    }
