"""ZePHyR-like hypothesis scorer: per-point features of a projected pose, a point network, and
ZePHyR's loss.

For a hypothesis T_cam_obj, the object's camera-facing model points are projected into the
frame; each point that lands on valid depth gets 7 features (ZePHyR's channels): u and v
normalised to the hypothesis's projected box, the hue / saturation / value difference
between the observed colour (image blurred 5x5) and the model colour (hue wrapped to
[-0.5, 0.5]), the depth difference z_model - z_observed (metres, clipped to +-0.1), and the
cosine between the observed normal (from depth) and the model normal. A PointNet (shared
MLP, max pool over the valid points, MLP) maps them to one score per hypothesis: an
uncalibrated logit, higher = better. Loss over one target's hypotheses (ZePHyR):
sum_i softmax(score)_i * log(error_i).
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from ossid.pose.features import FrameContext
from ossid.pose.kernels import point_features_kernel
from ossid.pose.objects import PoseObject

N_FEATURES = 7


def _rgb_to_hsv(rgb: np.ndarray) -> np.ndarray:
    import cv2

    img = (np.clip(rgb, 0, 1) * 255).astype(np.uint8)[None]
    return cv2.cvtColor(img, cv2.COLOR_RGB2HSV_FULL)[0].astype(np.float32) / 255.0


def point_features(
    T_cam_obj: np.ndarray,
    obj: PoseObject,
    ctx: FrameContext,
    n_points: int = 256,
    rng: np.random.Generator | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Features (N, n_points, 7) float32 and validity (N, n_points) bool of N hypotheses.

    Model points facing the camera under each hypothesis are subsampled to ``n_points``
    (seeded ``rng``; the first points in order without one). Without ``rng`` every hypothesis
    is done at once (:func:`point_features_batched`); with one, hypothesis by hypothesis
    (:func:`point_features_loop`, the reference: both give the same features)."""
    if rng is None and len(T_cam_obj):
        return point_features_batched(T_cam_obj, obj, ctx, n_points)
    return point_features_loop(T_cam_obj, obj, ctx, n_points, rng)


def _model_hsv(obj: PoseObject) -> np.ndarray:
    if "hsv" not in obj.cache:
        obj.cache["hsv"] = _rgb_to_hsv(obj.colors)
    return obj.cache["hsv"]


