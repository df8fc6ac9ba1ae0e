"""The round gate: a finetune round's weights are kept only if they detect the labelled
objects the round did not train on at least as well as the weights before it.

Self-supervised: the judge is the loop's own labels (pseudo-labels for OSSID, ground truth
for the oracle), never anything else. With ``gate_labels`` = V, the V newest labels of a
round are held back from its training and judge it. Those targets were detected by the
current weights (the loop's records, before any training on their frames), so the current
weights' top box on them costs nothing; the round's weights detect them once more. A hit is
a top-1 box of IoU >= 0.5 with the label's box. Kept: hits after >= hits before (a tie keeps
the round, so a detector that is right on all of them keeps learning). Rejected: the model and
optimizer return to their state before the round; every label stays, and the held-back ones
train in the next round.

The bias is conservative: the held-back labels were accepted from poses searched in the
current weights' crops, so the current weights tend to be right on them.
"""

from __future__ import annotations

import copy
import time

from ossid.evaluation import box_iou

HIT_IOU = 0.5


def top_hit(box, label_box) -> bool:
    """Whether a top-1 ``box`` ([x0, y0, x1, y1] pixels; None: no detection) hits the
    label's box (IoU >= 0.5)."""
    return box is not None and box_iou(box, label_box) >= HIT_IOU


def held_out_hits(detector, stream, labels) -> int:
    """Hits of ``detector``'s top box on each label's frame and object."""
    hits = 0
    for lb in labels:
        o = stream.observation(lb.scene_id, lb.im_id)
        d = detector.detect(o.rgb, lb.obj_id)
        box = [float(v) for v in d.boxes[0]] if len(d.boxes) else None
        hits += top_hit(box, lb.box)
    return hits


def gated_round(train, finetuner, detector, stream, held, records) -> dict:
    """Runs ``train()`` (one finetune round on the labels not in ``held``) and keeps its
    weights only if they hit ``held`` (the held-back :class:`Label` s) at least as often as
    the weights before it did; ``records``: the loop's :class:`TargetRecord` s, indexed by
    target (``Label.frame``), whose ``box`` is the current weights' top box. Returns the
    gate's log entry: held, hits_before, hits_after, kept, gate_seconds (the detections)."""
    before = sum(top_hit(records[lb.frame].box, lb.box) for lb in held)
    backup = copy.deepcopy(finetuner.state_dict())
    train()
    detector.refresh()
    t0 = time.perf_counter()
    after = held_out_hits(detector, stream, held)
    kept = after >= before
    if not kept:
        finetuner.load_state_dict(backup)
        detector.refresh()
    return {
        "held": len(held),
        "hits_before": int(before),
        "hits_after": int(after),
        "kept": bool(kept),
        "gate_seconds": time.perf_counter() - t0,
    }
