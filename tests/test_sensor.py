"""Sensor model: analytic checks on synthetic planes, steps and flat images (no rendering)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from sim.configlib import ConfigError, from_dict
from sim.sensor import (
    DepthNoiseConfig,
    RgbNoiseConfig,
    SensorConfig,
    apply_depth_noise,
    apply_rgb_noise,
    apply_sensor,
)


def assert_close(a, b, atol: float) -> None:
    """Asserts ``|a - b| <= atol`` everywhere, reporting the worst difference and where."""
    a = np.asarray(a, dtype=np.float64)
    b = np.broadcast_to(np.asarray(b, dtype=np.float64), a.shape)
    diff = np.abs(a - b)
    if diff.size and not diff.max() <= atol:
        idx = np.unravel_index(int(np.nanargmax(np.where(np.isnan(diff), np.inf, diff))), a.shape)
        raise AssertionError(
            f"worst difference {diff[idx]:.3g} > atol {atol:.3g} at {idx}: {a[idx]!r} vs {b[idx]!r}"
        )


def make_K(W: int, H: int, f: float) -> np.ndarray:
    return np.array([[f, 0.0, (W - 1) / 2], [0.0, f, (H - 1) / 2], [0.0, 0.0, 1.0]])


# Depth model with every effect off but the one a test switches on.
QUIET = DepthNoiseConfig(
    enabled=True,
    axial_sigma_base_m=0.0,
    axial_sigma_quadratic=0.0,
    edge_noise_px=0.0,
    discontinuity_dropout=0.0,
    grazing_dropout=0.0,
    random_dropout=0.0,
    quantization="none",
)
ALL_ON = DepthNoiseConfig(enabled=True, random_dropout=0.05)


def scene_depth(H: int = 60, W: int = 80) -> np.ndarray:
    """A tilted table, a box in front of it, and a few holes (0 = no depth)."""
    v, u = np.mgrid[0:H, 0:W]
    z = (1.2 - 0.004 * v).astype(np.float32)
    z[15:40, 20:50] = 0.8
    z[5:9, 60:70] = 0.0
    z[50:, :6] = 0.0
    return z


def sigma_model(cfg: DepthNoiseConfig, z: float) -> float:
    return cfg.axial_sigma_base_m + cfg.axial_sigma_quadratic * (z - cfg.axial_offset_m) ** 2


# --- disabled / bookkeeping ------------------------------------------------------------


def test_disabled_returns_input_and_draws_nothing():
    rng = np.random.default_rng(0)
    depth = scene_depth()
    rgb = rng.integers(0, 256, size=(*depth.shape, 3), dtype=np.uint8)
    K = make_K(80, 60, 70.0)
    state = rng.bit_generator.state
    rgb_out, depth_out = apply_sensor(rgb, depth, K, SensorConfig(), rng)
    assert rng.bit_generator.state == state
    assert np.array_equal(depth_out, depth) and depth_out.dtype == depth.dtype
    assert np.array_equal(rgb_out, rgb) and rgb_out.dtype == np.uint8
    assert not np.shares_memory(depth_out, depth) and not np.shares_memory(rgb_out, rgb)


def test_input_never_modified_and_output_float32():
    depth = scene_depth()
    before = depth.copy()
    out = apply_depth_noise(depth, make_K(80, 60, 70.0), ALL_ON, np.random.default_rng(1))
    assert np.array_equal(depth, before)
    assert out.dtype == np.float32 and out.shape == depth.shape


def test_zero_and_nonfinite_depth_stays_zero():
    rng = np.random.default_rng(2)
    depth = scene_depth()
    depth[rng.random(depth.shape) < 0.2] = 0.0
    depth[3, 3] = np.nan
    cfg = dataclasses.replace(ALL_ON, edge_noise_px=2.0)
    out = apply_depth_noise(depth, make_K(80, 60, 70.0), cfg, rng)
    assert np.all(out[~(depth > 0)] == 0.0)
    assert np.all(np.isfinite(out)) and np.all(out >= 0)


def test_same_seed_same_output_different_seed_different():
    depth, K = scene_depth(), make_K(80, 60, 70.0)
    a = apply_depth_noise(depth, K, ALL_ON, np.random.default_rng(7))
    b = apply_depth_noise(depth, K, ALL_ON, np.random.default_rng(7))
    c = apply_depth_noise(depth, K, ALL_ON, np.random.default_rng(8))
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    rgb = np.full((*depth.shape, 3), 120, dtype=np.uint8)
    rc = RgbNoiseConfig(enabled=True)
    assert np.array_equal(
        apply_rgb_noise(rgb, rc, np.random.default_rng(3)),
        apply_rgb_noise(rgb, rc, np.random.default_rng(3)),
    )
    assert not np.array_equal(
        apply_rgb_noise(rgb, rc, np.random.default_rng(3)),
        apply_rgb_noise(rgb, rc, np.random.default_rng(4)),
    )


def test_rgb_noise_does_not_change_depth_sequence():
    depth, K = scene_depth(), make_K(80, 60, 70.0)
    rgb = np.full((*depth.shape, 3), 90, dtype=np.uint8)
    off = SensorConfig(depth=ALL_ON)
    on = SensorConfig(depth=ALL_ON, rgb=RgbNoiseConfig(enabled=True))
    rgb_off, d_off = apply_sensor(rgb, depth, K, off, np.random.default_rng(5))
    rgb_on, d_on = apply_sensor(rgb, depth, K, on, np.random.default_rng(5))
    assert np.array_equal(d_off, d_on)
    assert np.array_equal(rgb_off, rgb) and not np.array_equal(rgb_on, rgb)


# --- axial noise and quantisation ------------------------------------------------------


@pytest.mark.parametrize("z0", [0.5, 1.0, 2.0])
def test_axial_noise_on_fronto_parallel_plane(z0):
    cfg = dataclasses.replace(
        QUIET,
        axial_sigma_base_m=DepthNoiseConfig.axial_sigma_base_m,
        axial_sigma_quadratic=DepthNoiseConfig.axial_sigma_quadratic,
    )
    depth = np.full((240, 320), z0, dtype=np.float32)
    out = apply_depth_noise(depth, make_K(320, 240, 300.0), cfg, np.random.default_rng(11))
    assert np.all(out > 0)
    sigma = sigma_model(cfg, z0)
    n = out.size
    assert abs(out.std() / sigma - 1.0) < 0.03, (out.std(), sigma)
    assert abs(out.mean(dtype=np.float64) - z0) < 5 * sigma / math.sqrt(n)


def test_axial_noise_grows_with_distance():
    cfg = dataclasses.replace(QUIET, axial_sigma_base_m=0.0012, axial_sigma_quadratic=0.0019)
    K = make_K(160, 120, 150.0)
    stds = [
        apply_depth_noise(
            np.full((120, 160), z, np.float32), K, cfg, np.random.default_rng(12)
        ).std()
        for z in (0.5, 1.0, 2.0, 3.0)
    ]
    assert all(a < b for a, b in zip(stds, stds[1:])), stds


def test_disparity_quantisation_levels():
    fx, b, step = 500.0, 0.075, 0.125
    cfg = dataclasses.replace(QUIET, quantization="disparity", baseline_m=b, disparity_step_px=step)
    W, H = 200, 10
    depth = np.tile(np.linspace(0.4, 3.0, W, dtype=np.float32), (H, 1))
    out = apply_depth_noise(depth, make_K(W, H, fx), cfg, np.random.default_rng(0))
    assert np.all(out > 0)
    k = fx * b / (out.astype(np.float64) * step)  # disparity in steps: must be whole
    assert_close(k, np.rint(k), atol=1e-3)
    # each depth goes to the nearest disparity level
    d_in = fx * b / depth.astype(np.float64)
    assert np.all(np.abs(k * step - d_in) <= step / 2 + 1e-4)
    # a few exact values: z = 1 m is disparity 37.5 px = 300 steps, 1.001 m rounds to it too
    few = np.array([[1.0, 1.001, 0.5, 2.0]], dtype=np.float32)
    got = apply_depth_noise(few, make_K(4, 1, fx), cfg, np.random.default_rng(0))
    expected = [fx * b / (300 * step), fx * b / (300 * step), 0.5, 2.0]
    assert_close(got[0], expected, atol=1e-6)


def test_disparity_quantisation_with_noise_stays_on_levels():
    fx, b, step = 600.0, 0.075, 0.125
    cfg = dataclasses.replace(
        QUIET, axial_sigma_base_m=0.002, quantization="disparity", baseline_m=b
    )
    depth = np.full((50, 50), 1.3, dtype=np.float32)
    out = apply_depth_noise(depth, make_K(50, 50, fx), cfg, np.random.default_rng(1))
    k = fx * b / (out.astype(np.float64) * step)
    assert_close(k, np.rint(k), atol=1e-3)
    assert len(np.unique(np.rint(k))) > 3  # noise spans several levels


def test_mm_quantisation_gives_whole_mm():
    cfg = dataclasses.replace(QUIET, axial_sigma_base_m=0.003, quantization="mm")
    depth = np.tile(np.linspace(0.3, 3.0, 150, dtype=np.float32), (20, 1))
    out = apply_depth_noise(depth, make_K(150, 20, 100.0), cfg, np.random.default_rng(3))
    mm = out.astype(np.float64) * 1000.0
    assert_close(mm, np.rint(mm), atol=1e-3)
    noiseless = apply_depth_noise(
        depth,
        make_K(150, 20, 100.0),
        dataclasses.replace(cfg, axial_sigma_base_m=0.0),
        np.random.default_rng(0),
    )
    assert_close(noiseless, depth, atol=0.0005 + 1e-6)


# --- discontinuities -------------------------------------------------------------------


def step_depth(near: float = 1.0, far: float = 1.5, H: int = 60, W: int = 80, col: int = 40):
    depth = np.full((H, W), far, dtype=np.float32)
    depth[:, :col] = near
    return depth


def test_step_dropout_removes_exactly_the_edge_pixels():
    depth = step_depth()
    cfg = dataclasses.replace(QUIET, discontinuity_dropout=1.0, grazing_dropout=1.0)
    out = apply_depth_noise(depth, make_K(80, 60, 200.0), cfg, np.random.default_rng(0))
    expected_missing = np.zeros(depth.shape, dtype=bool)
    expected_missing[:, 39:41] = True  # both sides of the jump between columns 39 and 40
    assert np.array_equal(out == 0, expected_missing)
    assert np.array_equal(out[~expected_missing], depth[~expected_missing])


def test_step_below_threshold_is_not_a_discontinuity():
    depth = step_depth(near=1.0, far=1.02)
    cfg = dataclasses.replace(QUIET, discontinuity_dropout=1.0)
    out = apply_depth_noise(depth, make_K(80, 60, 200.0), cfg, np.random.default_rng(0))
    assert np.array_equal(out, depth)


def test_partial_discontinuity_dropout_rate():
    depth = step_depth(H=400)
    cfg = dataclasses.replace(QUIET, discontinuity_dropout=0.3)
    out = apply_depth_noise(depth, make_K(80, 400, 200.0), cfg, np.random.default_rng(4))
    rate = float((out[:, 39:41] == 0).mean())
    assert abs(rate - 0.3) < 0.05
    assert np.all(out[:, :39] > 0) and np.all(out[:, 41:] > 0)


def test_edge_jitter_only_near_the_step_and_takes_neighbour_depths():
    depth = step_depth()
    cfg = dataclasses.replace(QUIET, edge_noise_px=1.0)
    out = apply_depth_noise(depth, make_K(80, 60, 200.0), cfg, np.random.default_rng(9))
    r = 3  # ceil(3 * edge_noise_px)
    far_cols = np.r_[0 : 39 - r, 41 + r : 80]
    assert np.array_equal(out[:, far_cols], depth[:, far_cols])
    assert np.all(np.isin(out, [1.0, 1.5]))
    changed = out != depth
    assert changed.any()
    assert not changed[:, far_cols].any()


# --- grazing angles --------------------------------------------------------------------


def plane_depth(normal, z0: float, K: np.ndarray, H: int, W: int):
    """Depth of the plane ``n . P = n_z * z0`` and the true angle (deg) to each pixel's ray."""
    n = np.asarray(normal, dtype=np.float64)
    v, u = np.mgrid[0:H, 0:W]
    rays = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones((H, W))], -1)
    nr = rays @ n
    assert np.all(nr > 0), "plane must be in front of every pixel"
    depth = (n[2] * z0 / nr).astype(np.float32)
    cos = np.abs(nr) / (np.linalg.norm(n) * np.linalg.norm(rays, axis=-1))
    return depth, np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


