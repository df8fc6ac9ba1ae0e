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

from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from ossid.pose_model import PoseObject

N_FEATURES = 7


@dataclass
class FrameContext:
    """Per-frame inputs of the features: ``hsv`` (H, W, 3) float32 in [0, 1] of the blurred
    image, ``depth_m`` (H, W), ``normals`` (H, W, 3) camera-frame unit normals from depth (0
    where undefined), ``K`` (3, 3)."""

    hsv: np.ndarray
    depth_m: np.ndarray
    normals: np.ndarray
    K: np.ndarray

    @classmethod
    def from_frame(cls, rgb: np.ndarray, depth_m: np.ndarray, K: np.ndarray) -> FrameContext:
        import cv2

        blurred = cv2.GaussianBlur(rgb, (5, 5), 0)
        hsv = cv2.cvtColor(blurred, cv2.COLOR_RGB2HSV_FULL).astype(np.float32) / 255.0
        return cls(hsv, depth_m.astype(np.float32), depth_normals(depth_m, K), np.asarray(K))


def depth_normals(depth_m: np.ndarray, K: np.ndarray) -> np.ndarray:
    """(H, W, 3) unit normals of the back-projected depth (central differences), facing
    the camera; 0 where a neighbour has no depth or depth jumps by > 2 cm."""
    h, w = depth_m.shape
    z = depth_m.astype(np.float64)
    u, v = np.meshgrid(np.arange(w), np.arange(h))
    P = np.stack([(u - K[0, 2]) / K[0, 0] * z, (v - K[1, 2]) / K[1, 1] * z, z], -1)
    dx = np.zeros_like(P)
    dy = np.zeros_like(P)
    dx[:, 1:-1] = P[:, 2:] - P[:, :-2]
    dy[1:-1] = P[2:] - P[:-2]
    n = np.cross(dx, dy)
    ok = np.zeros((h, w), bool)
    zr, zl, zd, zu = z[1:-1, 2:], z[1:-1, :-2], z[2:, 1:-1], z[:-2, 1:-1]
    zc = z[1:-1, 1:-1]
    ok[1:-1, 1:-1] = (
        (zc > 0)
        & (zr > 0)
        & (zl > 0)
        & (zd > 0)
        & (zu > 0)
        & (np.abs(zr - zl) < 0.02)
        & (np.abs(zd - zu) < 0.02)
    )
    norm = np.linalg.norm(n, axis=-1, keepdims=True)
    n = np.where(ok[..., None] & (norm > 0), n / np.maximum(norm, 1e-12), 0.0)
    flip = (n * P).sum(-1) > 0  # towards the camera
    n[flip] *= -1
    return n.astype(np.float32)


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
    (seeded ``rng``; the first points in order without one)."""
    h, w = ctx.depth_m.shape
    if "hsv" not in obj.cache:
        obj.cache["hsv"] = _rgb_to_hsv(obj.colors)
    m_hsv = obj.cache["hsv"]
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
