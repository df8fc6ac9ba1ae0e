"""The detector finetuner of the online loop (its labels: :mod:`ossid.online.labels`).

Finetuning is OSSID's: one epoch over all labels so far, batch 8,
Adam with AMSGrad, lr 1e-4, weight decay 1e-6, optimizer state kept between rounds, frames
resized to the detector's input scale, the pretraining's photometric augmentation; every
draw seeded by (seed, round) so a resumed run repeats it exactly.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F

from ossid.common import unrle
from ossid.detection import PhotometricConfig, TemplateDetector, detection_loss, photometric
from ossid.online.labels import Label, TemplateBank
from ossid.online.replay import ReplaySource


@dataclass(frozen=True)
class FinetuneConfig:
    batch: int = 8
    lr: float = 1e-4
    weight_decay: float = 1e-6
    scale: float = 0.5  # frames resized to the detector's input scale
    seed: int = 0
    photometric: bool = True


class Finetuner:
    """Finetunes ``model`` in place on labels; ``frames(scene_id, im_id)`` gives the rgb."""

    def __init__(
        self,
        model: TemplateDetector,
        frames,
        bank: TemplateBank,
        cfg: FinetuneConfig,
        replay: ReplaySource | None = None,
    ):
        self.model, self.frames, self.bank, self.cfg = model, frames, bank, cfg
        self.replay = replay
        self.opt = torch.optim.Adam(
            model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay, amsgrad=True
        )
        self.steps = 0

    def set_lr(self, lr: float) -> None:
        for g in self.opt.param_groups:
            g["lr"] = lr

    def _item(self, lb: Label, gen: torch.Generator):
        rgb = self.frames(lb.scene_id, lb.im_id)
        h, w = rgb.shape[:2]
        hi, wi = self._size(h, w)
        img = torch.from_numpy(np.ascontiguousarray(rgb)).permute(2, 0, 1)[None].float() / 255
        img = F.interpolate(
            img, size=(hi, wi), mode="bilinear", align_corners=False, antialias=True
        )[0]
        if self.cfg.photometric:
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

    def _replay_item(self, index: int, gen: torch.Generator, size: tuple[int, int]):
        """A replay sample resized to the stream's finetune input ``size`` (box scaled)."""
        img, template, box, m = self.replay.item(index, gen)
        hi, wi = size
        h, w = img.shape[1:]
        if (h, w) != (hi, wi):
            img = F.interpolate(img[None], size=(hi, wi), mode="bilinear", align_corners=False)[0]
            m = F.interpolate(m[None, None].float(), size=(hi, wi), mode="nearest")[0, 0] > 0.5
            box = box * torch.tensor([wi / w, hi / h, wi / w, hi / h])
        return img, template, box, m

    def epoch(self, labels: list[Label], round_index: int) -> dict:
        """One pass over ``labels`` (and, with a replay source, its draw of pretraining
        samples for this round) in a seeded random order; returns the mean losses."""
        if not labels:
            return {}
        gen = torch.Generator().manual_seed(self.cfg.seed * 1_000_003 + round_index)
        pool = [("label", lb) for lb in labels]
        if self.replay is not None:
            pool += [("replay", i) for i in self.replay.draw(self.cfg.seed, round_index)]
        order = torch.randperm(len(pool), generator=gen).tolist()
        if self.replay is not None:  # the stream's frames share one size
            size = self._size(*self.frames(labels[0].scene_id, labels[0].im_id).shape[:2])
        self.model.train()
        sums: dict[str, float] = {}
        n = math.ceil(len(order) / self.cfg.batch)
        for b in range(n):
            items = [
                self._item(pool[i][1], gen)
                if pool[i][0] == "label"
                else self._replay_item(pool[i][1], gen, size)
                for i in order[b * self.cfg.batch : (b + 1) * self.cfg.batch]
            ]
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
        other = Finetuner(copy.deepcopy(self.model), self.frames, self.bank, self.cfg, self.replay)
        other.opt.load_state_dict(copy.deepcopy(self.opt.state_dict()))
        other.steps = self.steps
        return other

    def adopt(self, other: Finetuner) -> None:
        """Takes over another finetuner's weights and optimizer state (in place)."""
        self.model.load_state_dict(other.model.state_dict())
        self.opt.load_state_dict(other.opt.state_dict())
        self.steps = other.steps

    def state_dict(self) -> dict:
        return {
            "model": self.model.state_dict(),
            "optim": self.opt.state_dict(),
            "steps": self.steps,
        }

    def load_state_dict(self, d: dict) -> None:
        self.model.load_state_dict(d["model"])
        self.opt.load_state_dict(d["optim"])
        self.steps = d["steps"]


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