@pytest.mark.parametrize(
    "tilt_deg, axis, f",
    [
        (85.0, "u", 500.0),  # steep: all beyond 75 deg
        (85.0, "v", 500.0),
        (60.0, "u", 500.0),  # moderate: all within
        (-80.0, "v", 500.0),
        (0.0, "u", 8.0),  # fronto-parallel, very wide field of view: rays at the rim graze
    ],
)
def test_grazing_dropout_matches_true_angle(tilt_deg, axis, f):
    H, W = 48, 64
    K = make_K(W, H, f)
    t = math.radians(tilt_deg)
    normal = (math.sin(t), 0.0, math.cos(t)) if axis == "u" else (0.0, math.sin(t), math.cos(t))
    depth, angle = plane_depth(normal, 1.0, K, H, W)
    cfg = dataclasses.replace(QUIET, grazing_dropout=1.0, grazing_angle_deg=75.0)
    out = apply_depth_noise(depth, K, cfg, np.random.default_rng(0))
    clear = np.abs(angle - 75.0) > 0.05
    assert np.array_equal((out == 0)[clear], (angle > 75.0)[clear])
    if abs(tilt_deg) >= 80:
        assert (out == 0).mean() > 0.99
    if tilt_deg == 60.0:
        assert np.array_equal(out, depth)
    if f < 10:
        assert 0 < (out == 0).mean() < 1


