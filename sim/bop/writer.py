"""Writes simulated frames as a BOP dataset (thodan/bop_toolkit, docs/bop_datasets_format.md).

Layout written::

    ROOT/camera.json
    ROOT/models/obj_XXXXXX.ply, models_info.json, models_names.json (our extension)
    ROOT/SPLIT/SCENE/rgb/IMID.png, depth/IMID.png, mask/IMID_GTIDX.png, mask_visib/IMID_GTIDX.png
    ROOT/SPLIT/SCENE/scene_gt.json, scene_gt_info.json, scene_camera.json,
                     scene_gt_distractors.json (our extension)
    ROOT/test_targets_bop19.json, ROOT/SPLIT_gt_coco.json

(models: :mod:`sim.bop.models`; the split-level index files: :mod:`sim.bop.index`.)

Units in the files are BOP's: millimetres, row-wise rotations, OpenCV cameras. Depth PNGs hold
``depth_mm / depth_scale`` as uint16 (0 = missing).

Format decisions (beyond the BOP documentation):

* 2D boxes ``[x, y, w, h]`` are the tight pixel boxes of the masks, ``w = x_max - x_min + 1``
  (as pycocotools' ``toBbox``); bop_toolkit's ``calc_2d_bbox`` omits the ``+ 1``. Empty mask:
  ``[-1, -1, -1, -1]``.
* JSON is byte-deterministic: integer keys as strings in numeric order, floats via ``repr``,
  one top-level entry per line, written atomically (:mod:`sim.atomic`).
* ``scene_gt.json`` is written last by :meth:`SceneWriter.finish`, so a scene folder holding
  ``scene_gt.json``, ``scene_gt_info.json`` and ``scene_camera.json`` is complete.
* COCO annotation ids start at 1 (pycocotools' COCOeval treats a matched gt id 0 as no match);
  image ids start at 0; ``ignore`` is 0/1.
"""

from __future__ import annotations

import json
import logging
import re
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import cv2
import numpy as np

from sim.atomic import atomic_write_bytes
from sim.transforms import MM_PER_M, T_to_bop, invert_T
from sim.types import Frame

logger = logging.getLogger(__name__)

SCENE_DIR_RE = re.compile(r"^\d{6}$")
SCENE_FILES = ("scene_gt.json", "scene_gt_info.json", "scene_camera.json")
# zlib level 1 with the "up" filter only: measured ~1.7x faster to encode than OpenCV's
# default adaptive filtering on our renders, at about the same file size.
_PNG_RGB_FLAGS = [cv2.IMWRITE_PNG_COMPRESSION, 1, cv2.IMWRITE_PNG_FILTER, cv2.IMWRITE_PNG_FILTER_UP]
_PNG_DEPTH_FLAGS = _PNG_RGB_FLAGS
_PNG_MASK_FLAGS = [cv2.IMWRITE_PNG_BILEVEL, 1]
_EMPTY_BBOX = [-1, -1, -1, -1]


