"""Masks and ``scene_gt_info.json`` computed from a dataset's poses, models and depth, for a
BOP dataset that has ``scene_gt.json`` but not them (a writer that skipped the BOP toolkit's
``calc_gt_masks`` / ``calc_gt_info``).

The computation is the toolkit's (scripts/calc_gt_masks.py and calc_gt_info.py,
bop_toolkit_lib/visibility.py, read at thodan/bop_toolkit):

* each annotated instance is rendered alone (depth only) at its pose, on a canvas three
  times the image in each direction with the image in its centre, so that the part of the
  silhouette outside the image is counted too;
* depth images become distance images (the distance of a pixel's 3D point from the camera
  centre, :func:`distance_image`);
* ``mask`` is the rendered silhouette inside the image; ``mask_visib`` is the BOP19
  visibility test (:func:`visible_mask_bop19`): a silhouette pixel is visible where the
  rendered distance is at most ``delta_mm`` (15 mm, the toolkit's default) behind the
  measured one, or where the sensor has no depth;
* ``px_count_all`` counts the whole silhouette (the enlarged canvas), ``px_count_valid`` the
  silhouette pixels with a depth measurement, ``px_count_visib`` the visible ones,
  ``visib_fract`` their ratio; ``bbox_obj`` / ``bbox_visib`` are the boxes of the whole
  silhouette and of the visible part, ``[-1, -1, -1, -1]`` when nothing is visible.

One difference from the toolkit, for consistency with the rest of a dataset this project
writes (:func:`sim.bop.writer.mask_bbox`): a box's width is ``x_max - x_min + 1`` (it
contains its last pixel), where the toolkit's ``calc_2d_bbox`` gives ``x_max - x_min``.

Depth is required: without it no visibility can be measured.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from sim.atomic import atomic_write_bytes
from sim.bop.files import BopFormatError, load_json
from sim.bop.reader import BopObservations
from sim.bop.writer import mask_bbox, write_json
from sim.render_depth import PyrenderDepthRenderer

logger = logging.getLogger(__name__)

#: the toolkit's visibility tolerance for every dataset but ITODD (5), millimetres
DELTA_MM = 15.0
_EMPTY = [-1, -1, -1, -1]


def distance_image(depth_mm: np.ndarray, K: np.ndarray) -> np.ndarray:
    """(H, W) float64 distance (mm) of each pixel's 3D point from the camera centre, from a
    depth image (its Z, mm; 0 = none, which stays 0) and the intrinsics ``K`` (3, 3)."""
    h, w = depth_mm.shape
    xs, ys = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    z = depth_mm.astype(np.float64)
    x = (xs - K[0, 2]) * z / K[0, 0]
    y = (ys - K[1, 2]) * z / K[1, 1]
    return np.sqrt(x * x + y * y + z * z)


def visible_mask_bop19(dist_im: np.ndarray, dist_gt: np.ndarray, delta_mm: float) -> np.ndarray:
    """The BOP19 visible-surface mask: where the model is rendered (``dist_gt`` > 0) and
    either lies at most ``delta_mm`` behind the measured distance ``dist_im`` or the sensor
    has no measurement there (``dist_im`` == 0)."""
    diff = dist_gt.astype(np.float32) - dist_im.astype(np.float32)
    return ((diff <= delta_mm) | (dist_im == 0)) & (dist_gt > 0)


def box_xywh(mask: np.ndarray, dx: int = 0, dy: int = 0) -> list[int]:
    """:func:`sim.bop.writer.mask_bbox` of ``mask`` with its corner shifted by ``(-dx, -dy)``
    (a box on the enlarged canvas back in image pixels); ``[-1, -1, -1, -1]`` when empty."""
    x, y, w, h = mask_bbox(mask)
    return list(_EMPTY) if w < 0 else [x - dx, y - dy, w, h]


@dataclass
class InstanceMasks:
    """One annotated instance: ``mask`` and ``mask_visib`` (H, W) bool and its
    ``scene_gt_info.json`` entry ``info``."""

    mask: np.ndarray
    mask_visib: np.ndarray
    info: dict


def instance_masks(renderer, obj_id: int, R, t_mm, depth_mm, K, delta_mm=DELTA_MM, dist_im=None):
    """:class:`InstanceMasks` of model ``obj_id`` at ``(R, t_mm)`` (BOP's ``cam_R_m2c``,
    ``cam_t_m2c``) in an image of depth ``depth_mm`` (H, W) and intrinsics ``K``;
    ``renderer``: a :class:`sim.render_depth.PyrenderDepthRenderer` holding the model;
    ``dist_im``: the image's :func:`distance_image`, if already made."""
    h, w = depth_mm.shape
    K = np.asarray(K, dtype=np.float64).reshape(3, 3)
    K_large = K.copy()
    K_large[0, 2] += w
    K_large[1, 2] += h
    large = renderer.render(obj_id, R, t_mm, K_large, (3 * h, 3 * w))
    depth_gt = large[h : 2 * h, w : 2 * w]
    dist_gt = distance_image(depth_gt, K)
    if dist_im is None:  # (a frame's instances share it: pass it in)
        dist_im = distance_image(depth_mm, K)
    visib = visible_mask_bop19(dist_im, dist_gt, delta_mm)
    mask = dist_gt > 0
    n_all = int(np.count_nonzero(large > 0))
    n_visib = int(np.count_nonzero(visib))
    info = {
        "bbox_obj": box_xywh(large > 0, w, h) if n_visib > 0 else list(_EMPTY),
        "bbox_visib": box_xywh(visib) if n_visib > 0 else list(_EMPTY),
        "px_count_all": n_all,
        "px_count_valid": int(np.count_nonzero(dist_im[mask] > 0)),
        "px_count_visib": n_visib,
        "visib_fract": n_visib / n_all if n_all > 0 else 0.0,
    }
    return InstanceMasks(mask, visib, info)


