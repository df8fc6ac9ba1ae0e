"""A pose confidence that is comparable across targets: how much of the posed model the depth
image explains.

The scorer (``pose_scorer``) is trained with ZePHyR's loss, a softmax over one target's
hypotheses, so its logit is defined only up to a per-target shift: it ranks hypotheses well
but a single threshold on it separates right from wrong poses poorly across targets
(calibration accepted 3.7% of poses at 91% precision). The OSSID loop needs an acceptance
test, so the estimator also reports a geometric verification of its best pose, in [0, 1]:

    confidence = inliers / (inliers + in_front + occluded_weight * occluded)

over the model's camera-facing surface points that project onto valid depth, where (with
dz = z_model - z_observed) an *inlier* has |dz| < ``inlier_m`` and observed and model normals
agreeing (cosine > ``min_normal_cos``), *in front* means dz < -``inlier_m`` (the model would
float in free space: impossible for a right pose), and *occluded* means dz > ``inlier_m``
(something is in front: possible for a right pose, so it counts only partly). It uses only the
observation and the model, never ground truth.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ossid.pose.features import FrameContext
from ossid.pose.objects import PoseObject


@dataclass(frozen=True)
class ConfidenceConfig:
    inlier_m: float = 0.01
    min_normal_cos: float = 0.5
    occluded_weight: float = 0.5


@dataclass(frozen=True)
class DepthAgreement:
    """Counts of the posed model's camera-facing surface points (see the module docstring);
    ``n_points`` those that project onto valid depth."""

    n_points: int
    inliers: int
    in_front: int
    occluded: int
    normal_misfit: int  # within inlier_m in depth but with disagreeing normals

    def confidence(self, occluded_weight: float) -> float:
        denom = self.inliers + self.in_front + self.normal_misfit + occluded_weight * self.occluded
        return float(self.inliers / denom) if denom > 0 else 0.0


def depth_agreement(
    T_cam_obj: np.ndarray, obj: PoseObject, ctx: FrameContext, cfg: ConfidenceConfig
) -> DepthAgreement:
    """Depth agreement of one pose ``T_cam_obj`` (4, 4) metres with the frame ``ctx``."""
    h, w = ctx.depth_m.shape
    p = obj.points_m @ T_cam_obj[:3, :3].T + T_cam_obj[:3, 3]
    nm = obj.normals @ T_cam_obj[:3, :3].T
    facing = ((nm * p).sum(1) < 0) & (p[:, 2] > 1e-3)
    p, nm = p[facing], nm[facing]
    if len(p) == 0:
        return DepthAgreement(0, 0, 0, 0, 0)
    iu = np.round(p[:, 0] / p[:, 2] * ctx.K[0, 0] + ctx.K[0, 2]).astype(int)
    iv = np.round(p[:, 1] / p[:, 2] * ctx.K[1, 1] + ctx.K[1, 2]).astype(int)
    inside = (iu >= 0) & (iu < w) & (iv >= 0) & (iv < h)
    p, nm, iu, iv = p[inside], nm[inside], iu[inside], iv[inside]
    z_obs = ctx.depth_m[iv, iu]
    ok = z_obs > 0
    p, nm, iu, iv, z_obs = p[ok], nm[ok], iu[ok], iv[ok], z_obs[ok]
    dz = p[:, 2] - z_obs
    near = np.abs(dz) < cfg.inlier_m
    n_obs = ctx.normals[iv, iu]
    # undefined observed normals (0 at depth edges) do not count against a pose
    normal_ok = ((n_obs * nm).sum(1) > cfg.min_normal_cos) | (np.abs(n_obs).sum(1) == 0)
    return DepthAgreement(
        n_points=len(p),
        inliers=int((near & normal_ok).sum()),
        in_front=int((dz <= -cfg.inlier_m).sum()),
        occluded=int((dz >= cfg.inlier_m).sum()),
        normal_misfit=int((near & ~normal_ok).sum()),
    )


def pose_confidence(
    T_cam_obj: np.ndarray, obj: PoseObject, ctx: FrameContext, cfg: ConfidenceConfig
) -> float:
    """The confidence in [0, 1] of one pose (see the module docstring)."""
    return depth_agreement(T_cam_obj, obj, ctx, cfg).confidence(cfg.occluded_weight)
