"""The online loop's state: what it records per target (:class:`TargetRecord`), what a
resumed run needs (:class:`LoopState`), and its checkpoint (:func:`save_state`,
:func:`load_state`; written atomically, read with ``weights_only=True``)."""

from __future__ import annotations

import logging
from dataclasses import asdict, dataclass, field
from pathlib import Path

import torch

from ossid.online.finetune import Finetuner
from ossid.online.labels import Label
from sim.atomic import atomic_torch_save

__all__ = ["LoopState", "TargetRecord", "load_state", "save_state"]

log = logging.getLogger(__name__)


@dataclass
class TargetRecord:
    """What the loop output for one (frame, object) target, before training on its frame:
    the top-1 detection (``box`` [x0, y0, x1, y1] pixels, ``score``, ``mask_rle`` COCO RLE),
    the pose (``R``, ``t_mm``, ``pose_score``, ``pose_confidence``, ``pose_appearance``: the
    colour agreement; None without one), whether a label was made,
    and seconds spent (detector, pose, finetune charged to this target)."""

    frame: int
    scene_id: int
    im_id: int
    obj_id: int
    box: list[float] | None = None
    score: float = 0.0
    mask_rle: dict | None = None
    R: list[float] | None = None
    t_mm: list[float] | None = None
    pose_score: float | None = None
    pose_confidence: float | None = None
    pose_appearance: float | None = None
    # the share of the posed model behind the frame's support plane (``accept.support``
    # set; None otherwise)
    pose_below: float | None = None
    pose_cached: bool = False
    # with ``crop.cascade``: which search answered ("top": the top box's, "region": the
    # whole region's after the top box's pose failed a filter); None without
    cascade: str | None = None
    # detected by the pretrained weights (``policy.min_object_labels``: too few of the object's
    # labels trained yet)
    pretrained_detector: bool = False
    labelled: bool = False
    # each filter's verdict on its own pose (ossid.online.filters: bar, colour, support; and
    # min_px where the label was rendered; own_overlap where ``resolve.own`` judged it);
    # None: no pose judged
    verdicts: dict | None = None
    # a carried candidate (``adapt.carry``): its source [scene_id, im_id, target index], the
    # carried pose (refined; ``carry_R`` row-major, ``carry_t_mm``) and its verdicts (the
    # filters with ``carry.filters``, min_px (with ``carry.min_visib``: the visible share too),
    # overlap: the frame resolver's)
    carry_source: list[int] | None = None
    carry_R: list[float] | None = None
    carry_t_mm: list[float] | None = None
    carry_verdicts: dict | None = None
    # its label (own, with ``resolve.own``, or carried) was dropped by the frame resolver
    conflict_dropped: bool = False
    # its label is the carried pose's (R and t_mm stay the target's own pose)
    carried: bool = False
    label_box: list[float] | None = None
    round: int = 0  # finetune rounds completed before this target
    t_detector: float = 0.0
    t_pose: float = 0.0
    t_finetune: float = 0.0


@dataclass
class LoopState:
    """Everything a resumed run needs (saved after every finetune round)."""

    next_target: int = 0
    records: list[TargetRecord] = field(default_factory=list)
    labels: list[Label] = field(default_factory=list)
    new_labels: int = 0
    rounds: int = 0
    round_log: list[dict] = field(default_factory=list)
    # the first this many of ``labels`` are the ones the current weights were trained on
    trained_labels: int = 0

    def trained_counts(self) -> dict[int, int]:
        """Per object id: how many of its labels the current weights were trained on."""
        counts: dict[int, int] = {}
        for lb in self.labels[: self.trained_labels]:
            counts[lb.obj_id] = counts.get(lb.obj_id, 0) + 1
        return counts


def save_state(
    path: Path, state: LoopState, finetuner: Finetuner | None, extra: dict | None = None
) -> None:
    """Writes ``state`` (and the finetuner's model and optimizer, and ``extra``: plain
    values) atomically to ``path``, for :func:`load_state`."""
    blob = {
        "state": {
            "next_target": state.next_target,
            "records": [asdict(r) for r in state.records],
            "labels": [lb.to_dict() for lb in state.labels],
            "new_labels": state.new_labels,
            "rounds": state.rounds,
            "round_log": state.round_log,
            "trained_labels": state.trained_labels,
        },
        "finetuner": finetuner.state_dict() if finetuner else None,
        "extra": extra or {},
    }
    atomic_torch_save(blob, path)


def load_state(path: Path, finetuner: Finetuner | None) -> tuple[LoopState, dict]:
    """The state saved by :func:`save_state` (the finetuner restored in place) and its extra."""
    blob = torch.load(path, map_location="cpu", weights_only=True)
    s = blob["state"]
    if finetuner is not None and blob["finetuner"] is not None:
        finetuner.load_state_dict(blob["finetuner"])
    log.info("resuming %s at target %d (round %d)", path, s["next_target"], s["rounds"])
    state = LoopState(
        next_target=s["next_target"],
        records=[TargetRecord(**r) for r in s["records"]],
        labels=[Label.from_dict(d) for d in s["labels"]],
        new_labels=s["new_labels"],
        rounds=s["rounds"],
        round_log=s["round_log"],
        trained_labels=s.get("trained_labels", 0),
    )
    return state, blob.get("extra", {})
