"""Frame and unit conversions: round trips on random poses and hand-computed cases."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest
from scipy.spatial.transform import Rotation

from sim.transforms import (
    T_from_bop,
    T_from_pybullet,
    T_to_bop,
    T_to_pybullet,
    T_world_cam_from_gl,
    T_world_camgl_from_cv,
    backproject,
    invert_T,
    look_at,
    make_T,
    project,
    random_rotation,
    transform_points,
)
from tests.helpers import assert_close


def random_poses(seed: int, n: int = 20) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [make_T(random_rotation(rng), rng.uniform(-2.0, 2.0, 3)) for _ in range(n)]


def assert_rotation(R: np.ndarray, what: str = "R") -> None:
    assert_close(R.T @ R, np.eye(3), atol=1e-12, what=f"{what}^T {what}")
    assert_close(np.linalg.det(R), 1.0, atol=1e-12, what=f"det {what}")


def quat_equal_up_to_sign(q1, q2, atol: float = 1e-9) -> None:
    q1, q2 = np.asarray(q1, float), np.asarray(q2, float)
    sign = 1.0 if np.dot(q1, q2) >= 0 else -1.0
    assert_close(q1, sign * q2, atol=atol, what="quaternion (up to sign)")


K = np.array([[500.0, 0.0, 320.0], [0.0, 480.0, 240.0], [0.0, 0.0, 1.0]])


# --- make_T / invert_T / transform_points ----------------------------------------------


def test_make_T_layout():
    R = Rotation.from_euler("z", 90, degrees=True).as_matrix()
    T = make_T(R, [1.0, 2.0, 3.0])
    assert T.shape == (4, 4) and T.dtype == np.float64
    assert_close(T[:3, :3], R, what="R block")
    assert_close(T[:3, 3], [1.0, 2.0, 3.0], what="t block")
    assert_close(T[3], [0.0, 0.0, 0.0, 1.0], what="last row")


@pytest.mark.parametrize("seed", [0, 1])
def test_invert_T_matches_numpy_inverse(seed):
    for T in random_poses(seed):
        Ti = invert_T(T)
        assert_close(Ti, np.linalg.inv(T), atol=1e-12, what="invert_T vs inv")
        assert_close(Ti @ T, np.eye(4), atol=1e-12, what="T^-1 T")
        assert_close(Ti[3], [0.0, 0.0, 0.0, 1.0], atol=0.0, what="last row")


def test_transform_points_matches_homogeneous_product():
    rng = np.random.default_rng(7)
    T = random_poses(7, 1)[0]
    pts = rng.normal(size=(50, 3))
    homog = np.c_[pts, np.ones(len(pts))] @ T.T
    assert_close(transform_points(T, pts), homog[:, :3], atol=1e-12, what="points")


def test_transform_points_hand_case():
    # 90 degrees about z, then +1 m in x: (1, 0, 0) -> (0, 1, 0) -> (1, 1, 0)
    T = make_T(Rotation.from_euler("z", 90, degrees=True).as_matrix(), [1.0, 0.0, 0.0])
    assert_close(transform_points(T, [[1.0, 0.0, 0.0]]), [[1.0, 1.0, 0.0]], atol=1e-12)


# --- pybullet ---------------------------------------------------------------------------


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_pybullet_round_trip(seed):
    for T in random_poses(seed):
        pos, quat = T_to_pybullet(T)
        assert isinstance(pos, list) and isinstance(quat, list)
        assert len(pos) == 3 and len(quat) == 4
        assert all(type(v) is float for v in pos + quat)
        assert_close(np.linalg.norm(quat), 1.0, atol=1e-12, what="|q|")
        assert_close(T_from_pybullet(pos, quat), T, atol=1e-12, what="T round trip")


def test_pybullet_quaternion_round_trip():
    rng = np.random.default_rng(11)
    for _ in range(20):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        t = rng.uniform(-1, 1, 3)
        pos, q2 = T_to_pybullet(T_from_pybullet(t, q))
        assert_close(pos, t, atol=1e-12, what="position")
        quat_equal_up_to_sign(q2, q, atol=1e-12)


def test_pybullet_identity_and_hand_case():
    pos, quat = T_to_pybullet(np.eye(4))
    assert_close(pos, [0, 0, 0], atol=0.0)
    quat_equal_up_to_sign(quat, [0.0, 0.0, 0.0, 1.0], atol=1e-15)
    # 90 degrees about z: quat_xyzw = (0, 0, sin 45, cos 45)
    s = np.sqrt(0.5)
    T = T_from_pybullet([0.1, 0.2, 0.3], [0.0, 0.0, s, s])
    assert_close(T[:3, :3], [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-12, what="Rz(90)")
    assert_close(T[:3, 3], [0.1, 0.2, 0.3], atol=0.0, what="position")


@pytest.mark.parametrize(
    "rpy", [(0.0, 0.0, 0.0), (0.3, 0.0, 0.0), (0.0, -0.7, 0.0), (0.0, 0.0, 2.5), (0.1, 0.2, 0.3)]
)
def test_pybullet_agrees_with_pybullet_functions(rpy):
    q_pb = p.getQuaternionFromEuler(rpy)
    R_pb = np.array(p.getMatrixFromQuaternion(q_pb)).reshape(3, 3)  # row-major
    T = T_from_pybullet([0.0, 0.0, 0.0], q_pb)
    assert_close(T[:3, :3], R_pb, atol=1e-7, what="R vs getMatrixFromQuaternion")
    # pybullet's Euler convention: R = Rz(yaw) Ry(pitch) Rx(roll)
    R_euler = Rotation.from_euler("xyz", rpy).as_matrix()
    _, q = T_to_pybullet(make_T(R_euler, [0.0, 0.0, 0.0]))
    quat_equal_up_to_sign(q, q_pb, atol=1e-7)


# --- OpenGL camera ----------------------------------------------------------------------


@pytest.mark.parametrize("seed", [0, 1])
def test_gl_conversions_are_involutions(seed):
    for T in random_poses(seed):
        gl = T_world_camgl_from_cv(T)
        assert_close(T_world_cam_from_gl(gl), T, atol=0.0, what="cv -> gl -> cv")
        assert_close(T_world_camgl_from_cv(T_world_camgl_from_cv(T)), T, atol=0.0, what="twice")
        # same camera centre, x axis kept, y and z flipped
        assert_close(gl[:3, 3], T[:3, 3], atol=0.0, what="camera centre")
        assert_close(gl[:3, 0], T[:3, 0], atol=0.0, what="x axis")
        assert_close(gl[:3, 1], -T[:3, 1], atol=0.0, what="y axis")
        assert_close(gl[:3, 2], -T[:3, 2], atol=0.0, what="z axis")
        assert_close(np.linalg.det(gl[:3, :3]), 1.0, atol=1e-12, what="det")


def test_point_in_front_of_cv_camera_has_negative_gl_z():
    rng = np.random.default_rng(3)
    for T_world_cam in random_poses(3, 10):
        p_cam = np.array([rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(0.2, 3.0)])
        p_world = transform_points(T_world_cam, p_cam[None])[0]
        T_world_camgl = T_world_camgl_from_cv(T_world_cam)
        p_gl = transform_points(invert_T(T_world_camgl), p_world[None])[0]
        assert p_gl[2] < 0
        assert_close(p_gl, [p_cam[0], -p_cam[1], -p_cam[2]], atol=1e-12, what="p_gl")


# --- BOP --------------------------------------------------------------------------------


def test_bop_hand_case():
    R = Rotation.from_euler("x", 90, degrees=True).as_matrix()  # rows (1,0,0),(0,0,-1),(0,1,0)
    T = make_T(R, [0.1, -0.2, 0.5])
    R_bop, t_mm = T_to_bop(T)
    assert_close(t_mm, [100.0, -200.0, 500.0], atol=1e-9, what="t mm")
    assert_close(R_bop, [1, 0, 0, 0, 0, -1, 0, 1, 0], atol=1e-12, what="row-wise R")
    assert all(type(v) is float for v in R_bop + t_mm)
    assert_close(T_from_bop(R_bop, t_mm), T, atol=1e-12, what="back from BOP")


def test_from_bop_hand_case():
    T = T_from_bop([0, -1, 0, 1, 0, 0, 0, 0, 1], [250.0, 0.0, -1000.0])
    assert_close(T[:3, :3], [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=0.0, what="R")
    assert_close(T[:3, 3], [0.25, 0.0, -1.0], atol=1e-15, what="t m")


@pytest.mark.parametrize("seed", [0, 1])
def test_bop_round_trip(seed):
    for T in random_poses(seed):
        R_bop, t_mm = T_to_bop(T)
        assert len(R_bop) == 9 and len(t_mm) == 3
        assert_close(t_mm, T[:3, 3] * 1000.0, atol=1e-12, what="t mm")
        assert_close(T_from_bop(R_bop, t_mm), T, atol=1e-12, what="T round trip")


# --- look_at ----------------------------------------------------------------------------


def check_look_at(eye, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    T = look_at(np.array(eye, float), np.array(target, float), up)
    R = T[:3, :3]
    assert_rotation(R)
    assert_close(T[:3, 3], eye, atol=1e-15, what="eye")
    d = np.asarray(target, float) - np.asarray(eye, float)
    assert_close(R[:, 2], d / np.linalg.norm(d), atol=1e-12, what="z towards target")
    # the target projects onto the optical axis: camera-frame (0, 0, |d|)
    p_cam = transform_points(invert_T(T), np.asarray(target, float)[None])[0]
    assert_close(p_cam, [0.0, 0.0, np.linalg.norm(d)], atol=1e-12, what="target in camera")
    return T


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_look_at_random(seed):
    rng = np.random.default_rng(seed)
    up = np.array([0.0, 0.0, 1.0])
    for _ in range(20):
        eye = rng.uniform(-2, 2, 3)
        target = rng.uniform(-0.3, 0.3, 3)
        T = check_look_at(eye, target)
        x, y, z = T[:3, 0], T[:3, 1], T[:3, 2]
        # image up (-y) is the projection of world up onto the image plane
        proj = up - np.dot(up, z) * z
        assert_close(-y, proj / np.linalg.norm(proj), atol=1e-12, what="-y vs projected up")
        assert_close(np.dot(x, up), 0.0, atol=1e-12, what="x horizontal")


def test_look_at_hand_case():
    # camera at -1 m on y looking at the origin: right is +x, down is -z
    T = check_look_at([0.0, -1.0, 0.0], [0.0, 0.0, 0.0])
    assert_close(T[:3, :3], [[1, 0, 0], [0, 0, 1], [0, -1, 0]], atol=1e-12, what="R")


def test_look_at_other_up():
    T = check_look_at([2.0, 0.0, 0.0], [0.0, 0.0, 0.0], up=(0.0, 1.0, 0.0))
    assert_close(-T[:3, 1], [0.0, 1.0, 0.0], atol=1e-12, what="-y = up")


@pytest.mark.parametrize("eye", [(0.0, 0.0, 1.0), (0.3, -0.2, 0.8)])
def test_look_at_straight_down(eye):
    target = (eye[0], eye[1], 0.0)
    T = check_look_at(eye, target)
    assert np.all(np.isfinite(T))
    assert_close(T[:3, 2], [0.0, 0.0, -1.0], atol=1e-12, what="z down")
    # a point on the table right below lands at the principal point
    uv = project(K, invert_T(T), np.array([target]))
    assert_close(uv, [[K[0, 2], K[1, 2]]], atol=1e-9, what="pixel")


def test_look_at_straight_up():
    T = check_look_at([0.0, 0.0, 0.0], [0.0, 0.0, 2.0])
    assert_close(T[:3, 2], [0.0, 0.0, 1.0], atol=1e-12, what="z up")


# --- project / backproject --------------------------------------------------------------


def test_project_hand_case():
    T_cam_obj = make_T(np.eye(3), [0.1, -0.05, 1.0])
    # object (0.2, 0.1, 0) -> camera (0.3, 0.05, 1.0) -> (500 * 0.3 + 320, 480 * 0.05 + 240)
    uv = project(K, T_cam_obj, np.array([[0.2, 0.1, 0.0], [0.0, 0.0, 1.0]]))
    assert_close(uv, [[470.0, 264.0], [320.0 + 500 * 0.05, 240.0 - 480 * 0.025]], atol=1e-9)


def test_project_principal_point_and_rotated_pose():
    # camera rotated 90 deg about its z axis: object +x appears along image +y (down)
    R = Rotation.from_euler("z", 90, degrees=True).as_matrix()
    T_cam_obj = make_T(R, [0.0, 0.0, 2.0])
    uv = project(K, T_cam_obj, np.array([[0.0, 0.0, 0.0], [0.4, 0.0, 0.0]]))
    assert_close(uv, [[320.0, 240.0], [320.0, 240.0 + 480 * 0.2]], atol=1e-9)


def plane_depth(H=48, W=64, z=0.7, dtype=np.float64):
    depth = np.full((H, W), z, dtype=dtype)
    depth[5:9, 10:20] = 0.0  # holes have no depth
    depth[-1, :] = 0.0
    return depth


def test_backproject_fronto_parallel_plane():
    H, W = 48, 64
    Ks = np.array([[80.0, 0.0, 31.5], [0.0, 90.0, 23.5], [0.0, 0.0, 1.0]])
    depth = plane_depth(H, W)
    pts = backproject(depth, Ks)
    v, u = np.nonzero(depth > 0)
    assert pts.shape == (int((depth > 0).sum()), 3) and pts.dtype == np.float64
    assert np.all(pts[:, 2] == 0.7)
    assert_close(pts[:, 0], (u - 31.5) * 0.7 / 80.0, atol=1e-15, what="x")
    assert_close(pts[:, 1], (v - 23.5) * 0.7 / 90.0, atol=1e-15, what="y")
    # project is its inverse: every point lands on its own pixel centre
    uv = project(Ks, np.eye(4), pts)
    assert_close(uv, np.stack([u, v], axis=1), atol=1e-9, what="pixels")


def test_backproject_float32_depth_and_mask():
    depth = plane_depth(dtype=np.float32)
    mask = np.zeros(depth.shape, bool)
    mask[:, :32] = True
    pts = backproject(depth, K, mask)
    assert len(pts) == int(((depth > 0) & mask).sum())
    assert np.all(pts[:, 2] == np.float64(np.float32(0.7)))
    v, u = np.nonzero((depth > 0) & mask)
    assert u.max() < 32
    assert_close(pts[:, 0], (u - K[0, 2]) * pts[:, 2] / K[0, 0], atol=1e-15, what="x")
    # an integer (0/1) mask behaves like a bool one
    assert np.array_equal(backproject(depth, K, mask.astype(np.uint8)), pts)


def test_backproject_then_project_through_object_pose():
    rng = np.random.default_rng(5)
    H, W = 30, 40
    v, u = np.mgrid[0:H, 0:W]
    depth = 0.5 + 0.01 * u + 0.005 * v + rng.uniform(0, 0.01, (H, W))  # tilted, bumpy surface
    pts_cam = backproject(depth, K)
    T_cam_obj = random_poses(5, 1)[0]
    pts_obj = transform_points(invert_T(T_cam_obj), pts_cam)
    uv = project(K, T_cam_obj, pts_obj)
    assert_close(uv, np.stack([u.ravel(), v.ravel()], axis=1), atol=1e-8, what="pixels")
    assert_close(pts_cam[:, 2], depth.ravel(), atol=0.0, what="z")


def test_backproject_empty():
    assert backproject(np.zeros((4, 5)), K).shape == (0, 3)


# --- random_rotation --------------------------------------------------------------------


def test_random_rotation_orthonormal_and_deterministic():
    a = [random_rotation(np.random.default_rng(42)) for _ in range(2)]
    assert np.array_equal(a[0], a[1])
    rng = np.random.default_rng(0)
    Rs = [random_rotation(rng) for _ in range(200)]
    for R in Rs:
        assert R.shape == (3, 3)
        assert_rotation(R)
    # successive draws differ
    assert not np.allclose(Rs[0], Rs[1])
    # same seed, same sequence
    rng2 = np.random.default_rng(0)
    assert all(np.array_equal(R, random_rotation(rng2)) for R in Rs[:10])


def test_random_rotation_is_roughly_uniform():
    # For uniform rotations, E[R] = 0 and E[trace R] = 0; 2000 draws: std of each mean ~ 0.013
    rng = np.random.default_rng(1)
    Rs = np.stack([random_rotation(rng) for _ in range(2000)])
    assert_close(Rs.mean(axis=0), np.zeros((3, 3)), atol=0.06, what="mean rotation")
