"""Zero-shot pose estimation: PPF voting, hypotheses on a rendered frame, features, scorer."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
import torch
from scipy.spatial.transform import Rotation

from ossid.pose import (
    FrameContext,
    HypothesisConfig,
    PointScorer,
    PoseConfig,
    PoseEstimator,
    PoseObject,
    Region,
    depth_mm_to_m,
    free_space_violation,
    generate_hypotheses,
    make_pose_object,
    point_features,
    ppf,
    sample_surface,
    zephyr_loss,
)
from sim.transforms import make_T
from tests.helpers import assert_close

W, H = 128, 96
K = np.array([[160.0, 0, W / 2 - 0.5], [0, 160.0, H / 2 - 0.5], [0, 0, 1]])


def l_asset():
    """An asymmetric L of two boxes (no pose ambiguity), textured, metres."""
    import trimesh

    from sim.assets import CollisionShape, ObjectAsset, geometry_hash, triplanar_uv
    from sim.textures import object_texture

    a = trimesh.creation.box(extents=(0.08, 0.03, 0.03))
    b = trimesh.creation.box(extents=(0.03, 0.05, 0.03))
    b.apply_translation((-0.025, 0.04, 0.0))
    c = trimesh.creation.box(extents=(0.02, 0.02, 0.04))
    c.apply_translation((0.03, 0.0, 0.035))
    mesh = trimesh.util.concatenate([a, b, c])
    v, f = np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int64)
    v = v - (v.min(0) + v.max(0)) / 2
    return ObjectAsset(
        name="test/L",
        vertices=v,
        faces=f,
        uv=triplanar_uv(v, f, False),
        texture=object_texture("test/L"),
        collision=CollisionShape([v.copy()], 0.1),
        roughness=0.8,
        geometry_hash=geometry_hash(v, f),
    )


T_TRUE = make_T(
    Rotation.from_euler("xyz", [35, -20, 60], degrees=True).as_matrix(), [0.01, -0.005, 0.4]
)


def rot_err_deg(A, B):
    return float(np.degrees(np.arccos(np.clip((np.trace(A[:3, :3].T @ B[:3, :3]) - 1) / 2, -1, 1))))


@pytest.fixture(scope="module")
def frame():
    """(rgb, depth_m, asset) of the L alone at T_TRUE, noise off."""
    from sim.render import Renderer
    from sim.types import Intrinsics, SceneObject
    from tests.helpers import black_environment

    asset = l_asset()
    r = Renderer(Intrinsics(W, H, K), backend="egl")
    try:
        r.set_scene([SceneObject(asset.name, 1, T_TRUE)], [asset], black_environment())
        out = r.render(np.eye(4))
    finally:
        r.close()
    return out.rgb, out.depth_m.astype(np.float32), asset


@pytest.fixture(scope="module")
def obj(frame):
    return make_pose_object(frame[2], n_points=2000, with_templates=False)


def test_align_to_x_moves_point_to_origin_and_normal_to_x():
    rng = np.random.default_rng(0)
    p = rng.normal(size=(20, 3))
    n = rng.normal(size=(20, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    n[0] = [-1.0, 0, 0]  # antiparallel to x: the degenerate axis
    n[1] = [1.0, 0, 0]
    T = ppf._align_to_x(p, n)
    assert_close(np.einsum("nij,nj->ni", T[:, :3, :3], p) + T[:, :3, 3], np.zeros((20, 3)), 1e-9)
    assert_close(np.einsum("nij,nj->ni", T[:, :3, :3], n), np.tile([1.0, 0, 0], (20, 1)), 1e-9)


def test_ppf_voting_recovers_a_known_pose_of_a_point_cloud(frame):
    pts, nrm, _ = sample_surface(frame[2], 4000)
    d = 0.1
    m = ppf.build_model(pts[::4], nrm[::4], d, 0.05 * d)
    rng = np.random.default_rng(1)
    sp = pts[1::3] @ T_TRUE[:3, :3].T + T_TRUE[:3, 3]
    sn = nrm[1::3] @ T_TRUE[:3, :3].T
    facing = (sp * sn).sum(1) < 0  # what a camera at the origin sees
    sp = sp[facing] + rng.normal(0, 0.0005, (facing.sum(), 3))
    poses, votes = ppf.vote(m, sp, sn[facing], ref_stride=3)
    best, _ = ppf.cluster_poses(poses, votes, 0.01, 12, 5)
    assert np.linalg.norm(best[0][:3, 3] - T_TRUE[:3, 3]) < 0.01
    assert rot_err_deg(best[0], T_TRUE) < 5


def test_bucket_cap_bounds_every_key():
    rng = np.random.default_rng(0)
    p = rng.normal(size=(60, 3))
    n = np.tile([0.0, 0.0, 1.0], (60, 1))
    p[:, 2] = 0  # a plane: all pairs share very few keys
    m = ppf.build_model(p, n, 6.0, 0.3, max_bucket=16)
    _, counts = np.unique(m.keys, return_counts=True)
    assert counts.max() <= 16
    assert len(m.keys) < 60 * 59


def test_hypotheses_on_a_rendered_frame_contain_the_true_pose(frame, obj):
    rgb, depth, _ = frame
    hyp = generate_hypotheses(rgb, depth, K, obj, HypothesisConfig(), appearance=False)
    assert len(hyp) > 0
    dt = np.linalg.norm(hyp.T_cam_obj[:, :3, 3] - T_TRUE[:3, 3], axis=1)
    dr = np.array([rot_err_deg(T, T_TRUE) for T in hyp.T_cam_obj])
    assert ((dt < 0.01) & (dr < 5)).any(), (dt.min(), dr.min())


def test_region_restricts_the_points_used(frame, obj):
    rgb, depth, _ = frame
    full = generate_hypotheses(rgb, depth, K, obj, HypothesisConfig(), appearance=False)
    assert full.n_scene_points == int((depth > 0).sum())
    box = (0, 0, W // 2, H)  # left half
    half = generate_hypotheses(
        rgb, depth, K, obj, HypothesisConfig(), Region(box=box), appearance=False
    )
    assert half.n_scene_points == int((depth[:, : W // 2] > 0).sum()) < full.n_scene_points


@pytest.mark.parametrize(
    "region",
    [
        Region(box=(10, 10, 10, 40)),
        Region(box=(500, 500, 600, 600)),
        Region(mask=np.zeros((H, W), bool)),
    ],
    ids=["empty", "outside", "empty-mask"],
)
def test_empty_regions_give_no_pose_not_a_crash(frame, obj, region):
    rgb, depth, _ = frame
    est = PoseEstimator(PointScorer(), PoseConfig(appearance=False))
    obs = type("O", (), {"rgb": rgb, "depth_mm": depth * 1000, "K": K})()
    r = est.estimate(obs, obj, region)
    assert r.T_cam_obj is None and r.n_hypotheses == 0 and r.score == float("-inf")


def test_no_depth_and_nan_depth(frame, obj):
    rgb, depth, _ = frame
    est = PoseEstimator(PointScorer(), PoseConfig(appearance=False))
    none = type("O", (), {"rgb": rgb, "depth_mm": np.zeros_like(depth), "K": K})()
    assert est.estimate(none, obj).T_cam_obj is None
    nan = np.full_like(depth, np.nan)
    r = est.estimate(type("O", (), {"rgb": rgb, "depth_mm": nan, "K": K})(), obj)
    assert r.T_cam_obj is None
    # NaN in part of the frame is missing depth: the rest still gives a finite pose
    partial = depth * 1000
    partial[:, :10] = np.nan
    r = est.estimate(type("O", (), {"rgb": rgb, "depth_mm": partial, "K": K})(), obj)
    assert r.T_cam_obj is not None and np.isfinite(r.T_cam_obj).all() and np.isfinite(r.score)


def test_free_space_violation_of_true_and_too_close_poses(frame, obj):
    _, depth, _ = frame
    near = T_TRUE.copy()
    near[:3, 3] *= 0.8  # 8 cm closer to the camera: in front of the observed surface
    v = free_space_violation(np.stack([T_TRUE, near]), obj, depth, K, 20.0)
    assert v[0] < 0.05 and v[1] > 0.8


def test_depth_mm_to_m_and_the_observation_context(frame):
    depth_mm = np.array([[1500.0, np.nan], [np.inf, 0.0]], np.float64)
    m = depth_mm_to_m(depth_mm)
    assert m.dtype == np.float32
    assert_close(m, np.array([[1.5, 0.0], [0.0, 0.0]], np.float32))
    rgb, depth, _ = frame  # depth in metres; its observation in millimetres with a hole
    depth_mm = depth * 1000.0
    depth_mm[0, 0] = np.nan
    ctx = FrameContext.from_observation(SimpleNamespace(rgb=rgb, depth_mm=depth_mm, K=K))
    ref = FrameContext.from_frame(rgb, np.where(np.isfinite(depth_mm), depth_mm / 1000, 0), K)
    assert ctx.depth_m[0, 0] == 0.0
    assert_close(ctx.depth_m, ref.depth_m, atol=1e-6)
    assert_close(ctx.normals, ref.normals, atol=1e-4)
    assert_close(ctx.hsv, ref.hsv)


def test_features_of_the_true_pose(frame, obj):
    rgb, depth, _ = frame
    ctx = FrameContext.from_frame(rgb, depth, K)
    f, valid = point_features(T_TRUE[None], obj, ctx, 256)
    v = valid[0]
    assert v.sum() > 100
    assert np.median(np.abs(f[0, v, 5])) < 0.001  # depth difference (m)
    assert np.median(f[0, v, 6]) > 0.9  # normal agreement
    assert f[0, v, :2].min() >= 0 and f[0, v, :2].max() <= 1  # normalised u, v


def test_scorer_learns_to_rank_the_true_pose_above_a_perturbed_one(frame, obj):
    rgb, depth, _ = frame
    ctx = FrameContext.from_frame(rgb, depth, K)
    rng = np.random.default_rng(0)
    sets = []
    for _ in range(6):
        T = [T_TRUE]
        for _ in range(7):
            dR = Rotation.from_rotvec(rng.normal(size=3) * 0.2).as_matrix()
            T.append(make_T(dR @ T_TRUE[:3, :3], T_TRUE[:3, 3] + rng.normal(0, 0.01, 3)))
        T = np.stack(T)
        pts = obj.points_m
        gt = pts @ T_TRUE[:3, :3].T + T_TRUE[:3, 3]
        err = np.array(
            [np.linalg.norm(pts @ t[:3, :3].T + t[:3, 3] - gt, axis=1).mean() for t in T]
        )
        f, v = point_features(T, obj, ctx, 128, rng)
        sets.append((torch.from_numpy(f), torch.from_numpy(v), torch.from_numpy(err)))
    torch.manual_seed(0)
    model = PointScorer()
    opt = torch.optim.Adam(model.parameters(), lr=3e-3)
    for _ in range(40):
        loss = sum(zephyr_loss(model(f, v), e) for f, v, e in sets)
        opt.zero_grad()
        loss.backward()
        opt.step()
    model.eval()
    test = np.stack(
        [
            T_TRUE,
            make_T(
                Rotation.from_euler("z", 15, degrees=True).as_matrix() @ T_TRUE[:3, :3],
                T_TRUE[:3, 3] + [0.01, 0, 0],
            ),
        ]
    )
    f, v = point_features(test, obj, ctx, 128)
    s = model(torch.from_numpy(f), torch.from_numpy(v)).detach().numpy()
    assert s[0] > s[1]


def test_pose_object_colours_match_its_texture_through_a_template(frame):
    """Surface-sample colours (texture lookup at uv) agree with the renderer's colours."""
    rgb, depth, asset = frame
    o = PoseObject("x", *sample_surface(asset, 3000), diameter_m=asset.diameter_m)
    p = o.points_m @ T_TRUE[:3, :3].T + T_TRUE[:3, 3]
    facing = (o.normals @ T_TRUE[:3, :3].T * p).sum(1) < -0.3 * np.linalg.norm(p, axis=1)
    u = np.round(p[:, 0] / p[:, 2] * K[0, 0] + K[0, 2]).astype(int)
    v = np.round(p[:, 1] / p[:, 2] * K[1, 1] + K[1, 2]).astype(int)
    ok = facing & (u >= 0) & (u < W) & (v >= 0) & (v < H)
    ok &= np.abs(depth[v.clip(0, H - 1), u.clip(0, W - 1)] - p[:, 2]) < 0.002
    seen = rgb[v[ok], u[ok]].astype(float) / 255
    # rendered colour = texture x shading: compare chromaticity, robust to the shading
    chroma = lambda c: c / c.sum(1, keepdims=True).clip(1e-3)  # noqa: E731
    diff = np.abs(chroma(seen) - chroma(o.colors[ok])).sum(1)
    assert np.median(diff) < 0.08


