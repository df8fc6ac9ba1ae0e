"""The Blender render backend (sim.photoreal): its settings, its message without the extra,
the scene records it is sent, and (with the extra installed) a small Cycles smoke test against
the pyrender backend's ground truth on the same scene."""

from __future__ import annotations

import importlib.util
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import trimesh

from sim.assets import process_object
from sim.config import GenerateConfig
from sim.configlib import ConfigError, load_config
from sim.generate.sampling import build_scene, object_table
from sim.photoreal import (
    EXTRA,
    BlenderRenderer,
    BlenderSettings,
    PhotorealUnavailable,
    photoreal_available,
    scene_payload,
    srgb_to_linear,
)
from sim.photoreal import renderer as photoreal_renderer
from sim.render import OBJECTS_ONLY, Renderer
from sim.transforms import look_at
from sim.types import Environment, Intrinsics, Light, SceneObject
from tests.helpers import write_two_colour_mesh

REPO = Path(__file__).resolve().parents[1]
SMALL = [
    "camera.width=64",
    "camera.height=48",
    "camera.fx=75",
    "camera.fy=75",
    "camera.cx=31.5",
    "camera.cy=23.5",
    "camera.radius_m=[0.6, 0.7]",
    "objects.count=[3, 3]",
    "distractors.count=[1, 1]",
    "scenes=1",
    "frames=1",
]


def test_render_settings_are_checked_and_the_old_backend_values_point_to_gl_platform():
    cfg = load_config(
        GenerateConfig,
        REPO / "scenes/ycbv_novel.yaml",
        ["render.backend=blenderproc"],
    )
    assert cfg.render.backend == "blenderproc" and cfg.render.samples == 16
    with pytest.raises(ConfigError, match="gl_platform"):
        load_config(GenerateConfig, REPO / "scenes/ycbv_novel.yaml", ["render.backend=egl"])
    for bad in ("render.samples=0", "render.denoiser=optix", "render.threads=0"):
        with pytest.raises(ConfigError, match=bad.split("=")[0].split(".")[1]):
            load_config(GenerateConfig, REPO / "scenes/ycbv_novel.yaml", [bad])


def test_without_the_extra_the_backend_names_it(monkeypatch):
    real = importlib.util.find_spec
    monkeypatch.setattr(
        photoreal_renderer, "find_spec", lambda name, *a: None if name == "bpy" else real(name, *a)
    )
    with pytest.raises(PhotorealUnavailable, match=r"ossid-sim\[photoreal\]"):
        BlenderRenderer(None)


def test_srgb_to_linear_at_known_points():
    assert srgb_to_linear(0.0) == 0.0 and srgb_to_linear(1.0) == pytest.approx(1.0)
    assert srgb_to_linear(0.5) == pytest.approx(0.21404, abs=1e-5)
    assert srgb_to_linear(0.04045) == pytest.approx(0.04045 / 12.92)


def test_scene_records_carry_the_lights_in_blender_units_and_objects_first():
    env = Environment(
        table_size_m=(1.0, 0.6),
        table_texture=("plain", 0),
        table_kind="slab",
        background="room",
        background_texture=("plain", 1),
        background_color=(0.5, 0.5, 0.5),
        ambient=0.3,
        lights=(
            Light("point", (0.0, 0.0, 2.0), (1.0, 1.0, 1.0), 5.0),
            Light("directional", (1.0, 0.0, 1.0), (1.0, 0.9, 0.8), 2.0),
        ),
    )
    cfg = load_config(GenerateConfig, REPO / "scenes/ycbv_novel.yaml", SMALL)
    scene, assets = build_scene(cfg, 0, *object_table(cfg))
    meshes, lights, world = scene_payload(scene.objects, assets, env)
    n = len(scene.objects)
    assert [m["name"] for m in meshes[:n]] == [o.name for o in scene.objects]
    assert [m["name"] for m in meshes[n:]] == ["table", "floor", "wall0", "wall1", "wall2", "wall3"]
    assert all(len(m["uv_corners"]) == 3 * len(m["faces"]) for m in meshes)
    # a point light of intensity I (falls off as I / d^2) is a Blender light of 4 pi I watts
    assert lights[0]["type"] == "POINT" and lights[0]["energy"] == pytest.approx(4 * np.pi * 5.0)
    # a sun shines along its -z: from its position towards the world origin
    R = lights[1]["R_world_light"]
    towards = -R[:, 2]
    assert np.allclose(towards, -np.array([1.0, 0.0, 1.0]) / np.sqrt(2), atol=1e-9)
    assert lights[1]["energy"] == 2.0
    assert world["ambient_rgb"] == (0.3, 0.3, 0.3)
    assert world["background_rgb"][0] == pytest.approx(srgb_to_linear(0.5))


