"""Reads any BOP dataset (ours or a real one such as LM-O or YCB-V).

What a method may see (:class:`BopObservations`: images, depth, intrinsics, object models,
test targets) and the ground truth (:class:`BopGroundTruth`: poses, masks, visibility,
camera poses) are separate objects, so a method cannot read ground truth by accident::

    obs, gt = open_bop("data/ycbv_sim", split="test")
    for t in obs.targets():
        o = obs.observation(t.scene_id, t.im_id)

Units follow BOP's files (millimetres) except where a name says ``_m``. Scene JSON files are
read lazily, once per scene, and cached. Missing or malformed files raise
:class:`BopFormatError` naming the path (:class:`BopMissingFileError`, also a
``FileNotFoundError``, when a file or folder is absent).
"""

from __future__ import annotations

import logging
import re
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from sim.bop.files import (
    BopFormatError,
    BopMissingFileError,
    find_image,
    finite_numbers,
    imread,
    int_keyed,
    load_json,
    positive_number,
)
from sim.bop.model_reader import ObjectModel, load_models
from sim.transforms import T_from_bop, invert_T

logger = logging.getLogger(__name__)

#: the inventory file at a dataset's root: {scene_id: [obj_id, ...]}
INVENTORY_FILE = "inventory.json"

_SCENE_DIR_RE = re.compile(r"^\d{6}$")
_RGB_EXTS = (".png", ".jpg", ".jpeg", ".tif")
_DEPTH_EXTS = (".png", ".tif")


# --- records ----------------------------------------------------------------------------


@dataclass(frozen=True)
class Observation:
    """What a method sees of one image: ``rgb`` (H, W, 3) uint8 RGB, ``depth_mm`` (H, W)
    float32 millimetres (0 = missing), ``K`` (3, 3) float64."""

    scene_id: int
    im_id: int
    rgb: np.ndarray
    depth_mm: np.ndarray
    K: np.ndarray


@dataclass(frozen=True)
class Target:
    """One BOP test target: ``inst_count`` instances of ``obj_id`` to find in an image."""

    scene_id: int
    im_id: int
    obj_id: int
    inst_count: int


@dataclass(frozen=True)
class AnnotatedInstance:
    """What a BOP dataset's files say about one instance (``gt_index``: its position in
    ``scene_gt``): the reader's view of any BOP dataset, ours or not. (The simulator's own
    truth, with its masks, before it is written, is :class:`sim.types.InstanceGT`.)

    ``R`` (3, 3) and ``t_mm`` (3,) map model to camera (BOP ``cam_R_m2c``, ``cam_t_m2c``).
    Boxes ``(x, y, w, h)``, pixel counts and ``visib_fract`` come from ``scene_gt_info.json``
    and are None where the dataset has none.
    """

    obj_id: int
    R: np.ndarray
    t_mm: np.ndarray
    bbox_obj: tuple[int, int, int, int] | None
    bbox_visib: tuple[int, int, int, int] | None
    px_count_all: int | None
    px_count_valid: int | None
    px_count_visib: int | None
    visib_fract: float | None
    gt_index: int

    @property
    def T_cam_obj_m(self) -> np.ndarray:
        """4x4 model-to-camera pose in metres."""
        return T_from_bop(self.R, self.t_mm)


class _SplitFiles:
    """Per-split path logic and a lazy per-scene JSON cache (one per public object)."""

    def __init__(self, root: Path, split: str):
        self.root = root
        self.split = split
        self.split_dir = root / split
        self._json: dict[tuple[int, str], dict | None] = {}
        self._scene_ids: list[int] | None = None

    def scene_ids(self) -> list[int]:
        if self._scene_ids is None:
            self._scene_ids = sorted(
                int(p.name)
                for p in self.split_dir.iterdir()
                if p.is_dir() and _SCENE_DIR_RE.match(p.name)
            )
        return list(self._scene_ids)

    def scene_dir(self, scene_id: int) -> Path:
        d = self.split_dir / f"{int(scene_id):06d}"
        if not d.is_dir():
            raise BopMissingFileError(d, "scene folder does not exist")
        return d

    def scene_json(self, scene_id: int, name: str, required: bool = True) -> dict | None:
        key = (int(scene_id), name)
        if key not in self._json:
            path = self.scene_dir(scene_id) / name
            if not required and not path.is_file():
                self._json[key] = None
            else:
                self._json[key] = int_keyed(path, load_json(path))
        data = self._json[key]
        if data is None and required:
            raise BopMissingFileError(self.scene_dir(scene_id) / name)
        return data

    def image_entry(self, scene_id: int, name: str, im_id: int, required: bool = True):
        data = self.scene_json(scene_id, name, required)
        if data is None:
            return None
        if int(im_id) not in data:
            path = self.scene_dir(scene_id) / name
            raise BopFormatError(path, f"no entry for im_id {im_id}")
        return data[int(im_id)]


