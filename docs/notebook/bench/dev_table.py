"""Rows of the development sweep's table (docs/benchmarks.md, "Adaptation recipe"): each run
of bench/dev_sweep.sh against the baseline run on the same stream, with 95% bootstrap
intervals over its streams (paired for the difference).

    python bench/dev_table.py --baseline runs/dev_inplane6/baseline runs/dev/NAME [...]

Prints one markdown row per run and a JSON line last.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ossid.experiment import DetectionUnits, bench_intervals


def variant_metrics(run: Path) -> tuple[str, dict]:
    """(variant, metrics) of a run folder holding one variant (or a variant folder)."""
    if (run / "metrics.json").is_file() and "det_map50" in json.loads(
        (run / "metrics.json").read_text()
    ):
        return run.name, json.loads((run / "metrics.json").read_text())
    m = json.loads((run / "metrics.json").read_text())
    names = [k for k in m if not k.startswith("_")]
    if len(names) != 1:
        raise SystemExit(f"{run}: expected one variant, found {names}")
    return names[0], m[names[0]]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--baseline", required=True, type=Path)
    ap.add_argument("runs", nargs="+", type=Path)
    args = ap.parse_args()
    _, base = variant_metrics(args.baseline)
    rows = []
    for run in args.runs:
        v, m = variant_metrics(run)
        units = {
            "baseline": DetectionUnits.from_dict(base["det_units"]),
            "x": DetectionUnits.from_dict(m["det_units"]),
        }
        counts = {
            "baseline": {int(k): c for k, c in base["pose_scene_counts"].items()},
            "x": {int(k): c for k, c in m["pose_scene_counts"].items()},
        }
        iv = bench_intervals(
            units, counts, [("map50", "x", "baseline"), ("ar", "x", "baseline")], []
        )
        mv, d = iv["variants"]["x"]["map50"], iv["differences"]["map50: x - baseline"]
        ar = iv["differences"]["ar: x - baseline"]
        lab = m.get("label_rounds") or []
        n_lab = sum(r["labels"] for r in lab)
        right = sum(
            r["labels"] * r["precision"] / 100 for r in lab if r.get("precision") is not None
        )
        final = (m.get("map_curve") or [{}])[-1].get("map50")
        row = {
            "run": run.name,
            "variant": v,
            "map50": mv["value"],
            "map50_ci": mv["ci95"],
            "minus_baseline": d["value"],
            "minus_baseline_ci": d["ci95"],
            "ar_minus_baseline": ar["value"],
            "ar_minus_baseline_ci": ar["ci95"],
            "labels": m["labels"],
            "label_precision": 100 * right / n_lab if n_lab else None,
            "final_snapshot_map50": final,
            "targets": mv["targets"],
        }
        rows.append(row)
        prec = f"{row['label_precision']:.1f}%" if row["label_precision"] is not None else "-"
        fin = f"{final:.1f}" if final is not None else "-"
        print(
            f"| {run.name} | {mv['value']:.1f} [{mv['ci95'][0]:.1f}, {mv['ci95'][1]:.1f}] | "
            f"{d['value']:+.1f} [{d['ci95'][0]:+.1f}, {d['ci95'][1]:+.1f}] | "
            f"{m['labels']} ({prec}) | {fin} |"
        )
    print(json.dumps(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
