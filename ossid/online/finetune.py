"""The detector finetuner of the online loop (its labels: :mod:`ossid.online.labels`).

Finetuning is OSSID's: a pass over the round's labels (``adapt.rounds``), batch 8,
Adam with AMSGrad, lr 1e-3, weight decay 1e-6, optimizer state kept between rounds, frames
resized to the detector's input scale, the pretraining's photometric augmentation; every
draw seeded by (seed, round) so a resumed run repeats it exactly.
"""

from __future__ import annotations

import copy
import math
import threading
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F

from ossid.common import unrle
from ossid.detection import PhotometricConfig, TemplateDetector, detection_loss, photometric
from ossid.online.labels import Label, TemplateBank


@dataclass(frozen=True)
class FinetuneConfig:
    batch: int = 8
    lr: float = 1e-3
    weight_decay: float = 1e-6
    scale: float = 0.5  # frames resized to the detector's input scale
    seed: int = 0
    photometric: bool = True


#: how many resized frames a finetuner keeps (about 0.9 MB each at 640 x 480, scale 0.5)
FRAME_CACHE_FRAMES = 256


class FrameCache:
    """A thread-safe least-recently-used map (the background finetune reads it too)."""

    def __init__(self, size: int):
        self.size, self.items, self.lock = size, OrderedDict(), threading.Lock()

    def get(self, key):
        with self.lock:
            if key not in self.items:
                return None
            self.items.move_to_end(key)
            return self.items[key]

    def put(self, key, value) -> None:
        with self.lock:
            self.items[key] = value
            self.items.move_to_end(key)
            while len(self.items) > self.size:
                self.items.popitem(last=False)