@pytest.mark.skipif(not photoreal_available(), reason=f"needs the extra {EXTRA}")
def test_cycles_renders_the_scene_the_ground_truth_describes():
    """64x48, 4 samples: Cycles' object-index pass matches pyrender's visible masks, its depth
    the rasterised depth, the same seed gives the same bytes, and its image is the scene's
    (close in mean colour to pyrender's image of it, not equal)."""
    cfg = load_config(GenerateConfig, REPO / "scenes/ycbv_novel.yaml", SMALL)
    scene, assets = build_scene(cfg, 0, *object_table(cfg))
    T = scene.T_world_cams[0]
    with Renderer(scene.intrinsics) as r:
        r.set_scene(scene.objects, assets, scene.environment)
        ref = r.render(T)
    with BlenderRenderer(scene.intrinsics, BlenderSettings(samples=4)) as b:
        b.set_scene(scene.objects, assets, scene.environment)
        out = b.render(T, seed=123)
        index = b.last_index
        again = b.render(T, seed=123)
        other = b.render(T, seed=124)
    assert np.array_equal(out.rgb, again.rgb) and not np.array_equal(out.rgb, other.rgb)
    for k, m in enumerate(out.masks_visib):
        if m.sum() >= 10:
            iou = (m & (index == k + 1)).sum() / (m | (index == k + 1)).sum()
            assert iou > 0.9, (k, iou)
    both = (out.depth_m > 0) & (ref.depth_m > 0)
    assert both.mean() > 0.95
    assert np.median(np.abs(out.depth_m - ref.depth_m)[both]) < 1e-4
    assert not np.array_equal(out.rgb, ref.rgb)
    assert np.abs(out.rgb.mean((0, 1)) - ref.rgb.mean((0, 1))).max() < 40


@pytest.mark.skipif(not photoreal_available(), reason=f"needs the extra {EXTRA}")
def test_cycles_draws_a_textured_model_right_side_up_and_as_bright_as_pyrender(tmp_path):
    """A red-top, blue-bottom textured box under one sun and a little ambient light, seen
    from above and from below: Cycles shows the same colours as pyrender, to within a few
    grey levels (image rows and v not flipped, light units converted)."""
    mesh = trimesh.creation.box(extents=(60.0, 60.0, 60.0))
    mesh.unmerge_vertices()
    write_two_colour_mesh(tmp_path / "models", mesh)
    asset = process_object(f"bop/{tmp_path / 'models'}/1", use_cache=False)
    K = np.array([[90.0, 0, 31.5], [0, 90.0, 23.5], [0, 0, 1]])
    intr = Intrinsics(64, 48, K)
    obj = [SceneObject(asset.name, 1, np.eye(4))]
    means = {}
    for side in (1.0, -1.0):
        sun = Light("directional", (0.0, 0.3, 2.0 * side), (1.0, 1.0, 1.0), 2.5)
        env = replace(OBJECTS_ONLY, ambient=0.1, lights=(sun,))
        T = look_at(np.array([0.05, 0.1, 0.45 * side]), np.zeros(3))
        with Renderer(intr) as r:
            r.set_scene(obj, [asset], env)
            ref = r.render(T)
        with BlenderRenderer(intr, BlenderSettings(samples=16)) as b:
            b.set_scene(obj, [asset], env)
            out = b.render(T, seed=1)
        m = ref.masks_visib[0]
        means[side] = (ref.rgb[m].mean(0), out.rgb[m].mean(0))
    (top_ref, top), (bottom_ref, bottom) = means[1.0], means[-1.0]
    assert top[0] > 2 * top[2] and bottom[2] > 2 * bottom[0], (top, bottom)
    assert np.abs(top - top_ref).max() < 20 and np.abs(bottom - bottom_ref).max() < 20, means
