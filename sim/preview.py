"""Contact sheets of a BOP dataset: for people to look at, not for methods to read.

Each row is one frame: RGB | depth (colour-mapped, black = missing) | visible masks with ids.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from sim.atomic import atomic_path
from sim.bop import BopMissingFileError, open_bop


def _colorize_depth(depth_mm: np.ndarray) -> np.ndarray:
    valid = depth_mm > 0
    out = np.zeros(depth_mm.shape + (3,), np.uint8)
    if valid.any():
        lo, hi = np.percentile(depth_mm[valid], [1, 99])
        t = np.clip((depth_mm - lo) / max(hi - lo, 1e-6), 0, 1)
        cm = cv2.applyColorMap((t * 255).astype(np.uint8), cv2.COLORMAP_TURBO)[..., ::-1]
        out[valid] = cm[valid]
    return out


def _id_color(obj_id: int) -> np.ndarray:
    rng = np.random.default_rng(obj_id * 7919)
    return (rng.uniform(60, 255, 3)).astype(np.uint8)


def _mask_panel(rgb: np.ndarray, masks: list[tuple[int, np.ndarray]]) -> np.ndarray:
    panel = (rgb.astype(np.float32) * 0.35).astype(np.uint8)
    labels = []
    for obj_id, m in masks:
        if not m.any():
            continue
        panel[m] = (0.3 * panel[m] + 0.7 * _id_color(obj_id)).astype(np.uint8)
        ys, xs = np.nonzero(m)
        labels.append((obj_id, int(np.median(xs)), int(np.median(ys))))
    panel = np.ascontiguousarray(panel)
    scale = max(rgb.shape[0] / 480, 0.3)
    for obj_id, x, y in labels:
        for color, thick in (((0, 0, 0), 4), ((255, 255, 255), 1)):
            cv2.putText(
                panel,
                str(obj_id),
                (x - 8, y + 6),
                cv2.FONT_HERSHEY_SIMPLEX,
                0.7 * scale,
                color,
                thick,
                cv2.LINE_AA,
            )
    return panel


def contact_sheet(
    root: str | Path, split: str = "test", max_frames: int = 6, width: int = 960
) -> np.ndarray:
    """An (H, width, 3) uint8 RGB sheet of up to ``max_frames`` frames spread over the dataset."""
    if max_frames < 1:
        raise ValueError(f"max_frames = {max_frames}: a contact sheet needs >= 1 frame")
    obs, gt = open_bop(root, split)
    frames = [(s, i) for s in obs.scene_ids() for i in obs.image_ids(s)]
    if not frames:
        raise ValueError(f"{root}/{split}: no frames to preview")
    picks = [
        frames[k]
        for k in np.linspace(0, len(frames) - 1, min(max_frames, len(frames))).round().astype(int)
    ]
    rows = []
    for scene_id, im_id in dict.fromkeys(picks):
        o = obs.observation(scene_id, im_id)
        try:
            masks = [
                (inst.obj_id, gt.mask_visib(scene_id, im_id, inst.gt_index))
                for inst in gt.instances(scene_id, im_id)
            ]
        except BopMissingFileError:  # no ground truth (a recording, BlenderProc without
            masks = []  # masks): RGB and depth only
        row = np.concatenate(
            [o.rgb, _colorize_depth(o.depth_mm), _mask_panel(o.rgb, masks)], axis=1
        )
        cv2.putText(
            row,
            f"scene {scene_id} im {im_id}",
            (8, 24),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.7,
            (255, 255, 255),
            2,
            cv2.LINE_AA,
        )
        rows.append(row)
    sheet = np.concatenate(rows, axis=0)
    h = int(round(sheet.shape[0] * width / sheet.shape[1]))
    return cv2.resize(sheet, (width, h), interpolation=cv2.INTER_AREA)


def write_contact_sheet(
    root: str | Path, out_png: str | Path, split: str = "test", max_frames: int = 6
) -> Path:
    sheet = contact_sheet(root, split, max_frames)
    out_png = Path(out_png)
    with atomic_path(out_png) as tmp:
        if not cv2.imwrite(str(tmp), sheet[..., ::-1]):
            raise OSError(f"cannot write {tmp}")
    return out_png
