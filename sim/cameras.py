"""Cameras: intrinsics and the camera paths of a stream.

All poses are OpenCV camera-to-world ``T_world_cam`` in metres; world z is up and the table top
is the plane z = 0.
"""

from __future__ import annotations

import numpy as np

from sim.config import CameraConfig
from sim.transforms import look_at
from sim.types import Intrinsics


def intrinsics_from_config(cfg: CameraConfig) -> Intrinsics:
    w, h, fx, fy, cx, cy = cfg.intrinsics_values()
    K = np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])
    return Intrinsics(width=int(w), height=int(h), K=K)


def _eye(target: np.ndarray, radius: float, azimuth: float, elevation: float) -> np.ndarray:
    ce = np.cos(elevation)
    return target + radius * np.array(
        [ce * np.cos(azimuth), ce * np.sin(azimuth), np.sin(elevation)]
    )


def _smooth_profile(rng: np.random.Generator, n: int, lo: float, hi: float) -> np.ndarray:
    """A smooth curve over ``n`` frames that stays within [lo, hi]: a random-phase sum of two
    slow sinusoids, like a hand-held sweep."""
    if n == 1 or hi == lo:
        return np.full(n, rng.uniform(lo, hi))
    s = np.linspace(0.0, 1.0, n)
    f1, f2 = rng.uniform(0.3, 1.0), rng.uniform(1.0, 2.0)
    p1, p2 = rng.uniform(0, 2 * np.pi, 2)
    w = rng.uniform(0.2, 0.5)
    curve = (1 - w) * np.sin(2 * np.pi * f1 * s + p1) + w * np.sin(2 * np.pi * f2 * s + p2)
    curve = (curve - curve.min()) / max(np.ptp(curve), 1e-9)  # [0, 1]
    span = rng.uniform(0.5, 1.0)  # use part of the range, not always all of it
    start = rng.uniform(0.0, 1.0 - span)
    return lo + (hi - lo) * (start + span * curve)


def trajectory_poses(
    cfg: CameraConfig, centre: np.ndarray, n_frames: int, rng: np.random.Generator
) -> list[np.ndarray]:
    """Camera poses along a smooth arc around ``centre`` (3,), metres."""
    a0 = rng.uniform(0, 2 * np.pi)
    arc = np.deg2rad(rng.uniform(*cfg.arc_deg)) * rng.choice([-1.0, 1.0])
    azimuth = a0 + arc * np.linspace(0.0, 1.0, n_frames)
    elevation = np.deg2rad(_smooth_profile(rng, n_frames, *cfg.elevation_deg))
    radius = _smooth_profile(rng, n_frames, *cfg.radius_m)
    # The look-at point drifts smoothly, like a hand-held camera re-aiming.
    jitter = np.stack([_smooth_profile(rng, n_frames, -1.0, 1.0) for _ in range(3)], axis=1)
    targets = centre + cfg.lookat_jitter_m * jitter * np.array([1.0, 1.0, 0.5])
    return [look_at(_eye(t, r, a, e), t) for t, r, a, e in zip(targets, radius, azimuth, elevation)]


def random_view_poses(
    cfg: CameraConfig, centre: np.ndarray, n_frames: int, rng: np.random.Generator
) -> list[np.ndarray]:
    """Independent views on a shell around ``centre`` (BlenderProc-like sampling)."""
    poses = []
    for _ in range(n_frames):
        radius = rng.uniform(*cfg.radius_m)
        # Uniform on the sphere's band: sample sin(elevation) uniformly.
        s_lo, s_hi = np.sin(np.deg2rad(cfg.elevation_deg))
        elevation = np.arcsin(rng.uniform(s_lo, s_hi))
        azimuth = rng.uniform(0, 2 * np.pi)
        target = centre + rng.uniform(-1, 1, 3) * cfg.lookat_jitter_m * np.array([1, 1, 0.5])
        poses.append(look_at(_eye(target, radius, azimuth, elevation), target))
    return poses


def camera_poses(
    cfg: CameraConfig, centre: np.ndarray, n_frames: int, rng: np.random.Generator
) -> list[np.ndarray]:
    if cfg.mode == "trajectory":
        return trajectory_poses(cfg, centre, n_frames, rng)
    return random_view_poses(cfg, centre, n_frames, rng)
