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

Only the loop's own accepted poses are read: never the ground truth, nor the camera poses of
the simulation. Poses ``T`` are (4, 4) camera-from-object, metres (OpenCV camera).
"""

from __future__ import annotations

import numpy as np

__all__ = ["carried_pose", "relative_motion"]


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
