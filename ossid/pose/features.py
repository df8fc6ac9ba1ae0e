"""Per-frame inputs of the pose scorer's features: colour, depth and normals."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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
    def from_observation(cls, observation) -> FrameContext:
        """The context of an observation (``rgb`` (H, W, 3) uint8, ``depth_mm`` (H, W), ``K``)."""
        return cls.from_frame(
            observation.rgb, depth_mm_to_m(observation.depth_mm), np.asarray(observation.K)
        )

    @classmethod
    def from_frame(cls, rgb: np.ndarray, depth_m: np.ndarray, K: np.ndarray) -> FrameContext:
        import cv2

        blurred = cv2.GaussianBlur(rgb, (5, 5), 0)
        hsv = cv2.cvtColor(blurred, cv2.COLOR_RGB2HSV_FULL).astype(np.float32) / 255.0
        return cls(hsv, depth_m.astype(np.float32), depth_normals(depth_m, K), np.asarray(K))


def depth_mm_to_m(depth_mm) -> np.ndarray:
    """(H, W) float32 metres of a depth image in millimetres; missing depth (NaN, inf) is 0,
    the pose search's "no depth"."""
    depth_m = np.asarray(depth_mm, np.float32) / np.float32(1000.0)
    return np.where(np.isfinite(depth_m), depth_m, np.float32(0))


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