def reference_grazing(depth: np.ndarray, K: np.ndarray, angle_deg: float) -> np.ndarray:
    """Slow reference: cross product of back-projected one-sided differences (the side with
    the smaller |dz|, forward on ties), compared with the viewing ray, in float64."""
    H, W = depth.shape
    valid = depth > 0
    v, u = np.mgrid[0:H, 0:W]
    z = depth.astype(np.float64)
    P = np.stack([(u - K[0, 2]) / K[0, 0] * z, (v - K[1, 2]) / K[1, 1] * z, z], -1)

    def tangent(axis):
        T, ok = np.zeros((H, W, 3)), np.zeros((H, W), dtype=bool)
        for i in range(H):
            for j in range(W):
                best = None
                for d in (1, -1):
                    ii, jj = (i + d, j) if axis == 0 else (i, j + d)
                    if 0 <= ii < H and 0 <= jj < W and valid[i, j] and valid[ii, jj]:
                        t = (P[ii, jj] - P[i, j]) * d
                        if best is None or abs(t[2]) < abs(best[2]):
                            best = t
                if best is not None:
                    T[i, j], ok[i, j] = best, True
        return T, ok

    tu, ok_u = tangent(1)
    tv, ok_v = tangent(0)
    n = np.cross(tu, tv)
    norms = np.linalg.norm(n, axis=-1) * np.linalg.norm(P, axis=-1)
    cos = np.abs((n * P).sum(-1)) / np.where(norms > 0, norms, 1.0)
    angle = np.degrees(np.arccos(np.clip(cos, 0.0, 1.0)))
    return ok_u & ok_v & (norms > 0) & (angle > angle_deg), angle


