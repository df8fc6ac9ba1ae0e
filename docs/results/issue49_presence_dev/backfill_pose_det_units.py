"""Adds pose_det_units to finished experiment runs' metrics.json (scored before they existed)."""

import glob
import json
import sys
from pathlib import Path

from ossid.evaluation import evaluate_pose_detection
from sim.atomic import atomic_write_text

exp = Path(sys.argv[1])
for m in sorted(glob.glob(str(exp / "runs" / "*" / "*-*" / "metrics.json"))):
    d = json.loads(Path(m).read_text())
    if (
        "pose_det_units" in d
        or not (Path(m).parent / "results.csv").is_file()
        or d.get("pose_scene_counts") is None
    ):
        continue
    ds = Path(m).parent.parent.name
    out = evaluate_pose_detection(exp / "data" / ds, Path(m).parent / "results.csv")
    assert abs(out["map"] - d["pose_det_ap"]) < 1e-6, (m, out["map"], d["pose_det_ap"])
    d["pose_det_units"] = out["units"]
    atomic_write_text(m, json.dumps(d, indent=1, default=float))
    print("filled", m)  # noqa: T201 (an analysis script: its output)
