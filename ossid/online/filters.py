"""The filters of the label pipeline: what a pose must pass to become a pseudo-label
(``adapt.accept``).

The filters are one table, :data:`CHECKS`: each named check says when it applies (a setting
of ``accept``) and what it asks of a pose's measurements (:class:`PoseMeasures`). The loop
(:func:`verdicts`: every applicable check's verdict, kept in the target's record so no
analysis has to re-derive them), the tests (:func:`accepts`, for measurements already made)
and ``ossid analyze funnel`` (:func:`ossid.analysis.bar_grid`, the same table under other
bars) all read it. A pose is accepted when every verdict holds:

- ``bar``: the thresholded pose quantity (``accept.quantity``: confidence, score, or joint:
  confidence and score) above its bar (``full_frame_threshold`` for a full-frame search);
- ``colour``: the colour agreement above ``accept.colour`` (when set);
- ``support``: at most ``accept.support`` of the posed model behind the support plane
  (when set; the share is measured by ``LoopPose``, which fits the plane once per frame).

The label's own filter, ``min_px`` (its visible mask keeps ``accept.min_px`` pixels), is
applied where the label is rendered (:class:`ossid.online.labels.Labeler`); the frame's
overlap rules are the resolver's (:mod:`ossid.online.resolver`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from ossid.online.config import AcceptConfig

__all__ = ["CHECKS", "Check", "PoseMeasures", "accepts", "bar_passes", "judge", "verdicts"]


@dataclass(frozen=True)
class PoseMeasures:
    """What the filters read of a pose: its depth-agreement ``confidence``, scorer
    ``score``, colour agreement ``appearance``, the share of the model behind the support
    plane (``below``; None: not measured) and whether it was searched on the whole frame
    (``full_frame``)."""

    confidence: float
    score: float
    appearance: float = 1.0
    below: float | None = None
    full_frame: bool = False


@dataclass(frozen=True)
class Check:
    """One named filter: ``applies(accept)`` (whether the settings switch it on) and
    ``passes(accept, measures)``."""

    name: str
    applies: Callable[[AcceptConfig], bool]
    passes: Callable[[AcceptConfig, PoseMeasures], bool]


def bar_passes(
    cfg: AcceptConfig, confidence: float, score: float, full_frame: bool = False
) -> bool:
    """The ``bar`` filter: ``accept.quantity``'s quantity above its bar."""
    bar = cfg.threshold
    if full_frame and cfg.full_frame_threshold is not None:
        bar = cfg.full_frame_threshold
    if cfg.quantity == "confidence":
        return confidence > bar
    if cfg.quantity == "score":
        return score > bar
    return confidence > bar and score > cfg.score_threshold


#: the filters, in the order their verdicts are recorded
CHECKS = (
    Check(
        "bar",
        lambda a: True,
        lambda a, m: bar_passes(a, m.confidence, m.score, m.full_frame),
    ),
    Check("colour", lambda a: a.colour is not None, lambda a, m: m.appearance > a.colour),
    Check(
        "support",
        lambda a: a.support is not None,
        lambda a, m: m.below is not None and m.below <= a.support,
    ),
)


def judge(cfg: AcceptConfig, measures: PoseMeasures) -> dict[str, bool]:
    """Every applicable check's verdict on ``measures``: {name: passed}, in table order."""
    return {c.name: c.passes(cfg, measures) for c in CHECKS if c.applies(cfg)}


def verdicts(
    cfg: AcceptConfig,
    pose,
    o,
    obj_id: int,
    T_cam_obj,
    confidence: float,
    score: float,
    appearance: float,
    full_frame: bool = False,
) -> tuple[dict[str, bool], float | None]:
    """Every filter's verdict on a pose ``T_cam_obj`` ((4, 4), metres) of ``obj_id`` in the
    observation ``o`` (``pose``: the loop's :class:`ossid.online.LoopPose`, which measures
    the support plane), its ``confidence``, ``score`` and colour agreement ``appearance``;
    ``full_frame``: it was searched on the whole frame. Returns ({filter: passed}, the share
    of the model behind the support plane or None without the support filter)."""
    below = None
    if cfg.support is not None:
        below = pose.support_below(o, obj_id, T_cam_obj, cfg.support_margin_m)
    measures = PoseMeasures(confidence, score, appearance, below, full_frame)
    return judge(cfg, measures), below


def accepts(
    cfg: AcceptConfig,
    confidence: float,
    score: float,
    full_frame: bool = False,
    appearance: float = 1.0,
    below: float = 0.0,
) -> bool:
    """Whether a pose of these measurements passes every filter (``appearance`` read only
    with ``accept.colour`` set, ``below``, the share behind the support plane, only with
    ``accept.support``): :func:`verdicts` for measurements already made."""
    return all(judge(cfg, PoseMeasures(confidence, score, appearance, below, full_frame)).values())
