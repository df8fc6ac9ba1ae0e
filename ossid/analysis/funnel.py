"""Where OSSID's pseudo-labels are lost: per target of finished runs (``records.json`` of an
ossid variant), whether the detector's top box found the target, whether the pose in its
region was right, and whether the loop accepted it; for the right poses it rejected, the
bars that rejected them.

Right means box IoU >= 0.5 with a visible ground-truth box of the object (the pose's box:
its rendered visible mask's tight box, as a label's): ground truth, for this analysis only.
The bars are an :class:`ossid.online.AcceptConfig` (the run's, or others to try), judged by
the loop's own table of filters (:data:`ossid.online.CHECKS`, full-frame bar included).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ossid.common import tight_box
from ossid.evaluation import box_iou, gt_boxes_masks
from ossid.online import (
    AcceptConfig,
    AdaptConfig,
    GroundTruthStore,
    Labeler,
    PoseMeasures,
    Stream,
    judge,
    searched_full_frame,
)


@dataclass(frozen=True)
class TargetRow:
    """One target of a run against the ground truth: ``hit`` (the detector's top box has
    IoU >= 0.5 with a visible box of the object), ``posed`` (a pose was estimated),
    ``right`` (the label's box, else the pose's, has IoU >= 0.5), ``labelled``, ``carried``
    (a carried label), the pose's ``confidence``, ``score`` and ``appearance`` (None when
    not posed), ``below`` (the share of the model behind the support plane, None when the
    run did not record it), ``pretrained`` (the object guard sent it to the pretrained
    weights), the ``round`` it was seen in and ``full_frame`` (its pose was searched on the
    whole frame, where the full-frame bar applies)."""

    hit: bool
    posed: bool
    right: bool
    labelled: bool
    confidence: float | None = None
    score: float | None = None
    appearance: float | None = None
    below: float | None = None
    carried: bool = False
    pretrained: bool = False
    round: int | None = None
    full_frame: bool = False

    def measures(self) -> PoseMeasures:
        """What the filters read of the row's pose (a posed row's)."""
        return PoseMeasures(
            self.confidence, self.score, self.appearance, self.below, self.full_frame
        )

    def passes(self, accept: AcceptConfig) -> bool:
        """Whether the row's pose passes every filter of ``accept`` (a pose at all)."""
        return self.posed and all(judge(accept, self.measures()).values())


def check_record_pairs(pairs: list[str]) -> list[tuple[str, str]]:
    """``records.json DATA`` arguments, repeated, as (records, data) pairs; a ValueError
    naming what is wrong: an odd count, a records file that is not there, or a dataset folder
    without ``ossid_dataset.json``. Checked before any work starts."""
    if len(pairs) % 2:
        raise ValueError("give records.json and its DATA folder in pairs")
    out = list(zip(pairs[::2], pairs[1::2]))
    for records, data in out:
        if not Path(records).is_file():
            raise ValueError(f"{records}: no such records file (a finished run's records.json)")
        if not (Path(data) / "ossid_dataset.json").is_file():
            raise ValueError(f"{data}: not a dataset folder (no ossid_dataset.json)")
    return out


def best_iou(box, boxes) -> float:
    """The largest IoU of ``box`` (x1, y1, x2, y2, px) with any of ``boxes`` (0 if none)."""
    return max((box_iou(box, b) for b in boxes), default=0.0)


