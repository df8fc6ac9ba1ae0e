# ruff: noqa: T201  (an analysis script: printing is its output)
"""Set 19's figures beyond results.md: per-stream rows, stage times side by side, the pose
searches' regions, and the all-in library / inventory ratio (read-only over the run folders).

python set19_report.py runs/set19_table1 [runs/set19_inventory]"""

import collections
import json
import sys
from pathlib import Path

import numpy as np

root = Path(sys.argv[1])
res = json.loads((root / "results.json").read_text())
print("seeds", res["seeds"])
for c in res["cells"]:
    lv = c["levels"]
    print(f"\n=== {lv}")
    V = c["variants"]
    for key in ("det_map50", "pose_ar", "pose_det_ap", "inference_ms_per_frame", "ms_per_frame"):
        print(key, {v: [round(x, 1) for x in V[v][key]["values"]] for v in V})
    o, b = V["ossid"], V["baseline"]
    for key in ("det_map50", "pose_ar", "pose_det_ap"):
        d = [x - y for x, y in zip(o[key]["values"], b[key]["values"])]
        print(f"ossid-baseline {key} per stream", [f"{x:+.1f}" for x in d])
        if "zephyr" in V:
            z = V["zephyr"][key]["values"]
            print(
                f"ossid-zephyr {key} per stream",
                [f"{x - y:+.1f}" for x, y in zip(o[key]["values"], z)],
            )
    for r, s in sorted(c["ratios"].items()):
        if "inference" in r:
            print(r, [round(x, 2) for x in s["values"]], "median", round(s["median"], 2))
    # stage times and regions, from the runs' metrics and records
    for v in V:
        det = pose = fin = 0.0
        n = 0
        casc = collections.Counter()
        for run in V[v]["runs"]:
            m = json.loads((root / run / "metrics.json").read_text())
            t = m["ms_breakdown"]
            det += t["detector"]
            pose += t["pose"]
            fin += t["finetune"]
            n += 1
            recs = json.loads((root / run / "records.json").read_text())
            for r in recs:
                casc[r.get("cascade") if r.get("presence") != "absent" else "skipped"] += 1
        tot = sum(casc.values())
        share = {k: f"{100 * x / tot:.1f}%" for k, x in casc.most_common()}
        print(
            f"{v}: detector {det / n:.0f} + pose {pose / n:.0f} = inference {(det + pose) / n:.0f}"
            f" ms a frame; training {fin / n:.0f}; queries by region {share}"
        )

if len(sys.argv) > 2:
    inv = json.loads((Path(sys.argv[2]) / "results.json").read_text())
    iv = inv["cells"][0]["variants"]["ossid"]
    lib = [c for c in res["cells"] if c["levels"].get("scene") == "ycbv_novel"][0]
    lv = lib["variants"]["ossid"]
    assert inv["seeds"] == res["seeds"]
    for key in ("ms_per_frame", "inference_ms_per_frame"):
        r = [a / b for a, b in zip(lv[key]["values"], iv[key]["values"])]
        print(
            f"OSSID library / inventory {key} per stream",
            [round(x, 2) for x in r],
            "median",
            round(float(np.median(r)), 2),
            "ratio of means",
            round(float(np.mean(lv[key]["values"]) / np.mean(iv[key]["values"])), 2),
        )
    for key in ("det_map50", "pose_ar", "pose_det_ap", "label_precision"):
        print(f"inventory OSSID {key}", round(iv[key]["mean"], 1), iv[key]["ci95"])
