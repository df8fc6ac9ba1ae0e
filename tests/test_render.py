"""Renderer against analytic answers: plane depth, projected pixels, mask consistency."""

from __future__ import annotations

import numpy as np
import pytest

from sim.render import Renderer
from sim.transforms import look_at, make_T, project
from sim.types import Intrinsics, SceneObject
from tests.helpers import assert_close, black_environment, box_asset

W, H = 128, 96
K = np.array([[110.0, 0.0, 63.2], [0.0, 112.0, 47.7], [0.0, 0.0, 1.0]])


@pytest.fixture(scope="module")
def renderer():
    r = Renderer(Intrinsics(W, H, K), backend="egl")
    yield r
    r.close()


def test_plane_at_known_distance_renders_exact_depth(renderer):
    # The table top (plane z = 0) seen straight down from 0.7 m: every pixel is at z = 0.7.
    renderer.set_scene([], [], black_environment("plane", (3.0, 3.0)))
    out = renderer.render(look_at([0.0, 0.0, 0.7], [0.0, 0.0, 0.0], up=(0.0, 1.0, 0.0)))
    assert out.depth_m.dtype == np.float32 and out.depth_m.shape == (H, W)
    assert (out.depth_m > 0).all()
    assert_close(out.depth_m, 0.7, atol=2e-5, what="plane depth (m)")


def test_tilted_plane_depth_matches_ray_intersection(renderer):
    # Camera 0.8 m above the table, pitched: depth z of pixel (u, v) is where its ray meets z=0.
    renderer.set_scene([], [], black_environment("plane", (6.0, 6.0)))
    T_world_cam = look_at([0.0, -0.5, 0.8], [0.0, 0.2, 0.0])
    out = renderer.render(T_world_cam)
    v, u = np.mgrid[0:H, 0:W]
    rays = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones_like(u, float)], -1)
    R, c = T_world_cam[:3, :3], T_world_cam[:3, 3]
    dz_world = rays @ R[2]  # world z change per unit camera z along each ray
    expected = -c[2] / dz_world  # camera z at which the ray reaches the plane z = 0
    assert_close(out.depth_m, expected, atol=1e-4, what="tilted plane depth (m)")


def test_model_points_project_to_the_pixels_K_and_the_pose_predict(renderer):
    # A pixel is covered exactly when its centre (integer OpenCV coordinates) lies inside the
    # projected silhouette (the convex hull of the projected cube corners).
    import cv2

    cube = box_asset((0.04, 0.04, 0.04))
    for centre in ([0.05, -0.03, 0.6], [-0.08, 0.04, 0.5], [0.0, 0.0, 0.8]):
        T_cam_obj = make_T(np.eye(3), centre)
        renderer.set_scene([SceneObject("box", 1, T_cam_obj)], [cube], black_environment())
        out = renderer.render(np.eye(4))  # camera at the world origin: T_cam_obj = T_world_obj
        corners = project(K, T_cam_obj, cube.vertices).astype(np.float32)
        hull = cv2.convexHull(corners)
        v, u = np.mgrid[0:H, 0:W]
        signed = np.array(
            [
                cv2.pointPolygonTest(hull, (float(x), float(y)), True)
                for x, y in zip(u.ravel(), v.ravel())
            ]
        ).reshape(H, W)
        clear = np.abs(signed) > 0.02  # ignore centres within 0.02 px of an edge
        assert np.array_equal(out.masks_visib[0][clear], (signed > 0)[clear]), centre
        # the centre pixel's depth is the cube's front face
        uc, vc = np.round(project(K, T_cam_obj, np.zeros((1, 3)))[0]).astype(int)
        assert_close(out.depth_m[vc, uc], centre[2] - 0.02, atol=2e-5, what="front face depth")


def test_full_masks_from_cropped_passes_equal_full_frame_renders(renderer):
    rng = np.random.default_rng(3)
    assets = [box_asset(tuple(rng.uniform(0.02, 0.08, 3)), f"test/box{i}") for i in range(4)]
    objects = [
        SceneObject(a.name, i + 1, make_T(np.eye(3), [x, y, 0.55 + 0.05 * i]))
        for i, (a, x, y) in enumerate(zip(assets, [-0.03, 0.0, 0.02, 0.2], [0.0, 0.01, -0.02, 0.1]))
    ]
    renderer.set_scene(objects, assets, black_environment())
    out = renderer.render(np.eye(4))
    for i, (obj, asset) in enumerate(zip(objects, assets)):
        renderer.set_scene([obj], [asset], black_environment())
        alone = renderer.render(np.eye(4)).masks_visib[0]
        assert alone.any()
        assert np.array_equal(out.masks[i], alone), (
            f"object {i}: {np.sum(out.masks[i] != alone)} px differ"
        )
        assert not (out.masks_visib[i] & ~out.masks[i]).any()
    # the boxes overlap in the image, so some are occluded: visible masks are disjoint and smaller
    stacked = np.stack(out.masks_visib).astype(int).sum(0)
    assert stacked.max() == 1
    assert sum(m.sum() for m in out.masks_visib) < sum(m.sum() for m in out.masks)


def test_silhouette_is_measured_beyond_the_image_border(renderer):
    # A box straddling the right image border. A wider camera (same focal lengths, principal
    # point shifted by the padding) sees all of it: its mask is what the canvas must measure.
    box = box_asset((0.06, 0.06, 0.06))
    x_edge = (W - 0.5 - K[0, 2]) / K[0, 0] * 0.63  # camera x of the border at the box centre
    obj = SceneObject("box", 1, make_T(np.eye(3), [x_edge, 0.0, 0.63]))
    renderer.set_scene([obj], [box], black_environment())
    out = renderer.render(np.eye(4))
    inside = int(out.masks[0].sum())
    assert 1.5 * inside < out.silhouette_px[0]  # a good part of it lies outside the image
    pad = W // 2
    K_wide = K.copy()
    K_wide[0, 2] += pad
    with Renderer(Intrinsics(W + 2 * pad, H, K_wide)) as wide:
        wide.set_scene([obj], [box], black_environment())
        full = wide.render(np.eye(4)).masks[0]
    assert out.silhouette_px[0] == int(full.sum())
    ys, xs = np.nonzero(full)
    expected_box = [xs.min() - pad, ys.min(), xs.max() - xs.min() + 1, ys.max() - ys.min() + 1]
    assert out.silhouette_bbox[0] == expected_box and expected_box[0] + expected_box[2] > W
    assert np.array_equal(full[:, pad : pad + W], out.masks[0])


def test_object_partly_outside_the_image_gets_a_clipped_full_mask(renderer):
    box = box_asset((0.1, 0.1, 0.1))
    obj = SceneObject("box", 1, make_T(np.eye(3), [0.3, 0.0, 0.6]))  # straddles the right edge
    renderer.set_scene([obj], [box], black_environment())
    out = renderer.render(np.eye(4))
    assert out.masks[0][:, -1].any() and np.array_equal(out.masks[0], out.masks_visib[0])


def test_object_behind_camera_has_empty_masks(renderer):
    box = box_asset()
    renderer.set_scene(
        [SceneObject("box", 1, make_T(np.eye(3), [0, 0, -0.5]))], [box], black_environment()
    )
    out = renderer.render(np.eye(4))
    assert not out.masks[0].any() and not out.masks_visib[0].any()
    assert not (out.depth_m > 0).any()
