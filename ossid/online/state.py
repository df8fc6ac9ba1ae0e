"""The online loop's state: what it records per target (:class:`TargetRecord`, in parts:
detection, pose, carry, timing), what a
resumed run needs (:class:`LoopState`), and its checkpoint (:func:`save_state`,
:func:`load_state`; written atomically, read with ``weights_only=True``)."""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from ossid.online.finetune import Finetuner
from ossid.online.labels import Label
from sim.atomic import atomic_torch_save

__all__ = [
    "RECORD_KEYS",
    "CarryPart",
    "DetectionPart",
    "LoopState",
    "PosePart",
    "TargetRecord",
    "Timing",
    "load_state",
    "pose_lists",
    "pose_matrix",
    "save_state",
]

log = logging.getLogger(__name__)


@dataclass
class DetectionPart:
    """The detector's top-1 answer for a target: ``box`` [x0, y0, x1, y1] pixels (None: no
    detection), its ``score``, its mask (``mask_rle``, COCO RLE) and whether the pretrained
    weights answered (``pretrained``: the object guard, ``policy.min_object_labels``)."""

    box: list[float] | None = None
    score: float = 0.0
    mask_rle: dict | None = None
    pretrained: bool = False


@dataclass
class PosePart:
    """The target's own pose: ``R`` (3x3 row-major) and ``t_mm`` (camera frame, mm), its
    scorer ``score``, depth-agreement ``confidence`` and colour agreement ``appearance``
    (None without a pose); ``below``: the share of the posed model behind the support plane
    (``accept.support`` set, else None); ``cached``: a shared identical search answered;
    ``cascade``: which search answered with ``crop.cascade`` ("top" or "region";
    "top_only": the top box searched alone, :mod:`ossid.online.trust`; None without); ``verdicts``: each filter's verdict on it (:mod:`ossid.online.filters`: bar,
    colour, support; min_px where its label was rendered; own_overlap where ``resolve.own``
    judged it; None: not judged)."""

    R: list[float] | None = None
    t_mm: list[float] | None = None
    score: float | None = None
    confidence: float | None = None
    appearance: float | None = None
    below: float | None = None
    cached: bool = False
    cascade: str | None = None
    verdicts: dict | None = None

    def T_cam_obj(self) -> np.ndarray | None:
        """The pose as a (4, 4) camera-from-object matrix in metres (None without one)."""
        return pose_matrix(self.R, self.t_mm)


@dataclass
class CarryPart:
    """A carried candidate for the target (``adapt.carry``): its ``source`` [scene_id, im_id,
    target index], the carried pose (refined; ``R`` row-major, ``t_mm``), its ``verdicts``
    (the filters with ``carry.filters``; min_px (with ``carry.min_visib``: the visible share
    too); overlap: the frame resolver's) and whether the target's label is the carried pose's
    (``gave_label``; the pose part stays the target's own)."""

    source: list[int] | None = None
    R: list[float] | None = None
    t_mm: list[float] | None = None
    verdicts: dict | None = None
    gave_label: bool = False


@dataclass
class Timing:
    """Seconds charged to the target: the detector, the pose search (its filters and any
    carried candidate's refinement and filters included) and finetuning (a round started
    after it, or the wait for a background round at its frame)."""

    detector: float = 0.0
    pose: float = 0.0
    finetune: float = 0.0