def point_features_loop(
    T_cam_obj: np.ndarray,
    obj: PoseObject,
    ctx: FrameContext,
    n_points: int = 256,
    rng: np.random.Generator | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`point_features`, one hypothesis at a time."""
    h, w = ctx.depth_m.shape
    m_hsv = _model_hsv(obj)
    N = len(T_cam_obj)
    feats = np.zeros((N, n_points, N_FEATURES), np.float32)
    valid = np.zeros((N, n_points), bool)
    for k, T in enumerate(T_cam_obj):
        p = obj.points_m @ T[:3, :3].T + T[:3, 3]
        nm = obj.normals @ T[:3, :3].T
        idx = np.nonzero(((nm * p).sum(1) < 0) & (p[:, 2] > 1e-3))[0]
        if len(idx) == 0:
            continue
        if len(idx) > n_points:
            idx = np.sort(rng.choice(idx, n_points, replace=False)) if rng else idx[:n_points]
        p, nm = p[idx], nm[idx]
        u = p[:, 0] / p[:, 2] * ctx.K[0, 0] + ctx.K[0, 2]
        v = p[:, 1] / p[:, 2] * ctx.K[1, 1] + ctx.K[1, 2]
        iu, iv = np.round(u).astype(int), np.round(v).astype(int)
        inside = (iu >= 0) & (iu < w) & (iv >= 0) & (iv < h)
        z_obs = np.zeros(len(p), np.float32)
        z_obs[inside] = ctx.depth_m[iv[inside], iu[inside]]
        ok = inside & (z_obs > 0)
        n_ok = int(ok.sum())
        if n_ok == 0:
            continue
        iu, iv = iu[ok], iv[ok]
        span_u = max(u.max() - u.min(), 1.0)
        span_v = max(v.max() - v.min(), 1.0)
        f = feats[k, :n_ok]
        f[:, 0] = (u[ok] - u.min()) / span_u
        f[:, 1] = (v[ok] - v.min()) / span_v
        d_hsv = ctx.hsv[iv, iu] - m_hsv[idx[ok]]
        d_hsv[:, 0] = (d_hsv[:, 0] + 0.5) % 1.0 - 0.5  # hue is an angle
        f[:, 2:5] = d_hsv
        f[:, 5] = np.clip(p[ok, 2] - z_obs[ok], -0.1, 0.1)
        f[:, 6] = (ctx.normals[iv, iu] * nm[ok]).sum(1)
        valid[k, :n_ok] = True
    return feats, valid


def point_features_batched(
    T_cam_obj: np.ndarray, obj: PoseObject, ctx: FrameContext, n_points: int = 256
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`point_features` of all hypotheses at once (compiled, parallel over them)."""
    N = len(T_cam_obj)
    feats = np.zeros((N, n_points, N_FEATURES), np.float32)
    valid = np.zeros((N, n_points), bool)
    point_features_kernel(
        np.ascontiguousarray(T_cam_obj, np.float64),
        np.ascontiguousarray(obj.points_m, np.float64),
        np.ascontiguousarray(obj.normals, np.float64),
        np.ascontiguousarray(_model_hsv(obj), np.float32),
        np.ascontiguousarray(ctx.depth_m, np.float32),
        np.ascontiguousarray(ctx.hsv, np.float32),
        np.ascontiguousarray(ctx.normals, np.float32),
        np.asarray(ctx.K, np.float64),
        n_points,
        feats,
        valid,
    )
    return feats, valid


class PointScorer(nn.Module):
    """PointNet over (B, P, 7) point features with a validity mask -> (B,) scores."""

    def __init__(self, width: int = 128, dropout: float = 0.2):
        super().__init__()
        self.config = {"width": width, "dropout": dropout}  # saved with the weights
        self.point_mlp = nn.Sequential(
            nn.Linear(N_FEATURES, 32),
            nn.ReLU(True),
            nn.Linear(32, 64),
            nn.ReLU(True),
            nn.Linear(64, width),
            nn.ReLU(True),
        )
        # + the fraction of valid points (how much of the hypothesis lands on depth)
        self.head = nn.Sequential(
            nn.Linear(width + 1, 64),
            nn.ReLU(True),
            nn.Dropout(dropout),
            nn.Linear(64, 16),
            nn.ReLU(True),
            nn.Linear(16, 1),
        )

    def forward(self, feats: torch.Tensor, valid: torch.Tensor) -> torch.Tensor:
        x = self.point_mlp(feats)  # (B, P, C)
        x = torch.where(valid[..., None], x, torch.zeros((), dtype=x.dtype))
        pooled = x.max(1).values  # ReLU outputs are >= 0, so masked zeros never win wrongly
        frac = valid.float().mean(1, keepdim=True)
        return self.head(torch.cat([pooled, frac], 1))[:, 0]


def zephyr_loss(scores: torch.Tensor, errors: torch.Tensor, eps: float = 1e-3) -> torch.Tensor:
    """sum_i softmax(scores)_i * log(errors_i) over one target's hypotheses (errors > 0)."""
    return (torch.softmax(scores, 0) * torch.log(errors.clamp(min=eps))).sum()


def add_error(T_est: np.ndarray, T_gt: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(N,) mean distance (points' unit) of model points under N poses vs the true pose."""
    gt = points @ T_gt[:3, :3].T + T_gt[:3, 3]
    est = np.einsum("nij,pj->npi", T_est[:, :3, :3], points) + T_est[:, None, :3, 3]
    return np.linalg.norm(est - gt[None], axis=2).mean(1)
