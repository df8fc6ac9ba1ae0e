"""End-to-end generation on a mini dataset: ground-truth consistency, determinism, resume."""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import trimesh

from sim.assets import load_object
from sim.bop import open_bop
from sim.config import GenerateConfig
from sim.configlib import load_config
from sim.generate import generate
from sim.photoreal import EXTRA, photoreal_available
from sim.render import Renderer
from sim.transforms import backproject, invert_T, transform_points
from sim.types import Intrinsics, SceneObject

REPO = Path(__file__).resolve().parents[1]
MINI = [
    "camera.width=128",
    "camera.height=96",
    "camera.fx=150",
    "camera.fy=150",
    "camera.cx=63.5",
    "camera.cy=47.5",
    "camera.radius_m=[0.6, 0.8]",
    "objects.split=ycbv",
    "objects.count=[3, 4]",
    "distractors.count=[1, 1]",
    "sensor.depth.enabled=false",
    "sensor.rgb.enabled=false",
]


def mini_config(tmp_path: Path, scenes=2, frames=3, extra=()) -> GenerateConfig:
    # Distractors from a user mesh folder: exercises that source and stays fast.
    meshes = tmp_path / "distractor_meshes"
    if not meshes.exists():
        meshes.mkdir()
        trimesh.creation.capsule(radius=0.02, height=0.06).export(meshes / "capsule.ply")
        trimesh.creation.box(extents=(0.03, 0.05, 0.02)).export(meshes / "slab.obj")
    return load_config(
        GenerateConfig,
        REPO / "scenes" / "ycbv_novel.yaml",
        MINI
        + [f"scenes={scenes}", f"frames={frames}", f"distractors.split=meshes:{meshes}", *extra],
    )


def tree_hashes(root: Path) -> dict[str, str]:
    return {
        str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(root.rglob("*"))
        if p.is_file()
    }


# Every check below runs on a dataset of each render backend: the Blender one (Cycles,
# sim.photoreal) must meet the pyrender one's ground-truth checks (skipped without the extra).
BACKENDS = {
    "pyrender": [],
    "blenderproc": ["render.backend=blenderproc", "render.samples=2"],
}


@pytest.fixture(scope="module", params=list(BACKENDS))
def mini_dataset(request, tmp_path_factory):
    if request.param == "blenderproc" and not photoreal_available():
        pytest.skip(f"the Blender backend needs the extra {EXTRA}")
    tmp = tmp_path_factory.mktemp(f"mini_{request.param}")
    cfg = mini_config(tmp, extra=BACKENDS[request.param])
    generate(cfg, tmp / "data")
    return cfg, tmp / "data"


def _distance_to_surface(mesh_m: trimesh.Trimesh, points_m: np.ndarray) -> np.ndarray:
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(
        o3d.core.Tensor(np.asarray(mesh_m.vertices, np.float32)),
        o3d.core.Tensor(np.asarray(mesh_m.faces, np.uint32)),
    )
    return scene.compute_distance(o3d.core.Tensor(points_m.astype(np.float32))).numpy()


def test_layout_and_index_files(mini_dataset):
    cfg, root = mini_dataset
    for name in (
        "camera.json",
        "models/models_info.json",
        "test_targets_bop19.json",
        "test_gt_coco.json",
        "ossid_dataset.json",
    ):
        assert (root / name).is_file(), name
    info = json.loads((root / "models/models_info.json").read_text())
    assert len(info) == 21 and len(list((root / "models").glob("obj_*.ply"))) == 21
    scene = root / "test" / "000000"
    for name in ("scene_gt.json", "scene_gt_info.json", "scene_camera.json", "scene_sim.json"):
        assert (scene / name).is_file(), name
    assert len(list((scene / "rgb").glob("*.png"))) == cfg.frames
    ident = json.loads((root / "ossid_dataset.json").read_text())
    assert ident["seed"] == cfg.seed and ident["config"]["frames"] == cfg.frames


def test_depth_inside_visible_masks_lies_on_the_posed_model(mini_dataset):
    _, root = mini_dataset
    obs, gt = open_bop(root, "test")
    models = obs.models()
    meshes = {
        i: trimesh.Trimesh(m.vertices_mm / 1000.0, m.faces, process=False)
        for i, m in models.items()
    }
    checked = 0
    for s in obs.scene_ids():
        for im in obs.image_ids(s):
            o = obs.observation(s, im)
            for inst in gt.instances(s, im):
                mv = gt.mask_visib(s, im, inst.gt_index)
                if mv.sum() < 20:
                    continue
                pts_cam = backproject(o.depth_mm / 1000.0, o.K, mv)
                pts_obj = transform_points(invert_T(inst.T_cam_obj_m), pts_cam)
                d = _distance_to_surface(meshes[inst.obj_id], pts_obj)
                assert np.median(d) < 1e-3, (
                    f"scene {s} im {im} obj {inst.obj_id}: median {np.median(d)}"
                )
                assert np.percentile(d, 90) < 3e-3
                checked += 1
    assert checked >= 6


