"""Physical plausibility of a pose: the support plane a tabletop scene's objects rest on.

A box- or plate-shaped model fitted flat onto the table passes the per-pose tests: its
camera-facing face lies on observed depth (the geometric confidence is high) and, on a table
of the object's colour, the colour agreement is high too. What gives it away is where the rest
of the model lies: *inside the table*. The table is the largest plane of the depth image; a
pose whose surface points lie behind that plane (on the side away from the camera) by more
than ``margin_m`` puts part of the object inside a solid support, which no right pose of an
object resting on it does.

:func:`fit_support_plane` fits the plane by RANSAC on the back-projected depth (every
``stride_px``-th pixel), refined by least squares on its inliers; :func:`below_support` is
the share of a posed model's surface sample behind it. Uses only the observed depth and the
model, never ground truth. A right pose of an object that fell off the table (below the
table's plane) would be rejected: on the testbed's tabletop scenes that is rare.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SupportConfig:
    stride_px: int = 4  # every stride-th pixel of each image row and column is sampled
    iterations: int = 256  # RANSAC plane hypotheses
    inlier_m: float = 0.01  # |distance| to the plane of an inlier
    # the plane must hold this share of the sampled valid depth points, else no plane
    min_share: float = 0.2
    margin_m: float = 0.01  # a model point is behind the plane beyond this distance
    seed: int = 0

    def __post_init__(self):
        if self.stride_px < 1 or self.iterations < 1:
            raise ValueError(f"stride_px and iterations must be >= 1, got {self}")
        if not (self.inlier_m > 0 and self.margin_m >= 0 and 0 <= self.min_share <= 1):
            raise ValueError(f"inlier_m > 0, margin_m >= 0, min_share in [0, 1]: got {self}")


@dataclass(frozen=True)
class SupportPlane:
    """``normal`` (3,) unit vector, camera frame, pointing to the camera's side;
    ``offset_m``: ``normal @ x + offset_m`` is the signed distance (metres) of a camera-frame
    point ``x`` (positive on the camera's side, so ``offset_m`` > 0); ``share`` of the
    sampled valid depth points within ``inlier_m`` of it."""

    normal: np.ndarray
    offset_m: float
    share: float

    def signed_distance_m(self, points_cam_m: np.ndarray) -> np.ndarray:
        """(N,) signed distances of (N, 3) camera-frame points in metres."""
        return np.asarray(points_cam_m, np.float64) @ self.normal + self.offset_m


def depth_points(depth_m: np.ndarray, K: np.ndarray, stride_px: int = 1) -> np.ndarray:
    """(N, 3) camera-frame points in metres of the valid (> 0) pixels of an (H, W) depth
    image, every ``stride_px``-th row and column."""
    depth = np.asarray(depth_m, np.float64)[::stride_px, ::stride_px]
    v, u = np.nonzero(depth > 0)
    z = depth[v, u]
    u, v = u * stride_px, v * stride_px
    K = np.asarray(K, np.float64)
    x = (u - K[0, 2]) * z / K[0, 0]
    y = (v - K[1, 2]) * z / K[1, 1]
    return np.stack([x, y, z], axis=1)


def plane_through(points: np.ndarray) -> tuple[np.ndarray, float] | None:
    """The least-squares plane (unit normal, offset) of (N >= 3, 3) points; None when they
    are (nearly) collinear."""
    centre = points.mean(axis=0)
    _, s, vt = np.linalg.svd(points - centre, full_matrices=False)
    if len(s) < 2 or s[1] < 1e-9:
        return None
    normal = vt[-1]
    return normal, -float(normal @ centre)


def fit_support_plane(
    depth_m: np.ndarray, K: np.ndarray, cfg: SupportConfig = SupportConfig()
) -> SupportPlane | None:
    """The largest plane of an (H, W) depth image (metres; 0 = no depth) with intrinsics
    ``K`` (3, 3): RANSAC over ``cfg.iterations`` three-point samples (seeded: the same image
    gives the same plane), refined on its inliers; None when fewer than ``cfg.min_share`` of
    the sampled points lie on it, or there are fewer than 3 points."""
    pts = depth_points(depth_m, K, cfg.stride_px)
    if len(pts) < 3:
        return None
    rng = np.random.default_rng(cfg.seed)
    idx = rng.integers(0, len(pts), size=(cfg.iterations, 3))
    a, b, c = pts[idx[:, 0]], pts[idx[:, 1]], pts[idx[:, 2]]
    normals = np.cross(b - a, c - a)
    norm = np.linalg.norm(normals, axis=1)
    ok = norm > 1e-12
    if not ok.any():
        return None
    normals = normals[ok] / norm[ok, None]
    offsets = -np.einsum("ij,ij->i", normals, a[ok])
    best_count, best = -1, None
    for start in range(0, len(normals), 32):  # (32, N) distances at a time
        d = np.abs(pts @ normals[start : start + 32].T + offsets[start : start + 32])
        counts = (d < cfg.inlier_m).sum(axis=0)
        k = int(np.argmax(counts))
        if counts[k] > best_count:
            best_count, best = int(counts[k]), start + k
    inliers = np.abs(pts @ normals[best] + offsets[best]) < cfg.inlier_m
    refined = plane_through(pts[inliers]) if inliers.sum() >= 3 else None
    normal, offset = refined if refined is not None else (normals[best], float(offsets[best]))
    inliers = np.abs(pts @ normal + offset) < cfg.inlier_m
    share = float(inliers.mean())
    if share < cfg.min_share:
        return None
    if offset < 0:  # the camera (the origin) on the positive side
        normal, offset = -normal, -offset
    return SupportPlane(np.asarray(normal, np.float64), float(offset), share)


def below_support(
    points_obj_m: np.ndarray,
    T_cam_obj: np.ndarray,
    plane: SupportPlane | None,
    margin_m: float = 0.01,
) -> float:
    """Share in [0, 1] of a model's (N, 3) object-frame surface points (metres) that the pose
    ``T_cam_obj`` (4, 4, metres) puts behind the support ``plane`` by more than ``margin_m``:
    inside the table. 0 without a plane or points."""
    if plane is None or len(points_obj_m) == 0:
        return 0.0
    T = np.asarray(T_cam_obj, np.float64)
    cam = np.asarray(points_obj_m, np.float64) @ T[:3, :3].T + T[:3, 3]
    return float((plane.signed_distance_m(cam) < -margin_m).mean())
