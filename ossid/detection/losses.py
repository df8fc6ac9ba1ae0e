"""Training targets and losses of :mod:`ossid.detection.model`.

Losses follow OSSID's port of DTOID: focal loss on objectness, a box loss (GIoU here), L1 on
the centre heatmap and BCE on the mask. (Inference: :mod:`ossid.detection.inference`.)
"""

from __future__ import annotations

from collections.abc import Callable

import torch
import torch.nn.functional as F

from ossid.detection.model import (
    STRIDE,
    cell_centres,
    decode_boxes,
    giou_loss,
)


def make_targets(
    boxes: torch.Tensor, h16: int, w16: int, radius: float = 1.5
) -> dict[str, torch.Tensor]:
    """Per-location targets for (B, 4) ground-truth boxes ``[x0, y0, x1, y1]`` (pixels).

    ``positive``: cells whose centre lies inside the box and within ``radius`` cells of the
    box centre (centre sampling); ``heatmap``: a Gaussian at the box centre, sigma a sixth of
    the box size (at least half a cell).
    """
    c = cell_centres(h16, w16, boxes.device)  # (h, w, 2)
    ctr = (boxes[:, :2] + boxes[:, 2:]) / 2  # (B, 2)
    wh = (boxes[:, 2:] - boxes[:, :2]).clamp(min=1.0)
    d = c[None] - ctr[:, None, None]  # (B, h, w, 2)
    inside = ((c[None] >= boxes[:, None, None, :2]) & (c[None] <= boxes[:, None, None, 2:])).all(-1)
    near = (d.abs() <= radius * STRIDE).all(-1)
    positive = inside & near
    # always at least the cell holding the centre
    ij = (ctr / STRIDE).floor().long()
    ij[:, 0].clamp_(0, w16 - 1)
    ij[:, 1].clamp_(0, h16 - 1)
    positive[torch.arange(len(boxes)), ij[:, 1], ij[:, 0]] = True
    sigma = (wh / 6).clamp(min=STRIDE / 2)
    heat = torch.exp(-0.5 * ((d / sigma[:, None, None]) ** 2).sum(-1))
    return {"positive": positive, "heatmap": heat}


def focal_loss(
    logits: torch.Tensor,
    target: torch.Tensor,
    alpha: float = 0.25,
    gamma: float = 2.0,
    normaliser: torch.Tensor | None = None,
):
    """Sigmoid focal loss summed, divided by ``normaliser`` (default: the positives, >= 1)."""
    p = torch.sigmoid(logits)
    ce = F.binary_cross_entropy_with_logits(logits, target, reduction="none")
    p_t = p * target + (1 - p) * (1 - target)
    a_t = alpha * target + (1 - alpha) * (1 - target)
    if normaliser is None:
        normaliser = target.sum()
    return (a_t * (1 - p_t) ** gamma * ce).sum() / normaliser.clamp(min=1.0)


def detection_loss(
    out: dict[str, torch.Tensor],
    boxes: torch.Tensor,
    masks: torch.Tensor,
    reduce_sum: Callable[[torch.Tensor], torch.Tensor] | None = None,
) -> dict[str, torch.Tensor]:
    """Losses for one target object per sample: ``boxes`` (B, 4) visible-mask boxes,
    ``masks`` (B, H, W) visible masks (float or bool). Returns each term and ``total``.

    Every term is a sum over the batch divided by a batch-wide count (positive cells, pixels,
    mask pixels). In data-parallel training each process holds a shard of the global batch:
    ``reduce_sum`` (an all-reduce of a small tensor) makes those counts global, so each
    process's losses are its share of the global-batch losses and the shares add up to them
    exactly; the batch-local normalisers of a naive DDP loss would weight samples differently.
    """
    h16, w16 = out["objectness"].shape[-2:]
    tg = make_targets(boxes, h16, w16)
    pos = tg["positive"]
    m = F.interpolate(masks[:, None].float(), size=out["mask"].shape[-2:], mode="area")[:, 0]
    target_m = (m > 0.5).float()
    counts = torch.stack(
        [
            pos.sum().float(),
            torch.tensor(float(tg["heatmap"].numel()), device=pos.device),
            target_m.sum(),
            torch.tensor(float(target_m.numel()), device=pos.device),
        ]
    ).detach()
    if reduce_sum is not None:
        counts = reduce_sum(counts)
    n_pos, n_heat, n_mask_pos, n_mask_px = counts
    l_obj = focal_loss(out["objectness"], pos.float(), normaliser=n_pos)
    l_heat = (out["heatmap"] - tg["heatmap"]).abs().sum() / n_heat
    pred = decode_boxes(out["box_ltrb"])[pos]  # (P, 4)
    target = boxes[:, None, None].expand(-1, h16, w16, -1)[pos]
    l_box = giou_loss(pred, target).sum() / n_pos.clamp(min=1.0)
    # BCE with the object's pixels weighted up to balance the background: an object covers
    # ~1% of a cluttered frame, and unweighted BCE was minimised by predicting no mask at all
    # (seen: mIoU 0 after 4 pretraining epochs).
    n_mask_pos = n_mask_pos.clamp(min=1.0)
    pos_weight = ((n_mask_px - n_mask_pos) / n_mask_pos).clamp(max=100.0)
    l_mask = F.binary_cross_entropy_with_logits(
        out["mask"], target_m, pos_weight=pos_weight, reduction="sum"
    )
    l_mask = l_mask / n_mask_px / (1 + pos_weight).log()  # scale comparable to the other terms
    total = l_obj + l_box + 5.0 * l_heat + l_mask
    for name, v in (("objectness", l_obj), ("box", l_box), ("heatmap", l_heat), ("mask", l_mask)):
        if not torch.isfinite(v):
            raise FloatingPointError(f"non-finite {name} loss: {float(v.detach())}")
    return {"objectness": l_obj, "box": l_box, "heatmap": l_heat, "mask": l_mask, "total": total}


def negative_loss(out: dict[str, torch.Tensor], boxes: torch.Tensor) -> torch.Tensor:
    """The loss of template negatives: per sample, another object's template shown with a
    frame whose ``boxes`` (B, 4) pixels hold a labelled object. That template must not fire
    there: focal loss towards objectness 0 and L1 towards heatmap 0 at the box's positive
    cells (:func:`make_targets`), each averaged over those cells; only what the label proves
    (the rest of the frame may hold the other object)."""
    h16, w16 = out["objectness"].shape[-2:]
    pos = make_targets(boxes, h16, w16)["positive"]
    n = pos.sum().float()
    l_obj = focal_loss(
        out["objectness"][pos], torch.zeros_like(out["objectness"][pos]), normaliser=n
    )
    l_heat = out["heatmap"][pos].abs().sum() / n.clamp(min=1.0)
    return l_obj + 5.0 * l_heat
