"""How many of OSSID's pseudo-labels correct the detector, against the gain, per stream.

A label is *corrective* when the detector's top box for its target (recorded before the
label was made) missed it (box IoU < 0.5, or no box): what only the pose estimator found. A
lead was to start rounds on corrective labels alone; this reads finished experiments'
``records.json`` (OSSID runs with their stream's baseline) to see whether the labels the
detector already found are worth their rounds.

    python bench/corrective_labels.py runs/exp_demo_dev3 runs/exp_gate_dev [...]

Prints a line per OSSID run and a JSON line last (per-run figures and their correlation).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from ossid.online import top_hit


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("experiments", nargs="+", help="experiment output folders")
    args = ap.parse_args()
    rows, seen = [], set()
    for exp in args.experiments:
        for stream in sorted(Path(exp, "runs").iterdir()):
            base = list(stream.glob("baseline-*/metrics.json"))
            if not base:
                continue
            b = json.loads(base[0].read_text())["det_map50"]
            for run in sorted(stream.glob("ossid-*")):
                if run.name in seen or not (run / "records.json").is_file():
                    continue  # the same run copied into another experiment: once
                seen.add(run.name)
                recs = json.loads((run / "records.json").read_text())
                m = json.loads((run / "metrics.json").read_text())
                labelled = [r for r in recs if r["labelled"]]
                corr = [r for r in labelled if not top_hit(r["box"], r["label_box"])]
                row = {
                    "run": f"{stream.name}/{run.name}",
                    "baseline": b,
                    "gain": m["det_map50"] - b,
                    "labels": len(labelled),
                    "corrective": len(corr),
                    "rounds": m["rounds"],
                }
                rows.append(row)
                share = row["corrective"] / max(1, row["labels"])
                print(
                    f"{row['run']:60s} baseline {b:5.1f} gain {row['gain']:+6.1f} labels "
                    f"{row['labels']:4d} corrective {row['corrective']:4d} ({share:.0%})"
                )
    trained = [r for r in rows if r["rounds"] > 0]
    share = np.array([r["corrective"] / r["labels"] for r in trained])
    gain = np.array([r["gain"] for r in trained])
    corr = float(np.corrcoef(share, gain)[0, 1]) if len(trained) > 2 else float("nan")
    print(
        json.dumps(
            {"runs": len(rows), "trained_runs": len(trained), "corr_share_gain": corr, "rows": rows}
        )
    )


if __name__ == "__main__":
    main()
