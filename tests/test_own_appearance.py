"""Objects in their own colours: vertex colours, a BOP PLY's texture and an OBJ's material
texture are baked onto the processed mesh (sim.own_appearance) and drawn by the renderer and
the templates; BOP models_info.json symmetries are carried into the asset and the dataset."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import trimesh
from PIL import Image

from ossid.templates import TemplateConfig, render_templates
from sim.assets import process_object
from sim.bop import open_bop
from sim.config import GenerateConfig
from sim.configlib import load_config
from sim.generate import generate
from sim.own_appearance import bake_atlas, surface_colour_samples
from sim.photoreal import EXTRA, photoreal_available
from sim.render import OBJECTS_ONLY, Renderer
from sim.transforms import look_at
from sim.types import Intrinsics, SceneObject
from tests.helpers import write_two_colour_mesh

REPO = Path(__file__).resolve().parents[1]
RED, BLUE, GREEN = (220, 30, 30), (30, 40, 210), (20, 190, 60)


def halves_sphere() -> trimesh.Trimesh:
    """A sphere of radius 5 cm, red where x > 0 and blue where x < 0 (vertex colours)."""
    s = trimesh.creation.icosphere(4, radius=0.05)
    s.visual.vertex_colors = np.where(s.vertices[:, :1] > 0, [*RED, 255], [*BLUE, 255])
    return s


def corner_colours(uv: np.ndarray, texture: np.ndarray) -> np.ndarray:
    h, w = texture.shape[:2]
    px = np.clip((uv[:, 0] * w).astype(int), 0, w - 1)
    py = np.clip(((1 - uv[:, 1]) * h).astype(int), 0, h - 1)
    return texture[py, px]


def test_the_bake_gives_each_corner_the_colour_of_its_side():
    src = halves_sphere()
    dec = src.simplify_quadric_decimation(face_count=800)
    uv, tex = bake_atlas(dec.vertices, dec.faces, *surface_colour_samples(src, 100_000))
    x = dec.vertices[dec.faces.reshape(-1), 0]
    col = corner_colours(uv, tex)
    assert np.abs(col[x > 0.01] - RED).max() <= 2 and np.abs(col[x < -0.01] - BLUE).max() <= 2
    assert uv.shape == (3 * len(dec.faces), 2) and (uv >= 0).all() and (uv <= 1).all()


def mean_object_colour(asset, from_dir: np.ndarray) -> np.ndarray:
    K = np.array([[120.0, 0, 47.5], [0, 120.0, 47.5], [0, 0, 1]])
    with Renderer(Intrinsics(96, 96, K)) as r:
        r.set_scene([SceneObject(asset.name, 1, np.eye(4))], [asset], OBJECTS_ONLY)
        out = r.render(look_at(0.4 * from_dir, np.zeros(3)))
    return out.rgb[out.masks_visib[0]].mean(0)


def test_a_vertex_coloured_mesh_file_is_rendered_in_its_colours(tmp_path):
    path = tmp_path / "halves.ply"
    halves_sphere().export(path)
    asset = process_object(f"mesh/{path}", face_budget=1000, use_cache=False)
    assert asset.own_colours
    red_side = mean_object_colour(asset, np.array([1.0, 0, 0]))
    blue_side = mean_object_colour(asset, np.array([-1.0, 0, 0]))
    assert red_side[0] > 2 * red_side[2] and blue_side[2] > 2 * blue_side[0]
    # and its templates (the detector's view of it)
    t = render_templates(asset, TemplateConfig(n_views=12, n_inplane=1, size=32))
    mean = np.array([t.rgb[i][t.mask[i]].mean(0) for i in range(len(t.rgb))])
    dirs_x = t.view_dirs[:, 0]
    assert (mean[dirs_x > 0.5, 0] > mean[dirs_x > 0.5, 2]).all()
    assert (mean[dirs_x < -0.5, 2] > mean[dirs_x < -0.5, 0]).all()


@pytest.mark.parametrize("faces", [12, 1280])
def test_a_two_colour_texture_shows_its_top_half_on_top(tmp_path, faces):
    """12 faces: the model's own uv and image are kept; 1280 faces (over a 300-face budget):
    the texture is baked. Either way the top (z > 0) is red and the bottom blue, from the
    side of each, so no path flips v or the image rows."""
    mesh = trimesh.creation.box(extents=(40.0, 40.0, 40.0))
    if faces > 12:
        mesh = trimesh.creation.icosphere(3, radius=25.0)
    mesh.unmerge_vertices()
    write_two_colour_mesh(tmp_path / "models", mesh)
    asset = process_object(f"bop/{tmp_path / 'models'}/1", face_budget=300, use_cache=False)
    assert asset.own_colours
    assert (asset.texture.shape == (16, 16, 3)) == (faces == 12)  # kept, or baked
    top = mean_object_colour(asset, np.array([0.2, 0.1, 1.0]))
    bottom = mean_object_colour(asset, np.array([0.2, 0.1, -1.0]))
    assert top[0] > 2 * top[2] and bottom[2] > 2 * bottom[0], (top, bottom)


def write_bop_textured_box(models: Path) -> None:
    """A BOP model (mm) with texture_u/v and its obj_000001.png: one green texture."""
    models.mkdir(parents=True)
    Image.fromarray(np.tile(np.array([[GREEN]], np.uint8), (16, 16, 1))).save(
        models / "obj_000001.png"
    )
    box = trimesh.creation.box(extents=(60.0, 40.0, 30.0))
    box.unmerge_vertices()
    uv = np.random.default_rng(0).uniform(0, 1, (len(box.vertices), 2))
    lines = [
        "ply",
        "format ascii 1.0",
        "comment TextureFile obj_000001.png",
        f"element vertex {len(box.vertices)}",
        "property float x",
        "property float y",
        "property float z",
        "property float texture_u",
        "property float texture_v",
        f"element face {len(box.faces)}",
        "property list uchar int vertex_indices",
        "end_header",
    ]
    lines += [f"{x} {y} {z} {u} {v}" for (x, y, z), (u, v) in zip(box.vertices, uv)]
    lines += [f"3 {a} {b} {c}" for a, b, c in box.faces]
    (models / "obj_000001.ply").write_text("\n".join(lines) + "\n")
    info = {
        "1": {
            "diameter": 78.1,
            "symmetries_continuous": [{"axis": [0, 0, 1], "offset": [0, 0, 5.0]}],
            "symmetries_discrete": [[-1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1, 2.0, 0, 0, 0, 1]],
        }
    }
    (models / "models_info.json").write_text(json.dumps(info))


def test_a_bop_textured_model_keeps_its_texture_and_its_symmetries(tmp_path):
    models = tmp_path / "lm" / "models"
    write_bop_textured_box(models)
    asset = process_object(f"bop/{models}/1", use_cache=False)
    assert asset.own_colours
    # 12 faces, below the face budget: its own uv and image are kept as they are
    assert asset.texture.shape == (16, 16, 3) and (asset.texture == GREEN).all()
    assert np.abs(asset.vertex_colors().astype(int) - GREEN).max() <= 2
    assert np.abs(mean_object_colour(asset, np.array([0.3, -0.5, 0.8])) - GREEN).max() < 90
    assert asset.symmetries_continuous == [{"axis": [0.0, 0.0, 1.0], "offset_m": [0, 0, 0.005]}]
    (S,) = asset.symmetries_discrete
    assert S[:3, 3] == pytest.approx([0, 0, 0.002]) and S[0, 0] == -1


def test_an_edited_texture_is_processed_again(tmp_path, monkeypatch):
    models = tmp_path / "lm" / "models"
    write_bop_textured_box(models)
    monkeypatch.setenv("OSSID_SIM_CACHE", str(tmp_path / "cache"))
    first = process_object(f"bop/{models}/1")
    Image.fromarray(np.tile(np.array([[RED]], np.uint8), (16, 16, 1))).save(
        models / "obj_000001.png"
    )
    again = process_object(f"bop/{models}/1")
    assert np.abs(first.vertex_colors().astype(int) - GREEN).max() <= 2
    assert np.abs(again.vertex_colors().astype(int) - RED).max() <= 2


def test_an_obj_with_a_material_texture_and_a_plain_mesh(tmp_path):
    box = trimesh.creation.box(extents=(0.06, 0.04, 0.03))
    box.unmerge_vertices()
    image = Image.fromarray(np.tile(np.array([[BLUE]], np.uint8), (8, 8, 1)))
    box.visual = trimesh.visual.TextureVisuals(
        uv=np.random.default_rng(1).uniform(0, 1, (len(box.vertices), 2)), image=image
    )
    box.export(tmp_path / "box.obj")
    asset = process_object(f"mesh/{tmp_path / 'box.obj'}", use_cache=False)
    assert asset.own_colours
    assert np.abs(asset.vertex_colors().astype(int) - BLUE).max() <= 2
    plain = tmp_path / "plain.ply"
    trimesh.creation.icosphere(2, radius=0.04).export(plain)
    assert not process_object(f"mesh/{plain}", use_cache=False).own_colours


@pytest.mark.parametrize("backend", ["pyrender", "blenderproc"])
def test_a_dataset_of_a_textured_bop_model_shows_its_colour_and_keeps_its_symmetries(
    backend, tmp_path
):
    if backend == "blenderproc" and not photoreal_available():
        pytest.skip(f"needs the extra {EXTRA}")
    models = tmp_path / "lm" / "models"
    write_bop_textured_box(models)
    cfg = load_config(
        GenerateConfig,
        REPO / "scenes" / "ycbv_novel.yaml",
        [
            "camera.width=96",
            "camera.height=72",
            "camera.fx=110",
            "camera.fy=110",
            "camera.cx=47.5",
            "camera.cy=35.5",
            "camera.radius_m=[0.35, 0.4]",
            f"objects.split=bop:{models}",
            "objects.count=[1, 1]",
            "distractors.count=[0, 0]",
            "appearance.hue_jitter=0.0",
            "sensor.rgb.enabled=false",
            "scenes=1",
            "frames=1",
            f"render.backend={backend}",
            "render.samples=4",
        ],
    )
    generate(cfg, tmp_path / "data")
    info = json.loads((tmp_path / "data/models/models_info.json").read_text())["1"]
    assert info["symmetries_continuous"][0]["offset"] == pytest.approx([0, 0, 5.0])
    assert np.reshape(info["symmetries_discrete"][0], (4, 4))[2, 3] == pytest.approx(2.0)
    obs, gt = open_bop(tmp_path / "data", "test")
    rgb = obs.observation(0, 0).rgb
    (inst,) = gt.instances(0, 0)
    mask = gt.mask_visib(0, 0, inst.gt_index)
    assert mask.sum() > 50
    mean = rgb[mask].mean(0)
    assert mean[1] > 1.5 * mean[0] and mean[1] > 1.5 * mean[2], mean  # green, as its texture
