"""Trusting the adapted detector's top box: where a query's pose is searched in it alone.

With ``crop.cascade`` the pose is searched in the top box first and, where that pose fails a
filter, in the whole region (the top box and every box over ``crop.score``) again: the wide
region is every query's fallback, and on the development streams it answers a quarter of
the queries of shown objects at four times the top box's cost. The paper searches the crop
only. Here an object earns that in its scene: once the finetuned weights' top box gave it
an accepted pose (its own pose passed every filter, :func:`ossid.online.presence.
passed_filters`, with the top box answering the cascade) in ``crop.trust`` frames, and its
last searched frame's pose passed too, its queries search the top box alone
(``rec.pose.cascade`` "top_only"); a failed frame withdraws the trust until the next
confirmation, so the wide region stays the fallback of an object the detector loses.

The same rule serves the presence stage's explored queries with ``presence.explore_region``
"top": an object judged absent is looked for where the detector puts it, not in the wide
region.

The counts use the loop's records only (no ground truth); they change at frame ends and
are rebuilt from the records on resume (:meth:`TrustMemory.from_records`).
"""

from __future__ import annotations

from dataclasses import dataclass

from ossid.online.config import PresenceConfig
from ossid.online.presence import passed_filters

__all__ = ["TOP_ONLY", "ObjectTrust", "TrustMemory", "confirms"]

#: ``rec.pose.cascade`` of a query searched in its top box alone
TOP_ONLY = "top_only"


@dataclass
class ObjectTrust:
    """One object in one scene: frames whose finetuned top box gave an accepted pose
    (``confirmed``), and whether its last searched frame's pose passed the filters."""

    confirmed: int = 0
    last_passed: bool = False


def confirms(rec) -> bool:
    """Whether a record confirms its object's top box: the finetuned weights answered (not
    the object guard's pretrained ones), the top box's search gave the pose (cascade "top"
    or "top_only") and the pose passed every filter but the frame resolver's."""
    return (
        not rec.detection.pretrained
        and rec.pose.cascade in ("top", TOP_ONLY)
        and passed_filters(rec)
    )


class TrustMemory:
    """The per-(scene, object) confirmations and the rule of :mod:`ossid.online.trust`;
    ``after`` None: nothing is trusted."""

    def __init__(self, after: int | None):
        self.after = after
        self.objects: dict[tuple[int, int], ObjectTrust] = {}

    def trusted(self, scene_id: int, obj_id: int) -> bool:
        """Whether a query of ``obj_id`` in a frame of ``scene_id`` searches its top box
        alone (when the finetuned weights answer for it: the caller checks)."""
        if self.after is None:
            return False
        t = self.objects.get((scene_id, obj_id))
        return t is not None and t.confirmed >= self.after and t.last_passed

    def top_only(self, presence: PresenceConfig, decision: str, scene_id: int, obj_id: int):
        """Why a query's top box may be searched alone: "explored" (the presence stage
        explores it, ``decision``, and ``presence.explore_region`` is top), "trusted"
        (:meth:`trusted`), else None."""
        if decision == "explored" and presence.explore_region == "top":
            return "explored"
        return "trusted" if self.trusted(scene_id, obj_id) else None

    def end_frame(self, records) -> None:
        """Counts a finished frame's records (a query that searched nothing counts not)."""
        for r in records:
            if r.pose.verdicts is None and r.pose.cascade is None:
                continue  # skipped (presence), or no detection: no evidence either way
            t = self.objects.setdefault((r.scene_id, r.obj_id), ObjectTrust())
            t.confirmed += confirms(r)
            t.last_passed = passed_filters(r)

    @classmethod
    def from_records(cls, after: int | None, records) -> TrustMemory:
        """The memory after ``records`` (whole frames: a resumed run's), as the run had it."""
        mem = cls(after)
        mem.end_frame(records)
        return mem
