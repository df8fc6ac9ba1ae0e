""":func:`ossid.analysis.target_rows` on a simulated stream: a target posed at its
ground-truth pose is right, one posed far off is wrong, a box on the object is a hit, and
``ossid analyze funnel`` counts them."""

from __future__ import annotations

import json

import numpy as np

from ossid.analysis import funnel, target_rows
from ossid.cli.main import main
from ossid.evaluation import gt_boxes_masks
from ossid.online import AcceptConfig, GroundTruthStore, TargetRecord


def test_rows_judge_poses_and_boxes_against_the_ground_truth(ossid_stream, tmp_path, capsys):
    root = ossid_stream.root
    gt = GroundTruthStore(root)
    f = ossid_stream.frames[0]
    inst = max(gt.instances(f.scene_id, f.im_id), key=lambda g: g.visib_fract or 0.0)
    _, boxes, _ = gt_boxes_masks(gt, f.scene_id, f.im_id, inst.obj_id)
    box = max(boxes, key=lambda b: (b[2] - b[0]) * (b[3] - b[1]))
    R, t = np.asarray(inst.R).ravel().tolist(), np.asarray(inst.t_mm).tolist()
    off = (np.asarray(inst.t_mm) + [400.0, 400.0, 0.0]).tolist()
    base = dict(frame=0, scene_id=f.scene_id, im_id=f.im_id, obj_id=inst.obj_id)
    pose = dict(pose_score=-5.0, pose_confidence=0.9, pose_appearance=0.9)
    records = [
        TargetRecord.from_dict(
            {**base, "box": list(box), "score": 0.9, "R": R, "t_mm": t, "labelled": True, **pose}
        ),
        TargetRecord.from_dict(
            {**base, "box": [0.0, 0.0, 2.0, 2.0], "score": 0.5, "R": R, "t_mm": off, **pose}
        ),
        TargetRecord.from_dict({**base, "box": None}),
    ]
    path = tmp_path / "records.json"
    path.write_text(json.dumps([r.to_dict() for r in records]))
    rows = target_rows(path, root)
    assert [(r.hit, r.posed, r.right, r.labelled) for r in rows] == [
        (True, True, True, True),
        (False, True, False, False),
        (False, False, False, False),
    ]
    out = funnel(rows, AcceptConfig(threshold=0.1, score_threshold=-25.0, colour=0.6, support=None))
    assert (out["targets"], out["hit"], out["right"], out["labelled_right"]) == (3, 1, 1, 1)
    assert main(["analyze", "funnel", str(path), str(root)]) == 0
    printed = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert printed == out
