"""The label sources of the label pipeline: where a candidate label's pose comes from.

- the **pose in the detector's crop** or **on the full frame**: the estimator's search in the
  region :mod:`ossid.online.policies` chose (:func:`search_pose`), or with ``crop.cascade``
  in the top box first and the whole region only where that pose fails a filter
  (:func:`cascade_search`);
- the **carried pose** (``adapt.carry``): an earlier frame's accepted pose carried into this
  frame by the camera motion its poses agree on; the whole carried pipeline (source, refiner,
  filters, resolver) is :mod:`ossid.online.carry`;
- the **oracle's label**: the ground-truth mask, for the ``oracle`` variant only, optionally
  made wrong on purpose (:func:`oracle_label`; ``adapt.oracle``).

A candidate then meets the filters (:mod:`ossid.online.filters`) and is rendered into a label
(:class:`ossid.online.labels.Labeler`); the loop composes them. Poses ``T`` are (4, 4)
camera-from-object, metres (OpenCV).
"""

from __future__ import annotations

import time

import numpy as np

from ossid.online.config import AcceptConfig, OracleConfig
from ossid.online.filters import verdicts
from ossid.online.label_noise import corrupt_label

__all__ = ["cascade_search", "oracle_label", "search_pose"]


def search_pose(pose, o, obj_id: int, region, rec):
    """The estimator's search for ``obj_id`` in ``region`` (None: the full frame) of
    observation ``o`` (``pose``: the loop's ``LoopPose``); its time is charged to the record
    ``rec`` (a shared identical search counts its measured time, ``rec.pose.cached``)."""
    t0 = time.perf_counter()
    est = pose.estimate(o, obj_id, region)
    rec.timing.pose = time.perf_counter() - t0
    if est.times.get("cached"):
        rec.timing.pose, rec.pose.cached = est.times["total"], True
    return est


def cascade_search(pose, o, obj_id: int, top, region, rec, accept: AcceptConfig):
    """The pose of ``obj_id`` searched in the top box's region ``top`` first: kept where it
    passes every filter of ``accept`` (:func:`ossid.online.filters.verdicts`), else the
    search of the whole ``region`` (both :class:`ossid.pose.Region`). Both searches' time
    (and the filters') is charged to ``rec``, which notes which region answered
    (``rec.pose.cascade``: "top" or "region"; "top" too where the region is the top box's)
    and, where the top box's pose is kept, its verdicts (``rec.pose.verdicts``, ``.below``)."""
    est = search_pose(pose, o, obj_id, top, rec)
    if np.array_equal(top.mask, region.mask):
        rec.pose.cascade = "top"
        return est
    if est is not None and est.T_cam_obj is not None:
        t0 = time.perf_counter()
        checks, below = verdicts(
            accept, pose, o, obj_id, est.T_cam_obj, est.confidence, est.score, est.appearance
        )
        rec.timing.pose += time.perf_counter() - t0
        if all(checks.values()):  # the loop keeps these verdicts (not judged twice)
            rec.pose.cascade, rec.pose.verdicts, rec.pose.below = "top", checks, below
            return est
    spent = rec.timing.pose
    est = search_pose(pose, o, obj_id, region, rec)
    rec.timing.pose += spent
    rec.pose.cascade = "region"
    return est


def oracle_label(
    cfg: OracleConfig, labeler, gt, o, obj_id: int, k: int, noisy: bool, seed: int, min_px: int
):
    """The oracle's label of target ``k`` (``obj_id`` in observation ``o``) from the
    ground-truth store ``gt``; with ``noisy``, made wrong the way ``cfg.noise`` names
    (:mod:`ossid.online.label_noise`, a draw seeded by ``seed`` and ``k``). None: no label."""
    label = labeler.gt_label(gt, o, obj_id, frame=k)
    if label is not None and noisy:
        rng = np.random.default_rng([seed, 13, k])
        label = corrupt_label(label, cfg.noise, gt, o.rgb.shape[:2], rng, min_px)
    return label
