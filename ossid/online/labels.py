"""Labels of the online loop: pseudo-labels from poses, and the oracle's ground-truth labels.

A :class:`Label` is one (frame, object): the visible mask (COCO RLE), its tight box, and the
index of the training template (in the object's :class:`TemplateBank`: the subset of
templates the detector matches at inference, or the 42-view set of pretraining) nearest the
label's pose.

Pseudo-label (OSSID): render the object model at the estimated pose; the visible mask is
where the rendered surface is no more than ``delta_mm`` behind the observed depth (BOP's
visibility rule: observed depth present and d_rendered - d_observed <= delta); the box is
the mask's tight box; the training template is the one nearest the *estimated* pose's
viewpoint. Only the oracle's labels come from the ground truth, via :meth:`gt_label`.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import torch

from ossid.common import rle, tight_box
from ossid.templates import TemplateConfig, TemplateSet, load_templates
from sim.assets import load_object
from sim.render_depth import PyrenderDepthRenderer


class Labeler:
    def __init__(self, stream, bank: TemplateBank, delta_mm: float = 15.0, min_px: int = 100):
        self.stream, self.bank = stream, bank
        self.delta_mm, self.min_px = delta_mm, min_px
        self.renderer = PyrenderDepthRenderer(stream.models())

    def close(self) -> None:
        self.renderer.close()

    def visible_mask(self, observation, obj_id: int, T_cam_obj: np.ndarray) -> np.ndarray:
        """(H, W) bool: rendered at T_cam_obj (metres) and consistent with observed depth."""
        return self.visibility(observation, obj_id, T_cam_obj)[0]

    def visibility(self, observation, obj_id: int, T_cam_obj: np.ndarray):
        """(mask, share): the visible mask of :meth:`visible_mask` and its share of the
        model's silhouette inside the image (0 when the silhouette is empty)."""
        d_obs = np.asarray(observation.depth_mm, np.float32)
        d_ren = self.renderer.render(
            obj_id, T_cam_obj[:3, :3], T_cam_obj[:3, 3] * 1000.0, observation.K, d_obs.shape
        )
        mask = (d_ren > 0) & (d_obs > 0) & (d_ren - d_obs <= self.delta_mm)
        silhouette = int((d_ren > 0).sum())
        return mask, (float(mask.sum()) / silhouette if silhouette else 0.0)

    def label(
        self,
        observation,
        obj_id: int,
        T_cam_obj: np.ndarray,
        frame: int,
        min_visib: float | None = None,
    ) -> Label | None:
        """The pseudo-label of ``obj_id`` at ``T_cam_obj`` (metres, camera frame), or None
        where fewer than ``min_px`` pixels are visible, or (``min_visib``) less than that
        share of its silhouette (:meth:`visibility`)."""
        mask, share = self.visibility(observation, obj_id, T_cam_obj)
        if mask.sum() < self.min_px or (min_visib is not None and share < min_visib):
            return None
        template = self.bank.nearest(obj_id, T_cam_obj[:3, :3], T_cam_obj[:3, 3])
        return Label(
            frame,
            observation.scene_id,
            observation.im_id,
            obj_id,
            tight_box(mask),
            rle(mask),
            template,
            "pseudo",
        )

    def gt_label(self, gt, observation, obj_id: int, frame: int) -> Label | None:
        """The oracle's label: the most visible ground-truth instance of the object."""
        inst = [
            g for g in gt.instances(observation.scene_id, observation.im_id) if g.obj_id == obj_id
        ]
        if not inst:
            return None
        g = max(inst, key=lambda g: g.visib_fract or 0.0)
        mask = gt.mask_visib(observation.scene_id, observation.im_id, g.gt_index)
        box = tight_box(mask)
        if box is None or mask.sum() < self.min_px:
            return None
        template = self.bank.nearest(obj_id, g.R, g.t_mm)
        return Label(
            frame,
            observation.scene_id,
            observation.im_id,
            obj_id,
            box,
            rle(mask),
            template,
            "oracle",
        )


@dataclass
class Label:
    frame: int
    scene_id: int
    im_id: int
    obj_id: int
    box: list[float]  # [x0, y0, x1, y1] pixels of the frame
    mask_rle: dict
    template: int
    source: str = "pseudo"  # or "oracle"

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> Label:
        return cls(**d)


class TemplateBank:
    """Training templates per object (42 views, no in-plane rotation, like pretraining) and
    the nearest-viewpoint choice for a rotation. ``n_select``: only the templates
    :meth:`TemplateSet.select` picks (the detector's inference set); None: all."""

    def __init__(
        self, names: dict[int, str], cfg: TemplateConfig | None = None, n_select: int | None = None
    ):
        self.names, self.n_select = names, n_select
        self.cfg = cfg or TemplateConfig(n_inplane=1)
        self._sets: dict[int, TemplateSet] = {}
        self._tensors: dict[int, torch.Tensor] = {}

    def __getstate__(self) -> dict:
        # pickles without its loaded templates (a worker process loads them again from the
        # template cache)
        return {"names": self.names, "n_select": self.n_select, "cfg": self.cfg}

    def __setstate__(self, d: dict) -> None:
        self.names, self.n_select, self.cfg = d["names"], d["n_select"], d["cfg"]
        self._sets, self._tensors = {}, {}

    def set(self, obj_id: int) -> TemplateSet:
        if obj_id not in self._sets:
            ts = load_templates(load_object(self.names[obj_id]), self.cfg)
            self._sets[obj_id] = (
                ts if self.n_select is None else ts.subset(ts.select(self.n_select))
            )
            self._tensors[obj_id] = self._sets[obj_id].as_tensor()
        return self._sets[obj_id]

    def nearest(self, obj_id: int, R: np.ndarray, t: np.ndarray) -> int:
        """The template nearest pose (R, t) (:meth:`TemplateSet.closeness`)."""
        return int(np.argmax(self.set(obj_id).closeness(R, t)))

    def objects(self) -> list[int]:
        """The object ids the bank can give templates for (the stream's objects)."""
        return sorted(self.names)

    def count(self, obj_id: int) -> int:
        """How many training templates ``obj_id`` has."""
        self.set(obj_id)
        return int(self._tensors[obj_id].shape[0])

    def tensor(self, obj_id: int, index: int) -> torch.Tensor:
        self.set(obj_id)
        return self._tensors[obj_id][index]
