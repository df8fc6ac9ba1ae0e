"""The detector finetuner of the online loop (its labels: :mod:`ossid.online.labels`).

Finetuning is OSSID's: a pass over the round's labels (``adapt.rounds``), batch 8,
Adam with AMSGrad, lr 1e-3, weight decay 1e-6, optimizer state kept between rounds, frames
resized to the detector's input scale, the pretraining's photometric augmentation; every
draw seeded by (seed, round) so a resumed run repeats it exactly. With ``mask_crop`` the
mask head trains in a window around each label only (:func:`windowed_forward`).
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


@dataclass(frozen=True)
class FinetuneConfig:
    batch: int = 8
    lr: float = 1e-3
    weight_decay: float = 1e-6
    scale: float = 0.5  # frames resized to the detector's input scale
    seed: int = 0
    photometric: bool = True
    # the mask head trained on each label's box enlarged this many times only (None: the
    # whole frame); see :func:`windowed_forward`
    mask_crop: float | None = None
    # samples as windows of this many input pixels a side around their label (None: whole
    # frames), the first ``full_frames`` of each batch still whole (the frame's background
    # and other objects as negatives); see :func:`label_window`
    window: int | None = None
    full_frames: int = 1
    # the scene backbone's first stages frozen: 1 the stem, 2 the stem and the stride-4
    # block (Detectron2's freeze_at); 0 none
    freeze_at: int = 0
    # the forward and backward under bfloat16 autocast (the CPU's AVX-512 BF16)
    bf16: bool = False
    # template negatives: per label, this many templates of other objects (drawn from every
    # object the bank holds) shown with the label's whole frame must not fire on its box
    # (:func:`ossid.detection.negative_loss`): what the label proves about other objects;
    # 0: none
    negatives: int = 0


#: the logit the mask outside a label's window is held at: background, with no gradient
OUTSIDE_LOGIT = -30.0


def mask_windows(boxes: torch.Tensor, enlarge: float, hw: tuple[int, int], stride: int = 4):
    """Per box ``[x0, y0, x1, y1]`` (input pixels, (B, 4)): its window on the stride-``stride``
    mask grid of size ``hw``, the box enlarged ``enlarge`` times about its centre, as
    ``(y0, y1, x0, x1)`` cell indices (end exclusive, clipped, at least one cell)."""
    h, w = hw
    out = []
    for x0, y0, x1, y1 in boxes.tolist():
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        hw_x, hw_y = (x1 - x0) * enlarge / 2, (y1 - y0) * enlarge / 2
        a = min(max(int(math.floor((cy - hw_y) / stride)), 0), h - 1)
        b = max(min(int(math.ceil((cy + hw_y) / stride)), h), a + 1)
        c = min(max(int(math.floor((cx - hw_x) / stride)), 0), w - 1)
        d = max(min(int(math.ceil((cx + hw_x) / stride)), w), c + 1)
        out.append((a, b, c, d))
    return out


def windowed_forward(
    model: TemplateDetector,
    scenes: torch.Tensor,
    templates: torch.Tensor,
    boxes: torch.Tensor,
    enlarge: float,
) -> dict[str, torch.Tensor]:
    """The training forward with the mask head (the costliest part of a step: it runs at
    stride 4) evaluated only in each sample's window (:func:`mask_windows`); the mask logits
    outside it are :data:`OUTSIDE_LOGIT`, a constant (no loss worth counting on a background
    pixel, no gradient). Inside the window the logits equal the full head's exactly: each
    window is cut one cell wider where the image goes on (the head's 3x3 convolution sees
    the same neighbours) and that border dropped. Shapes as :meth:`TemplateDetector.forward`."""
    f4, f8 = model.scene_features(scenes)
    out = model.heads(f4, f8, model.encode_templates(templates), with_mask=False, with_fused=True)
    fused = out.pop("fused")
    h4, w4 = f4.shape[-2:]
    up = F.interpolate(fused, size=(h4, w4), mode="bilinear", align_corners=False)
    x = torch.cat([up, f4], 1)
    full = torch.full((len(scenes), h4, w4), OUTSIDE_LOGIT, dtype=x.dtype)
    for i, (a, b, c, d) in enumerate(mask_windows(boxes, enlarge, (h4, w4))):
        a1, b1, c1, d1 = max(a - 1, 0), min(b + 1, h4), max(c - 1, 0), min(d + 1, w4)
        logits = model.mask_up(x[i : i + 1, :, a1:b1, c1:d1])[0, 0]
        full[i, a:b, c:d] = logits[a - a1 : a - a1 + b - a, c - c1 : c - c1 + d - c]
    out["mask"] = full
    return out


def label_window(
    box: torch.Tensor, hw: tuple[int, int], size: int, gen: torch.Generator, step: int = 16
) -> tuple[int, int, int, int]:
    """A training window ``(y0, x0, h, w)`` (input pixels) for a label whose box ``[x0, y0,
    x1, y1]`` lies in a frame of size ``hw``: ``size`` a side (more where the box is larger,
    the box plus a cell each side; at most the frame), its corner on the ``step`` grid (the
    detector's stride: cells keep their place) drawn by ``gen`` among the corners whose
    window holds the whole box (the nearest one when none does)."""
    h, w = hw
    x0, y0, x1, y1 = (float(v) for v in box)

    def side(lo: float, hi: float, n: int) -> tuple[int, int]:
        need = math.ceil((hi - lo + 2 * step) / step) * step
        length = min(n - n % step if n % step else n, max(size, need))
        last = (n - length) // step  # corners on the grid: 0 .. last steps
        first_ok = max(0, math.ceil((hi - length) / step))
        last_ok = min(last, math.floor(lo / step))
        if first_ok > last_ok:  # no corner holds the box: the one nearest to centring it
            c = round(((lo + hi) / 2 - length / 2) / step)
            first_ok = last_ok = min(max(c, 0), last)
        k = first_ok + int(torch.randint(last_ok - first_ok + 1, (1,), generator=gen))
        return k * step, length

    top, hh = side(y0, y1, h)
    left, ww = side(x0, x1, w)
    return top, left, hh, ww


def freeze_backbone(model: TemplateDetector, freeze_at: int) -> None:
    """Stops the gradients of the scene backbone's first ``freeze_at`` stages (1: the stem, 2:
    and the stride-4 block); their weights stay as pretrained."""
    for stage in (model.stem, model.s4)[:freeze_at]:
        for p in stage.parameters():
            p.requires_grad_(False)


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
        freeze_backbone(model, cfg.freeze_at)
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
            losses = batch_losses(self.model, items, self.cfg, gen)
            if self.cfg.negatives:
                neg = self.negative_samples(batch, items, gen)
                if neg is not None:
                    with torch.autocast("cpu", torch.bfloat16, enabled=self.cfg.bf16):
                        out = self.model(neg[0], neg[1])
                    out = {k: v.float() for k, v in out.items()}
                    losses["negative"] = negative_loss(out, neg[2])
                    losses["total"] = losses["total"] + losses["negative"]
            self.opt.zero_grad()
            losses["total"].backward()
            self.opt.step()
            self.steps += 1
            for k, v in losses.items():
                sums[k] = sums.get(k, 0.0) + float(v.detach())
        self.model.eval()
        return {k: v / n for k, v in sums.items()}

    def negative_samples(self, batch: list[Label], items: list, gen: torch.Generator):
        """``cfg.negatives`` samples per label of ``batch``: its (augmented) whole frame, a
        template of another object of the bank (object and view drawn by ``gen``) and the
        label's box, stacked as ``(scenes, templates, boxes)``; None without another object."""
        objects = self.bank.objects()
        scenes, temps, boxes = [], [], []
        for lb, (img, _, box, _) in zip(batch, items):
            others = [o for o in objects if o != lb.obj_id]
            for _ in range(self.cfg.negatives if others else 0):
                o = others[int(torch.randint(len(others), (1,), generator=gen))]
                view = int(torch.randint(self.bank.count(o), (1,), generator=gen))
                scenes.append(img)
                temps.append(self.bank.tensor(o, view))
                boxes.append(box)
        if not scenes:
            return None
        return torch.stack(scenes), torch.stack(temps), torch.stack(boxes)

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


