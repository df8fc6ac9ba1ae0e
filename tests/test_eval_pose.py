"""BOP 2019 pose errors, matching and recalls against hand-computed answers.

VSD runs on an analytic fake renderer (a fronto-parallel plate); one test renders a box with
the real EGL depth renderer at 64 x 48 px.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from ossid.evaluation import (
    ResultRow,
    ResultsFormatError,
    depth_to_distance,
    evaluate_poses,
    match_poses,
    mspd,
    mssd,
    read_results_csv,
    rotation_about_axis,
    symmetry_transforms,
    vsd,
    vsd_from_depths,
    write_results_csv,
)
from sim.render_depth import PyrenderDepthRenderer
from sim.transforms import make_T, random_rotation
from tests.helpers import assert_close

TAU_FRACTIONS = np.arange(0.05, 0.51, 0.05)


class PlateRenderer:
    """Analytic fake: every object is a fronto-parallel square plate of half-size ``half_mm``
    centred on ``t`` (``R`` ignored); depth ``t_z`` where a pixel's ray meets it."""

    def __init__(self, half_mm: float):
        self.half_mm = half_mm
        self.calls = 0

    def render(self, obj_id, R, t_mm, K, shape):
        self.calls += 1
        t = np.asarray(t_mm, dtype=np.float64)
        h, w = shape
        x = (np.arange(w) - K[0, 2]) * t[2] / K[0, 0]
        y = (np.arange(h) - K[1, 2]) * t[2] / K[1, 1]
        m = (np.abs(y[:, None] - t[1]) <= self.half_mm) & (np.abs(x[None] - t[0]) <= self.half_mm)
        return np.where(m, t[2], 0.0).astype(np.float32)


def box_points(extents=(40.0, 60.0, 80.0)) -> np.ndarray:
    return np.asarray(trimesh.creation.box(extents=extents).vertices, dtype=np.float64)


def Rz(deg: float) -> np.ndarray:
    return rotation_about_axis([0, 0, 1], math.radians(deg))


# --- MSSD / MSPD ------------------------------------------------------------------------

K_MSPD = np.array([[500.0, 0.0, 320.0], [0.0, 500.0, 240.0], [0.0, 0.0, 1.0]])


def test_identity_pose_has_zero_errors():
    rng = np.random.default_rng(0)
    R, t = random_rotation(rng), np.array([10.0, -20.0, 700.0])
    pts = box_points()
    assert mssd(R, t, R, t, pts) == 0.0
    assert mspd(R, t, R, t, K_MSPD, pts) == 0.0
    K = np.array([[100.0, 0, 16], [0, 100.0, 16], [0, 0, 1]])
    ren = PlateRenderer(45.0)
    depth = ren.render(1, R, t, K, (32, 32))
    assert vsd(R, t, R, t, depth, K, 15.0, [5.0, 50.0], ren, obj_id=1) == [0.0, 0.0]


def test_translation_gives_its_norm_as_mssd_and_the_projected_shift_as_mspd():
    rng = np.random.default_rng(1)
    R, t = random_rotation(rng), np.array([0.0, 0.0, 800.0])
    pts = box_points()
    assert mssd(R, t + [3.0, 4.0, 12.0], R, t, pts) == pytest.approx(13.0, abs=1e-9)
    # (10, 0, 0) at z 500 vs z 1000: u = 320 + 500 * 10 / z -> 330 vs 325; the origin stays
    # on the principal point: MSPD = 5 px.
    pts2 = np.array([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0]])
    I3 = np.eye(3)
    assert mspd(I3, [0, 0, 500.0], I3, [0, 0, 1000.0], K_MSPD, pts2) == pytest.approx(5.0)
    # a lateral 4 mm x 3 mm shift at 1 m: every point moves by (2, 1.5) px -> 2.5 px
    assert mspd(I3, [4.0, 3.0, 1000.0], I3, [0, 0, 1000.0], K_MSPD, pts2) == pytest.approx(2.5)


def cylinder_info(radius=30.0, height=50.0, offset=(0.0, 0.0, 0.0)):
    mesh = trimesh.creation.cylinder(radius=radius, height=height, sections=64)
    pts = np.asarray(mesh.vertices) + offset
    info = {
        "diameter": math.hypot(2 * radius, height),
        "symmetries_continuous": [{"axis": [0.0, 0.0, 1.0], "offset": list(offset)}],
    }
    return pts, info


