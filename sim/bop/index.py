"""Split-level index files, written once every scene of a split is complete:
``test_targets_bop19.json`` (BOP 2019: objects and instance counts per image, from the
ground truth), ``test_targets_bop24.json`` (BOP 2024: images only), the inventory
(``inventory.json``: each scene's objects, what a robot knows) and the split's COCO
annotations. The BOP 2024 file and the inventory never read ground truth."""

from __future__ import annotations

import json
import logging
import struct
from pathlib import Path

import cv2
import numpy as np

from sim.bop.reader import INVENTORY_FILE, BopGroundTruth, BopObservations
from sim.bop.writer import SCENE_DIR_RE, SCENE_FILES, write_json

logger = logging.getLogger(__name__)


def _read_json(path: Path):
    with open(path, "rb") as f:
        return json.load(f)


def _image_size(path: Path) -> tuple[int, int]:
    """(width, height) of an image: from the PNG header when possible."""
    with open(path, "rb") as f:
        head = f.read(24)
    if head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR":
        w, h = struct.unpack(">II", head[16:24])
        return int(w), int(h)
    im = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if im is None:
        raise OSError(f"cannot read image {path}")
    return int(im.shape[1]), int(im.shape[0])


def _rgb_path(scene_dir: Path, im_id: int) -> Path:
    for ext in (".png", ".jpg", ".jpeg", ".tif"):
        p = scene_dir / "rgb" / f"{im_id:06d}{ext}"
        if p.exists():
            return p
    raise FileNotFoundError(f"no rgb image for im_id {im_id} in {scene_dir / 'rgb'}")


def complete_scene_dirs(split_dir: Path) -> list[Path]:
    """Scene folders (6-digit names) holding all scene JSON files, in scene id order."""
    out = []
    if not split_dir.is_dir():
        raise FileNotFoundError(f"split folder {split_dir} does not exist")
    for p in sorted(split_dir.iterdir()):
        if not (p.is_dir() and SCENE_DIR_RE.match(p.name)):
            continue
        if all((p / f).is_file() for f in SCENE_FILES):
            out.append(p)
        else:
            logger.warning("skipping incomplete scene folder %s", p)
    return out


def write_split_index(root: Path, split: str, min_visib_fract: float = 0.1) -> None:
    """Writes ``test_targets_bop19.json`` (test splits) and ``{split}_gt_coco.json`` for
    all complete scenes of ``root/split``."""
    import pycocotools.mask as mask_util

    root = Path(root)
    names: dict[int, str] = {}
    names_path = root / "models" / "models_names.json"
    if names_path.is_file():
        names = {int(k): str(v) for k, v in _read_json(names_path).items()}
    cat_ids: set[int] = set()
    info_path = root / "models" / "models_info.json"
    if info_path.is_file():
        cat_ids.update(int(k) for k in _read_json(info_path))

    targets, images, annotations = [], [], []
    for scene_dir in complete_scene_dirs(root / split):
        scene_id = int(scene_dir.name)
        scene_gt = {int(k): v for k, v in _read_json(scene_dir / "scene_gt.json").items()}
        gt_info = {int(k): v for k, v in _read_json(scene_dir / "scene_gt_info.json").items()}
        for im_id in sorted(scene_gt):
            gts, infos = scene_gt[im_id], gt_info.get(im_id)
            if infos is None or len(infos) != len(gts):
                raise ValueError(f"{scene_dir}: scene_gt_info does not match scene_gt at {im_id}")
            rgb = _rgb_path(scene_dir, im_id)
            width, height = _image_size(rgb)
            image_id = len(images)
            images.append(
                {
                    "id": image_id,
                    "file_name": rgb.relative_to(root).as_posix(),
                    "width": width,
                    "height": height,
                    "scene_id": scene_id,
                    "im_id": im_id,
                }
            )
            counts: dict[int, int] = {}
            for gt_idx, (gt, info) in enumerate(zip(gts, infos)):
                obj_id = int(gt["obj_id"])
                cat_ids.add(obj_id)
                visib_fract = float(info["visib_fract"])
                if visib_fract >= min_visib_fract:
                    counts[obj_id] = counts.get(obj_id, 0) + 1
                if int(info["px_count_visib"]) <= 0:
                    continue
                mpath = scene_dir / "mask_visib" / f"{im_id:06d}_{gt_idx:06d}.png"
                m = cv2.imread(str(mpath), cv2.IMREAD_GRAYSCALE)
                if m is None:
                    raise FileNotFoundError(f"cannot read mask {mpath}")
                rle = mask_util.encode(np.asfortranarray((m > 0).astype(np.uint8)))
                annotations.append(
                    {
                        "id": len(annotations) + 1,
                        "image_id": image_id,
                        "category_id": obj_id,
                        "bbox": [int(x) for x in info["bbox_visib"]],
                        "area": int(info["px_count_visib"]),
                        "segmentation": {
                            "size": [int(s) for s in rle["size"]],
                            "counts": rle["counts"].decode("ascii"),
                        },
                        "iscrowd": 0,
                        "ignore": int(visib_fract < min_visib_fract),
                    }
                )
            for obj_id in sorted(counts):
                targets.append(
                    {
                        "im_id": im_id,
                        "inst_count": counts[obj_id],
                        "obj_id": obj_id,
                        "scene_id": scene_id,
                    }
                )

    if split.startswith("test"):
        write_json(root / "test_targets_bop19.json", targets)
        write_image_targets(root, split)
        inventory = simulated_inventory(root, split)
        if inventory:
            write_inventory(root, inventory)
    categories = [{"id": c, "name": names.get(c, str(c))} for c in sorted(cat_ids)]
    coco = {"images": images, "annotations": annotations, "categories": categories}
    write_json(root / f"{split}_gt_coco.json", coco, expand=2)
    logger.info(
        "indexed %s/%s: %d images, %d annotations, %d targets",
        root,
        split,
        len(images),
        len(annotations),
        len(targets),
    )


