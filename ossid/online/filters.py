"""The filters of the label pipeline: what a pose must pass to become a pseudo-label
(``adapt.accept``).

Each filter gives a verdict; :func:`verdicts` returns them all (the loop's record keeps them,
so no analysis has to re-derive them) and a pose is accepted when every one holds:

- ``bar``: the thresholded pose quantity (``accept.quantity``: confidence, score, or joint:
  confidence and score) above its bar (``full_frame_threshold`` for a full-frame search);
- ``colour``: the colour agreement above ``accept.colour`` (when set);
- ``support``: at most ``accept.support`` of the posed model behind the support plane
  (when set; the share is returned, the plane fitted once per frame by ``LoopPose``).

The label's own filter, ``min_px`` (its visible mask keeps ``accept.min_px`` pixels), is
applied where the label is rendered (:class:`ossid.online.labels.Labeler`); the frame's
overlap rule is the resolver's (:mod:`ossid.online.resolver`).
"""

from __future__ import annotations

from ossid.online.config import AcceptConfig

__all__ = ["accepts", "bar_passes", "verdicts"]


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
    out = {"bar": bar_passes(cfg, confidence, score, full_frame)}
    if cfg.colour is not None:
        out["colour"] = appearance > cfg.colour
    below = None
    if cfg.support is not None:
        below = pose.support_below(o, obj_id, T_cam_obj, cfg.support_margin_m)
        out["support"] = below <= cfg.support
    return out, below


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
    if cfg.colour is not None and not appearance > cfg.colour:
        return False
    if cfg.support is not None and not below <= cfg.support:
        return False
    return bar_passes(cfg, confidence, score, full_frame)