@pytest.mark.parametrize("offset", [(0.0, 0.0, 0.0), (10.0, -5.0, 3.0)])
def test_cylinder_turned_about_its_axis_has_near_zero_errors(offset):
    pts, info = cylinder_info(offset=offset)
    syms = symmetry_transforms(info, 0.01)
    R_g, t_g = random_rotation(np.random.default_rng(2)), np.array([30.0, 10.0, 600.0])
    # turned by 37 deg about the symmetry axis (through `offset`), in the model frame
    S = make_T(Rz(37.0), np.asarray(offset) - Rz(37.0) @ np.asarray(offset))
    R_e, t_e = R_g @ S[:3, :3], R_g @ S[:3, 3] + t_g
    # nearest discrete step is at most half a step away: <= r * pi / 315 = 0.3 mm
    assert mssd(R_e, t_e, R_g, t_g, pts, syms) <= 30.0 * math.pi / 315 + 1e-9
    assert mspd(R_e, t_e, R_g, t_g, K_MSPD, pts, syms) < 0.5
    no_sym = mssd(R_e, t_e, R_g, t_g, pts)  # chord of the rim: 2 r sin(37 / 2 deg)
    assert no_sym == pytest.approx(2 * 30.0 * math.sin(math.radians(18.5)), rel=1e-9)


def test_box_with_a_discrete_symmetry_turned_180_deg_has_zero_errors():
    # box centred at x = 5: its 180 deg turn about z maps x -> 10 - x (translation 10 mm)
    pts = box_points() + [5.0, 0.0, 0.0]
    S = make_T(Rz(180.0), [10.0, 0.0, 0.0])
    info = {"diameter": 116.0, "symmetries_discrete": [list(S.reshape(-1))]}
    syms = symmetry_transforms(info)
    assert len(syms.R) == 2
    R_g, t_g = random_rotation(np.random.default_rng(3)), np.array([0.0, 0.0, 900.0])
    R_e, t_e = R_g @ S[:3, :3], R_g @ S[:3, 3] + t_g
    assert mssd(R_e, t_e, R_g, t_g, pts, syms) == pytest.approx(0.0, abs=1e-9)
    assert mspd(R_e, t_e, R_g, t_g, K_MSPD, pts, syms) == pytest.approx(0.0, abs=1e-9)
    assert mssd(R_e, t_e, R_g, t_g, pts) == pytest.approx(2 * math.hypot(20, 30), rel=1e-9)


def test_symmetry_discretisation_bound_and_composition():
    pts, info = cylinder_info(offset=(10.0, -5.0, 3.0))
    syms = symmetry_transforms(info, 0.01)
    n = math.ceil(math.pi / 0.01)
    assert n == 315 and len(syms.R) == n
    assert_close(syms.R[0], np.eye(3), 1e-12, "first transform is the identity")
    assert_close(np.linalg.det(syms.R), 1.0, 1e-12, "det")
    on_axis = np.array([10.0, -5.0, 42.0])  # points on the axis stay put
    assert_close(syms.R @ on_axis + syms.t, on_axis[None].repeat(n, 0), 1e-9, "axis point")
    moved = pts @ syms.R.transpose(0, 2, 1) + syms.t[:, None]
    step = np.linalg.norm(np.diff(moved, axis=0), axis=-1).max()
    assert step <= 0.01 * info["diameter"]
    # with one discrete symmetry: every continuous step composed with both discrete ones
    info["symmetries_discrete"] = [list(np.diag([1.0, -1.0, -1.0, 1.0]).reshape(-1))]
    assert len(symmetry_transforms(info, 0.01).R) == 2 * n
    assert len(symmetry_transforms({"diameter": 1.0}).R) == 1
    with pytest.raises(ValueError, match=r"symmetries_discrete\[0\]"):
        symmetry_transforms({"symmetries_discrete": [[1.0] * 15]})


# --- VSD --------------------------------------------------------------------------------

K_VSD = np.array([[100.0, 0.0, 16.0], [0.0, 100.0, 16.0], [0.0, 0.0, 1.0]])


def occluded_scene():
    """GT plate at 1 m covering u, v in 12..20 (10 mm per px, half-size 45 mm); an occluder
    at 500 mm over columns u <= 15 hides its 4 left columns; no depth elsewhere."""
    ren = PlateRenderer(45.0)
    t_g = np.array([0.0, 0.0, 1000.0])
    depth = ren.render(1, None, t_g, K_VSD, (32, 32))
    assert np.count_nonzero(depth) == 81
    depth[:, :16] = 500.0
    return ren, t_g, depth


