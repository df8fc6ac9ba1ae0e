"""The compiled pose-search kernels against their numpy references: PPF votes and poses,
the scorer's point features, free-space pruning, and crop-local SIFT against the whole frame."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ossid.pose import FrameContext, free_space_violation, point_features, ppf, scene_sift
from ossid.pose.hypotheses import free_space_violation_loop
from ossid.pose.scorer import point_features_loop
from sim.transforms import make_T
from tests.test_pose import T_TRUE, K, frame, obj  # noqa: F401 (fixtures)


def box_cloud(n: int, size: np.ndarray, rng: np.random.Generator):
    """(points, outward normals) sampled on the faces of a box of ``size`` metres."""
    axis = rng.integers(3, size=n)
    side = rng.choice([-1.0, 1.0], size=n)
    pts = (rng.random((n, 3)) - 0.5) * size
    pts[np.arange(n), axis] = side * size[axis] / 2
    normals = np.zeros((n, 3))
    normals[np.arange(n), axis] = side
    return pts, normals


@pytest.fixture(scope="module")
def ppf_case():
    """A box model and a scene holding it at a known pose beside a plane of clutter."""
    rng = np.random.default_rng(7)
    size = np.array([0.08, 0.05, 0.12])
    m_pts, m_nrm = box_cloud(300, size, rng)
    diameter = float(np.linalg.norm(size))
    model = ppf.build_model(m_pts, m_nrm, diameter, 0.05 * diameter, 30)
    R = Rotation.from_euler("xyz", [20, 40, 10], degrees=True).as_matrix()
    s_pts = m_pts @ R.T + [0.05, -0.02, 0.7]
    s_nrm = m_nrm @ R.T
    s_nrm[(s_nrm * s_pts).sum(1) > 0] *= -1  # towards the camera
    plane = np.c_[rng.random((1500, 2)) * 0.6 - 0.3, np.full(1500, 0.8)]
    pts = np.r_[s_pts, plane]
    nrm = np.r_[s_nrm, np.tile([0.0, 0.0, -1.0], (1500, 1))]
    order = rng.permutation(len(pts))
    return model, pts[order], nrm[order], make_T(R, [0.05, -0.02, 0.7])


@pytest.mark.parametrize("stride", [1, 5])
def test_compiled_ppf_voting_gives_the_numpy_votes_and_poses(ppf_case, stride):
    """The float32 kernel against the float64 numpy reference: a feature within float32
    rounding of a bin edge may bin the other way (on crops about 1 pair key in 10^6,
    docs/results/ppf_kernel), which can move a reference point's peak. Stated tolerance: at
    least 99% of the reference points with votes give the reference's cell and votes, and
    every reference point's votes lie within 2% (+1) of the reference's. The first compiled
    kernel (``numba-v1``, the reference's arithmetic) gives the votes exactly."""
    model, pts, nrm, _ = ppf_case
    P_np, V_np = ppf.vote(model, pts, nrm, stride, backend="numpy")
    live = V_np > 0  # the numpy path drops a chunk without matches; both drop them later
    assert live.sum() > 100
    P_v1, V_v1 = ppf.vote(model, pts, nrm, stride, backend="numba-v1")
    np.testing.assert_array_equal(V_v1[live], V_np[live])
    np.testing.assert_allclose(P_v1[live], P_np[live], atol=1e-12)
    P_nb, V_nb = ppf.vote(model, pts, nrm, stride, backend="numba")
    same = (V_nb[live] == V_np[live]) & (np.abs(P_nb[live] - P_np[live]).max(axis=(1, 2)) < 1e-9)
    assert same.mean() >= 0.99
    assert np.all(np.abs(V_nb[live] - V_np[live]) <= 0.02 * V_np[live] + 1)


def test_compiled_ppf_voting_clusters_to_the_numpy_poses(ppf_case):
    """What the pipeline keeps of the votes, the clustered poses: the best few agree."""
    model, pts, nrm, _ = ppf_case
    tops = []
    for backend in ("numpy", "numba"):
        P, V = ppf.vote(model, pts, nrm, 5, backend=backend)
        tops.append(ppf.cluster_poses(P, V, 0.1 * model.diameter, 12.0, 3))
    (T_np, s_np), (T_nb, s_nb) = tops
    np.testing.assert_allclose(s_nb, s_np, rtol=0.02)
    np.testing.assert_allclose(T_nb, T_np, atol=1e-3)


def test_angle_bins_from_edge_cosines_equal_the_arccos_bins():
    """``floor(arccos(c) / step)`` by counting the bin edges' cosines >= c: the arccos bin
    for every c away from an edge, the upper bin on an edge (arccos(c) = k step floors to
    k), and a c outside [-1, 1] bins as clamped."""
    from ossid.pose.kernels import _angle_bin

    for n_angle in (30, 31, 12, 64):
        edges = ppf._angle_edges(n_angle)
        step = 2 * np.pi / n_angle
        c = np.random.default_rng(n_angle).uniform(-1, 1, 20000).astype(np.float32)
        c = np.r_[c, -1, 1, -1.0000001, 1.0000001, 0].astype(np.float32)
        want = np.floor(np.arccos(np.clip(c.astype(np.float64), -1, 1)) / step)
        got = np.array([_angle_bin(x, edges) for x in c])
        near = np.abs(c[:, None] - edges[None, 1:]).min(1) < 1e-6  # float32 ties
        np.testing.assert_array_equal(got[~near], want[~near])
        assert np.all(np.abs(got - want) <= 1)
        for k in range(1, n_angle // 2 + 1):  # on an edge: its upper bin
            assert _angle_bin(edges[k], edges) == k
        assert _angle_bin(np.float32(-1), edges) == n_angle // 2


@pytest.mark.parametrize("max_cells", [1 << 22, 8])
def test_neighbour_grid_holds_every_pair_within_a_cell_side(max_cells):
    """Each point's 27 neighbour cells hold every point within one cell side of it (also
    when the grid had to coarsen to ``max_cells``)."""
    rng = np.random.default_rng(2)
    pts = rng.random((400, 3)) * [0.6, 0.5, 0.3]
    order, cell_of, start, dims = ppf._neighbour_grid(pts, 0.07, max_cells)
    assert np.prod(dims) <= max_cells and len(start) == np.prod(dims) + 1
    s = pts[order]
    coords = np.stack(np.unravel_index(cell_of, dims), 1)
    assert np.all(np.diff(cell_of) >= 0)  # sorted by cell
    for i in range(0, len(s), 7):
        near = np.nonzero(np.linalg.norm(s - s[i], axis=1) <= 0.07)[0]
        assert np.all(np.abs(coords[near] - coords[i]).max(1) <= 1)


def test_compiled_ppf_voting_finds_the_pose(ppf_case):
    model, pts, nrm, T = ppf_case
    P, V = ppf.vote(model, pts, nrm, 5)
    best, _ = ppf.cluster_poses(P, V, 0.1 * model.diameter, 12.0, 1)
    assert np.linalg.norm(best[0, :3, 3] - T[:3, 3]) < 0.01
    dR = best[0, :3, :3].T @ T[:3, :3]
    assert np.degrees(np.arccos(np.clip((np.trace(dR) - 1) / 2, -1, 1))) < 10


def test_unknown_voting_backend_is_refused(ppf_case):
    model, pts, nrm, _ = ppf_case
    with pytest.raises(ValueError, match="backend"):
        ppf.vote(model, pts, nrm, 5, backend="cuda")


def hypotheses_around(T: np.ndarray, n: int, seed: int) -> np.ndarray:
    """``n`` poses near ``T`` (a few cm, tens of degrees), some of them off the image."""
    rng = np.random.default_rng(seed)
    out = np.tile(T, (n, 1, 1))
    out[:, :3, :3] = Rotation.from_rotvec(rng.normal(0, 0.4, (n, 3))).as_matrix() @ T[:3, :3]
    out[:, :3, 3] += rng.normal(0, 0.03, (n, 3))
    out[-3:, :3, 3] += [0.5, 0.0, 0.0]  # outside the image
    out[-1, :3, 3] = [0.0, 0.0, -0.4]  # behind the camera: nothing faces it
    return out


def test_compiled_point_features_equal_the_loop(frame, obj):  # noqa: F811
    rgb, depth, _ = frame
    ctx = FrameContext.from_frame(rgb, depth, K)
    T = hypotheses_around(T_TRUE, 60, 0)
    for n_points in (64, 256):
        f_loop, v_loop = point_features_loop(T, obj, ctx, n_points)
        f, v = point_features(T, obj, ctx, n_points)
        assert v_loop.any() and not v_loop.all()
        np.testing.assert_array_equal(v, v_loop)
        np.testing.assert_allclose(f, f_loop, rtol=0, atol=1e-6)


def test_compiled_free_space_pruning_equals_the_loop(frame, obj):  # noqa: F811
    _, depth, _ = frame
    T = hypotheses_around(T_TRUE, 60, 1)
    for prune_mm in (5.0, 20.0):
        ref = free_space_violation_loop(T, obj, depth, K, prune_mm)
        got = free_space_violation(T, obj, depth, K, prune_mm)
        assert ref.min() == 0 and 0 < np.median(ref) < 1 and ref[-1] == 1.0
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12)


def test_crop_local_sift_finds_the_frame_keypoints_inside_the_region(frame):  # noqa: F811
    import cv2

    rgb, _, _ = frame
    mask = np.zeros(rgb.shape[:2], bool)
    mask[20:80, 30:100] = True
    gray = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
    full_kps, _ = cv2.SIFT_create().detectAndCompute(gray, mask.astype(np.uint8) * 255)
    kps, desc, offset = scene_sift(rgb, mask)
    assert len(full_kps) >= 5
    full = np.array([k.pt for k in full_kps])
    crop = np.array([k.pt for k in kps]) + offset
    # every keypoint of the crop is one of the whole frame's (to 0.05 px), and most are kept
    nearest = np.linalg.norm(crop[:, None] - full[None], axis=2).min(1)
    assert (nearest < 0.05).mean() >= 0.9
    assert len(kps) >= 0.9 * len(full_kps)
    assert scene_sift(rgb, np.zeros_like(mask))[1] is None


def test_compiled_clustering_equals_the_numpy_original(ppf_case):
    """Voted rotations sit on a 12-degree grid, so relative angles of exactly the tolerance
    are common and each implementation's last bit decides them; off the grid (poses turned
    by ~1e-4 rad) both assign and average alike."""
    model, pts, nrm, _ = ppf_case
    P, V = ppf.vote(model, pts, nrm, 2)
    rng = np.random.default_rng(3)
    P = P.copy()
    P[:, :3, :3] = Rotation.from_rotvec(rng.normal(0, 1e-4, (len(P), 3))).as_matrix() @ P[:, :3, :3]
    P[:, :3, 3] += rng.normal(0, 1e-6, (len(P), 3))
    for dist, deg, n in ((0.1 * model.diameter, 12.0, 100), (0.02, 5.0, 10), (1.0, 90.0, 3)):
        got_T, got_v = ppf.cluster_poses(P, V, dist, deg, n)
        ref_T, ref_v = ppf.cluster_poses_reference(P, V, dist, deg, n)
        np.testing.assert_array_equal(got_v, ref_v)
        np.testing.assert_allclose(got_T, ref_T, rtol=0, atol=1e-9)
    empty = ppf.cluster_poses(P[:0], V[:0], 0.01, 12.0, 5)
    assert empty[0].shape == (0, 4, 4) and empty[1].shape == (0,)