def target_rows(
    records_path: str | Path, data: str | Path, adapt: AdaptConfig | None = None
) -> list[TargetRow]:
    """One row per target of a run's ``records.json`` against its dataset ``data``'s ground
    truth; a pose without a label is rendered (its visible mask's tight box) to judge it.
    The records are read as written (fields a run of another version lacks read as unset).
    ``adapt``: the run's settings, for which targets were searched on the full frame
    (:func:`ossid.online.searched_full_frame`; None: the shipped recipe's ossid variant)."""
    adapt = adapt or AdaptConfig(variant="ossid")
    records = json.loads(Path(records_path).read_text())
    stream, gt = Stream(str(data)), GroundTruthStore(str(data))
    labeler = Labeler(stream, bank=None)
    rows = []
    try:
        for r in records:
            scene_id, im_id, obj_id = r["scene_id"], r["im_id"], r["obj_id"]
            _, boxes, _ = gt_boxes_masks(gt, scene_id, im_id, obj_id)
            # a label's box when there is one (a carried label's record: the carried
            # pose's), else the target's own pose's
            box = r.get("label_box")
            if box is None and r.get("R") is not None:
                o = stream.observation(scene_id, im_id)
                T = np.eye(4)
                T[:3, :3] = np.reshape(r["R"], (3, 3))
                T[:3, 3] = np.asarray(r["t_mm"]) / 1000.0
                mask = labeler.visible_mask(o, obj_id, T)
                box = tight_box(mask) if mask.sum() >= labeler.min_px else None
            rows.append(
                TargetRow(
                    hit=r.get("box") is not None and best_iou(r["box"], boxes) >= 0.5,
                    posed=r.get("R") is not None,
                    right=box is not None and best_iou(box, boxes) >= 0.5,
                    labelled=bool(r.get("labelled")),
                    confidence=r.get("pose_confidence"),
                    score=r.get("pose_score"),
                    appearance=r.get("pose_appearance"),
                    below=r.get("pose_below"),
                    carried=bool(r.get("carried", False)),
                    pretrained=bool(r.get("pretrained_detector", False)),
                    round=r.get("round"),
                    full_frame=searched_full_frame(
                        adapt, r["frame"], r.get("score") if r.get("box") is not None else None
                    ),
                )
            )
    finally:
        labeler.close()
    return rows


def funnel(rows: list[TargetRow], accept: AcceptConfig) -> dict:
    """The funnel's counts over ``rows``: ``targets``, ``hit``, ``right`` (``right_hit``,
    ``right_miss``: inside the top box or not), ``wrong_hit`` (posed wrong in a found box),
    ``labelled`` and ``labelled_right``, ``carried`` and ``carried_right`` (carried labels),
    ``right_rejected`` (right poses not labelled) and ``rejected_by``: how many of those each
    filter of ``accept`` rejects (:data:`ossid.online.CHECKS`), and under ``only`` how many
    it rejects alone."""

    def count(pred) -> int:
        return sum(1 for r in rows if pred(r))

    rejected = [r for r in rows if r.right and not r.labelled]
    failed = [[k for k, ok in judge(accept, r.measures()).items() if not ok] for r in rejected]
    names = [k for k in judge(accept, PoseMeasures(0.0, 0.0))]
    by = {k: sum(k in f for f in failed) for k in names}
    return {
        "targets": len(rows),
        "hit": count(lambda r: r.hit),
        "right": count(lambda r: r.right),
        "right_hit": count(lambda r: r.right and r.hit),
        "right_miss": count(lambda r: r.right and not r.hit),
        "wrong_hit": count(lambda r: r.posed and not r.right and r.hit),
        "labelled": count(lambda r: r.labelled),
        "labelled_right": count(lambda r: r.labelled and r.right),
        "carried": count(lambda r: r.carried and r.labelled),
        "carried_right": count(lambda r: r.carried and r.labelled and r.right),
        "right_rejected": len(rejected),
        "rejected_by": {**by, "only": {k: sum(f == [k] for f in failed) for k in names}},
    }


def bar_grid(
    rows: list[TargetRow], accept: AcceptConfig, scores: list[float], appearances: list[float]
) -> list[dict]:
    """Offline, on the run's own trajectory: the poses each pair of score and colour bars
    accepts (``accept`` with its ``score_threshold`` and ``colour`` replaced: every filter of
    the loop's table, the confidence and full-frame bars and, with ``accept.support``, the
    support test, which only runs made with it recorded: a row without ``below`` fails it),
    and how many of them are right: one {score, appearance, accepted, right} per pair,
    scores outermost."""
    out = []
    for s in scores:
        for a in appearances:
            bars = replace(accept, score_threshold=s, colour=a)
            ok = [r for r in rows if r.passes(bars)]
            right = sum(1 for r in ok if r.right)
            out.append({"score": s, "appearance": a, "accepted": len(ok), "right": right})
    return out