def test_vsd_with_a_known_occlusion_pattern():
    ren, t_g, depth = occluded_scene()
    taus_mm = TAU_FRACTIONS * 100.0  # diameter 100 mm
    I3 = np.eye(3)
    # 27 mm further: same footprint, visible where the GT is (45 px), pixel distances
    # 27..27.04 mm: cost 1 for tau <= 25 mm, 0 from 30 mm
    errs = vsd(I3, t_g + [0, 0, 27.0], I3, t_g, depth, K_VSD, 15.0, taus_mm, ren, 1)
    assert_close(errs, [1.0] * 5 + [0.0] * 5, 1e-12, "vsd (z shift)")
    d_e = ren.render(1, I3, t_g + [0, 0, 27.0], K_VSD, (32, 32))
    d_g = ren.render(1, I3, t_g, K_VSD, (32, 32))
    by_fraction = vsd_from_depths(d_e, d_g, depth, K_VSD, 15.0, TAU_FRACTIONS, 100.0)
    assert by_fraction == errs
    # 30 mm right: columns 15..23; column 15 is behind the occluder, 16..20 match the GT,
    # 21..23 have no depth (visible in BOP 2019): union 8 x 9, intersection 5 x 9
    errs = vsd(I3, t_g + [30.0, 0, 0], I3, t_g, depth, K_VSD, 15.0, taus_mm, ren, 1)
    assert_close(errs, [27 / 72] * 10, 1e-12, "vsd (x shift)")
    # both poses entirely behind the occluder: empty union -> 1
    wall = np.full((32, 32), 500.0, np.float32)
    assert vsd(I3, t_g, I3, t_g, wall, K_VSD, 15.0, [5.0], ren, 1) == [1.0]


def test_depth_renderer_draws_a_box_at_its_pose():
    # 40 mm cube at 500 mm: front face at z = 480, half-width 20 / 480 * 100 = 4.17 px
    K = np.array([[100.0, 0.0, 32.0], [0.0, 100.0, 24.0], [0.0, 0.0, 1.0]])
    box = trimesh.creation.box(extents=(40.0, 40.0, 40.0))
    cyl = trimesh.creation.cylinder(radius=10.0, height=20.0)
    with PyrenderDepthRenderer(backend="egl") as ren:
        ren.add_model(1, box.vertices, box.faces)
        ren.add_model(2, cyl.vertices, cyl.faces)
        for R in (np.eye(3), Rz(90.0)):
            depth = ren.render(1, R, [0.0, 0.0, 500.0], K, (48, 64))
            assert depth.shape == (48, 64) and depth.dtype == np.float32
            covered = np.zeros((48, 64), bool)
            covered[20:29, 28:37] = True
            assert np.array_equal(depth > 0, covered)
            assert_close(depth[covered], 480.0, 0.05, "box front face depth (mm)")
        assert ren.render(2, np.eye(3), [0, 0, 500.0], K, (48, 64)).max() > 0
        assert ren.render(1, np.eye(3), [0, 0, -500.0], K, (48, 64)).max() == 0


# --- matching and recall ----------------------------------------------------------------


def test_greedy_matching_follows_scores_and_lowest_error():
    scores = [0.7, 0.9, 0.8]
    errors = [[0.10, 0.20], [0.30, 0.05], [0.15, 0.04]]
    assert list(match_poses(scores, errors, 0.25)) == [-1, 1, 0]
    assert list(match_poses(scores, errors, 0.12)) == [0, 1, -1]
    assert list(match_poses(scores, errors, 0.12, max_ests=2)) == [-1, 1, -1]
    assert list(match_poses(scores, errors, 0.25, gt_valid=[False, True])) == [-1, 1, -1]
    # strict: est 1 (error 0.05 to GT 1) misses, so est 2 (0.04) gets GT 1
    assert list(match_poses(scores, errors, 0.05)) == [-1, -1, 1]
    assert list(match_poses([], np.zeros((0, 2)), 1.0)) == []


K_TOY = np.array([[100.0, 0.0, 32.0], [0.0, 100.0, 24.0], [0.0, 0.0, 1.0]])
GT_T = [np.array([-60.0, 0.0, 500.0]), np.array([60.0, 0.0, 500.0])]
PLATE_HALF = 21.0