def write_targets_from_gt(root: Path, split: str = "test", min_visib_fract: float = 0.1) -> Path:
    """Writes ``test_targets_bop19.json`` of a dataset another tool wrote (BlenderProc's
    ``write_bop`` has none) from its ground truth, as the BOP toolkit derives targets: per
    image and object, the instances visible at ``min_visib_fract`` or more (every instance
    when the scene has no ``scene_gt_info.json``). Refuses to replace an existing file."""
    root = Path(root)
    out = root / "test_targets_bop19.json"
    if out.exists():
        raise FileExistsError(f"{out} exists: not replacing it")
    obs, gt = BopObservations(root, split), BopGroundTruth(root, split)
    targets, no_info = [], 0
    for s in obs.scene_ids():
        no_info += not (root / split / f"{s:06d}" / "scene_gt_info.json").is_file()
        for i in obs.image_ids(s):
            counts: dict[int, int] = {}
            for inst in gt.instances(s, i):
                if inst.visib_fract is None or inst.visib_fract >= min_visib_fract:
                    counts[inst.obj_id] = counts.get(inst.obj_id, 0) + 1
            targets += [
                {"im_id": i, "inst_count": n, "obj_id": o, "scene_id": s}
                for o, n in sorted(counts.items())
            ]
    if no_info:
        logger.warning(
            "%d scene(s) without scene_gt_info.json: every instance is a target", no_info
        )
    write_json(out, targets)
    return out


def write_image_targets(root: Path, split: str = "test") -> Path:
    """Writes ``test_targets_bop24.json``: every image of the split's scenes (BOP 2024's
    6D-detection targets name images only), from ``scene_camera.json``; no ground truth."""
    root = Path(root)
    obs = BopObservations(root, split)
    images = [{"im_id": i, "scene_id": s} for s in obs.scene_ids() for i in obs.image_ids(s)]
    out = root / "test_targets_bop24.json"
    write_json(out, images)
    return out


def write_inventory(root: Path, inventory: dict[int, list[int]]) -> Path:
    """Writes ``inventory.json``: scene_id -> the scene's object ids (sorted, unique)."""
    out = Path(root) / INVENTORY_FILE
    write_json(out, {str(s): sorted({int(o) for o in ids}) for s, ids in sorted(inventory.items())})
    return out


def simulated_inventory(root: Path, split: str = "test") -> dict[int, list[int]]:
    """scene_id -> the dataset objects the simulator placed in the scene (``scene_sim.json``:
    distractors, which have no model in the dataset, left out); scenes without the file are
    left out. This is what the robot put on the table, not what any one image shows."""
    out = {}
    for scene_dir in complete_scene_dirs(Path(root) / split):
        path = scene_dir / "scene_sim.json"
        if path.is_file():
            objects = _read_json(path)["objects"]
            out[int(scene_dir.name)] = sorted(
                {int(o["obj_id"]) for o in objects if not o["is_distractor"]}
            )
    return out