def test_points_without_a_normal_are_ignored_by_voting():
    rng = np.random.default_rng(0)
    p = rng.normal(size=(50, 3)) * 0.05
    n = rng.normal(size=(50, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    m = ppf.build_model(p, n, 0.3, 0.015)
    n_bad = n.copy()
    n_bad[::3] = 0.0  # as Open3D leaves them for isolated points
    poses, votes = ppf.vote(m, p, n_bad, ref_stride=1)
    assert len(poses) == len(p) - len(p[::3])
    assert np.isfinite(poses).all() and np.allclose(np.linalg.det(poses[:, :3, :3]), 1.0)
    best, _ = ppf.cluster_poses(poses, votes, 0.03, 12, 3)
    assert np.isfinite(best).all()


def test_clustering_ignores_poses_without_votes():
    T = np.tile(np.eye(4), (3, 1, 1))
    T[1, :3, :3] = 0.0  # what a reference without any vote would carry
    best, sums = ppf.cluster_poses(T, np.array([2.0, 0.0, 1.0]), 0.01, 10, 5)
    assert len(best) == 1 and sums[0] == 3.0 and np.allclose(best[0], np.eye(4))


def test_confidence_of_true_too_close_and_too_far_poses(frame, obj):
    from ossid.pose import ConfidenceConfig, depth_agreement

    rgb, depth, _ = frame
    ctx = FrameContext.from_frame(rgb, depth, K)
    cfg = ConfidenceConfig()
    near, far = T_TRUE.copy(), T_TRUE.copy()
    near[:3, 3] *= 0.8  # floats 8 cm in front of the observed surface
    far[:3, 3] *= 1.2  # hidden 8 cm behind it
    a_true, a_near, a_far = (depth_agreement(T, obj, ctx, cfg) for T in (T_TRUE, near, far))
    c = [a.confidence(cfg.occluded_weight) for a in (a_true, a_near, a_far)]
    # not 1: the L's camera-facing points include some its own parts hide (counted occluded)
    assert c[0] > 0.8, c
    assert c[1] < 0.1 and a_near.in_front > 0.8 * a_near.n_points, a_near
    assert c[2] < 0.1 and a_far.occluded > 0.8 * a_far.n_points, a_far


def test_confidence_of_a_half_occluded_patch_is_hand_computed():
    """A camera-facing square patch at 0.5 m; the depth image sees it on the left half and an
    occluder 5 cm in front on the right half: inliers n/2, occluded n/2, so confidence =
    (n/2) / (n/2 + w * n/2) = 1 / (1 + w)."""
    from ossid.pose import ConfidenceConfig, depth_agreement

    g = np.linspace(-0.04, 0.04, 20)
    xs, ys = np.meshgrid(g, g)
    pts = np.stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)], 1)
    patch = PoseObject("patch", pts, np.tile([0.0, 0.0, -1.0], (len(pts), 1)), pts * 0, 0.11)
    depth = np.full((H, W), 0.5, np.float32)
    depth[:, W // 2 :] = 0.45
    normals = np.zeros((H, W, 3), np.float32)
    normals[..., 2] = -1.0
    ctx = FrameContext(np.zeros((H, W, 3), np.float32), depth, normals, K)
    for w in (0.5, 1.0):
        cfg = ConfidenceConfig(occluded_weight=w)
        a = depth_agreement(make_T(np.eye(3), [0, 0, 0.5]), patch, ctx, cfg)
        assert a.n_points == 400 and a.inliers == 200 and a.occluded == 200, a
        assert a.confidence(w) == pytest.approx(1 / (1 + w))


def test_appearance_of_a_patch_half_on_another_colour_is_hand_computed():
    """A camera-facing patch at 0.5 m, red on the left half (model colours), seen as red on
    the left and green on the right, with the top quarter too dark to carry a colour: the
    colour-bearing inliers are 300, of which the left half's 150 agree, so appearance 0.5.
    A white model seen as light grey under a tinted light (saturation 0.1) agrees."""
    from ossid.pose import ConfidenceConfig, depth_agreement

    g = np.linspace(-0.04, 0.04, 20)
    xs, ys = np.meshgrid(g, g)
    pts = np.stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)], 1)
    normals = np.tile([0.0, 0.0, -1.0], (len(pts), 1))
    red = np.tile([0.9, 0.1, 0.1], (len(pts), 1))
    depth = np.full((H, W), 0.5, np.float32)
    n_img = np.zeros((H, W, 3), np.float32)
    n_img[..., 2] = -1.0
    hsv = np.zeros((H, W, 3), np.float32)
    hsv[..., 1], hsv[..., 2] = 0.85, 0.8
    hsv[:, W // 2 :, 0] = 1.0 / 3.0  # green on the right half; red (hue 0) on the left
    T = make_T(np.eye(3), [0, 0, 0.5])
    # the patch's rows project to v = K[1,1] * y / 0.5 + cy: the top 5 rows of 20 are y < -0.025
    v_top = int(np.floor(K[1, 1] * (g[4] + g[5]) / 2 / 0.5 + K[1, 2]))
    hsv[: v_top + 1, :, 2] = 0.05
    ctx = FrameContext(hsv, depth, n_img, K)
    cfg = ConfidenceConfig()
    a = depth_agreement(T, PoseObject("patch", pts, normals, red, 0.11), ctx, cfg)
    assert a.inliers == 400 and a.colour_points == 300 and a.colour_agree == 150, a
    assert a.appearance() == pytest.approx(0.5)
    grey = FrameContext(
        np.dstack([np.full((H, W), 0.1), np.full((H, W), 0.1), np.full((H, W), 0.7)]).astype(
            np.float32
        ),
        depth,
        n_img,
        K,
    )
    white = PoseObject("patch", pts, normals, np.ones_like(red), 0.11)
    assert depth_agreement(T, white, grey, cfg).appearance() == 1.0
    assert (
        depth_agreement(T, PoseObject("patch", pts, normals, red, 0.11), grey, cfg).appearance()
        == 0.0
    )


def test_appearance_of_the_true_pose_and_of_the_shape_in_other_colours(frame, obj):
    """The L at its true pose agrees in colour; the same shape with its colours' hues turned
    half way round the circle (another object of the same shape) agrees in depth, not colour."""
    import cv2

    from ossid.pose import ConfidenceConfig, depth_agreement

    rgb, depth, _ = frame
    ctx = FrameContext.from_frame(rgb, depth, K)
    cfg = ConfidenceConfig()
    hsv = cv2.cvtColor(obj.colors.astype(np.float32).reshape(-1, 1, 3), cv2.COLOR_RGB2HSV)
    assert np.median(hsv[:, 0, 1]) > 0.3  # the texture is coloured enough for the check
    hsv[:, 0, 0] = (hsv[:, 0, 0] + 180.0) % 360.0
    other_rgb = cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB).reshape(-1, 3).astype(np.float64)
    other = PoseObject("other", obj.points_m, obj.normals, other_rgb, obj.diameter_m)
    a_true, a_other = (
        depth_agreement(T_TRUE, obj, ctx, cfg),
        depth_agreement(T_TRUE, other, ctx, cfg),
    )
    assert a_true.inliers == a_other.inliers  # depth cannot tell them apart
    assert a_true.appearance() > 0.7, a_true
    assert a_other.appearance() < 0.3, a_other