def test_grazing_matches_reference_on_curved_surface_with_holes(monkeypatch):
    import sim.sensor as sensor

    H, W = 37, 45  # odd sizes: partial last band
    K = make_K(W, H, 40.0)
    v, u = np.mgrid[0:H, 0:W]
    depth = (1.0 + 0.3 * np.sin(u / 4.0) + 0.2 * np.cos(v / 3.0)).astype(np.float32)
    depth[10:20, 12:30] = 0.6
    depth[np.random.default_rng(0).random((H, W)) < 0.05] = 0.0
    expected, angle = reference_grazing(depth, K, 60.0)
    clear = np.abs(angle - 60.0) > 0.01
    assert 0.1 < expected.mean() < 0.9
    for band in (4, 1000):  # banding must not change the result
        monkeypatch.setattr(sensor, "_BAND_ROWS", band)
        got = sensor._grazing(depth, depth > 0, K, 60.0)
        assert np.array_equal(got[clear], expected[clear])


def test_all_effects_on_stay_near_truth():
    depth, K = scene_depth(), make_K(80, 60, 70.0)
    out = apply_depth_noise(depth, K, ALL_ON, np.random.default_rng(10))
    dropped = (out == 0) & (depth > 0)
    assert 0.0 < dropped.mean() < 0.3
    far_from_edges = np.zeros_like(dropped)
    far_from_edges[45:, 20:] = True  # plain table, 5+ px from the box
    kept = far_from_edges & (out > 0)
    assert kept.sum() > 0.9 * far_from_edges.sum()
    # 5 sigma of axial noise plus half a disparity step (~0.04 m at 1.2 m, fx = 70)
    tol = 5 * sigma_model(ALL_ON, 1.2) + 0.5 * 1.2**2 * 0.125 / (70.0 * 0.075) + 1e-3
    assert_close(out[kept], depth[kept], atol=tol)