def test_rerendering_each_instance_from_scene_gt_reproduces_its_mask(mini_dataset):
    _, root = mini_dataset
    obs, gt = open_bop(root, "test")
    names = json.loads((root / "models" / "models_names.json").read_text())
    o = obs.observation(0, 0)
    h, w = o.depth_mm.shape
    with Renderer(Intrinsics(w, h, o.K)) as r:
        for s in obs.scene_ids():
            for im in obs.image_ids(s):
                for inst in gt.instances(s, im):
                    full = gt.mask(s, im, inst.gt_index)
                    if full.sum() < 20:
                        continue
                    asset = load_object(names[str(inst.obj_id)])
                    r.set_scene([SceneObject(asset.name, inst.obj_id, inst.T_cam_obj_m)], [asset])
                    again = r.render(np.eye(4)).masks_visib[0]
                    iou = (again & full).sum() / (again | full).sum()
                    assert iou > 0.99, f"scene {s} im {im} obj {inst.obj_id}: IoU {iou:.4f}"


def test_gt_info_agrees_with_masks(mini_dataset):
    _, root = mini_dataset
    obs, gt = open_bop(root, "test")
    for s in obs.scene_ids():
        for im in obs.image_ids(s):
            depth = obs.observation(s, im).depth_mm
            for inst in gt.instances(s, im):
                m, mv = gt.mask(s, im, inst.gt_index), gt.mask_visib(s, im, inst.gt_index)
                assert not (mv & ~m).any(), "mask_visib must lie inside mask"
                assert inst.px_count_visib == mv.sum()
                assert inst.px_count_valid == (m & (depth > 0)).sum()
                border = m[0].any() or m[-1].any() or m[:, 0].any() or m[:, -1].any()
                if border:  # counted beyond the image, as BOP's calc_gt_info does
                    assert inst.px_count_all >= m.sum()
                else:
                    assert inst.px_count_all == m.sum()
                    if m.any():
                        ys, xs = np.nonzero(m)
                        assert list(inst.bbox_obj) == [
                            xs.min(),
                            ys.min(),
                            xs.max() - xs.min() + 1,
                            ys.max() - ys.min() + 1,
                        ]
                expected = mv.sum() / inst.px_count_all if inst.px_count_all else 0.0
                assert abs(inst.visib_fract - expected) < 1e-9
                if mv.any():
                    ys, xs = np.nonzero(mv)
                    assert list(inst.bbox_visib) == [
                        xs.min(),
                        ys.min(),
                        xs.max() - xs.min() + 1,
                        ys.max() - ys.min() + 1,
                    ]


def test_same_config_and_seed_give_identical_bytes(mini_dataset, tmp_path):
    cfg, root = mini_dataset
    generate(cfg, tmp_path / "again")
    assert tree_hashes(root) == tree_hashes(tmp_path / "again")


def test_two_workers_give_the_same_dataset_as_one(mini_dataset, tmp_path):
    cfg, root = mini_dataset
    generate(cfg, tmp_path / "parallel", workers=2)
    assert tree_hashes(root) == tree_hashes(tmp_path / "parallel")


def test_other_seed_gives_other_scenes(mini_dataset, tmp_path):
    cfg, root = mini_dataset
    other = mini_config(tmp_path, extra=["seed=77"])
    generate(other, tmp_path / "other")
    a = (root / "test/000000/scene_gt.json").read_bytes()
    assert a != (tmp_path / "other/test/000000/scene_gt.json").read_bytes()


def test_resume_after_a_kill_gives_the_uninterrupted_result(tmp_path):
    cfg_args = MINI + ["scenes=3", "frames=4"]
    meshes_cfg = mini_config(tmp_path, scenes=3, frames=4)  # creates the mesh folder
    cfg_args.append(f"distractors.split={meshes_cfg.distractors.split}")
    full = tmp_path / "full"
    generate(meshes_cfg, full)

    killed = tmp_path / "killed"
    cmd = [
        sys.executable,
        "-m",
        "ossid.cli",
        "generate",
        str(REPO / "scenes/ycbv_novel.yaml"),
        "--out",
        str(killed),
        *cfg_args,
    ]
    proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline and not (killed / "test" / "000000").is_dir():
        if proc.poll() is not None:
            break
        time.sleep(0.01)
    assert proc.poll() is None, "generate finished before the kill: nothing was tested"
    os.kill(proc.pid, signal.SIGKILL)
    assert proc.wait() == -signal.SIGKILL  # killed, not finished
    assert (killed / "test" / "000000").is_dir(), "the first scene should be complete"
    assert not (killed / "test" / "000002").is_dir(), "the kill came after the last scene"
    subprocess.run(cmd, cwd=REPO, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    assert tree_hashes(full) == tree_hashes(killed)
    assert not list((killed / "test").glob(".tmp_*"))


def test_a_changed_object_set_is_a_different_dataset(tmp_path):
    from sim.generate import DatasetMismatchError, prepare_root

    meshes = tmp_path / "objects"
    meshes.mkdir()
    trimesh.creation.box(extents=(0.04, 0.05, 0.06)).export(meshes / "a.ply")
    trimesh.creation.cylinder(radius=0.03, height=0.08).export(meshes / "c.ply")
    cfg = mini_config(tmp_path, extra=[f"objects.split=meshes:{meshes}", "objects.count=[1, 2]"])
    prepare_root(cfg, tmp_path / "data")
    prepare_root(cfg, tmp_path / "data")  # same objects: fine
    trimesh.creation.capsule(radius=0.02, height=0.05).export(meshes / "b.ply")
    with pytest.raises(DatasetMismatchError, match="resolved_objects"):
        prepare_root(cfg, tmp_path / "data")
