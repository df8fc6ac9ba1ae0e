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

Depth alone accepts a model fitted onto another object of a similar shape. The *appearance*
agreement checks the colours: over the inliers whose observed pixel is bright enough to have
a colour (HSV value >= ``min_value``), the fraction whose observed colour agrees with the
model's own colour at that point. Hue is what the scene's lights leave most alone (they set
the brightness, and highlights and ambient light wash saturation out), so two chromatic
colours (saturation >= ``min_saturation``) agree when their hues are within ``hue_tol`` of
the circle, two achromatic ones agree, and a chromatic and an achromatic one do not: a red
model fitted onto a green or a white box fails.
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
    hue_tol: float = 0.08  # appearance: the hue difference (a fraction of the circle) allowed
    min_saturation: float = 0.2  # appearance: less saturated colours count as achromatic
    min_value: float = 0.1  # appearance: darker observed pixels carry no colour evidence


@dataclass(frozen=True)
class DepthAgreement:
    """Counts of the posed model's camera-facing surface points (see the module docstring);
    ``n_points`` those that project onto valid depth."""

    n_points: int
    inliers: int
    in_front: int
    occluded: int
    normal_misfit: int  # within inlier_m in depth but with disagreeing normals
    colour_points: int = 0  # inliers whose observed pixel has a colour (value >= min_value)
    colour_agree: int = 0  # of those, the ones whose colour agrees with the model's

    def appearance(self) -> float:
        """The fraction of colour-bearing inliers whose colour agrees, in [0, 1]; 0 when no
        inlier carries colour evidence."""
        return self.colour_agree / self.colour_points if self.colour_points else 0.0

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
    hs_model = model_hue_saturation(obj)[facing]
    iu = np.round(p[:, 0] / p[:, 2] * ctx.K[0, 0] + ctx.K[0, 2]).astype(int)
    iv = np.round(p[:, 1] / p[:, 2] * ctx.K[1, 1] + ctx.K[1, 2]).astype(int)
    inside = (iu >= 0) & (iu < w) & (iv >= 0) & (iv < h)
    p, nm, iu, iv, hs_model = p[inside], nm[inside], iu[inside], iv[inside], hs_model[inside]
    z_obs = ctx.depth_m[iv, iu]
    ok = z_obs > 0
    p, nm, iu, iv, z_obs, hs_model = p[ok], nm[ok], iu[ok], iv[ok], z_obs[ok], hs_model[ok]
    dz = p[:, 2] - z_obs
    near = np.abs(dz) < cfg.inlier_m
    n_obs = ctx.normals[iv, iu]
    # undefined observed normals (0 at depth edges) do not count against a pose
    normal_ok = ((n_obs * nm).sum(1) > cfg.min_normal_cos) | (np.abs(n_obs).sum(1) == 0)
    inlier = near & normal_ok
    hsv = ctx.hsv[iv[inlier], iu[inlier]]
    bright = hsv[:, 2] >= cfg.min_value
    agree = colours_agree(hs_model[inlier][bright], hsv[bright, :2], cfg)
    return DepthAgreement(
        n_points=len(p),
        inliers=int(inlier.sum()),
        in_front=int((dz <= -cfg.inlier_m).sum()),
        occluded=int((dz >= cfg.inlier_m).sum()),
        normal_misfit=int((near & ~normal_ok).sum()),
        colour_points=int(bright.sum()),
        colour_agree=int(agree.sum()),
    )


def colours_agree(hs_a: np.ndarray, hs_b: np.ndarray, cfg: ConfidenceConfig) -> np.ndarray:
    """(N,) bool: whether colours (N, 2) (hue, saturation) in [0, 1] agree (module docstring)."""
    chromatic_a = hs_a[:, 1] >= cfg.min_saturation
    chromatic_b = hs_b[:, 1] >= cfg.min_saturation
    dh = np.abs(hs_a[:, 0] - hs_b[:, 0]) % 1.0
    near_hue = np.minimum(dh, 1.0 - dh) < cfg.hue_tol
    return np.where(chromatic_a & chromatic_b, near_hue, ~chromatic_a & ~chromatic_b)


def model_hue_saturation(obj: PoseObject) -> np.ndarray:
    """(N, 2) hue and saturation in [0, 1] of the object's surface-sample colours (cached on
    the object)."""
    if "hue_saturation" not in obj.cache:
        import cv2

        rgb = np.asarray(obj.colors, np.float32).reshape(-1, 1, 3)
        hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV).reshape(-1, 3)
        hsv[:, 0] /= 360.0  # float input: hue in degrees
        obj.cache["hue_saturation"] = hsv[:, :2].astype(np.float64)
    return obj.cache["hue_saturation"]


def pose_confidence(
    T_cam_obj: np.ndarray, obj: PoseObject, ctx: FrameContext, cfg: ConfidenceConfig
) -> float:
    """The confidence in [0, 1] of one pose (see the module docstring)."""
    return depth_agreement(T_cam_obj, obj, ctx, cfg).confidence(cfg.occluded_weight)
