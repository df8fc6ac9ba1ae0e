"""The frame resolver of the label pipeline: one pixel belongs to one object
(``adapt.resolve``).

At a frame end, the frame's labels are admitted in rank order: its own labels first (the
poses found in this frame), then the labels carried into it (:mod:`ossid.online.sources`),
in turn. A carried label whose visible mask overlaps an admitted label of the frame by
``resolve.overlap`` of the smaller mask or more (intersection over the smaller: a small
object's pose inside a larger neighbour's mask is caught, which IoU would miss) is dropped:
a pose found in this frame outranks one carried into it.

With ``resolve.own``, the frame's own labels are first judged against each other
(:func:`resolve_own`): in the order of their poses' scores, best first, one that overlaps a
kept own label by ``resolve.own`` or more is dropped. Two correct poses cannot both see one
pixel, so one of the two is on the wrong object; without a target list it is most often the
pose of an inventory object the frame does not show, fitted onto a shown one (issue 38).

:func:`resolve_frame_own` applies that rule to the loop's state at a frame end; the carried
labels meet a :class:`FrameResolver` in :func:`ossid.online.carry.carry_frame_labels`.

Uses only the labels' own masks, never ground truth.
"""

from __future__ import annotations

import numpy as np

from ossid.common import unrle

__all__ = [
    "FrameResolver",
    "frame_own_labels",
    "mask_overlap",
    "resolve_frame_own",
    "resolve_own",
]


def mask_overlap(a: np.ndarray, b: np.ndarray) -> float:
    """Intersection over the smaller of two (H, W) bool masks (0 when one is empty)."""
    smaller = min(int(a.sum()), int(b.sum()))
    return float(np.logical_and(a, b).sum() / smaller) if smaller else 0.0


class FrameResolver:
    """One frame's admitted label masks; ``overlap`` None admits every label unchecked."""

    def __init__(self, overlap: float | None, own_masks=()):
        """``own_masks``: the frame's own labels' (H, W) bool masks, admitted first."""
        self.overlap = overlap
        self.kept: list[np.ndarray] = list(own_masks) if overlap is not None else []

    def admit(self, mask: np.ndarray) -> bool:
        """Whether a carried label of (H, W) bool ``mask`` claims no admitted label's pixels
        (then it is admitted, and later ones are checked against it too)."""
        if self.overlap is None:
            return True
        if any(mask_overlap(mask, m) >= self.overlap for m in self.kept):
            return False
        self.kept.append(mask)
        return True


def resolve_own(masks, scores, overlap: float) -> list[bool]:
    """Which of a frame's own labels are kept: ``masks`` their (H, W) bool visible masks,
    ``scores`` their poses' scores (higher is better). In score order (ties: the earlier
    first), a label whose mask overlaps an already kept one by ``overlap`` of the smaller
    mask or more (:func:`mask_overlap`) is dropped. Returns one bool per label, in order."""
    keep = [False] * len(masks)
    kept: list[np.ndarray] = []
    for i in sorted(range(len(masks)), key=lambda i: (-scores[i], i)):
        if not any(mask_overlap(masks[i], m) >= overlap for m in kept):
            keep[i] = True
            kept.append(masks[i])
    return keep


def frame_own_labels(state) -> list[tuple[object, object]]:
    """The (record, label) pairs of the last frame's own labels, in target order: the frame's
    records (the last ones of ``state.records``) that hold an own (not carried) label, each
    with the label of ``state.labels`` made for its target (``Label.frame`` is the target's
    index, ``TargetRecord.frame``)."""
    last = state.records[-1]
    recs = []
    for r in reversed(state.records):
        if (r.scene_id, r.im_id) != (last.scene_id, last.im_id):
            break
        if r.own_label:
            recs.append(r)
    recs.reverse()
    by_target = {lb.frame: lb for lb in state.labels[len(state.labels) - len(recs) :]}
    missing = [r.frame for r in recs if r.frame not in by_target]
    if missing:
        raise ValueError(f"targets {missing} are labelled but their labels are not the last")
    return [(r, by_target[r.frame]) for r in recs]


def resolve_frame_own(state, overlap: float) -> list[np.ndarray]:
    """At a frame end, before labels are carried into it: the frame's own labels judged
    against each other (:func:`resolve_own`, ranked by pose score). A dropped label leaves
    ``state.labels`` (the others keep their order); its record is unlabelled, with the
    verdict ``own_overlap`` False and ``conflict_dropped``, so it is no source of carried
    labels. Returns the kept labels' masks, (H, W) bool each, in ``state.labels``' order
    (the frame resolver of the carried labels takes them instead of decoding them again)."""
    pairs = frame_own_labels(state)
    masks = [unrle(lb.mask_rle).astype(bool) for _, lb in pairs]
    if len(pairs) < 2:
        return masks
    keep = resolve_own(masks, [r.pose.score for r, _ in pairs], overlap)
    if all(keep):
        return masks
    dropped = {id(lb) for (_, lb), kept in zip(pairs, keep) if not kept}
    state.labels[:] = [lb for lb in state.labels if id(lb) not in dropped]
    for (r, _), kept in zip(pairs, keep):
        r.pose.verdicts = {**(r.pose.verdicts or {}), "own_overlap": kept}
        if not kept:
            r.labelled, r.label_box, r.conflict_dropped = False, None, True
            state.new_labels -= 1
    return [m for m, kept in zip(masks, keep) if kept]