# --- public objects ---------------------------------------------------------------------


class BopObservations:
    """Method-visible side of a BOP split: images, intrinsics, object models, targets."""

    def __init__(self, root: Path, split: str):
        self.root = Path(root)
        self.split = split
        self._files = _SplitFiles(self.root, split)
        self._camera_json: dict | None = None
        self._models: dict[int, ObjectModel] | None = None
        self._targets: list[Target] | None = None

    def __repr__(self) -> str:
        return f"BopObservations(root={str(self.root)!r}, split={self.split!r})"

    def scene_ids(self) -> list[int]:
        return self._files.scene_ids()

    def image_ids(self, scene_id: int) -> list[int]:
        return sorted(self._files.scene_json(scene_id, "scene_camera.json"))

    def _dataset_depth_scale(self) -> float:
        if self._camera_json is None:
            self._camera_json = load_json(self.root / "camera.json")
        path = self.root / "camera.json"
        if not isinstance(self._camera_json, dict) or "depth_scale" not in self._camera_json:
            raise BopFormatError(path, "no depth_scale")
        return positive_number(path, "depth_scale", self._camera_json["depth_scale"])

    def observation(self, scene_id: int, im_id: int) -> Observation:
        cam = self._files.image_entry(scene_id, "scene_camera.json", im_id)
        scene_dir = self._files.scene_dir(scene_id)
        cam_path = scene_dir / "scene_camera.json"
        if not isinstance(cam, dict) or "cam_K" not in cam:
            raise BopFormatError(cam_path, f"im_id {im_id} has no cam_K")
        K = finite_numbers(cam_path, f"im_id {im_id}: cam_K", cam["cam_K"], 9).reshape(3, 3)
        depth_scale = (
            positive_number(cam_path, f"im_id {im_id}: depth_scale", cam["depth_scale"])
            if "depth_scale" in cam
            else self._dataset_depth_scale()
        )

        rgb_path = find_image(scene_dir / "rgb", im_id, _RGB_EXTS)
        bgr = imread(rgb_path, cv2.IMREAD_COLOR)
        rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
        depth_path = find_image(scene_dir / "depth", im_id, _DEPTH_EXTS)
        raw = imread(depth_path, cv2.IMREAD_ANYDEPTH)
        if raw.ndim != 2:
            raise BopFormatError(depth_path, f"depth must be single-channel, got {raw.shape}")
        if raw.shape != rgb.shape[:2]:
            raise BopFormatError(depth_path, f"depth {raw.shape} != rgb {rgb.shape[:2]}")
        depth_mm = (raw.astype(np.float64) * depth_scale).astype(np.float32)
        return Observation(int(scene_id), int(im_id), rgb, depth_mm, K)

    def models(self) -> dict[int, ObjectModel]:
        """All object models of ``models/`` keyed by obj_id (loaded once)."""
        if self._models is None:
            self._models = load_models(self.root / "models")
        return dict(self._models)

    def test_images(self) -> list[tuple[int, int]]:
        """(scene_id, im_id) of the test images, BOP 2024's way: ``test_targets_bop24.json``
        (images only, no object list) where the dataset has one, else every image of
        ``scene_camera.json``; restricted to this split's scenes, in stream order."""
        path = self.root / "test_targets_bop24.json"
        scenes = set(self.scene_ids())
        if not path.is_file():
            return [(s, i) for s in sorted(scenes) for i in self.image_ids(s)]
        images = set(read_entries(path, lambda t: (int(t["scene_id"]), int(t["im_id"])), "entry"))
        return sorted(im for im in images if im[0] in scenes)

    def inventory(self) -> dict[int, list[int]]:
        """scene_id -> the object ids of the scene's inventory (``inventory.json``: what the
        robot put on the table, visible or not in any one image; not ground truth)."""
        path = self.root / INVENTORY_FILE
        if not path.is_file():
            raise BopMissingFileError(
                path,
                "inventory file does not exist (the inventory setting queries every object of a "
                "scene's inventory: `ossid index DATA --inventory ID,ID,...` writes one)",
            )
        data = load_json(path)
        if not isinstance(data, dict):
            raise BopFormatError(path, "expected a JSON object {scene_id: [obj_id, ...]}")
        try:
            inv = {int(k): sorted({int(o) for o in v}) for k, v in data.items()}
        except (TypeError, ValueError, OverflowError) as e:
            raise BopFormatError(path, f"malformed entry ({e!r})") from e
        missing = [s for s in self.scene_ids() if s not in inv]
        if missing:
            raise BopFormatError(path, f"no inventory for scene(s) {missing}")
        return inv

    def model_ids(self) -> list[int]:
        """The object ids of ``models/models_info.json`` (the dataset's object library)."""
        path = self.root / "models" / "models_info.json"
        data = load_json(path)
        if not isinstance(data, dict):
            raise BopFormatError(path, "expected a JSON object")
        try:
            return sorted(int(k) for k in data)
        except ValueError as e:
            raise BopFormatError(path, f"malformed object id ({e!r})") from e

    def targets(self) -> list[Target]:
        """Targets of ``test_targets_bop19.json`` (restricted to this split's scenes)."""
        if self._targets is None:
            path = self.root / "test_targets_bop19.json"
            if not path.is_file():
                raise BopMissingFileError(
                    path,
                    "test targets file does not exist (a dataset with ground truth: "
                    "`ossid index DATA` derives it)",
                )
            scenes = set(self.scene_ids())
            targets = read_entries(
                path,
                lambda t: Target(
                    int(t["scene_id"]), int(t["im_id"]), int(t["obj_id"]), int(t["inst_count"])
                ),
                "target",
            )
            self._targets = [t for t in targets if t.scene_id in scenes]
            if len(self._targets) < len(targets):
                logger.warning(
                    "%s: %d targets name scenes absent from %s",
                    path,
                    len(targets) - len(self._targets),
                    self.root / self.split,
                )
        return list(self._targets)


