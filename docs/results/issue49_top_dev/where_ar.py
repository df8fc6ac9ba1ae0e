# ruff: noqa: T201  (an analysis script: printing is its output)
"""Where the poses of shown objects are lost (diagnosis on development records): per query of
an object the frame shows (visible >= 10%), whether the top box hits it (IoU >= 0.5 with
its visible box), which search answered, and whether the output pose is right (MSSD <= 0.2
of the diameter, the middle of BOP's thresholds).

python where_ar.py EXPERIMENT_DIR CELL VARIANT"""

import collections
import json
import sys

from ossid.evaluation import box_iou
from ossid.evaluation.detection import gt_boxes_masks
from ossid.evaluation.pose_errors import mssd, symmetry_transforms
from ossid.online import GroundTruthStore, TargetRecord
from sim.bop import BopObservations

root, cell, variant = sys.argv[1], int(sys.argv[2]), sys.argv[3]
res = json.load(open(f"{root}/results.json"))
runs = res["cells"][cell]["variants"][variant]["runs"]
tally = collections.Counter()
for f in [f"{root}/{r}/records.json" for r in runs]:
    ds = f.split("/")[-3]
    data = f"{root}/data/{ds}"
    gt = GroundTruthStore(data, "test")
    models = BopObservations(data, "test").models()
    syms = {o: symmetry_transforms(m.info) for o, m in models.items()}
    for d in json.load(open(f)):
        r = TargetRecord.from_dict(d)
        inst, boxes, _ = gt_boxes_masks(gt, r.scene_id, r.im_id, r.obj_id)
        seen = [k for k, g in enumerate(inst) if (g.visib_fract or 0) >= 0.1]
        if not seen:
            continue
        if r.presence == "absent":
            tally["skipped"] += 1
            continue
        hit = (
            r.detection.box is not None
            and max(box_iou(r.detection.box, boxes[k]) for k in seen) >= 0.5
        )
        T = r.pose.T_cam_obj()
        right = False
        if T is not None:
            m = models[r.obj_id]
            diam = float(m.info["diameter"])
            e = min(
                mssd(
                    T[:3, :3],
                    1000 * T[:3, 3],
                    inst[k].R,
                    inst[k].t_mm,
                    m.vertices_mm,
                    syms[r.obj_id],
                )
                for k in seen
            )
            right = e <= 0.2 * diam
        tally[
            ("top hit" if hit else "top miss", r.pose.cascade, "right" if right else "wrong")
        ] += 1
tot = sum(tally.values())
for k, n in tally.most_common():
    print(f"{n:5d} {100 * n / tot:5.1f}%  {k}")
