"""Labels carried between the frames of a static scene (``adapt.propagate_frames``).

A stream's frames are views of one static scene from a moving camera (as in YCB-V's test
videos and in this testbed's trajectories). Where two frames both accepted poses of the same
objects, those poses fix the camera's motion between them: ``T_g_f = T_g_obj @ inv(T_f_obj)``
for every such object, and the motion is trusted only when at least ``min_agree`` objects
agree on it (each object's centre carried from frame f lands within ``tol_m`` of its pose in
frame g). An object accepted in frame f but not in frame g then has a *carried* pose in g,
``T_g_f @ T_f_obj``. With ``adapt.propagate_bars`` (the default) the loop checks it with
the same bars as its own poses (score, confidence, colour agreement, support) on frame g's
observation before it becomes a label; without, it is trusted as its source pose was.
With ``adapt.propagate_overlap``, a carried label whose visible mask overlaps a label already
made in frame g (its own labels first, then the carried ones in turn) by that share of the
smaller mask or more is dropped, as :mod:`ossid.online.conflicts` rules for a frame's own
labels: one pixel belongs to one object, and a pose found in this frame outranks one carried
into it (the record keeps ``conflict_dropped``). With ``adapt.propagate_icp_m``, the carried
pose is first refined by ICP onto frame g's depth (``LoopPose.refine``): the motion is
trusted within ``tol_m``, and a pose a centimetre or two off draws a label box beside the
object.

Only the loop's own accepted poses are read: never the ground truth, nor the camera poses of
the simulation. Poses ``T`` are (4, 4) camera-from-object, metres (OpenCV camera).
"""

from __future__ import annotations

import time

import numpy as np

from ossid.common import unrle
from ossid.online.config import AdaptConfig, passes_bars
from ossid.online.conflicts import mask_overlap

__all__ = ["accepted_poses", "carried_pose", "carry_labels", "relative_motion"]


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


def carry_labels(state, cfg: AdaptConfig, pose, labeler, o) -> None:
    """At a frame end of :func:`ossid.online.run_online` (``state``: its ``LoopState``;
    ``pose``: its ``LoopPose``; ``o``: the frame's observation): labels for the frame's
    targets it did not accept, carried from the scene's last ``propagate_frames`` frames
    (:mod:`ossid.online.propagate`): each object
    takes the most recent of those frames that accepted it and whose camera motion to this
    frame is agreed on; the carried pose (refined by ICP onto this frame's depth with
    ``propagate_icp_m``) becomes a label if it passes this frame's bars
    (``propagate_bars``; its check's time is charged to its target) and its visible mask
    keeps ``min_label_px`` pixels and (``propagate_overlap``) claims no label's pixels of
    the frame."""
    frames: list[list] = []  # this frame, then earlier ones of its scene
    for r in reversed(state.records):
        key = (r.scene_id, r.im_id)
        if frames and key == (frames[-1][0].scene_id, frames[-1][0].im_id):
            frames[-1].append(r)
        elif r.scene_id != o.scene_id or len(frames) > cfg.propagate_frames:
            break
        else:
            frames.append([r])
    frames = frames[: cfg.propagate_frames + 1]
    todo = {r.obj_id: r for r in frames[0] if not r.labelled}
    own = accepted_poses(frames[0])
    taken = []  # the masks of the frame's labels (its own end state.labels), for the overlap
    if cfg.propagate_overlap is not None:
        n_frame = sum(1 for r in frames[0] if r.labelled)
        taken = [
            unrle(lb.mask_rle).astype(bool) for lb in state.labels[len(state.labels) - n_frame :]
        ]
    for earlier in frames[1:]:
        if not todo or len(own) < cfg.propagate_agree:
            return
        source = accepted_poses(earlier)
        ready = [obj for obj in todo if obj in source]
        if not ready:
            continue
        motion = relative_motion(own, source, cfg.propagate_tol_m, cfg.propagate_agree)
        if motion is None:
            continue
        for obj in ready:
            r = todo.pop(obj)
            t0 = time.perf_counter()
            T = carried_pose(motion, source[obj])
            if cfg.propagate_icp_m is not None:
                T = pose.refine(o, obj, T, cfg.propagate_icp_m)
            ok = True  # without propagate_bars: trusted as its source pose was
            if cfg.propagate_bars:
                score, confidence, appearance = pose.check(o, obj, T)
                ok, _ = passes_bars(cfg, pose, o, obj, T, confidence, score, appearance)
            label = labeler.label(o, obj, T, frame=r.frame) if ok else None
            if label is not None and cfg.propagate_overlap is not None:
                mask = unrle(label.mask_rle).astype(bool)
                if any(mask_overlap(mask, m) >= cfg.propagate_overlap for m in taken):
                    label, r.conflict_dropped = None, True
                else:
                    taken.append(mask)
            r.t_pose += time.perf_counter() - t0
            if label is not None:
                r.labelled, r.carried, r.label_box = True, True, list(label.box)
                state.labels.append(label)
                state.new_labels += 1
