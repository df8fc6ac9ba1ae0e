"""The label sources of the label pipeline: where a candidate label's pose comes from.

- the **pose in the detector's crop** or **on the full frame**: the estimator's search in the
  region :mod:`ossid.online.policies` chose (:func:`search_pose`), or with ``crop.cascade``
  in the top box first and the whole region only where that pose fails a filter
  (:func:`cascade_search`);
- the **carried pose** (``adapt.carry``): a stream's frames are views of one static scene from
  a moving camera (as in YCB-V's test videos and this testbed's trajectories). Where two
  frames both accepted poses of the same objects, those poses fix the camera's motion between
  them: ``T_g_f = T_g_obj @ inv(T_f_obj)`` for every such object, trusted only when at least
  ``carry.agree`` objects agree on it (each object's centre carried from frame f lands within
  ``carry.tol_m`` of its pose in frame g). An object accepted in frame f but not in frame g
  then has a *carried* pose in g, ``T_g_f @ T_f_obj`` (:func:`carried_candidates`);
- the **oracle's label**: the ground-truth mask, for the ``oracle`` variant only, optionally
  made wrong on purpose (:func:`oracle_label`; ``adapt.oracle``).

A candidate then meets the refiners, the filters and the frame resolver (the loop composes
them). Only the loop's own accepted poses are read for carrying: never the ground truth, nor
the simulation's camera poses. Poses ``T`` are (4, 4) camera-from-object, metres (OpenCV).
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from ossid.online.config import AcceptConfig, CarryConfig, OracleConfig
from ossid.online.filters import verdicts
from ossid.online.label_noise import corrupt_label

__all__ = [
    "CarriedCandidate",
    "accepted_poses",
    "carried_candidates",
    "carried_pose",
    "cascade_search",
    "oracle_label",
    "relative_motion",
    "search_pose",
]


def search_pose(pose, o, obj_id: int, region, rec):
    """The estimator's search for ``obj_id`` in ``region`` (None: the full frame) of
    observation ``o`` (``pose``: the loop's ``LoopPose``); its time is charged to the record
    ``rec`` (a shared identical search counts its measured time, ``pose_cached``)."""
    t0 = time.perf_counter()
    est = pose.estimate(o, obj_id, region)
    rec.t_pose = time.perf_counter() - t0
    if est.times.get("cached"):
        rec.t_pose, rec.pose_cached = est.times["total"], True
    return est


def cascade_search(pose, o, obj_id: int, top, region, rec, accept: AcceptConfig):
    """The pose of ``obj_id`` searched in the top box's region ``top`` first: kept where it
    passes every filter of ``accept`` (:func:`ossid.online.filters.verdicts`), else the
    search of the whole ``region`` (both :class:`ossid.pose.Region`). Both searches' time
    (and the filters') is charged to ``rec``, which notes which region answered
    (``rec.cascade``: "top" or "region"; "top" too where the region is the top box's) and,
    where the top box's pose is kept, its verdicts (``rec.verdicts``, ``rec.pose_below``)."""
    est = search_pose(pose, o, obj_id, top, rec)
    if np.array_equal(top.mask, region.mask):
        rec.cascade = "top"
        return est
    if est is not None and est.T_cam_obj is not None:
        t0 = time.perf_counter()
        checks, below = verdicts(
            accept, pose, o, obj_id, est.T_cam_obj, est.confidence, est.score, est.appearance
        )
        rec.t_pose += time.perf_counter() - t0
        if all(checks.values()):  # the loop keeps these verdicts (not judged twice)
            rec.cascade, rec.verdicts, rec.pose_below = "top", checks, below
            return est
    spent = rec.t_pose
    est = search_pose(pose, o, obj_id, region, rec)
    rec.t_pose += spent
    rec.cascade = "region"
    return est


def relative_motion(
    poses_g: dict[int, np.ndarray],
    poses_f: dict[int, np.ndarray],
    tol_m: float = 0.02,
    min_agree: int = 2,
) -> np.ndarray | None:
    """The camera motion ``T_g_f`` (4, 4; a point in frame f's camera to frame g's) that the
    most objects posed in both frames agree on, or None when fewer than ``min_agree`` do.

    ``poses_g`` / ``poses_f``: object id -> ``T_cam_obj`` (4, 4, metres) accepted in frame g
    / f. Each shared object proposes ``T_g_obj @ inv(T_f_obj)``; an object agrees with a
    proposal when its centre carried from f lands within ``tol_m`` of its centre in g (the
    proposing object always agrees with itself). Ties go to the smallest object id."""
    shared = sorted(set(poses_g) & set(poses_f))
    best, best_n = None, 0
    for o in shared:
        T = poses_g[o] @ np.linalg.inv(poses_f[o])
        n = 0
        for p in shared:
            carried = T[:3, :3] @ poses_f[p][:3, 3] + T[:3, 3]
            n += bool(np.linalg.norm(carried - poses_g[p][:3, 3]) < tol_m)
        if n > best_n:
            best, best_n = T, n
    return best if best_n >= min_agree else None


def carried_pose(T_g_f: np.ndarray, T_f_obj: np.ndarray) -> np.ndarray:
    """The object's pose in frame g (``T_g_obj``, (4, 4) metres) from its pose in frame f
    and the camera motion ``T_g_f``, for a static object."""
    return T_g_f @ T_f_obj


def accepted_poses(records) -> dict[int, np.ndarray]:
    """Object id -> ``T_cam_obj`` (4, 4, metres) of the records' own accepted poses (the
    loop's ``TargetRecord``; carried labels are left out)."""
    poses = {}
    for r in records:
        if r.labelled and not r.carried and r.R is not None:
            T = np.eye(4)
            T[:3, :3] = np.reshape(r.R, (3, 3))
            T[:3, 3] = np.asarray(r.t_mm, float) / 1000.0
            poses[r.obj_id] = T
    return poses


@dataclass
class CarriedCandidate:
    """A carried pose for the target of ``record`` (this frame's, unlabelled): ``T_cam_obj``
    (4, 4, metres, this frame's camera), from the accepted pose of the record ``source`` (an
    earlier frame of the scene)."""

    record: object
    T_cam_obj: np.ndarray
    source: object


def carried_candidates(records, scene_id: int, cfg: CarryConfig) -> Iterator[CarriedCandidate]:
    """At a frame end: the carried candidates for the frame's unlabelled targets. ``records``:
    the loop's records so far, the frame's last (``scene_id`` its scene). Each object takes
    the most recent of the scene's last ``cfg.frames`` frames that accepted it and whose
    camera motion to this frame is agreed on."""
    frames: list[list] = []  # this frame, then earlier ones of its scene (newest first)
    for r in reversed(records):
        key = (r.scene_id, r.im_id)
        if frames and key == (frames[-1][0].scene_id, frames[-1][0].im_id):
            frames[-1].append(r)
        elif r.scene_id != scene_id or len(frames) > cfg.frames:
            break
        else:
            frames.append([r])
    frames = frames[: cfg.frames + 1]
    if not frames:
        return
    todo = {r.obj_id: r for r in frames[0] if not r.labelled}
    own = accepted_poses(frames[0])
    for earlier in frames[1:]:
        if not todo or len(own) < cfg.agree:
            return
        source = accepted_poses(earlier)
        ready = [obj for obj in todo if obj in source]
        if not ready:
            continue
        motion = relative_motion(own, source, cfg.tol_m, cfg.agree)
        if motion is None:
            continue
        by_obj = {r.obj_id: r for r in earlier if r.labelled and not r.carried and r.R is not None}
        for obj in ready:
            yield CarriedCandidate(todo.pop(obj), carried_pose(motion, source[obj]), by_obj[obj])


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