def missing_ground_truth(scene_dir: Path) -> list[str]:
    """What a scene with ``scene_gt.json`` lacks of the toolkit's derived ground truth:
    ``scene_gt_info.json``, ``mask``, ``mask_visib`` (a folder missing or any instance's
    file absent)."""
    gt = scene_gt(scene_dir)
    out = [] if (scene_dir / "scene_gt_info.json").is_file() else ["scene_gt_info.json"]
    for folder in ("mask", "mask_visib"):
        names = (f"{im:06d}_{k:06d}.png" for im, insts in gt.items() for k in range(len(insts)))
        if not all((scene_dir / folder / n).is_file() for n in names):
            out.append(folder)
    return out


def scene_gt(scene_dir: Path) -> dict[int, list]:
    """A scene's ``scene_gt.json``: image id -> its list of instances (a
    :class:`~sim.bop.BopFormatError` naming the file where it is not that)."""
    path = scene_dir / "scene_gt.json"
    raw = load_json(path)
    if not isinstance(raw, dict):
        raise BopFormatError(path, "must map image ids to lists of instances")
    out = {}
    for im, insts in raw.items():
        if not isinstance(insts, list) or not str(im).isdigit():
            raise BopFormatError(path, f"entry {im!r}: not an image id with a list of instances")
        out[int(im)] = insts
    return out


def complete_ground_truth(root: str | Path, split: str = "test", delta_mm: float = DELTA_MM):
    """Writes ``mask/``, ``mask_visib/`` and ``scene_gt_info.json`` of every scene of
    ``root/split`` that has ``scene_gt.json`` but lacks any of them (all three are made
    again for such a scene; complete scenes are not touched). Returns ``{scene_id: what was
    missing}`` for the scenes written."""
    root = Path(root)
    obs = BopObservations(root, split)
    todo = {}
    for s in obs.scene_ids():
        scene_dir = root / split / f"{s:06d}"
        if (scene_dir / "scene_gt.json").is_file():
            missing = missing_ground_truth(scene_dir)
            if missing:
                todo[s] = missing
    if not todo:
        return {}
    with PyrenderDepthRenderer(obs.models()) as renderer:
        for s, missing in todo.items():
            scene_dir = root / split / f"{s:06d}"
            gt = scene_gt(scene_dir)
            for folder in ("mask", "mask_visib"):
                (scene_dir / folder).mkdir(exist_ok=True)
            infos = {}
            for im in sorted(gt):
                im_key = str(im)
                o = obs.observation(s, im)
                if not np.any(o.depth_mm > 0):
                    raise ValueError(
                        f"{scene_dir}: image {im} has no depth: visibility cannot be measured"
                    )
                infos[im_key] = []
                dist_im = distance_image(o.depth_mm, o.K)
                for k, inst in enumerate(gt[im]):
                    m = instance_masks(
                        renderer,
                        int(inst["obj_id"]),
                        inst["cam_R_m2c"],
                        inst["cam_t_m2c"],
                        o.depth_mm,
                        o.K,
                        delta_mm,
                        dist_im,
                    )
                    for folder, mask in (("mask", m.mask), ("mask_visib", m.mask_visib)):
                        ok, png = cv2.imencode(".png", mask.astype(np.uint8) * 255)
                        if not ok:
                            raise OSError(f"cannot encode a mask of scene {s} image {im}")
                        atomic_write_bytes(
                            scene_dir / folder / f"{im:06d}_{k:06d}.png", png.tobytes()
                        )
                    infos[im_key].append(m.info)
            write_json(scene_dir / "scene_gt_info.json", infos)
            logger.info("computed %s of scene %d from its poses", ", ".join(missing), s)
    return todo
