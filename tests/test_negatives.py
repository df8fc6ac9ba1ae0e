"""Template negatives in rounds (``adapt.rounds.negatives``): per label, templates of other
objects of the bank shown with the label's frame, trained not to fire on its box."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import torch

from ossid.common import rle
from ossid.detection import TemplateDetector, negative_loss
from ossid.online import FinetuneConfig, Finetuner, Label
from ossid.online.config import RoundsConfig
from sim.configlib import ConfigError

H, W = 96, 128


class Bank:
    """Templates of ``objects``: object o's view v a fixed random image (seeded by o) plus
    v / 10; its first pixel o + v / 10 (to read back which object a template is)."""

    def __init__(self, objects, views=3):
        self.objs, self.views = list(objects), views

    def objects(self):
        return list(self.objs)

    def count(self, obj_id):
        return self.views

    def tensor(self, obj_id, index):
        t = torch.rand(4, 64, 64, generator=torch.Generator().manual_seed(obj_id)) + index / 10
        t[0, 0, 0] = obj_id + index / 10
        return t


def frames(scene_id, im_id):
    return np.random.default_rng(im_id).integers(0, 255, (H, W, 3), dtype=np.uint8)


def label(im_id, obj_id=1):
    m = np.zeros((H, W), bool)
    m[20:50, 30:70] = True
    return Label(im_id, 0, im_id, obj_id, [30.0, 20.0, 70.0, 50.0], rle(m), 0)


def finetuner(negatives, objects=(1, 2, 3), seed=0):
    torch.manual_seed(seed)
    model = TemplateDetector()
    cfg = FinetuneConfig(batch=2, scale=1.0, photometric=False, negatives=negatives)
    return Finetuner(model, frames, Bank(objects), cfg)


def test_negatives_are_other_objects_templates_on_the_label_s_frame_and_box():
    ft = finetuner(2)
    batch = [label(0), label(1)]
    gen = torch.Generator().manual_seed(0)
    items = [ft._item(lb, gen) for lb in batch]
    scenes, temps, boxes = ft.negative_samples(batch, items, gen)
    assert scenes.shape == (4, 3, H, W) and temps.shape == (4, 4, 64, 64)
    # each of a label's negatives shows its frame and box, with a template of object 2 or 3
    for k in range(4):
        assert torch.equal(scenes[k], items[k // 2][0])
        assert torch.equal(boxes[k], items[k // 2][2])
        obj = int(temps[k, 0, 0, 0])
        assert obj in (2, 3)
    # a bank of the label's object alone gives none
    alone = finetuner(2, objects=(1,))
    assert alone.negative_samples(batch, items, gen) is None


def test_a_round_with_negatives_adds_their_loss_and_off_adds_none():
    on, off = finetuner(1), finetuner(0)
    labels = [label(0), label(1)]
    assert "negative" in on.epoch(labels, 0) and "negative" not in off.epoch(labels, 0)


def test_the_negative_loss_is_the_loss_of_the_drawn_negatives_at_the_round_s_start():
    """One batch: the round's ``negative`` term equals negative_loss of the negatives drawn
    the same way (the round's seeded generator), on the weights before the step."""
    ft = finetuner(2)
    before = copy.deepcopy(ft.model).eval()
    labels = [label(0), label(1)]
    got = ft.epoch(labels, 3)["negative"]
    gen = torch.Generator().manual_seed(ft.cfg.seed * 1_000_003 + 3)
    order = torch.randperm(2, generator=gen).tolist()
    batch = [labels[i] for i in order]
    items = [ft._item(lb, gen) for lb in batch]
    scenes, temps, boxes = ft.negative_samples(batch, items, gen)
    before.train()
    want = negative_loss(before(scenes, temps), boxes)
    assert got == pytest.approx(float(want.detach()), rel=1e-5)
    assert got > 0


def test_a_negative_count_below_zero_is_refused():
    with pytest.raises(ConfigError):
        RoundsConfig(negatives=-1).validate()
