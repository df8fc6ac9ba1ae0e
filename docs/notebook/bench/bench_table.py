"""The bench's difference table from variants run in separate folders: 95% bootstrap
intervals over the streams (paired) of each variant's mAP and AR, OSSID - baseline,
OSSID - oracle, oracle - baseline, AR OSSID - zephyr and the gap share, with
``ossid.experiment.bench_intervals`` over their ``metrics.json``.

    python bench/bench_table.py baseline=runs/bench21/baseline/metrics.json \\
        zephyr=runs/bench21/zephyr/metrics.json ossid=runs/bench21_all/ossid/metrics.json \\
        oracle=runs/bench14c/oracle/metrics.json

Prints a line per figure and a JSON line last.
"""

from __future__ import annotations

import json
import sys

from ossid.experiment import DetectionUnits, bench_intervals

PAIRS = [
    ("map50", "ossid", "baseline"),
    ("map50", "ossid", "oracle"),
    ("map50", "oracle", "baseline"),
    ("ar", "ossid", "zephyr"),
    ("ar", "ossid", "baseline"),
]


def main() -> int:
    runs = dict(a.split("=", 1) for a in sys.argv[1:])
    ms = {v: json.loads(open(p).read()) for v, p in runs.items()}
    units = {v: DetectionUnits.from_dict(m["det_units"]) for v, m in ms.items()}
    counts = {v: {int(k): c for k, c in m["pose_scene_counts"].items()} for v, m in ms.items()}
    pairs = [p for p in PAIRS if p[1] in ms and p[2] in ms]
    shares = [("ossid", "baseline", "oracle")] if {"ossid", "baseline", "oracle"} <= set(ms) else []
    iv = bench_intervals(units, counts, pairs, shares)
    for v, d in iv["variants"].items():
        for k, x in d.items():
            lo, hi = x["ci95"]
            print(f"{v} {k}: {x['value']:.1f} [{lo:.1f}, {hi:.1f}] ({x['targets']} targets)")
    for k, x in {**iv["differences"], **iv["shares"]}.items():
        lo, hi = x["ci95"]
        print(f"{k}: {x['value']:+.1f} [{lo:+.1f}, {hi:+.1f}] ({x['targets']} targets)")
    print(json.dumps(iv, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
