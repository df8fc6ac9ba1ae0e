"""Why carried labels go wrong: for each carried label of finished runs (``records.json`` of
an ossid variant run with ``adapt.propagate_frames``), the earlier frame it was carried from
(found again with :func:`ossid.online.carry_labels`'s rule on the records' own accepted
poses), and, against the ground truth (for this analysis only):

- ``right``: the label's box has IoU >= 0.5 with a visible ground-truth box of the object;
- ``source_right``: so had the source frame's label of the object;
- ``t_err_mm``: the carried pose's centre against the ground-truth centre in this frame;
- ``visib``: the target's ground-truth visible fraction in this frame.

And what the loop itself could test (no ground truth): ``gap`` (frames back to the source),
``agree`` (objects agreeing on the motion), ``source_accepts`` (how many earlier frames
accepted the object itself), ``confirmed`` (two of those poses agree, carried to one
frame, within ``propagate_tol_m``), ``visible_share`` (the carried pose's visible mask over
its whole rendered silhouette), ``free_share`` (of the silhouette's pixels with observed
depth, those where the observed surface lies more than ``delta_mm`` behind the model: free
space the pose claims is filled), ``own_overlap`` (the largest overlap, over the smaller
mask, of the label's mask with an own label's mask of the frame).

    python bench/carried_sources.py RUN/ossid-*/records.json DATA [RECORDS DATA ...]
        [--tol 0.02] [--agree 2] [--frames 50]

Prints precision by each of those and a JSON line last.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict

import numpy as np
from record_pairs import add_record_pairs, record_pairs

from ossid.evaluation import box_iou, gt_boxes_masks
from ossid.online import (
    GroundTruthStore,
    Labeler,
    Stream,
    TargetRecord,
    accepted_poses,
    carried_pose,
    mask_overlap,
    relative_motion,
)


def best_iou(box, boxes) -> float:
    return max((box_iou(box, b) for b in boxes), default=0.0)


def frames_of(records: list[TargetRecord]) -> list[list[TargetRecord]]:
    """The records grouped by frame, in stream order."""
    out: list[list[TargetRecord]] = []
    for r in records:
        if out and (out[-1][0].scene_id, out[-1][0].im_id) == (r.scene_id, r.im_id):
            out[-1].append(r)
        else:
            out.append([r])
    return out


def confirmed(history: list[tuple[dict, np.ndarray]], obj: int, tol: float, agree: int) -> bool:
    """Whether two of the earlier frames that accepted ``obj`` agree on its pose, carried to
    one of them by the motion the other objects agree on."""
    seen = [(own, own[obj]) for own, _ in history if obj in own]
    for i in range(len(seen)):
        for j in range(i + 1, len(seen)):
            own_i, T_i = seen[i]
            own_j, T_j = seen[j]
            others_i = {k: v for k, v in own_i.items() if k != obj}
            others_j = {k: v for k, v in own_j.items() if k != obj}
            motion = relative_motion(others_i, others_j, tol, agree)
            if motion is not None:
                c = carried_pose(motion, T_j)
                if np.linalg.norm(c[:3, 3] - T_i[:3, 3]) < tol:
                    return True
    return False


def carried_frames(records: list[TargetRecord], window: int):
    """For each frame with carried labels, in stream order: (its records, its carried
    records, its own accepted poses, and its scene's up to ``window`` earlier frames as
    (accepted poses, records), the most recent first)."""
    frames = frames_of(records)
    for i, frame in enumerate(frames):
        carried = [r for r in frame if r.labelled and r.carried]
        if not carried:
            continue
        earlier = [f for f in frames[max(0, i - window) : i] if f[0].scene_id == frame[0].scene_id]
        history = [(accepted_poses(f), f) for f in reversed(earlier)]
        yield frame, carried, accepted_poses(frame), history


def source_of(r: TargetRecord, own: dict, history: list, tol: float, agree: int):
    """The carried label's source, found again with ``carry_labels``'s rule: (frames back,
    that frame's accepted poses, its records, the camera motion to this frame) of the most
    recent earlier frame that accepted the object and whose motion is agreed; None: none."""
    for gap, (poses, f) in enumerate(history, start=1):
        if r.obj_id in poses:
            motion = relative_motion(own, poses, tol, agree)
            if motion is not None:
                return gap, poses, f, motion
    return None


def carried_rows(records_path: str, data: str, tol: float, agree: int, window: int) -> list:
    records = [TargetRecord(**d) for d in json.loads(open(records_path).read())]
    stream, gt = Stream(data), GroundTruthStore(data)
    labeler = Labeler(stream, bank=None)
    rows = []
    for frame, carried, own, history in carried_frames(records, window):
        o = stream.observation(frame[0].scene_id, frame[0].im_id)
        for r in carried:
            src = source_of(r, own, history, tol, agree)
            _, boxes, _ = gt_boxes_masks(gt, r.scene_id, r.im_id, r.obj_id)
            inst = [g for g in gt.instances(r.scene_id, r.im_id) if g.obj_id == r.obj_id]
            row = {
                "right": best_iou(r.label_box, boxes) >= 0.5,
                "visib": max((g.visib_fract or 0.0 for g in inst), default=0.0),
                "source_accepts": sum(1 for poses, _ in history if r.obj_id in poses),
                "confirmed": confirmed(history, r.obj_id, tol, agree),
            }
            if src is not None:
                gap, poses, f, motion = src
                T = carried_pose(motion, poses[r.obj_id])
                srec = next(s for s in f if s.obj_id == r.obj_id)
                _, sboxes, _ = gt_boxes_masks(gt, srec.scene_id, srec.im_id, srec.obj_id)
                err = min(
                    (np.linalg.norm(T[:3, 3] * 1000.0 - np.asarray(g.t_mm).ravel()) for g in inst),
                    default=np.inf,
                )
                whole = labeler.renderer.render(
                    r.obj_id, T[:3, :3], T[:3, 3] * 1000.0, o.K, np.shape(o.depth_mm)
                )
                visible = labeler.visible_mask(o, r.obj_id, T)
                d_obs = np.asarray(o.depth_mm, np.float32)
                drawn = (whole > 0) & (d_obs > 0)
                free = drawn & (d_obs - whole > labeler.delta_mm)
                others = [labeler.visible_mask(o, p, own[p]) for p in own]
                overlap = max((mask_overlap(visible, m) for m in others), default=0.0)
                row.update(
                    gap=gap,
                    agree=sum(
                        np.linalg.norm((motion @ poses[p])[:3, 3] - own[p][:3, 3]) < tol
                        for p in set(own) & set(poses)
                    ),
                    source_right=best_iou(srec.label_box, sboxes) >= 0.5
                    if srec.label_box is not None
                    else False,
                    t_err_mm=float(err),
                    visible_share=float(visible.sum() / max((whole > 0).sum(), 1)),
                    free_share=float(free.sum() / max(drawn.sum(), 1)),
                    own_overlap=overlap,
                )
            rows.append(row)
    labeler.close()
    return rows


def split(rows: list[dict], key: str, edges) -> list[dict]:
    """Precision of the rows in each bin of ``key`` (``edges``: bin lower bounds)."""
    out = []
    for lo, hi in zip(edges, list(edges[1:]) + [np.inf]):
        sel = [r for r in rows if key in r and lo <= float(r[key]) < hi]
        right = sum(r["right"] for r in sel)
        out.append({"key": key, "from": lo, "to": hi, "n": len(sel), "right": right})
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_record_pairs(ap)
    ap.add_argument("--tol", type=float, default=0.02)
    ap.add_argument("--agree", type=int, default=2)
    ap.add_argument("--frames", type=int, default=50)
    args = ap.parse_args()
    rows = []
    for rec, data in record_pairs(ap, args):
        rows += carried_rows(rec, data, args.tol, args.agree, args.frames)
    n = len(rows)
    right = sum(r["right"] for r in rows)
    print(f"carried labels: {n}, right {right} ({100.0 * right / max(n, 1):.1f}%)")
    table = (
        split(rows, "source_right", [0, 1])
        + split(rows, "confirmed", [0, 1])
        + split(rows, "source_accepts", [0, 1, 2, 3, 5, 10])
        + split(rows, "gap", [1, 2, 3, 5, 10, 20])
        + split(rows, "agree", [2, 3, 4, 5])
        + split(rows, "visible_share", [0, 0.2, 0.4, 0.6, 0.8])
        + split(rows, "free_share", [0, 0.02, 0.05, 0.1, 0.2, 0.4])
        + split(rows, "own_overlap", [0, 0.05, 0.2, 0.5])
        + split(rows, "visib", [0, 0.2, 0.4, 0.6, 0.8])
        + split(rows, "t_err_mm", [0, 5, 10, 20, 40])
    )
    for t in table:
        share = 100.0 * t["right"] / max(t["n"], 1)
        print(f"{t['key']:>15} [{t['from']:g}, {t['to']:g}): {t['n']:4d}, {share:5.1f}% right")
    wrong = defaultdict(int)
    for r in rows:
        if not r["right"]:
            wrong["source wrong" if not r.get("source_right", False) else "source right"] += 1
    print(f"wrong carried labels: {dict(wrong)}")
    print(json.dumps({"carried": n, "right": right, "bins": table, "wrong": dict(wrong)}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