def test_grazing_dropout_off_at_90_degrees():
    H, W = 48, 64
    K = make_K(W, H, 500.0)
    t = math.radians(85.0)
    depth, _ = plane_depth((math.sin(t), 0.0, math.cos(t)), 1.0, K, H, W)
    cfg = dataclasses.replace(QUIET, grazing_dropout=1.0, grazing_angle_deg=90.0)
    assert np.array_equal(apply_depth_noise(depth, K, cfg, np.random.default_rng(0)), depth)


def test_random_dropout_rate():
    depth = np.full((200, 200), 1.0, dtype=np.float32)
    cfg = dataclasses.replace(QUIET, random_dropout=0.25)
    out = apply_depth_noise(depth, make_K(200, 200, 200.0), cfg, np.random.default_rng(6))
    assert abs(float((out == 0).mean()) - 0.25) < 0.01
    assert np.array_equal(out[out > 0], depth[out > 0])


# --- rgb -------------------------------------------------------------------------------


def test_rgb_defaults_follow_the_model_with_the_drawn_gain():
    """All defaults on a flat mid-grey image (blur changes nothing there): the output is the
    drawn exposure gain times the input plus N(0, 2) noise, rounded; the gain is the first
    draw of the same generator."""
    rgb = np.full((60, 80, 3), 120, dtype=np.uint8)
    out = apply_rgb_noise(rgb, RgbNoiseConfig(enabled=True), np.random.default_rng(0))
    assert out.dtype == np.uint8 and out.shape == rgb.shape
    gain = np.random.default_rng(0).uniform(0.85, 1.15)
    resid = out.astype(float) - 120 * gain
    assert abs(resid.mean()) < 0.1  # 14,400 samples: the mean's sd is ~0.02
    assert abs(resid.std() - np.sqrt(2.0**2 + 1 / 12)) < 0.1  # noise plus rounding


def test_rgb_exposure_gain_doubles_and_clips():
    rgb = np.full((10, 12, 3), 100, dtype=np.uint8)
    rgb[:, 6:] = 200
    cfg = RgbNoiseConfig(
        enabled=True, gaussian_sigma=0.0, blur_sigma_px=(0.0, 0.0), exposure_gain=(2.0, 2.0)
    )
    out = apply_rgb_noise(rgb, cfg, np.random.default_rng(0))
    assert np.all(out[:, :6] == 200)
    assert np.all(out[:, 6:] == 255)


