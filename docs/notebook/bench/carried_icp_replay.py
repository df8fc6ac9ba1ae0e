"""What ICP would make of finished runs' carried labels (``records.json`` of an ossid variant
run with ``adapt.propagate_frames``): each carried label's source pose is found again with
:func:`ossid.online.carry_labels`'s rule on the records' own accepted poses, carried to its
frame, refined by ``LoopPose.refine`` (ICP onto the frame's depth in the projected box x1.5)
with each correspondence distance given, and its label box made again; against the ground
truth (for this analysis only) a box is right when its IoU with a visible ground-truth box of
the object is >= 0.5.

    python bench/carried_icp_replay.py RUN/ossid-*/records.json DATA [RECORDS DATA ...]
        [--corr 0.01,0.02,0.03] [--front] [--tol 0.02] [--agree 2] [--frames 50]

``--front``: ICP with only the model points that face the camera at the carried pose.
Prints, per distance, how many labels were right before and after, and a JSON line last.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys

import numpy as np
from carried_sources import best_iou, carried_frames, source_of
from record_pairs import add_record_pairs, record_pairs

from ossid.evaluation import gt_boxes_masks
from ossid.online import (
    GroundTruthStore,
    Labeler,
    LoopPose,
    Stream,
    TargetRecord,
    carried_pose,
)
from ossid.pose import ObjectCache, PoseConfig, make_pose_object
from sim.assets import load_object


class Objects:
    """Pose objects by id (surface sample only, no templates), optionally front-facing."""

    def __init__(self, data: str):
        self.cache, self.objects, self.front = ObjectCache.for_dataset(data), {}, None

    def get(self, obj_id: int):
        if obj_id not in self.objects:
            asset = load_object(self.cache.names[obj_id])
            self.objects[obj_id] = make_pose_object(asset, with_templates=False)
        obj = self.objects[obj_id]
        if self.front is None:
            return obj
        T = self.front
        to_cam = -(obj.points_m @ T[:3, :3].T + T[:3, 3])
        facing = np.einsum("ij,ij->i", obj.normals @ T[:3, :3].T, to_cam) > 0
        return dataclasses.replace(obj, points_m=obj.points_m[facing])


def replay(records_path, data, corrs, front, tol, agree, window) -> list[dict]:
    records = [TargetRecord(**d) for d in json.loads(open(records_path).read())]
    stream, gt = Stream(data), GroundTruthStore(data)
    labeler = Labeler(stream, bank=None)
    objects = Objects(data)
    est = type("Estimator", (), {"cfg": PoseConfig()})()
    pose = LoopPose(est, objects)
    rows = []
    for frame, carried, own, history in carried_frames(records, window):
        o = stream.observation(frame[0].scene_id, frame[0].im_id)
        for r in carried:
            src = source_of(r, own, history, tol, agree)
            if src is None:
                continue
            _, poses, _, motion = src
            T = carried_pose(motion, poses[r.obj_id])
            _, boxes, _ = gt_boxes_masks(gt, r.scene_id, r.im_id, r.obj_id)
            row = {"right": best_iou(r.label_box, boxes) >= 0.5}
            objects.front = T if front else None
            for c in corrs:
                T2 = pose.refine(o, r.obj_id, T, c)
                mask = labeler.visible_mask(o, r.obj_id, T2)
                if mask.sum() >= labeler.min_px:
                    ys, xs = np.nonzero(mask)
                    box = [xs.min(), ys.min(), xs.max() + 1, ys.max() + 1]
                    row[f"right_{c:g}"] = best_iou(box, boxes) >= 0.5
                else:
                    row[f"right_{c:g}"] = None  # too few visible pixels: no label
                row[f"moved_mm_{c:g}"] = float(np.linalg.norm(T2[:3, 3] - T[:3, 3]) * 1000.0)
            rows.append(row)
    labeler.close()
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_record_pairs(ap)
    ap.add_argument("--corr", default="0.01,0.02,0.03", help="ICP correspondence distances (m)")
    ap.add_argument("--front", action="store_true", help="only the model points facing the camera")
    ap.add_argument("--tol", type=float, default=0.02)
    ap.add_argument("--agree", type=int, default=2)
    ap.add_argument("--frames", type=int, default=50)
    args = ap.parse_args()
    corrs = [float(c) for c in args.corr.split(",")]
    rows = []
    for rec, data in record_pairs(ap, args):
        rows += replay(rec, data, corrs, args.front, args.tol, args.agree, args.frames)
    n, right = len(rows), sum(r["right"] for r in rows)
    print(f"carried labels: {n}, right {right} ({100.0 * right / max(n, 1):.1f}%)")
    out = {"carried": n, "right": right, "front": args.front, "icp": []}
    for c in corrs:
        k = f"right_{c:g}"
        kept = [r for r in rows if r[k] is not None]
        res = {
            "corr_m": c,
            "labels": len(kept),
            "right": sum(bool(r[k]) for r in kept),
            "wrong_to_right": sum(1 for r in kept if not r["right"] and r[k]),
            "right_to_wrong": sum(1 for r in kept if r["right"] and not r[k]),
            "median_moved_mm": float(np.median([r[f"moved_mm_{c:g}"] for r in rows]))
            if rows
            else 0.0,
        }
        out["icp"].append(res)
        print(
            f"ICP {c * 100:g} cm: {res['labels']} labels, {res['right']} right; wrong -> right "
            f"{res['wrong_to_right']}, right -> wrong {res['right_to_wrong']}; moved "
            f"{res['median_moved_mm']:.1f} mm (median)"
        )
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