class Finetuner:
    """Finetunes ``model`` in place on labels; ``frames(scene_id, im_id)`` gives the rgb."""

    def __init__(self, model: TemplateDetector, frames, bank: TemplateBank, cfg: FinetuneConfig):
        self.model, self.frames, self.bank, self.cfg = model, frames, bank, cfg
        self.labelled: set[tuple[int, int, int]] = set()  # (scene, image, object) trained on
        self.opt = torch.optim.Adam(
            model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay, amsgrad=True
        )
        self.steps = 0
        # the resized frames of recent labels: every round draws old labels again, and
        # reading and resizing a frame costs more than its training step's data
        self.frame_cache = FrameCache(FRAME_CACHE_FRAMES)

    def set_lr(self, lr: float) -> None:
        for g in self.opt.param_groups:
            g["lr"] = lr

    def _frame(self, scene_id: int, im_id: int) -> tuple[torch.Tensor, int, int]:
        """``(img, h, w)``: the frame resized to the finetune input (3, hi, wi) float in
        [0, 1], and its size before (from the cache when recent)."""
        hit = self.frame_cache.get((scene_id, im_id))
        if hit is not None:
            return hit
        rgb = self.frames(scene_id, im_id)
        h, w = rgb.shape[:2]
        hi, wi = self._size(h, w)
        img = torch.from_numpy(np.ascontiguousarray(rgb)).permute(2, 0, 1)[None].float() / 255
        img = F.interpolate(
            img, size=(hi, wi), mode="bilinear", align_corners=False, antialias=True
        )[0]
        self.frame_cache.put((scene_id, im_id), (img, h, w))
        return img, h, w

    def _item(self, lb: Label, gen: torch.Generator):
        img, h, w = self._frame(lb.scene_id, lb.im_id)
        hi, wi = img.shape[1:]
        if self.cfg.photometric:  # (returns a new tensor: the cached frame stays as read)
            img = photometric(img, PhotometricConfig(), gen)
        m = torch.from_numpy(unrle(lb.mask_rle))[None, None].float()
        m = F.interpolate(m, size=(hi, wi), mode="nearest")[0, 0] > 0.5
        sx, sy = wi / w, hi / h
        x0, y0, x1, y1 = lb.box
        box = torch.tensor([x0 * sx, y0 * sy, x1 * sx, y1 * sy])
        return img, self.bank.tensor(lb.obj_id, lb.template), box, m

    def _size(self, h: int, w: int) -> tuple[int, int]:
        """The finetune input size of an (h, w) frame: scaled, multiples of 16."""
        s = self.cfg.scale
        return max(16, round(h * s / 16) * 16), max(16, round(w * s / 16) * 16)

    def epoch(self, labels: list[Label], round_index: int) -> dict:
        """One pass over ``labels`` in a seeded random order; returns the mean losses."""
        if not labels:
            return {}
        gen = torch.Generator().manual_seed(self.cfg.seed * 1_000_003 + round_index)
        self.labelled.update((lb.scene_id, lb.im_id, lb.obj_id) for lb in labels)
        order = torch.randperm(len(labels), generator=gen).tolist()
        self.model.train()
        sums: dict[str, float] = {}
        n = math.ceil(len(order) / self.cfg.batch)
        for b in range(n):
            batch = [labels[i] for i in order[b * self.cfg.batch : (b + 1) * self.cfg.batch]]
            items = [self._item(lb, gen) for lb in batch]
            scenes, templates, boxes, masks = (torch.stack(x) for x in zip(*items))
            losses = detection_loss(self.model(scenes, templates), boxes, masks)
            self.opt.zero_grad()
            losses["total"].backward()
            self.opt.step()
            self.steps += 1
            for k, v in losses.items():
                sums[k] = sums.get(k, 0.0) + float(v.detach())
        self.model.eval()
        return {k: v / n for k, v in sums.items()}

    def clone(self) -> Finetuner:
        """An independent copy (model and optimizer) for background training."""
        other = Finetuner.__new__(Finetuner)
        other.__dict__.update(self.__dict__)  # frames, bank, config: shared
        other.model = copy.deepcopy(self.model)
        other.opt = torch.optim.Adam(
            other.model.parameters(),
            lr=self.cfg.lr,
            weight_decay=self.cfg.weight_decay,
            amsgrad=True,
        )
        other.opt.load_state_dict(copy.deepcopy(self.opt.state_dict()))
        other.labelled = set(self.labelled)
        return other

    def adopt(self, other: Finetuner) -> None:
        """Takes over another finetuner's weights and optimizer state (in place)."""
        self.model.load_state_dict(other.model.state_dict())
        self.opt.load_state_dict(other.opt.state_dict())
        self.steps = other.steps
        self.labelled = set(other.labelled)

    def state_dict(self) -> dict:
        return {
            "model": self.model.state_dict(),
            "optim": self.opt.state_dict(),
            "steps": self.steps,
            "labelled": sorted(self.labelled),
        }

    def load_state_dict(self, d: dict) -> None:
        self.model.load_state_dict(d["model"])
        self.opt.load_state_dict(d["optim"])
        self.steps = d["steps"]
        self.labelled = {tuple(x) for x in d.get("labelled", [])}


def round_labels(
    labels: list[Label], n_new: int, budget: int | None, seed: int, round_index: int
) -> list[Label]:
    """The labels one finetune round trains on: all of ``labels`` when ``budget`` is None
    or not exceeded (the paper's epoch over all labels so far); otherwise the ``n_new``
    newest labels plus older ones drawn without replacement (seeded by ``seed`` and
    ``round_index``) up to ``budget`` samples (the newest alone when they reach it)."""
    if budget is None or len(labels) <= budget:
        return list(labels)
    n_new = min(n_new, len(labels))
    old, new = labels[: len(labels) - n_new], labels[len(labels) - n_new :]
    if len(new) >= budget:
        return list(new[-budget:])
    rng = np.random.default_rng([seed, round_index])
    pick = np.sort(rng.choice(len(old), size=budget - len(new), replace=False))
    return [old[i] for i in pick] + list(new)