def test_the_loop_pose_refines_a_pose_off_by_millimetres_onto_the_observed_depth(frame, obj):
    """LoopPose.refine (ICP onto the depth inside the pose's projected box) brings a pose
    6.7 mm and 3 degrees off, sideways, back onto the L: within 2 mm across the image and
    closer in all. (The whole model sample meets a one-sided view, so ICP draws it a few
    millimetres toward the camera, as the estimator's own ICP does.) Correspondences too
    short to reach the surface leave it where it was, and so does a pose behind the camera."""
    from ossid.online import LoopPose

    rgb, depth, _ = frame
    est = PoseEstimator(PointScorer(), PoseConfig(appearance=False))
    obs = type("O", (), {"rgb": rgb, "depth_mm": depth * 1000, "K": K, "scene_id": 0, "im_id": 0})()
    pose = LoopPose(est, type("Objects", (), {"get": lambda self, i: obj})())
    nudge = make_T(Rotation.from_euler("z", 3, degrees=True).as_matrix(), [0.006, -0.003, 0.0])
    off = nudge @ T_TRUE
    refined = pose.refine(obs, 1, off, max_corr_m=0.01)
    err, err0 = refined[:3, 3] - T_TRUE[:3, 3], off[:3, 3] - T_TRUE[:3, 3]
    assert np.linalg.norm(err0[:2]) > 0.006
    assert np.linalg.norm(err[:2]) < 0.002, err
    assert np.linalg.norm(err) < np.linalg.norm(err0), (err, err0)
    assert rot_err_deg(refined, T_TRUE) < rot_err_deg(off, T_TRUE), rot_err_deg(refined, T_TRUE)
    assert_close(pose.refine(obs, 1, off, max_corr_m=1e-5), off, atol=1e-9)
    behind = make_T(np.eye(3), [0.0, 0.0, -0.4])
    assert_close(pose.refine(obs, 1, behind, max_corr_m=0.01), behind, atol=0)