@dataclass
class TargetRecord:
    """What the loop output for one (frame, object) target, before training on its frame:
    its identity (``frame``: the target's index in the stream, ``scene_id``, ``im_id``,
    ``obj_id``), the parts (``detection``, ``pose``, ``carry``, ``timing``), the outcome
    (``labelled``, ``label_box``: the label's box; ``conflict_dropped``: its label, own with
    ``resolve.own`` or carried, was dropped by the frame resolver) and ``round``, the
    finetune rounds completed before it; ``presence``: the presence stage's decision
    (:data:`ossid.online.presence.PRESENCE_DECISIONS`; ``absent``: nothing searched, nothing
    output; None in the records of runs before it).

    :meth:`to_dict` and :meth:`from_dict` are its ``records.json`` form: one flat object per
    target, the keys of :data:`RECORD_KEYS` in that order."""

    frame: int
    scene_id: int
    im_id: int
    obj_id: int
    detection: DetectionPart = field(default_factory=DetectionPart)
    pose: PosePart = field(default_factory=PosePart)
    carry: CarryPart = field(default_factory=CarryPart)
    timing: Timing = field(default_factory=Timing)
    labelled: bool = False
    label_box: list[float] | None = None
    conflict_dropped: bool = False
    round: int = 0
    presence: str | None = None

    @property
    def carried(self) -> bool:
        """Whether the target's label is a carried pose's."""
        return self.carry.gave_label

    @property
    def own_label(self) -> bool:
        """Whether the target's label is its own pose's (or the oracle's), not carried."""
        return self.labelled and not self.carry.gave_label

    def to_dict(self) -> dict:
        """The flat ``records.json`` object (:data:`RECORD_KEYS`, in order)."""
        return {key: _get(self, part, name) for key, (part, name) in RECORD_KEYS.items()}

    @classmethod
    def from_dict(cls, d: dict) -> TargetRecord:
        """A record from its ``records.json`` object; keys a run of an older version lacks
        read as unset, a key no version wrote is refused (ValueError naming it)."""
        unknown = sorted(set(d) - set(RECORD_KEYS))
        if unknown:
            raise ValueError(f"not a target record's key: {', '.join(unknown)}")
        rec = cls(d["frame"], d["scene_id"], d["im_id"], d["obj_id"])
        for key, (part, name) in RECORD_KEYS.items():
            if key in d and part is not None:
                setattr(getattr(rec, part), name, d[key])
            elif key in d and key not in ("frame", "scene_id", "im_id", "obj_id"):
                setattr(rec, name, d[key])
        return rec


#: ``records.json`` key -> (part, field) of :class:`TargetRecord` (part None: the record's
#: own field), in the order the file writes them
RECORD_KEYS: dict[str, tuple[str | None, str]] = {
    "frame": (None, "frame"),
    "scene_id": (None, "scene_id"),
    "im_id": (None, "im_id"),
    "obj_id": (None, "obj_id"),
    "box": ("detection", "box"),
    "score": ("detection", "score"),
    "mask_rle": ("detection", "mask_rle"),
    "R": ("pose", "R"),
    "t_mm": ("pose", "t_mm"),
    "pose_score": ("pose", "score"),
    "pose_confidence": ("pose", "confidence"),
    "pose_appearance": ("pose", "appearance"),
    "pose_below": ("pose", "below"),
    "pose_cached": ("pose", "cached"),
    "cascade": ("pose", "cascade"),
    "pretrained_detector": ("detection", "pretrained"),
    "labelled": (None, "labelled"),
    "verdicts": ("pose", "verdicts"),
    "carry_source": ("carry", "source"),
    "carry_R": ("carry", "R"),
    "carry_t_mm": ("carry", "t_mm"),
    "carry_verdicts": ("carry", "verdicts"),
    "conflict_dropped": (None, "conflict_dropped"),
    "carried": ("carry", "gave_label"),
    "label_box": (None, "label_box"),
    "round": (None, "round"),
    "t_detector": ("timing", "detector"),
    "t_pose": ("timing", "pose"),
    "t_finetune": ("timing", "finetune"),
    # keys added since are appended (an older file lacks them: unset)
    "presence": (None, "presence"),
}


def _get(rec: TargetRecord, part: str | None, name: str):
    return getattr(rec if part is None else getattr(rec, part), name)


def pose_matrix(R, t_mm) -> np.ndarray | None:
    """A (4, 4) camera-from-object pose in metres from ``R`` (9 values, row-major) and
    ``t_mm`` (3 values, millimetres); None when either is None."""
    if R is None or t_mm is None:
        return None
    T = np.eye(4)
    T[:3, :3] = np.reshape(R, (3, 3))
    T[:3, 3] = np.asarray(t_mm, float) / 1000.0
    return T


def pose_lists(T_cam_obj: np.ndarray) -> tuple[list[float], list[float]]:
    """``R`` (row-major, 9 values) and ``t_mm`` (3 values, millimetres) of a (4, 4)
    camera-from-object pose in metres: :func:`pose_matrix`'s inverse."""
    return T_cam_obj[:3, :3].reshape(-1).tolist(), (T_cam_obj[:3, 3] * 1000).tolist()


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
            "records": [r.to_dict() for r in state.records],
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
        records=[TargetRecord.from_dict(r) for r in s["records"]],
        labels=[Label.from_dict(d) for d in s["labels"]],
        new_labels=s["new_labels"],
        rounds=s["rounds"],
        round_log=s["round_log"],
        trained_labels=s.get("trained_labels", 0),
    )
    return state, blob.get("extra", {})
