"""The presence stage of the label pipeline: whether a query's object is searched at all.

Without a per-frame list (the ``inventory`` and ``library`` target settings) most queries
ask for objects the frame does not show: in ``library`` on the development streams, 75% of
them, and 77% of the pose search's time went to them. The detector's top-box score does not
tell them apart (development streams 5830-5835: the area under the ROC curve of the top
score, shown against absent objects, 0.55; 0.50 for the finetuned weights; the pose's score
0.88): each template finds its best match somewhere. The loop's own poses do: a scene is static, so an object
there is accepted in most frames it is searched in, and an object whose pose never passed
the filters (:func:`passed_filters`: the frame resolver aside) in ``presence.after``
searched frames of its scene is judged absent there. Its next queries run
neither the detector nor the pose search and output nothing (no box, no pose); every
``presence.explore``-th of them is searched anyway (each next one ``explore_backoff`` times
further on), so an object uncovered later (or missed
early) comes back once one of its poses is accepted.

The judgment uses the loop's records only (searched, accepted): no ground truth. Every
query's decision is recorded (:attr:`ossid.online.state.TargetRecord.presence`):
``searched`` (not judged absent), ``absent`` (skipped) or ``explored`` (judged absent and
searched anyway). Counts are per (scene, object) and change at frame ends only, so every
query of a frame is judged on the frames before it; they are rebuilt from the records on
resume (:meth:`PresenceMemory.from_records`).
"""

from __future__ import annotations

from dataclasses import dataclass

from ossid.online.config import PresenceConfig

__all__ = [
    "PRESENCE_DECISIONS",
    "ObjectCounts",
    "PresenceMemory",
    "passed_filters",
    "explores",
    "presence_active",
]

#: what the presence stage decided for a query
PRESENCE_DECISIONS = ("searched", "absent", "explored")


def presence_active(cfg: PresenceConfig, setting: str, accepts: bool) -> bool:
    """Whether the stage judges at all: it is on (``after`` set), the variant accepts poses
    (its only evidence) and the target setting is not ``listed`` (whose list says every
    queried object is there)."""
    return cfg.after is not None and accepts and setting != "listed"


@dataclass
class ObjectCounts:
    """One object in one scene: frames its pose was searched in, of which accepted (its pose
    passed every filter: :func:`passed_filters`), and queries judged absent (skipped or
    explored)."""

    searched: int = 0
    accepted: int = 0
    judged_absent: int = 0


def passed_filters(rec) -> bool:
    """Whether a record's own pose passed every filter of the pose and made a label (its
    verdicts all true and ``min_px`` among them), the frame resolver aside: a pose that lost
    its pixels to another object's label (``own_overlap`` false) is still evidence that its
    object is there."""
    v = rec.pose.verdicts or {}
    return "min_px" in v and all(ok for k, ok in v.items() if k != "own_overlap")


def explores(n: int, every: int, backoff: float = 1.0) -> bool:
    """Whether an object's ``n``-th query judged absent (1-based) is explored: the
    ``every``-th, then each next one ``backoff`` times further on (``every`` 4, ``backoff``
    2: the 4th, 12th, 28th, ...; ``backoff`` 1: every 4th); ``every`` 0: none."""
    if not every:
        return False
    at, step = every, float(every)
    while at < n:
        step *= backoff
        at += max(1, round(step))
    return at == n


class PresenceMemory:
    """The per-(scene, object) counts and the decision rule of :mod:`ossid.online.presence`.
    ``active`` false: every query is searched (and recorded ``searched``)."""

    def __init__(self, cfg: PresenceConfig, active: bool):
        self.cfg, self.active = cfg, active
        self.counts: dict[tuple[int, int], ObjectCounts] = {}

    def judge(self, scene_id: int, obj_id: int) -> str:
        """The decision for a query of ``obj_id`` in a frame of ``scene_id``
        (:data:`PRESENCE_DECISIONS`); call once per query (it counts the absent ones)."""
        c = self.counts.setdefault((scene_id, obj_id), ObjectCounts())
        if not self.active or c.accepted or c.searched < self.cfg.after:
            return "searched"
        c.judged_absent += 1
        if explores(c.judged_absent, self.cfg.explore, self.cfg.explore_backoff):
            return "explored"
        return "absent"

    def end_frame(self, records) -> None:
        """Counts a finished frame's records (its labels final: own, carried or dropped)."""
        for r in records:
            if r.presence == "absent":
                continue
            c = self.counts.setdefault((r.scene_id, r.obj_id), ObjectCounts())
            c.searched += 1
            c.accepted += passed_filters(r)

    @classmethod
    def from_records(cls, cfg: PresenceConfig, active: bool, records) -> PresenceMemory:
        """The memory after ``records`` (whole frames: a resumed run's), as the run had it."""
        mem = cls(cfg, active)
        mem.end_frame(records)
        for r in records:
            if r.presence in ("absent", "explored"):
                mem.counts.setdefault((r.scene_id, r.obj_id), ObjectCounts()).judged_absent += 1
        return mem