@pytest.fixture(scope="module")
def toy_dataset(tmp_path_factory):
    """One 64 x 48 image with two GT instances of a 40 mm cube (diameter 40 sqrt 3 mm);
    the test depth shows their fake plates (9 x 9 px each)."""
    from sim.bop import ModelRecord, SceneWriter, write_camera_json, write_models, write_split_index
    from sim.types import Frame, InstanceGT

    root = tmp_path_factory.mktemp("bop_pose")
    box = trimesh.creation.box(extents=(0.04, 0.04, 0.04))
    colors = np.full((len(box.vertices), 3), 200, np.uint8)
    write_models(root, [ModelRecord(1, "test/box", box.vertices, box.faces, colors)])
    write_camera_json(root, K_TOY, 64, 48, 0.1)
    ren = PlateRenderer(PLATE_HALF)
    depth, insts = np.zeros((48, 64), np.float32), []
    for t in GT_T:
        d = ren.render(1, np.eye(3), t, K_TOY, (48, 64))
        m = d > 0
        depth[m] = d[m]
        insts.append(InstanceGT("test/box", 1, make_T(np.eye(3), t / 1000.0), m, m.copy()))
    frame = Frame(0, np.zeros((48, 64, 3), np.uint8), depth / 1000.0, K_TOY, np.eye(4), insts)
    writer = SceneWriter(root / "test" / "000000", depth_scale=0.1)
    writer.add_frame(frame)
    writer.finish()
    write_split_index(root, "test")
    return root


def est(t, score, time_s=0.25):
    return ResultRow(0, 0, 1, score, np.eye(3), np.asarray(t, float), time_s)


def test_evaluate_toy_case_with_hand_computed_average_recalls(toy_dataset, tmp_path):
    # A (0.9) is GT 0 exactly; B (0.8) is GT 1 moved 10 mm along x; C (0.7) is GT 1 exactly
    # but only the inst_count = 2 top-scored estimates count. GT 0 is found at every
    # threshold, GT 1 only when B passes:
    #   MSSD 10 / 69.28 = 0.144 < th for 8 of 10 thresholds -> (2 * 0.5 + 8) / 10 = 90 %
    #   MSPD max 100 * 10 / 480 px (front corners) x 640 / 64 = 20.8 < th for 25..50 -> 80 %
    #   VSD: plates 2 px apart, union 11 x 9, intersection 7 x 9: 36 / 99 = 0.364 < th for
    #   0.4, 0.45, 0.5 at every tau -> (7 * 0.5 + 3) / 10 = 65 %
    csv = tmp_path / "toy.csv"
    write_results_csv(csv, [est(GT_T[1], 0.7), est(GT_T[0], 0.9), est(GT_T[1] + [10.0, 0, 0], 0.8)])
    r = evaluate_poses(toy_dataset, csv, renderer=PlateRenderer(PLATE_HALF))
    assert r["ar_mssd"] == pytest.approx(90.0)
    assert r["ar_mspd"] == pytest.approx(80.0)
    assert r["ar_vsd"] == pytest.approx(65.0)
    assert r["ar"] == pytest.approx((90.0 + 80.0 + 65.0) / 3)
    assert r["per_object"][1]["ar"] == pytest.approx(r["ar"])
    assert r["per_object"][1]["gt_count"] == 2
    assert (r["num_targets"], r["num_gt"], r["num_estimates"]) == (1, 2, 3)
    assert r["num_estimates_evaluated"] == 2
    assert r["average_time_per_image_s"] == pytest.approx(0.25)
    assert r["recalls"]["mssd"] == pytest.approx([50.0] * 2 + [100.0] * 8)
    # the per-scene counts behind the bootstrap give the same AR, and a scene drawn twice
    # leaves a pooled recall unchanged
    from ossid.evaluation import ar_from_counts

    counts = r["per_scene"][0]
    assert counts["n"] == 2 and counts["mssd"] == [1, 1] + [2] * 8
    assert ar_from_counts([counts]) == pytest.approx(r["ar"])
    assert ar_from_counts([counts, counts], [2.0, 0.0]) == pytest.approx(r["ar"])


def test_evaluate_gt_as_results_is_100_and_no_results_is_0(toy_dataset, tmp_path):
    csv = tmp_path / "gt.csv"
    write_results_csv(csv, [est(GT_T[0], 0.5, -1.0), est(GT_T[1], 0.5, -1.0)])
    r = evaluate_poses(toy_dataset, csv, renderer=PlateRenderer(PLATE_HALF))
    assert (r["ar"], r["ar_vsd"], r["ar_mssd"], r["ar_mspd"]) == (100.0, 100.0, 100.0, 100.0)
    assert r["average_time_per_image_s"] == -1.0
    write_results_csv(csv, [])
    r = evaluate_poses(toy_dataset, csv, renderer=PlateRenderer(PLATE_HALF))
    assert r["ar"] == 0.0 and r["num_gt"] == 2 and r["num_estimates"] == 0


# --- results CSV ------------------------------------------------------------------------