# --- JSON -------------------------------------------------------------------------------


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def _normalise(obj):
    """Dicts with integer keys -> string keys in numeric order; numpy -> Python; recursive."""
    if isinstance(obj, dict):
        keys = list(obj.keys())
        if keys and all(isinstance(k, (int, np.integer)) and not isinstance(k, bool) for k in keys):
            return {str(int(k)): _normalise(obj[k]) for k in sorted(keys, key=int)}
        return {str(k): _normalise(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_normalise(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.generic, Path)):
        return _json_default(obj)
    return obj


def _dumps_compact(obj) -> str:
    return json.dumps(obj, separators=(", ", ": "), allow_nan=False, default=_json_default)


def _dumps_nested(obj, expand: int, indent: str = "") -> str:
    if expand <= 0 or not isinstance(obj, (dict, list)) or not obj:
        return _dumps_compact(obj)
    inner = indent + "  "
    if isinstance(obj, dict):
        items = [
            f"{inner}{json.dumps(k)}: {_dumps_nested(v, expand - 1, inner)}" for k, v in obj.items()
        ]
        return "{\n" + ",\n".join(items) + "\n" + indent + "}"
    items = [inner + _dumps_nested(v, expand - 1, inner) for v in obj]
    return "[\n" + ",\n".join(items) + "\n" + indent + "]"


def dumps_json(obj, expand: int = 1) -> bytes:
    """Deterministic JSON bytes: ``expand`` outer levels one entry per line, the rest compact."""
    return (_dumps_nested(_normalise(obj), expand) + "\n").encode("utf-8")


def write_json(path: Path, obj, expand: int = 1) -> None:
    atomic_write_bytes(Path(path), dumps_json(obj, expand))


_ENCODER_POOL: ThreadPoolExecutor | None = None


def _encoder_pool() -> ThreadPoolExecutor:
    global _ENCODER_POOL
    if _ENCODER_POOL is None:
        _ENCODER_POOL = ThreadPoolExecutor(max_workers=2, thread_name_prefix="png")
    return _ENCODER_POOL


def _imwrite(path: Path, image: np.ndarray, flags: list[int]) -> None:
    if not cv2.imwrite(str(path), image, flags):
        raise OSError(f"cv2.imwrite failed for {path}")


# --- object models ----------------------------------------------------------------------


def write_camera_json(
    root: Path, K: np.ndarray, width: int, height: int, depth_scale: float
) -> None:
    """Dataset-level BOP ``camera.json``."""
    K = np.asarray(K, dtype=np.float64).reshape(3, 3)
    cam = {
        "cx": float(K[0, 2]),
        "cy": float(K[1, 2]),
        "depth_scale": float(depth_scale),
        "fx": float(K[0, 0]),
        "fy": float(K[1, 1]),
        "height": int(height),
        "width": int(width),
    }
    write_json(Path(root) / "camera.json", cam, expand=0)


# --- scenes -----------------------------------------------------------------------------


def mask_bbox(mask: np.ndarray) -> list[int]:
    """Tight ``[x, y, w, h]`` pixel box of a boolean mask (``w = x_max - x_min + 1``);
    ``[-1, -1, -1, -1]`` when empty."""
    cols = np.flatnonzero(mask.any(axis=0))
    if len(cols) == 0:
        return list(_EMPTY_BBOX)
    rows = np.flatnonzero(mask.any(axis=1))
    x0, x1, y0, y1 = int(cols[0]), int(cols[-1]), int(rows[0]), int(rows[-1])
    return [x0, y0, x1 - x0 + 1, y1 - y0 + 1]


def depth_to_png_units(depth_m: np.ndarray, depth_scale: float) -> np.ndarray:
    """Metres -> BOP uint16 ``round(depth_mm / depth_scale)``; out of range or invalid -> 0."""
    d = np.asarray(depth_m, dtype=np.float64) * (MM_PER_M / depth_scale)
    d = np.rint(d, out=d)
    bad = ~np.isfinite(d) | (d < 0) | (d > 65535)
    d[bad] = 0
    return d.astype(np.uint16)


def _mask_png(mask: np.ndarray) -> np.ndarray:
    return np.multiply(mask, 255, dtype=np.uint8)


def _check_frame(frame: Frame) -> tuple[int, int]:
    rgb = frame.rgb
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise ValueError(
            f"frame {frame.im_id}: rgb must be (H, W, 3) uint8, got {rgb.shape} {rgb.dtype}"
        )
    h, w = rgb.shape[:2]
    if frame.depth_m.shape != (h, w):
        raise ValueError(f"frame {frame.im_id}: depth {frame.depth_m.shape} != rgb {(h, w)}")
    if np.asarray(frame.K).shape != (3, 3) or np.asarray(frame.T_world_cam).shape != (4, 4):
        raise ValueError(f"frame {frame.im_id}: K must be (3, 3) and T_world_cam (4, 4)")
    for inst in frame.instances:
        if inst.mask.shape != (h, w) or inst.mask_visib.shape != (h, w):
            raise ValueError(
                f"frame {frame.im_id}, instance {inst.name}: masks {inst.mask.shape} / "
                f"{inst.mask_visib.shape} != image {(h, w)}"
            )
        if np.asarray(inst.T_cam_obj).shape != (4, 4):
            raise ValueError(f"frame {frame.im_id}, instance {inst.name}: T_cam_obj not 4x4")
    return h, w


class SceneWriter:
    """Writes one BOP scene folder: images and masks as frames arrive, JSON at :meth:`finish`.

    ``depth_scale``: depth PNG unit in millimetres (0.1 -> up to 6.5535 m).
    Masks and gt entries follow the order of each frame's non-distractor instances.
    """

    def __init__(self, scene_dir: Path, depth_scale: float = 0.1):
        if not depth_scale > 0:
            raise ValueError(f"depth_scale must be > 0, got {depth_scale}")
        self.scene_dir = Path(scene_dir)
        self.depth_scale = float(depth_scale)
        for sub in ("rgb", "depth", "mask", "mask_visib"):
            (self.scene_dir / sub).mkdir(parents=True, exist_ok=True)
        self._gt: dict[int, list] = {}
        self._gt_info: dict[int, list] = {}
        self._camera: dict[int, dict] = {}
        self._distractors: dict[int, list] = {}
        self._finished = False

    def add_frame(self, frame: Frame) -> None:
        if self._finished:
            raise RuntimeError(f"{self.scene_dir}: add_frame after finish")
        im_id = int(frame.im_id)
        if im_id in self._camera:
            raise ValueError(f"{self.scene_dir}: duplicate im_id {im_id}")
        if im_id < 0 or im_id > 999999:
            raise ValueError(f"{self.scene_dir}: im_id {im_id} outside [0, 999999]")
        _check_frame(frame)
        d = self.scene_dir
        name = f"{im_id:06d}"

        depth_png = depth_to_png_units(frame.depth_m, self.depth_scale)
        # PNG encoding dominates writing; cv2 releases the GIL, so encode the frame's images
        # on a small thread pool (same bytes as writing them one by one).
        jobs = [
            (d / "rgb" / f"{name}.png", cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2BGR), _PNG_RGB_FLAGS),
            (d / "depth" / f"{name}.png", depth_png, _PNG_DEPTH_FLAGS),
        ]
        depth_valid = depth_png > 0

        gts, infos, distractors = [], [], []
        k = 0
        for inst in frame.instances:
            R, t_mm = T_to_bop(np.asarray(inst.T_cam_obj, dtype=np.float64))
            if inst.is_distractor:
                distractors.append({"name": inst.name, "cam_R_m2c": R, "cam_t_m2c": t_mm})
                continue
            mask = np.asarray(inst.mask, dtype=bool)
            visib = np.asarray(inst.mask_visib, dtype=bool)
            jobs.append((d / "mask" / f"{name}_{k:06d}.png", _mask_png(mask), _PNG_MASK_FLAGS))
            jobs.append(
                (d / "mask_visib" / f"{name}_{k:06d}.png", _mask_png(visib), _PNG_MASK_FLAGS)
            )
            # Silhouette size beyond the image border when the renderer measured it (as BOP's
            # calc_gt_info does on an enlarged canvas), else what the mask holds.
            n_all = (
                int(inst.px_count_all)
                if inst.px_count_all is not None
                else int(np.count_nonzero(mask))
            )
            n_visib = int(np.count_nonzero(visib))
            gts.append({"cam_R_m2c": R, "cam_t_m2c": t_mm, "obj_id": int(inst.obj_id)})
            infos.append(
                {
                    "bbox_obj": list(inst.bbox_obj)
                    if inst.bbox_obj is not None
                    else mask_bbox(mask),
                    "bbox_visib": mask_bbox(visib),
                    "px_count_all": n_all,
                    "px_count_valid": int(np.count_nonzero(mask & depth_valid)),
                    "px_count_visib": n_visib,
                    "visib_fract": n_visib / n_all if n_all > 0 else 0.0,
                }
            )
            k += 1

        for _ in _encoder_pool().map(lambda job: _imwrite(*job), jobs):
            pass  # re-raises the first failed write
        R_w2c, t_w2c_mm = T_to_bop(invert_T(np.asarray(frame.T_world_cam, dtype=np.float64)))
        self._camera[im_id] = {
            "cam_K": [float(x) for x in np.asarray(frame.K, dtype=np.float64).reshape(-1)],
            "depth_scale": self.depth_scale,
            "cam_R_w2c": R_w2c,
            "cam_t_w2c": t_w2c_mm,
        }
        self._gt[im_id] = gts
        self._gt_info[im_id] = infos
        self._distractors[im_id] = distractors

    def finish(self, extra_files: dict[str, object] | None = None) -> None:
        """Writes the scene JSON files (``scene_gt.json`` last, marking the scene complete)."""
        reserved = {*SCENE_FILES, "scene_gt_distractors.json"}
        d = self.scene_dir
        for fname, obj in (extra_files or {}).items():
            if fname in reserved or Path(fname).name != fname or fname in ("", ".", ".."):
                raise ValueError(f"{d}: bad extra file name {fname!r}")
            write_json(d / fname, obj)
        write_json(d / "scene_gt_distractors.json", self._distractors)
        write_json(d / "scene_camera.json", self._camera)
        write_json(d / "scene_gt_info.json", self._gt_info)
        write_json(d / "scene_gt.json", self._gt)
        self._finished = True
        logger.info("wrote scene %s: %d images", d, len(self._camera))


# --- split-level index files ------------------------------------------------------------
