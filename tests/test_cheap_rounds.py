"""Cheap finetune rounds (ossid/online/finetune.py): label windows, frozen stages, the batch
losses of mixed whole frames and windows, bfloat16."""

import pytest
import torch

from ossid.detection import TemplateDetector, detection_loss
from ossid.online import (
    FinetuneConfig,
    batch_losses,
    freeze_backbone,
    label_window,
    window_item,
)
from ossid.online.config import RoundsConfig
from sim.configlib import ConfigError


@pytest.mark.parametrize("seed", range(20))
def test_a_label_window_holds_its_box_on_the_cell_grid(seed):
    gen = torch.Generator().manual_seed(seed)
    x0, y0 = (
        float(torch.randint(0, 250, (1,), generator=gen)),
        float(torch.randint(0, 170, (1,), generator=gen)),
    )
    box = torch.tensor([x0, y0, x0 + 50.5, y0 + 61.0])
    top, left, h, w = label_window(box, (240, 320), 160, gen)
    assert (h, w) == (160, 160)
    assert top % 16 == 0 and left % 16 == 0
    assert 0 <= top and top + h <= 240 and 0 <= left and left + w <= 320
    assert left <= box[0] and box[2] <= left + w and top <= box[1] and box[3] <= top + h


def test_a_window_grows_for_a_large_box_and_stops_at_the_frame():
    gen = torch.Generator().manual_seed(0)
    top, left, h, w = label_window(torch.tensor([10.0, 20.0, 200.0, 90.0]), (240, 320), 160, gen)
    assert w == 224 and h == 160  # 190 px + a cell each side, on the grid
    assert left <= 10 and 200 <= left + w and top <= 20 and 90 <= top + h
    assert label_window(torch.tensor([0.0, 0.0, 320.0, 240.0]), (240, 320), 160, gen) == (
        0,
        0,
        240,
        320,
    )


def test_the_corner_is_drawn_among_the_windows_that_hold_the_box():
    """A 20 px box at x 100..120 in a 160 px window: corners 0..96 on the 16 px grid hold it
    (0, 16, ..., 96: seven), and every one of them is drawn."""
    gen = torch.Generator().manual_seed(0)
    seen = {
        label_window(torch.tensor([100.0, 100.0, 120.0, 120.0]), (240, 320), 160, gen)[1]
        for _ in range(400)
    }
    assert seen == {0, 16, 32, 48, 64, 80, 96}


def test_a_window_item_keeps_the_box_on_the_mask():
    h, w = 240, 320
    m = torch.zeros(h, w, dtype=torch.bool)
    m[150:190, 250:300] = True
    img = torch.rand(3, h, w)
    box = torch.tensor([250.0, 150.0, 300.0, 190.0])
    gen = torch.Generator().manual_seed(3)
    cut, _, b, mc = window_item((img, torch.rand(4, 8, 8), box, m), 160, gen)
    ys, xs = torch.nonzero(mc, as_tuple=True)
    assert torch.equal(b, torch.tensor([xs.min(), ys.min(), xs.max() + 1, ys.max() + 1]).float())
    assert mc.sum() == m.sum()  # the whole object inside
    top, left = int(box[1] - b[1]), int(box[0] - b[0])
    assert torch.equal(cut, img[:, top : top + 160, left : left + 160])


def _items(n, gen, side=30):
    """n samples of 96 x 128 frames, a box of about ``side`` px each (every window of 64 px
    holds it when side <= 32)."""
    out = []
    for k in range(n):
        m = torch.zeros(96, 128, dtype=torch.bool)
        y0, x0 = 20 + 4 * k, 30 + 8 * k
        m[y0 : y0 + side - 2 * k, x0 : x0 + side] = True
        box = torch.tensor([x0, y0, x0 + side, y0 + side - 2 * k]).float()
        out.append(
            (torch.rand(3, 96, 128, generator=gen), torch.rand(4, 64, 64, generator=gen), box, m)
        )
    return out


def test_whole_frame_batch_losses_are_the_detection_loss():
    torch.manual_seed(0)
    model = TemplateDetector()
    items = _items(3, torch.Generator().manual_seed(0))
    got = batch_losses(model, items, FinetuneConfig(), torch.Generator())
    scenes, templates, boxes, masks = (torch.stack(x) for x in zip(*items))
    want = detection_loss(model(scenes, templates), boxes, masks)
    for k in want:
        assert torch.equal(got[k], want[k])


def test_mixed_batch_losses_weight_each_group_by_its_samples():
    """One whole frame and two windows: each term is 1/3 the whole frame's plus 2/3 the
    windows' (computed here from the cut samples)."""
    torch.manual_seed(0)
    model = TemplateDetector()
    items = _items(3, torch.Generator().manual_seed(1))
    cfg = FinetuneConfig(window=64, full_frames=1)
    got = batch_losses(model, items, cfg, torch.Generator().manual_seed(5))
    gen = torch.Generator().manual_seed(5)
    cut = [window_item(it, 64, gen) for it in items[1:]]
    assert all(c[0].shape == (3, 64, 64) for c in cut)
    parts = []
    for g in (items[:1], cut):
        s, t, b, m = (torch.stack(x) for x in zip(*g))
        parts.append(detection_loss(model(s, t), b, m))
    for k in got:
        torch.testing.assert_close(got[k], parts[0][k] / 3 + parts[1][k] * 2 / 3)


def test_frozen_stages_get_no_gradient_and_the_rest_do():
    torch.manual_seed(0)
    model = TemplateDetector()
    freeze_backbone(model, 2)
    items = _items(2, torch.Generator().manual_seed(2))
    batch_losses(model, items, FinetuneConfig(window=64), torch.Generator())["total"].backward()
    for name, p in model.named_parameters():
        frozen = name.startswith(("stem.", "s4."))
        assert (p.grad is None) == frozen, name
    assert not any(p.requires_grad for p in model.s4.parameters())


def test_bf16_losses_are_float32_and_near_the_float32_ones():
    torch.manual_seed(0)
    model = TemplateDetector()
    items = _items(2, torch.Generator().manual_seed(4))
    a = batch_losses(model, items, FinetuneConfig(), torch.Generator())
    b = batch_losses(model, items, FinetuneConfig(bf16=True), torch.Generator())
    for k in a:
        assert b[k].dtype == torch.float32
        assert float(b[k].detach()) == pytest.approx(float(a[k].detach()), rel=0.05, abs=1e-3), k


@pytest.mark.parametrize(
    "key, value",
    [("window", 40), ("window", 16), ("full_frames", -1), ("freeze_at", 3)],
)
def test_bad_round_settings_are_refused_naming_the_key(key, value):
    with pytest.raises(ConfigError, match=key):
        RoundsConfig(**{key: value}).validate()
