"""BOP writer / reader round trips on small numpy-built frames (no rendering)."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from sim.bop import (
    BopFormatError,
    BopObservations,
    ModelRecord,
    SceneWriter,
    open_bop,
    write_camera_json,
    write_models,
    write_split_index,
)
from sim.transforms import invert_T, look_at, make_T, random_rotation
from sim.types import Frame, InstanceGT
from tests.helpers import assert_close

W, H = 64, 48
K = np.array([[60.0, 0.0, 31.7], [0.0, 61.0, 23.2], [0.0, 0.0, 1.0]])
DEPTH_SCALE = 0.1


def _rect(y0, y1, x0, x1) -> np.ndarray:
    m = np.zeros((H, W), dtype=bool)
    m[y0:y1, x0:x1] = True
    return m


def make_frame(im_id: int, seed: int = 0) -> Frame:
    """Two target instances (B partly occluded by A) and one distractor; some depth holes."""
    rng = np.random.default_rng(seed + im_id)
    rgb = rng.integers(0, 256, size=(H, W, 3), dtype=np.uint8)
    depth = rng.uniform(0.4, 1.5, size=(H, W)).astype(np.float32)
    depth[30:34, 20:26] = 0.0  # holes inside instance B's silhouette
    depth[0, 0] = 7.0  # beyond uint16 range at depth_scale 0.1 -> written as missing

    mask_a = _rect(5, 25, 5, 30)
    mask_b = _rect(15, 40, 20, 50)
    visib_b = mask_b & ~mask_a
    mask_d = _rect(40, 46, 0, 10)

    def pose():
        return make_T(random_rotation(rng), rng.uniform([-0.1, -0.1, 0.5], [0.1, 0.1, 1.0]))

    instances = [
        InstanceGT("006_mustard_bottle", 5, pose(), mask_a, mask_a.copy()),
        InstanceGT("011_banana", 10, pose(), mask_b, visib_b),
        InstanceGT("hammer", 99, pose(), mask_d, mask_d.copy(), is_distractor=True),
    ]
    T_world_cam = look_at(rng.uniform(-1, 1, 3) + [0, 0, 1.0], [0.0, 0.0, 0.0])
    return Frame(im_id, rgb, depth, K.copy(), T_world_cam, instances)


def write_scene(scene_dir: Path, frames: list[Frame]) -> None:
    w = SceneWriter(scene_dir, depth_scale=DEPTH_SCALE)
    for f in frames:
        w.add_frame(f)
    w.finish(extra_files={"scene_meta.json": {"seed": 3, "removed": []}})


def box_model() -> ModelRecord:
    import trimesh

    mesh = trimesh.creation.box(extents=(0.1, 0.2, 0.3))
    v = np.asarray(mesh.vertices) + [0.01, 0.02, 0.03]
    colors = (np.arange(len(v) * 3).reshape(-1, 3) * 7 % 256).astype(np.uint8)
    return ModelRecord(
        obj_id=5,
        name="006_mustard_bottle",
        vertices_m=v,
        faces=np.asarray(mesh.faces),
        vertex_colors=colors,
        symmetries_discrete=[make_T(np.diag([-1.0, -1.0, 1.0]), [0.02, 0.04, 0.0])],
        symmetries_continuous=[{"axis": [0, 0, 1], "offset_m": [0.01, 0.02, 0.0]}],
    )


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    root = tmp_path_factory.mktemp("bop")
    frames = {1: [make_frame(0), make_frame(3)], 2: [make_frame(1, seed=7)]}
    for scene_id, fs in frames.items():
        write_scene(root / "test" / f"{scene_id:06d}", fs)
    (root / "test" / ".tmp_000003").mkdir()  # temp folder: must be ignored
    write_models(root, [box_model()])
    write_camera_json(root, K, W, H, DEPTH_SCALE)
    write_split_index(root, "test", min_visib_fract=0.1)
    return root, frames


def test_round_trip(dataset):
    root, frames = dataset
    obs, gt = open_bop(root, "test")
    assert obs.scene_ids() == [1, 2]
    assert obs.image_ids(1) == [0, 3]
    for scene_id, fs in frames.items():
        for f in fs:
            o = obs.observation(scene_id, f.im_id)
            assert o.rgb.dtype == np.uint8 and np.array_equal(o.rgb, f.rgb)
            assert o.depth_mm.dtype == np.float32
            expected = f.depth_m.astype(np.float64) * 1000.0
            expected[expected > 65535 * DEPTH_SCALE] = 0.0
            assert_close(o.depth_mm, expected, atol=DEPTH_SCALE / 2 + 1e-4, what="depth mm")
            assert o.depth_mm[0, 0] == 0.0
            assert_close(o.K, f.K, atol=0, what="K")
            assert_close(gt.camera_pose(scene_id, f.im_id), f.T_world_cam, 1e-9, "T_world_cam")
            targets = [i for i in f.instances if not i.is_distractor]
            insts = gt.instances(scene_id, f.im_id)
            assert [g.obj_id for g in insts] == [i.obj_id for i in targets]
            for g, i in zip(insts, targets):
                assert_close(g.T_cam_obj_m, i.T_cam_obj, atol=1e-9, what="T_cam_obj")
                assert_close(g.t_mm, i.T_cam_obj[:3, 3] * 1000.0, atol=1e-9, what="t_mm")
                assert np.array_equal(gt.mask(scene_id, f.im_id, g.gt_index), i.mask)
                assert np.array_equal(gt.mask_visib(scene_id, f.im_id, g.gt_index), i.mask_visib)


def _bbox(m: np.ndarray) -> list[int]:
    ys, xs = np.nonzero(m)
    if len(xs) == 0:
        return [-1, -1, -1, -1]
    return [
        int(xs.min()),
        int(ys.min()),
        int(xs.max() - xs.min() + 1),
        int(ys.max() - ys.min() + 1),
    ]


def test_gt_info_agrees_with_masks(dataset):
    root, frames = dataset
    _, gt = open_bop(root, "test")
    f = frames[1][0]
    depth_written = cv2.imread(str(root / "test/000001/depth/000000.png"), cv2.IMREAD_UNCHANGED)
    assert depth_written.dtype == np.uint16
    a, b = gt.instances(1, 0)
    mask_b, visib_b = f.instances[1].mask, f.instances[1].mask_visib
    assert b.bbox_obj == (20, 15, 30, 25)  # x, y, w, h of rows 15..39, cols 20..49
    assert b.bbox_obj == tuple(_bbox(mask_b))
    assert b.bbox_visib == tuple(_bbox(visib_b))
    assert b.px_count_all == mask_b.sum() == 750
    assert b.px_count_visib == visib_b.sum()
    assert b.px_count_valid == (mask_b & (depth_written > 0)).sum() == 750 - 24
    assert b.visib_fract == pytest.approx(visib_b.sum() / 750)
    assert a.visib_fract == 1.0 and a.px_count_valid == a.px_count_all == 500
    assert a.bbox_visib == (5, 5, 25, 20)


def test_empty_mask_bbox(tmp_path):
    f = make_frame(0)
    f.instances[1].mask_visib[:] = False
    write_scene(tmp_path / "000000", [f])
    info = json.loads((tmp_path / "000000/scene_gt_info.json").read_text())["0"][1]
    assert info["bbox_visib"] == [-1, -1, -1, -1]
    assert info["px_count_visib"] == 0 and info["visib_fract"] == 0.0
    assert info["bbox_obj"] == [20, 15, 30, 25]


def test_distractors(dataset):
    root, frames = dataset
    scene = root / "test" / "000001"
    scene_gt = json.loads((scene / "scene_gt.json").read_text())
    assert all(g["obj_id"] != 99 for gts in scene_gt.values() for g in gts)
    assert len(list((scene / "mask").glob("000000_*.png"))) == 2
    assert len(list((scene / "mask_visib").glob("000000_*.png"))) == 2
    distractors = json.loads((scene / "scene_gt_distractors.json").read_text())
    assert sorted(distractors) == ["0", "3"]
    (d,) = distractors["0"]
    assert d["name"] == "hammer"
    T = frames[1][0].instances[2].T_cam_obj
    assert_close(d["cam_t_m2c"], T[:3, 3] * 1000.0, atol=1e-9, what="distractor t")
    assert_close(d["cam_R_m2c"], T[:3, :3].reshape(-1), atol=0, what="distractor R")
    assert json.loads((scene / "scene_meta.json").read_text()) == {"seed": 3, "removed": []}


def test_byte_identical_output(tmp_path):
    frames = [make_frame(2), make_frame(10), make_frame(1)]  # out of order: keys sort numerically
    write_scene(tmp_path / "a", frames)
    write_scene(tmp_path / "b", frames)
    files_a = sorted(p.relative_to(tmp_path / "a") for p in (tmp_path / "a").rglob("*.*"))
    files_b = sorted(p.relative_to(tmp_path / "b") for p in (tmp_path / "b").rglob("*.*"))
    assert files_a == files_b and len(files_a) == 3 * 2 + 3 * 4 + 5
    for rel in files_a:
        assert (tmp_path / "a" / rel).read_bytes() == (tmp_path / "b" / rel).read_bytes(), rel
    assert list(json.loads((tmp_path / "a/scene_gt.json").read_text())) == ["1", "2", "10"]
    assert not list(tmp_path.rglob(".*tmp*"))  # no temp files left behind


def test_scene_camera_w2c(dataset):
    root, frames = dataset
    cam = json.loads((root / "test/000001/scene_camera.json").read_text())["3"]
    T_cam_world = invert_T(frames[1][1].T_world_cam)
    assert_close(cam["cam_R_w2c"], T_cam_world[:3, :3].reshape(-1), 1e-12, "cam_R_w2c")
    assert_close(cam["cam_t_w2c"], T_cam_world[:3, 3] * 1000.0, 1e-9, "cam_t_w2c")
    assert cam["depth_scale"] == DEPTH_SCALE
    assert cam["cam_K"] == K.reshape(-1).tolist()
    camera = json.loads((root / "camera.json").read_text())
    assert camera == {
        "cx": 31.7,
        "cy": 23.2,
        "depth_scale": 0.1,
        "fx": 60.0,
        "fy": 61.0,
        "height": H,
        "width": W,
    }


def test_models(dataset):
    root, _ = dataset
    rec = box_model()
    obs, _ = open_bop(root, "test")
    models = obs.models()
    assert list(models) == [5]
    m = models[5]
    assert m.name == "006_mustard_bottle"
    assert_close(m.vertices_mm, rec.vertices_m * 1000.0, atol=1e-3, what="vertices mm")
    assert np.array_equal(m.vertex_colors, rec.vertex_colors)
    assert np.array_equal(m.faces, rec.faces)
    info = m.info
    assert_close([info["size_x"], info["size_y"], info["size_z"]], [100, 200, 300], 1e-9, "size")
    assert_close([info["min_x"], info["min_y"], info["min_z"]], [-40, -80, -120], 1e-9, "min")
    assert_close(info["diameter"], np.sqrt(0.01 + 0.04 + 0.09) * 1000.0, 1e-9, "diameter")
    (S,) = info["symmetries_discrete"]
    assert len(S) == 16
    assert_close(S, [-1, 0, 0, 20, 0, -1, 0, 40, 0, 0, 1, 0, 0, 0, 0, 1], 1e-9, "sym discrete")
    (c,) = info["symmetries_continuous"]
    assert c["axis"] == [0.0, 0.0, 1.0]
    assert_close(c["offset"], [10.0, 20.0, 0.0], 1e-9, "sym offset")
    header = (root / "models/obj_000005.ply").read_bytes().split(b"end_header")[0].decode()
    assert "binary_little_endian" in header
    props = [line.split()[-1] for line in header.splitlines() if line.startswith("property")]
    assert props == ["x", "y", "z", "nx", "ny", "nz", "red", "green", "blue", "vertex_indices"]
    assert obs.models() is not models and obs.models()[5] is m  # cached


def test_targets(dataset):
    root, _ = dataset
    obs, _ = open_bop(root, "test")
    targets = obs.targets()
    # B's visible fraction is 360 / 750 >= 0.1 everywhere: both objects are targets.
    assert [(t.scene_id, t.im_id, t.obj_id, t.inst_count) for t in targets] == [
        (1, 0, 5, 1),
        (1, 0, 10, 1),
        (1, 3, 5, 1),
        (1, 3, 10, 1),
        (2, 1, 5, 1),
        (2, 1, 10, 1),
    ]


def test_targets_min_visib_and_inst_count(tmp_path):
    f = make_frame(0)
    a, b, d = f.instances
    b.mask_visib[:] = False
    b.mask_visib[15, 40:50] = True  # 10 / 750 visible: below 0.1
    a2 = InstanceGT(a.name, a.obj_id, a.T_cam_obj, _rect(40, 48, 30, 60), _rect(40, 48, 30, 60))
    f.instances = [a, b, d, a2]
    write_scene(tmp_path / "test_x" / "000000", [f])
    write_split_index(tmp_path, "test_x", min_visib_fract=0.1)
    targets = json.loads((tmp_path / "test_targets_bop19.json").read_text())
    assert targets == [{"im_id": 0, "inst_count": 2, "obj_id": 5, "scene_id": 0}]
    coco = json.loads((tmp_path / "test_x_gt_coco.json").read_text())
    assert [a["ignore"] for a in coco["annotations"]] == [0, 1, 0]
    assert [c["name"] for c in coco["categories"]] == ["5", "10"]  # no models_names.json


@pytest.mark.filterwarnings("ignore::DeprecationWarning:pycocotools")
def test_coco(dataset):
    from pycocotools import mask as mask_util
    from pycocotools.coco import COCO

    root, frames = dataset
    _, gt = open_bop(root, "test")
    coco = COCO(str(root / "test_gt_coco.json"))
    assert sorted(coco.getImgIds()) == [0, 1, 2]
    assert {c["id"]: c["name"] for c in coco.loadCats(coco.getCatIds())} == {
        5: "006_mustard_bottle",
        10: "10",
    }
    img = coco.loadImgs(1)[0]
    assert img["file_name"] == "test/000001/rgb/000003.png"
    assert (img["scene_id"], img["im_id"], img["width"], img["height"]) == (1, 3, W, H)
    anns = coco.loadAnns(coco.getAnnIds(imgIds=[1]))
    assert len(anns) == 2 and min(a["id"] for a in coco.loadAnns(coco.getAnnIds())) == 1
    for ann, inst in zip(anns, gt.instances(1, 3)):
        visib = gt.mask_visib(1, 3, inst.gt_index)
        assert ann["category_id"] == inst.obj_id
        assert np.array_equal(coco.annToMask(ann).astype(bool), visib)
        assert ann["area"] == visib.sum() == inst.px_count_visib
        assert ann["bbox"] == _bbox(visib) == list(inst.bbox_visib)
        assert mask_util.toBbox(ann["segmentation"]).tolist() == ann["bbox"]
        assert ann["iscrowd"] == 0 and ann["ignore"] == 0


def test_observations_hide_ground_truth(dataset):
    root, _ = dataset
    obs, gt = open_bop(root, "test")
    assert isinstance(obs, BopObservations)
    for name in ("instances", "mask", "mask_visib", "camera_pose"):
        assert not hasattr(obs, name)
    o = obs.observation(1, 0)
    for name in ("instances", "T_world_cam", "mask"):
        assert not hasattr(o, name)
    assert hasattr(gt, "instances")


def test_missing_paths(tmp_path, dataset):
    root, _ = dataset
    missing = tmp_path / "nope"
    with pytest.raises(BopFormatError, match="nope"):
        open_bop(missing)
    with pytest.raises(BopFormatError, match="val"):
        open_bop(root, "val")
    obs, gt = open_bop(root, "test")
    with pytest.raises(BopFormatError, match="000042"):
        obs.image_ids(42)
    with pytest.raises(BopFormatError, match="scene_camera.json"):
        obs.observation(1, 77)
    with pytest.raises(BopFormatError, match="000000_000009.png"):
        gt.mask(1, 0, 9)
    (tmp_path / "empty" / "test").mkdir(parents=True)
    obs_empty, _ = open_bop(tmp_path / "empty")
    with pytest.raises(FileNotFoundError, match="test_targets_bop19.json"):
        obs_empty.targets()
    with pytest.raises(BopFormatError, match="models_info.json"):
        obs_empty.models()


def test_real_style_dataset(tmp_path):
    """Real BOP layout: jpg rgb, no masks, no scene_gt_info, depth_scale from camera.json."""
    root = tmp_path / "real"
    scene = root / "test" / "000048"
    (scene / "rgb").mkdir(parents=True)
    (scene / "depth").mkdir()
    rgb = np.full((H, W, 3), (10, 120, 240), dtype=np.uint8)
    cv2.imwrite(str(scene / "rgb" / "000001.jpg"), rgb[..., ::-1].copy())
    cv2.imwrite(str(scene / "depth" / "000001.png"), np.full((H, W), 500, dtype=np.uint16))
    cam = {"1": {"cam_K": K.reshape(-1).tolist()}}
    (scene / "scene_camera.json").write_text(json.dumps(cam))
    R = np.eye(3).reshape(-1).tolist()
    (scene / "scene_gt.json").write_text(
        json.dumps({"1": [{"cam_R_m2c": R, "cam_t_m2c": [1.0, 2.0, 800.0], "obj_id": 3}]})
    )
    (root / "camera.json").write_text(json.dumps({"depth_scale": 0.5}))
    obs, gt = open_bop(root)
    o = obs.observation(48, 1)
    assert np.abs(o.rgb.astype(int) - rgb).max() <= 3  # jpg
    assert np.all(o.depth_mm == 250.0)
    (g,) = gt.instances(48, 1)
    assert g.visib_fract is None and g.bbox_visib is None and g.gt_index == 0
    assert_close(g.T_cam_obj_m[:3, 3], [0.001, 0.002, 0.8], 1e-12, "t")
    assert gt.camera_pose(48, 1) is None
    with pytest.raises(FileNotFoundError, match="mask"):
        gt.mask(48, 1, 0)


def test_model_names_never_point_outside_the_datasets_models(tmp_path):
    from sim.bop import model_names

    models = tmp_path / "models"
    models.mkdir()
    for i in (1, 2, 3, 4):
        (models / f"obj_{i:06d}.ply").write_text("ply\n")
    own = f"bop/{models.resolve()}"
    # a dataset another tool wrote: no models_names.json, names from its own PLYs
    assert model_names(tmp_path) == {i: f"{own}/{i}" for i in (1, 2, 3, 4)}
    names = {
        "1": "ycb/003_cracker_box",  # an asset library object: kept
        "2": "mesh//home/user/secret.obj",  # a path: the dataset's own model instead
        "3": "pbd/../../../etc/passwd",  # escapes the library: the dataset's own model
        "4": "bop//elsewhere/models/4",
    }
    (models / "models_names.json").write_text(json.dumps(names))
    assert model_names(tmp_path) == {
        1: "ycb/003_cracker_box",
        2: f"{own}/2",
        3: f"{own}/3",
        4: f"{own}/4",
    }


def test_model_names_of_a_dataset_without_models(tmp_path):
    from sim.bop import BopMissingFileError, model_names

    with pytest.raises(BopMissingFileError, match="models"):
        model_names(tmp_path)
    assert model_names(tmp_path, required=False) == {}
