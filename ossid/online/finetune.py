"""The detector finetuner of the online loop (its labels: :mod:`ossid.online.labels`).

Finetuning is OSSID's: one epoch over all labels so far, batch 8,
Adam with AMSGrad, lr 1e-4, weight decay 1e-6, optimizer state kept between rounds, frames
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
from ossid.detection import (
    PhotometricConfig,
    TemplateDetector,
    detection_loss,
    negative_loss,
    photometric,
)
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
    # distillation against forgetting (learning without forgetting, Li & Hoiem 2016): per
    # label, this many other objects of the same frame that have no label are trained to
    # keep the pretrained detector's outputs (objectness and centre heatmap); 0: off
    distill: int = 0
    distill_weight: float = 1.0
    # the learning rate rises linearly from lr / warmup_steps to lr over the first this
    # many optimizer steps (fresh Adam's first steps move every weight by ~lr); 0: off
    warmup_steps: int = 0
    # which parameters train: "all", or "heads" (the fusion and prediction heads; the scene
    # and template encoders stay as pretrained)
    train: str = "all"
    # template negatives: per label, this many other objects of its frame (or, when it has
    # none, of the stream) whose templates must *not* fire on the label's box (objectness
    # and heatmap 0 at its positive cells): only what the label itself proves; 0: off
    negatives: int = 0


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

    def __init__(
        self,
        model: TemplateDetector,
        frames,
        bank: TemplateBank,
        cfg: FinetuneConfig,
        replay: ReplaySource | None = None,
        frame_objects=None,
    ):
        """``frame_objects(scene_id, im_id)``: the object ids the frame's test targets name
        (what BOP gives a method; no ground truth), for distillation."""
        self.model, self.frames, self.bank, self.cfg = model, frames, bank, cfg
        self.replay, self.frame_objects = replay, frame_objects
        self.teacher = None
        if cfg.distill > 0:
            if frame_objects is None:
                raise ValueError("distillation needs frame_objects (the frames' target objects)")
            self.teacher = copy.deepcopy(model).eval().requires_grad_(False)
        if cfg.train not in ("all", "heads"):
            raise ValueError(f"train: {cfg.train!r} is not 'all' or 'heads'")
        if cfg.negatives > 0 and frame_objects is None:
            raise ValueError("template negatives need frame_objects (the frames' target objects)")
        self.labelled: set[tuple[int, int, int]] = set()  # (scene, image, object) trained on
        self.opt = torch.optim.Adam(
            trained_parameters(model, cfg.train),
            lr=cfg.lr,
            weight_decay=cfg.weight_decay,
            amsgrad=True,
        )
        self.steps = 0
        self.base_lr = cfg.lr
        # the resized frames of recent labels: every round draws old labels again, and
        # reading and resizing a frame costs more than its training step's data
        self.frame_cache = FrameCache(FRAME_CACHE_FRAMES)

    def set_lr(self, lr: float) -> None:
        self.base_lr = lr
        self._apply_lr()

    def _apply_lr(self) -> None:
        """The optimizer's lr for the next step: ``base_lr``, ramped during warm-up."""
        w = self.cfg.warmup_steps
        lr = self.base_lr * min(1.0, (self.steps + 1) / w) if w > 0 else self.base_lr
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
        self.labelled.update((lb.scene_id, lb.im_id, lb.obj_id) for lb in labels)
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
            batch = [pool[i] for i in order[b * self.cfg.batch : (b + 1) * self.cfg.batch]]
            items = [
                self._item(entry, gen) if kind == "label" else self._replay_item(entry, gen, size)
                for kind, entry in batch
            ]
            scenes, templates, boxes, masks = (torch.stack(x) for x in zip(*items))
            losses = detection_loss(self.model(scenes, templates), boxes, masks)
            total = losses["total"]
            if self.teacher is not None:
                companions = self._companions(batch, scenes, gen)
                if companions is not None:
                    losses["distill"] = self._distill_loss(*companions)
                    total = total + self.cfg.distill_weight * losses["distill"]
            if self.cfg.negatives > 0:
                neg = self._negatives(batch, scenes, boxes, gen)
                if neg is not None:
                    losses["negative"] = negative_loss(self.model(neg[0], neg[1]), neg[2])
                    total = total + losses["negative"]
            self._apply_lr()
            self.opt.zero_grad()
            total.backward()
            self.opt.step()
            self.steps += 1
            for k, v in losses.items():
                sums[k] = sums.get(k, 0.0) + float(v.detach())
        self.model.eval()
        return {k: v / n for k, v in sums.items()}

    def _companions(self, batch, scenes: torch.Tensor, gen: torch.Generator):
        """For each label of ``batch``: ``cfg.distill`` (image, template) pairs of the same
        augmented image and an unlabelled object of its frame (a random one of its
        templates); None when no label's frame has one."""
        imgs, temps = [], []
        for j, (kind, lb) in enumerate(batch):
            if kind != "label":
                continue
            others = [
                o
                for o in self.frame_objects(lb.scene_id, lb.im_id)
                if o != lb.obj_id and (lb.scene_id, lb.im_id, o) not in self.labelled
            ]
            for t in self._random_templates(others, self.cfg.distill, gen):
                imgs.append(scenes[j])
                temps.append(t)
        if not imgs:
            return None
        return torch.stack(imgs), torch.stack(temps)

    def _random_templates(self, objects: list[int], n: int, gen: torch.Generator) -> list:
        """``n`` training templates, each of a seeded random one of ``objects`` (a random one
        of its templates); none when ``objects`` is empty."""
        out = []
        for _ in range(n if objects else 0):
            o = objects[int(torch.randint(len(objects), (1,), generator=gen))]
            k = int(torch.randint(self.bank.count(o), (1,), generator=gen))
            out.append(self.bank.tensor(o, k))
        return out

    def _negatives(self, batch, scenes: torch.Tensor, boxes: torch.Tensor, gen: torch.Generator):
        """For each label of ``batch``: ``cfg.negatives`` (image, other object's template,
        label box) triples; None when there is none (no label, or no other object)."""
        imgs, temps, bxs = [], [], []
        everyone = self.bank.objects()
        for j, (kind, lb) in enumerate(batch):
            if kind != "label":
                continue
            others = [o for o in self.frame_objects(lb.scene_id, lb.im_id) if o != lb.obj_id]
            others = others or [o for o in everyone if o != lb.obj_id]
            for t in self._random_templates(others, self.cfg.negatives, gen):
                imgs.append(scenes[j])
                temps.append(t)
                bxs.append(boxes[j])
        if not imgs:
            return None
        return torch.stack(imgs), torch.stack(temps), torch.stack(bxs)

    def _distill_loss(self, scenes: torch.Tensor, templates: torch.Tensor) -> torch.Tensor:
        """The student's objectness (KL divergence from the teacher's cell probabilities) and
        centre heatmap (L1) kept at the pretrained teacher's: summed over cells and averaged
        over samples (the label loss is per sample too: focal loss over its positive cells)."""
        with torch.no_grad():
            t = self.teacher(scenes, templates)
        s = self.model(scenes, templates)
        p_t = torch.sigmoid(t["objectness"])
        kl = F.binary_cross_entropy_with_logits(
            s["objectness"], p_t, reduction="none"
        ) - F.binary_cross_entropy_with_logits(t["objectness"], p_t, reduction="none")
        l1 = (s["heatmap"] - t["heatmap"]).abs()
        return (kl.sum() + l1.sum()) / scenes.shape[0]

    def clone(self) -> Finetuner:
        """An independent copy (model and optimizer) for background training."""
        other = Finetuner.__new__(Finetuner)
        other.__dict__.update(self.__dict__)  # frames, bank, config, replay, teacher: shared
        other.model = copy.deepcopy(self.model)
        other.opt = torch.optim.Adam(
            trained_parameters(other.model, self.cfg.train),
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


def trained_parameters(model: TemplateDetector, which: str) -> list[torch.nn.Parameter]:
    """The parameters a finetune trains: all, or with ``"heads"`` the fusion and prediction
    heads (``fuse``, ``objectness``, ``heatmap``, ``box``, ``mask_up``; the other parameters
    of ``model`` are set not to require gradients)."""
    if which == "all":
        return list(model.parameters())
    heads = ("fuse", "objectness", "heatmap", "box", "mask_up")
    for n, p in model.named_parameters():  # no gradients computed for the frozen encoders
        p.requires_grad_(n.split(".")[0] in heads)
    return [p for n, p in model.named_parameters() if n.split(".")[0] in heads]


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
