"""Template rendering: deterministic, mask-consistent, exact poses, spread selection, cache."""

from __future__ import annotations

import numpy as np
import pytest

from ossid import templates as tpl
from ossid.templates import TemplateConfig, load_templates, render_templates, view_directions
from sim.transforms import backproject, invert_T, transform_points
from tests.helpers import box_asset

SMALL = TemplateConfig(n_views=12, n_inplane=2, size=48)


@pytest.fixture(scope="module")
def box():
    return box_asset((0.04, 0.06, 0.1), "test/template-box")


@pytest.fixture(scope="module")
def templates(box):
    return render_templates(box, SMALL)


def test_shapes_and_types(templates):
    n, s = SMALL.n_views * SMALL.n_inplane, SMALL.size
    assert len(templates) == n
    assert templates.rgb.shape == (n, s, s, 3) and templates.rgb.dtype == np.uint8
    assert templates.mask.shape == (n, s, s) and templates.mask.dtype == bool
    assert templates.depth_m.shape == (n, s, s) and templates.depth_m.dtype == np.float32
    assert templates.T_cam_obj.shape == (n, 4, 4) and templates.K.shape == (n, 3, 3)
    np.testing.assert_allclose(np.linalg.norm(templates.view_dirs, axis=1), 1.0)
    assert sorted(set(templates.inplane_deg.tolist())) == [0.0, 180.0]


def test_rendering_is_deterministic(box, templates):
    again = render_templates(box, SMALL)
    assert np.array_equal(again.rgb, templates.rgb)
    assert np.array_equal(again.mask, templates.mask)
    assert np.array_equal(again.depth_m, templates.depth_m)


def test_masks_depth_and_rgb_agree(templates):
    assert np.array_equal(templates.mask, templates.depth_m > 0)
    assert not templates.rgb[~templates.mask].any()  # black outside the object
    assert (templates.rgb[templates.mask].max(axis=-1) > 0).mean() > 0.95  # lit inside


def test_object_fills_the_square(templates):
    s = SMALL.size
    for m in templates.mask:
        ys, xs = np.nonzero(m)
        side = max(xs.max() - xs.min() + 1, ys.max() - ys.min() + 1)
        # the longer side of the silhouette spans the square minus the margins (+-1 px)
        assert abs(side - s * (1 - 2 * SMALL.margin)) <= 1.5


def test_camera_distance_is_the_configured_factor_of_the_diameter(box, templates):
    dist = np.linalg.norm(np.stack([invert_T(T)[:3, 3] for T in templates.T_cam_obj]), axis=1)
    np.testing.assert_allclose(dist, SMALL.distance_factor * box.diameter_m, rtol=1e-9)


def test_depth_backprojects_onto_the_posed_model(box, templates):
    # every depth pixel, lifted with the template's K and pose, lies on the box surface
    half = np.array([0.02, 0.03, 0.05])
    for depth, K, T in zip(templates.depth_m, templates.K, templates.T_cam_obj):
        pts = transform_points(invert_T(T), backproject(depth, K))
        # distance to the box surface: points are inside-or-on the box, one coordinate at the face
        inside = np.abs(pts) <= half + 1e-4
        assert inside.all()
        gap = np.min(half - np.abs(pts), axis=1)
        assert np.median(gap) < 1e-4


def test_selection_is_spread_over_the_sphere(templates):
    rng = np.random.default_rng(0)
    chosen = templates.select(6)
    assert len(set(chosen.tolist())) == 6

    def min_angle(idx):
        v = templates.view_dirs[idx]
        cos = np.clip(v @ v.T, -1, 1) - 2 * np.eye(len(idx))
        return np.arccos(cos.max())

    random_angles = [min_angle(rng.choice(len(templates), 6, replace=False)) for _ in range(50)]
    assert min_angle(chosen) >= np.median(random_angles)
    assert np.array_equal(templates.select(6), chosen)  # deterministic
    assert len(templates.select(10_000)) == len(templates)
    sub = templates.subset(chosen)
    assert len(sub) == 6 and np.array_equal(sub.rgb, templates.rgb[chosen])


def test_view_directions_cover_the_sphere():
    for n in (42, 100):
        v = view_directions(n)
        assert v.shape == (n, 3)
        np.testing.assert_allclose(np.linalg.norm(v, axis=1), 1.0)
        assert np.linalg.norm(v.mean(0)) < 0.05  # balanced


def test_cache_round_trip(box, monkeypatch, tmp_path):
    monkeypatch.setenv("OSSID_SIM_CACHE", str(tmp_path))
    first = load_templates(box, SMALL)
    monkeypatch.setattr(tpl, "render_templates", lambda *a, **k: pytest.fail("should be cached"))
    second = load_templates(box, SMALL)
    for name in ("rgb", "mask", "depth_m", "T_cam_obj", "K", "view_dirs", "inplane_deg"):
        assert np.array_equal(getattr(first, name), getattr(second, name)), name
    other = TemplateConfig(n_views=12, n_inplane=2, size=40)
    assert tpl._cache_key(box, other) != tpl._cache_key(box, SMALL)


def test_bad_settings_are_rejected():
    with pytest.raises(ValueError):
        TemplateConfig(n_views=0)
    with pytest.raises(ValueError):
        TemplateConfig(size=4)
