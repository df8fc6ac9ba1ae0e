"""Frame and unit conversions: the only module that converts between conventions.

Conventions used everywhere else in the project:

* Poses are 4x4 float64 homogeneous matrices named ``T_<to>_<from>``: ``T_cam_obj`` maps
  points in the object frame to the camera frame (``p_cam = T_cam_obj @ p_obj``).
* Internal units are metres. BOP files are millimetres.
* Camera frames are OpenCV's (x right, y down, z forward) unless a name says ``_gl``
  (OpenGL / pyrender: x right, y up, z backward).
* Quaternions are named by their component order; pybullet uses ``quat_xyzw``.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

# Flips the y and z axes: OpenCV camera <-> OpenGL camera (an involution).
_CV_FROM_GL = np.diag([1.0, -1.0, -1.0, 1.0])

M_PER_MM = 1e-3
MM_PER_M = 1e3


def make_T(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Builds a 4x4 pose from a 3x3 rotation and a 3-vector translation (same units out as in)."""
    T = np.eye(4)
    T[:3, :3] = np.asarray(R, dtype=np.float64).reshape(3, 3)
    T[:3, 3] = np.asarray(t, dtype=np.float64).reshape(3)
    return T


def invert_T(T: np.ndarray) -> np.ndarray:
    """Inverse of a rigid 4x4 transform (exact for rotations, no general matrix inverse)."""
    R = T[:3, :3]
    t = T[:3, 3]
    return make_T(R.T, -R.T @ t)


def transform_points(T: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Applies a 4x4 transform to (N, 3) points."""
    points = np.asarray(points, dtype=np.float64)
    return points @ T[:3, :3].T + T[:3, 3]


# --- pybullet (metres, quat_xyzw) -------------------------------------------------------


def T_from_pybullet(position_m, quat_xyzw) -> np.ndarray:
    """pybullet ``(position, orientation)`` -> 4x4 pose in metres."""
    R = Rotation.from_quat(np.asarray(quat_xyzw, dtype=np.float64)).as_matrix()
    return make_T(R, position_m)


def T_to_pybullet(T: np.ndarray) -> tuple[list[float], list[float]]:
    """4x4 pose in metres -> pybullet ``(position_m, quat_xyzw)`` lists."""
    quat_xyzw = Rotation.from_matrix(T[:3, :3]).as_quat()
    return [float(v) for v in T[:3, 3]], [float(v) for v in quat_xyzw]


# --- pyrender / OpenGL camera -----------------------------------------------------------


def T_world_camgl_from_cv(T_world_cam: np.ndarray) -> np.ndarray:
    """OpenCV camera-to-world pose -> the OpenGL camera pose pyrender expects."""
    return T_world_cam @ _CV_FROM_GL


def T_world_cam_from_gl(T_world_camgl: np.ndarray) -> np.ndarray:
    """OpenGL (pyrender) camera-to-world pose -> OpenCV camera-to-world pose."""
    return T_world_camgl @ _CV_FROM_GL


# --- BOP (OpenCV camera, millimetres, row-wise R) ----------------------------------------


def T_to_bop(T_cam_obj: np.ndarray) -> tuple[list[float], list[float]]:
    """Pose in metres -> BOP ``(cam_R_m2c, cam_t_m2c)``: 9 row-wise floats, 3 floats in mm."""
    R = [float(v) for v in T_cam_obj[:3, :3].reshape(-1)]
    t_mm = [float(v) for v in T_cam_obj[:3, 3] * MM_PER_M]
    return R, t_mm


def T_from_bop(cam_R_m2c, cam_t_m2c_mm) -> np.ndarray:
    """BOP ``(cam_R_m2c, cam_t_m2c)`` (row-wise R, t in mm) -> 4x4 pose in metres."""
    return make_T(np.asarray(cam_R_m2c).reshape(3, 3), np.asarray(cam_t_m2c_mm) * M_PER_MM)


# --- camera geometry --------------------------------------------------------------------


def look_at(eye: np.ndarray, target: np.ndarray, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """OpenCV camera-to-world pose ``T_world_cam`` at ``eye`` looking at ``target`` (metres).

    The image's "up" (-y) points as close to world ``up`` as possible.
    """
    eye = np.asarray(eye, dtype=np.float64)
    z = np.asarray(target, dtype=np.float64) - eye
    z /= np.linalg.norm(z)
    up = np.asarray(up, dtype=np.float64)
    x = np.cross(z, up)
    if np.linalg.norm(x) < 1e-9:  # looking straight along `up`: any x orthogonal to z works
        x = np.cross(z, [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return make_T(np.stack([x, y, z], axis=1), eye)


def project(K: np.ndarray, T_cam_obj: np.ndarray, points_obj: np.ndarray) -> np.ndarray:
    """Projects (N, 3) object points to (N, 2) pixel coordinates (OpenCV: pixel centres at
    integer coordinates). Points must lie in front of the camera."""
    p = transform_points(T_cam_obj, points_obj)
    uvw = p @ np.asarray(K, dtype=np.float64).T
    return uvw[:, :2] / uvw[:, 2:3]


def backproject(depth_m: np.ndarray, K: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
    """Camera-frame (N, 3) points (metres) of the pixels with depth > 0 (and inside ``mask``).

    ``depth_m`` is camera z per pixel (H, W), not distance along the ray.
    """
    valid = depth_m > 0
    if mask is not None:
        valid &= mask.astype(bool)
    v, u = np.nonzero(valid)
    z = depth_m[v, u].astype(np.float64)
    x = (u - K[0, 2]) * z / K[0, 0]
    y = (v - K[1, 2]) * z / K[1, 1]
    return np.stack([x, y, z], axis=1)


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    """A rotation matrix drawn uniformly from SO(3)."""
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    return Rotation.from_quat(q).as_matrix()
