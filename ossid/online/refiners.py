"""The refiners of the label pipeline: a candidate's pose made better before its label is
rendered (``adapt.carry.icp_m``).

A carried pose is trusted within ``carry.tol_m`` (2 cm), and a pose a centimetre or two off
draws its label's box beside the object, so it is refined by point-to-point ICP onto this
frame's observed depth inside its projected box (enlarged 1.5x): ``LoopPose.refine``
(:func:`ossid.pose.icp_refine`, Open3D). Only observed depth is read.
"""

from __future__ import annotations

import numpy as np

__all__ = ["refine_pose"]


def refine_pose(pose, o, obj_id: int, T_cam_obj: np.ndarray, icp_m: float | None) -> np.ndarray:
    """``T_cam_obj`` ((4, 4), metres) of ``obj_id`` in observation ``o`` refined by ICP with
    correspondences up to ``icp_m`` metres (``pose``: the loop's ``LoopPose``); unchanged
    with ``icp_m`` None."""
    if icp_m is None:
        return T_cam_obj
    return pose.refine(o, obj_id, T_cam_obj, icp_m)
