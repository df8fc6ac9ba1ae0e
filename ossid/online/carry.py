"""Carrying, the label pipeline's second source, whole: a pose accepted in an earlier frame of
the scene carried into this frame, refined, filtered and admitted (``adapt.carry``).

- **source**: a stream's frames are views of one static scene from a moving camera (as in
  YCB-V's test videos and this testbed's trajectories). Where two frames both accepted poses
  of the same objects, those poses fix the camera's motion between them:
  ``T_g_f = T_g_obj @ inv(T_f_obj)`` for every such object, trusted only when at least
  ``carry.agree`` objects agree on it (each object's centre carried from frame f lands within
  ``carry.tol_m`` of its pose in frame g; :func:`relative_motion`). An object accepted in
  frame f but not in frame g then has a *carried* pose in g, ``T_g_f @ T_f_obj``
  (:func:`carried_candidates`);
- **refiner** (``carry.icp_m``): a carried pose is trusted within ``carry.tol_m`` (2 cm), and
  a pose a centimetre or two off draws its label's box beside the object, so it is refined by
  point-to-point ICP onto this frame's observed depth inside its projected box (enlarged
  1.5x): ``LoopPose.refine`` (:func:`ossid.pose.icp_refine`, Open3D; :func:`refine_pose`);
- then the filters (with ``carry.filters``; :mod:`ossid.online.filters`), the label's
  rendering (``accept.min_px``, ``carry.min_visib``) and the frame resolver behind the
  frame's own labels (:class:`ossid.online.resolver.FrameResolver`):
  :func:`carry_frame_labels`, which the loop calls at a frame end.

Only the loop's own accepted poses and observed depth are read: never the ground truth, nor
the simulation's camera poses. Poses ``T`` are (4, 4) camera-from-object, metres (OpenCV).
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from ossid.common import unrle
from ossid.online.config import AdaptConfig, CarryConfig
from ossid.online.filters import verdicts
from ossid.online.resolver import FrameResolver, frame_own_labels
from ossid.online.state import LoopState, pose_lists

__all__ = [
    "CarriedCandidate",
    "accepted_poses",
    "carried_candidates",
    "carried_pose",
    "carry_frame_labels",
    "own_accepted",
    "refine_pose",
    "relative_motion",
]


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
    return {r.obj_id: r.pose.T_cam_obj() for r in records if own_accepted(r)}


def own_accepted(record) -> bool:
    """Whether a record holds an own label from its own pose: a carrying source."""
    return record.own_label and record.pose.R is not None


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
        by_obj = {r.obj_id: r for r in earlier if own_accepted(r)}
        for obj in ready:
            yield CarriedCandidate(todo.pop(obj), carried_pose(motion, source[obj]), by_obj[obj])


def refine_pose(pose, o, obj_id: int, T_cam_obj: np.ndarray, icp_m: float | None) -> np.ndarray:
    """``T_cam_obj`` ((4, 4), metres) of ``obj_id`` in observation ``o`` refined by ICP with
    correspondences up to ``icp_m`` metres (``pose``: the loop's ``LoopPose``); unchanged
    with ``icp_m`` None."""
    if icp_m is None:
        return T_cam_obj
    return pose.refine(o, obj_id, T_cam_obj, icp_m)


def carry_frame_labels(
    state: LoopState, cfg: AdaptConfig, pose, labeler, o, own_masks: list | None = None
) -> None:
    """At a frame end (observation ``o``): the carried pipeline for the frame's targets it did
    not accept. Each carried candidate (:func:`carried_candidates`) is refined
    (:func:`refine_pose`), checked by the filters with ``carry.filters``
    (:mod:`ossid.online.filters`; without, trusted as its source pose was), rendered into a
    label that keeps ``accept.min_px`` pixels, and admitted by the frame resolver
    (:class:`ossid.online.resolver.FrameResolver`) behind the frame's own labels. Its
    record's carry part keeps the source, the carried pose and each verdict; the time is
    charged to its target. ``own_masks``: the frame's own label masks when the caller has
    them decoded (:func:`ossid.online.resolver.resolve_frame_own`'s return), else they are
    decoded here."""
    own: list = []
    if cfg.resolve.overlap is not None and own_masks is not None:
        own = own_masks
    elif cfg.resolve.overlap is not None:
        own = [unrle(lb.mask_rle).astype(bool) for _, lb in frame_own_labels(state)]
    resolver = FrameResolver(cfg.resolve.overlap, own)
    for cand in carried_candidates(state.records, o.scene_id, cfg.carry):
        r, src = cand.record, cand.source
        t0 = time.perf_counter()
        T = refine_pose(pose, o, r.obj_id, cand.T_cam_obj, cfg.carry.icp_m)
        r.carry.source = [src.scene_id, src.im_id, src.frame]
        r.carry.R, r.carry.t_mm = pose_lists(T)
        checks: dict[str, bool] = {}
        if cfg.carry.filters:
            score, confidence, appearance = pose.check(o, r.obj_id, T)
            checks, _ = verdicts(cfg.accept, pose, o, r.obj_id, T, confidence, score, appearance)
        label = None
        if all(checks.values()):
            label = labeler.label(o, r.obj_id, T, frame=r.frame, min_visib=cfg.carry.min_visib)
            checks["min_px"] = label is not None
        if label is not None and cfg.resolve.overlap is not None:
            checks["overlap"] = resolver.admit(unrle(label.mask_rle).astype(bool))
            if not checks["overlap"]:
                label, r.conflict_dropped = None, True
        r.carry.verdicts = checks
        r.timing.pose += time.perf_counter() - t0
        if label is not None:
            r.labelled, r.carry.gave_label, r.label_box = True, True, list(label.box)
            state.labels.append(label)
            state.new_labels += 1