def batch_losses(
    model: TemplateDetector, items: list, cfg: FinetuneConfig, gen: torch.Generator
) -> dict[str, torch.Tensor]:
    """The losses of one batch of samples ``(frame (3, H, W), template (4, S, S), box (4,)
    input pixels, mask (H, W) bool)``: whole frames, or (``cfg.window``) the first
    ``cfg.full_frames`` whole and the rest cut to their :func:`label_window` (drawn by
    ``gen``), each group its own forward, every term averaged over the groups weighted by
    their samples (one group: exactly its :func:`detection_loss`)."""
    groups = [items]
    if cfg.window is not None:
        k = min(cfg.full_frames, len(items))
        groups = [
            g for g in (items[:k], [window_item(it, cfg.window, gen) for it in items[k:]]) if g
        ]
    total: dict[str, torch.Tensor] = {}
    for g in groups:
        scenes, templates, boxes, masks = (torch.stack(x) for x in zip(*_same_size(g)))
        with torch.autocast("cpu", torch.bfloat16, enabled=cfg.bf16):
            if cfg.mask_crop is None:
                out = model(scenes, templates)
            else:
                out = windowed_forward(model, scenes, templates, boxes, cfg.mask_crop)
        if cfg.bf16:  # the losses in float32
            out = {name: v.float() for name, v in out.items()}
        for name, v in detection_loss(out, boxes, masks).items():
            total[name] = total.get(name, 0.0) + v * (len(g) / len(items))
    return total


def window_item(item, size: int, gen: torch.Generator):
    """One sample cut to its :func:`label_window` of ``size`` (its box shifted into it)."""
    img, template, box, m = item
    top, left, hh, ww = label_window(box, img.shape[1:], size, gen)
    shift = torch.tensor([left, top, left, top], dtype=box.dtype)
    return (
        img[:, top : top + hh, left : left + ww],
        template,
        box - shift,
        m[top : top + hh, left : left + ww],
    )


def _same_size(items: list) -> list:
    """Windows of one batch at one size: each padded (zeros, bottom and right; its mask and
    box unchanged) to the group's largest window."""
    h = max(it[0].shape[1] for it in items)
    w = max(it[0].shape[2] for it in items)
    out = []
    for img, template, box, m in items:
        dh, dw = h - img.shape[1], w - img.shape[2]
        if dh or dw:
            img = F.pad(img, (0, dw, 0, dh))
            m = F.pad(m, (0, dw, 0, dh))
        out.append((img, template, box, m))
    return out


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