def test_rgb_gaussian_noise_std():
    rgb = np.full((200, 200, 3), 128, dtype=np.uint8)
    cfg = RgbNoiseConfig(
        enabled=True, gaussian_sigma=5.0, blur_sigma_px=(0.0, 0.0), exposure_gain=(1.0, 1.0)
    )
    out = apply_rgb_noise(rgb, cfg, np.random.default_rng(1)).astype(np.float64)
    expected = math.sqrt(5.0**2 + 1.0 / 12.0)  # plus rounding to whole levels
    assert abs(out.std() / expected - 1.0) < 0.03
    assert abs(out.mean() - 128.0) < 0.1


def test_rgb_blur_keeps_flat_image_and_smooths_checkerboard():
    cfg = RgbNoiseConfig(
        enabled=True, gaussian_sigma=0.0, blur_sigma_px=(1.5, 1.5), exposure_gain=(1.0, 1.0)
    )
    flat = np.full((20, 20, 3), 77, dtype=np.uint8)
    assert np.array_equal(apply_rgb_noise(flat, cfg, np.random.default_rng(0)), flat)
    v, u = np.mgrid[0:20, 0:20]
    checker = np.repeat((((u + v) % 2) * 200 + 20).astype(np.uint8)[..., None], 3, axis=2)
    out = apply_rgb_noise(checker, cfg, np.random.default_rng(0))
    assert out.std() < 0.2 * checker.std()


# --- validation ------------------------------------------------------------------------


def test_defaults_validate():
    DepthNoiseConfig().validate()
    RgbNoiseConfig().validate()
    from_dict(SensorConfig, {"depth": {"enabled": True}, "rgb": {"enabled": True}})


BAD_DEPTH = [
    ("axial_sigma_base_m", -0.001),
    ("axial_sigma_quadratic", -1.0),
    ("axial_offset_m", float("nan")),
    ("edge_noise_px", -0.5),
    ("discontinuity_threshold_m", 0.0),
    ("discontinuity_dropout", 1.5),
    ("grazing_dropout", -0.1),
    ("random_dropout", 2.0),
    ("grazing_angle_deg", 0.0),
    ("grazing_angle_deg", 90.5),
    ("quantization", "cm"),
    ("baseline_m", 0.0),
    ("disparity_step_px", -0.125),
]
BAD_RGB = [
    ("gaussian_sigma", -1.0),
    ("blur_sigma_px", (1.0, 0.5)),
    ("blur_sigma_px", (-0.5, 0.5)),
    ("exposure_gain", (1.2, 0.8)),
    ("exposure_gain", (0.0, 1.0)),
]


@pytest.mark.parametrize(
    "cls, key, value",
    [(DepthNoiseConfig, k, v) for k, v in BAD_DEPTH] + [(RgbNoiseConfig, k, v) for k, v in BAD_RGB],
)
def test_validate_names_the_field(cls, key, value):
    with pytest.raises(ConfigError) as err:
        cls(**{key: value}).validate()
    assert err.value.key == key
    raw = list(value) if isinstance(value, tuple) else value
    with pytest.raises(ConfigError) as err:
        from_dict(cls, {key: raw})
    assert err.value.key == key
    section = "depth" if cls is DepthNoiseConfig else "rgb"
    with pytest.raises(ConfigError) as err:
        from_dict(SensorConfig, {section: {key: raw}})
    assert err.value.key == f"{section}.{key}"


def test_apply_with_invalid_config_raises():
    bad = dataclasses.replace(QUIET, discontinuity_dropout=3.0)
    with pytest.raises(ConfigError):
        apply_depth_noise(step_depth(), make_K(80, 60, 200.0), bad, np.random.default_rng(0))
    with pytest.raises(ValueError):
        apply_rgb_noise(
            np.zeros((4, 4), np.uint8), RgbNoiseConfig(enabled=True), np.random.default_rng(0)
        )