def read_entries(path: Path, parse, what: str) -> list:
    """``parse`` of each entry of the JSON list in ``path`` (a BOP targets file); a
    :class:`BopFormatError` naming the file when it is no list or an entry is malformed."""
    data = load_json(path)
    if not isinstance(data, list):
        raise BopFormatError(path, "expected a JSON list")
    try:
        return [parse(t) for t in data]
    except (KeyError, TypeError, ValueError, OverflowError) as e:
        raise BopFormatError(path, f"malformed {what} ({e!r})") from e


class BopGroundTruth:
    """Ground-truth side of a BOP split (evaluators and oracles only)."""

    def __init__(self, root: Path, split: str):
        self.root = Path(root)
        self.split = split
        self._files = _SplitFiles(self.root, split)
        self._instances: dict[tuple[int, int], list[AnnotatedInstance]] = {}
        self._shapes: dict[tuple[int, int], tuple[int, int]] = {}

    def __repr__(self) -> str:
        return f"BopGroundTruth(root={str(self.root)!r}, split={self.split!r})"

    def instances(self, scene_id: int, im_id: int) -> list[AnnotatedInstance]:
        key = (int(scene_id), int(im_id))
        if key not in self._instances:
            self._instances[key] = self._load_instances(*key)
        return list(self._instances[key])

    def _load_instances(self, scene_id: int, im_id: int) -> list[AnnotatedInstance]:
        gts = self._files.image_entry(scene_id, "scene_gt.json", im_id)
        scene_dir = self._files.scene_dir(scene_id)
        if not isinstance(gts, list) or not all(isinstance(g, dict) for g in gts):
            raise BopFormatError(
                scene_dir / "scene_gt.json", f"im_id {im_id}: expected a list of instances"
            )
        infos = self._files.scene_json(scene_id, "scene_gt_info.json", required=False)
        info_list = None
        if infos is not None:
            info_list = infos.get(im_id)
            if not isinstance(info_list, list) or len(info_list) != len(gts):
                raise BopFormatError(
                    scene_dir / "scene_gt_info.json",
                    f"im_id {im_id}: entries do not match scene_gt.json ({len(gts)} instances)",
                )
        out = []
        for i, gt in enumerate(gts):
            gt_path, where = scene_dir / "scene_gt.json", f"im_id {im_id}, gt {i}"
            try:
                R = finite_numbers(gt_path, f"{where}: cam_R_m2c", gt["cam_R_m2c"], 9).reshape(3, 3)
                t = finite_numbers(gt_path, f"{where}: cam_t_m2c", gt["cam_t_m2c"], 3)
                obj_id = int(gt["obj_id"])
            except (KeyError, TypeError, ValueError, OverflowError) as e:
                if isinstance(e, BopFormatError):
                    raise
                raise BopFormatError(gt_path, f"{where}: malformed ({e!r})") from e
            info = info_list[i] if info_list is not None else {}
            if not isinstance(info, dict):
                raise BopFormatError(scene_dir / "scene_gt_info.json", f"{where}: not an object")

            def _get(k, conv, info=info, where=where):
                if k not in info:
                    return None
                try:
                    return conv(info[k])
                except (TypeError, ValueError, OverflowError) as e:
                    raise BopFormatError(
                        scene_dir / "scene_gt_info.json", f"{where}: {k} = {info[k]!r} ({e})"
                    ) from e

            def _box(v):
                if len(v) != 4:
                    raise ValueError("expected 4 numbers")
                return tuple(int(x) for x in v)

            out.append(
                AnnotatedInstance(
                    obj_id=obj_id,
                    R=R,
                    t_mm=t,
                    bbox_obj=_get("bbox_obj", _box),
                    bbox_visib=_get("bbox_visib", _box),
                    px_count_all=_get("px_count_all", int),
                    px_count_valid=_get("px_count_valid", int),
                    px_count_visib=_get("px_count_visib", int),
                    visib_fract=_get("visib_fract", float),
                    gt_index=i,
                )
            )
        return out

    def _mask(self, folder: str, scene_id: int, im_id: int, gt_index: int) -> np.ndarray:
        path = (
            self._files.scene_dir(scene_id) / folder / f"{int(im_id):06d}_{int(gt_index):06d}.png"
        )
        if not path.is_file():
            raise BopMissingFileError(path)
        m = imread(path, cv2.IMREAD_GRAYSCALE) > 0
        shape = self._image_shape(scene_id, im_id)
        if m.shape != shape:
            raise BopFormatError(path, f"mask is {m.shape[::-1]} (w, h), the image {shape[::-1]}")
        return m

    def _image_shape(self, scene_id: int, im_id: int) -> tuple[int, int]:
        """(H, W) of an image: from its RGB file's header (cached per scene)."""
        key = (int(scene_id), int(im_id))
        if key not in self._shapes:
            rgb = find_image(self._files.scene_dir(scene_id) / "rgb", im_id, _RGB_EXTS)
            self._shapes[key] = imread(rgb, cv2.IMREAD_GRAYSCALE).shape[:2]
        return self._shapes[key]

    def mask(self, scene_id: int, im_id: int, gt_index: int) -> np.ndarray:
        """Full silhouette of instance ``gt_index`` (H, W) bool."""
        return self._mask("mask", scene_id, im_id, gt_index)

    def mask_visib(self, scene_id: int, im_id: int, gt_index: int) -> np.ndarray:
        """Visible part of instance ``gt_index`` (H, W) bool."""
        return self._mask("mask_visib", scene_id, im_id, gt_index)

    def camera_pose(self, scene_id: int, im_id: int) -> np.ndarray | None:
        """``T_world_cam`` (4x4, metres, OpenCV camera) or None when the dataset has none."""
        cam = self._files.image_entry(scene_id, "scene_camera.json", im_id)
        if not isinstance(cam, dict) or "cam_R_w2c" not in cam or "cam_t_w2c" not in cam:
            return None
        path = self._files.scene_dir(scene_id) / "scene_camera.json"
        R = finite_numbers(path, f"im_id {im_id}: cam_R_w2c", cam["cam_R_w2c"], 9)
        t = finite_numbers(path, f"im_id {im_id}: cam_t_w2c", cam["cam_t_w2c"], 3)
        return invert_T(T_from_bop(R.tolist(), t.tolist()))


def open_bop(root: str | Path, split: str = "test") -> tuple[BopObservations, BopGroundTruth]:
    """Opens ``root/split``; returns the method-visible and the ground-truth views."""
    root = Path(root)
    if not root.is_dir():
        raise BopMissingFileError(root, "dataset root does not exist")
    if not (root / split).is_dir():
        raise BopMissingFileError(root / split, f"split folder '{split}' does not exist")
    return BopObservations(root, split), BopGroundTruth(root, split)