def test_results_csv_round_trip(tmp_path):
    rng = np.random.default_rng(4)
    rows = [
        ResultRow(s, i, o, float(rng.random()), random_rotation(rng), rng.normal(size=3) * 300, 0.1)
        for s, i, o in [(0, 0, 1), (0, 0, 5), (2, 17, 3)]
    ]  # fmt: skip
    path = tmp_path / "sub" / "res_lmo-test.csv"
    write_results_csv(path, rows)
    assert [p.name for p in path.parent.iterdir()] == [path.name]  # no temporary left
    assert path.read_text().splitlines()[0] == "scene_id,im_id,obj_id,score,R,t,time"
    back = read_results_csv(path)
    assert len(back) == 3
    for a, b in zip(rows, back):
        assert (a.scene_id, a.im_id, a.obj_id, a.score, a.time_s) == (
            b.scene_id, b.im_id, b.obj_id, b.score, b.time_s,
        )  # fmt: skip
        assert np.array_equal(a.R, b.R) and np.array_equal(a.t_mm, b.t_mm)


def test_malformed_results_csv_names_file_and_line(tmp_path):
    path = tmp_path / "bad.csv"
    good = "0,0,1,0.5,1 0 0 0 1 0 0 0 1,0 0 500,-1"
    path.write_text(f"scene_id,im_id,obj_id,score,R,t,time\n{good}\n0,0,1,0.5,1 0 0,0 0 500,-1\n")
    with pytest.raises(ResultsFormatError, match=r"bad\.csv:3: R needs 9"):
        read_results_csv(path)
    path.write_text(f"scene_id,im_id,obj_id,score,R,t,time\n{good}\n0,0,1,high,{good[10:]}\n")
    with pytest.raises(ResultsFormatError, match=r"bad\.csv:3: bad score value 'high'"):
        read_results_csv(path)
    path.write_text(f"scene,im,obj,score,R,t\n{good}\n")
    with pytest.raises(ResultsFormatError, match=r"bad\.csv:1: header"):
        read_results_csv(path)
    with pytest.raises(FileNotFoundError, match="missing.csv"):
        read_results_csv(tmp_path / "missing.csv")


def test_depth_to_distance_of_a_window_is_the_window_of_the_whole():
    rng = np.random.default_rng(3)
    depth = rng.uniform(300, 900, (48, 64)) * (rng.random((48, 64)) > 0.2)
    K = np.array([[60.0, 0, 31.5], [0, 62.0, 24.2], [0, 0, 1]])
    whole = depth_to_distance(depth, K)
    assert np.array_equal(depth_to_distance(depth[10:30, 7:50], K, (7, 10)), whole[10:30, 7:50])


def _vsd_whole_image(d_e, d_g, d_test, K, delta, taus, diameter):
    """VSD over the whole image (the definition, no window): the reference for the windowed
    computation of vsd_from_depths."""
    dt, dg, de = (depth_to_distance(d, K) for d in (d_test, d_g, d_e))
    vis_g = ((dg.astype(np.float32) - dt.astype(np.float32) <= delta) | (dt == 0)) & (dg > 0)
    vis_e = ((de.astype(np.float32) - dt.astype(np.float32) <= delta) | (dt == 0)) & (de > 0)
    vis_e |= vis_g & (de > 0)
    union, inter = vis_g | vis_e, vis_g & vis_e
    if not union.any():
        return [1.0] * len(taus)
    dist = np.abs(dg[inter] - de[inter]) / diameter
    out = union.sum() - inter.sum()
    return [float((np.count_nonzero(dist >= t) + out) / union.sum()) for t in taus]


@pytest.mark.parametrize("seed", range(6))
def test_vsd_in_the_renders_window_equals_the_whole_image_definition(seed):
    rng = np.random.default_rng(seed)
    h, w = 60, 80
    K = np.array([[70.0, 0, 40.3], [0, 70.0, 29.7], [0, 0, 1]])
    d_test = rng.uniform(400, 700, (h, w)) * (rng.random((h, w)) > 0.1)
    d_e, d_g = np.zeros((h, w), np.float32), np.zeros((h, w), np.float32)
    for d in (d_e, d_g):  # a blob each, overlapping or not
        y0, x0 = rng.integers(0, h - 20), rng.integers(0, w - 20)
        d[y0 : y0 + rng.integers(5, 20), x0 : x0 + rng.integers(5, 20)] = rng.uniform(380, 720)
    taus = [0.05, 0.1, 0.2, 0.3, 0.5]
    got = vsd_from_depths(d_e, d_g, d_test, K, 15.0, taus, 100.0)
    assert got == _vsd_whole_image(d_e, d_g, d_test, K, 15.0, taus, 100.0)
    empty = np.zeros((h, w), np.float32)
    assert vsd_from_depths(empty, empty, d_test, K, 15.0, taus, 100.0) == [1.0] * 5