def test_icp_without_open3d_names_the_extra(obj, monkeypatch):
    import sys

    from ossid.pose import icp_refine

    monkeypatch.setitem(sys.modules, "open3d", None)  # import open3d raises ImportError
    with pytest.raises(ImportError, match=r"ossid-sim\[open3d\]"):
        icp_refine(np.eye(4), obj, np.zeros((20, 3)), 0.01)


def test_full_frame_sampling_modes():
    from ossid.pose import pose_config
    from ossid.run import RunConfig
    from sim.configlib import ConfigError

    assert pose_config().hypotheses.max_scene_points is None  # equal: sampled as a crop
    assert pose_config(True, "coarse").hypotheses.max_scene_points == 5000
    assert pose_config(True, "coarse").icp
    with pytest.raises(ConfigError) as err:
        RunConfig(full_frame_sampling="dense")
    assert err.value.key == "full_frame_sampling"


def test_the_loop_pose_check_of_the_best_pose_reproduces_the_estimators_report(frame, obj):
    """LoopPose.check scores a given pose (a carried one) the way estimate scores its best
    hypothesis: the same score, confidence and colour agreement for that pose."""
    import torch

    from ossid.online import LoopPose

    rgb, depth, _ = frame
    torch.manual_seed(0)
    est = PoseEstimator(PointScorer(), PoseConfig(appearance=False))
    obs = type("O", (), {"rgb": rgb, "depth_mm": depth * 1000, "K": K, "scene_id": 0, "im_id": 0})()
    objects = type("Objects", (), {"get": lambda self, i: obj})()
    pose = LoopPose(est, objects)
    r = pose.estimate(obs, 1, None)
    assert r.T_cam_obj is not None
    score, confidence, appearance = pose.check(obs, 1, r.T_cam_obj)
    assert score == pytest.approx(r.score, abs=1e-4)
    assert confidence == pytest.approx(r.confidence, abs=1e-9)
    assert appearance == pytest.approx(r.appearance, abs=1e-9)
    # a pose 5 cm off is a different pose: lower confidence
    off = r.T_cam_obj.copy()
    off[:3, 3] += [0.05, 0.0, 0.0]
    assert pose.check(obs, 1, off)[1] < confidence
