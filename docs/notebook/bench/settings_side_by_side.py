"""Two `heldout` results on the same streams (e.g. the listed and the scene target settings),
side by side per stream, with paired differences over the streams (95% bootstrap interval of
the mean, the project's bootstrap, seed 0).

    python bench/settings_side_by_side.py LISTED/results.json SCENE/results.json

Prints the per-stream values of each figure and variant, then the paired lines; the last line
is one JSON object of the paired figures.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from ossid.analysis import interval_of_mean

FIGURES = ("det_map50", "pose_ar", "pose_det_ap", "label_precision", "labels", "ms_per_frame")
VARIANTS = ("baseline", "zephyr", "ossid", "oracle")


def values(cell: dict, variant: str, key: str) -> np.ndarray:
    return np.asarray(cell["variants"][variant][key]["values"], float)


def fmt(a) -> str:
    return "-" if a is None else " ".join(f"{x:7.1f}" for x in a)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("a", help="results.json of the first setting (listed)")
    ap.add_argument("b", help="results.json of the second setting (scene), same seeds")
    args = ap.parse_args()
    ra, rb = json.load(open(args.a)), json.load(open(args.b))
    if ra["seeds"] != rb["seeds"]:
        raise SystemExit(f"not the same streams: seeds {ra['seeds']} and {rb['seeds']}")
    a, b = ra["cells"][0], rb["cells"][0]
    print("seeds", ra["seeds"])
    for k in FIGURES:
        for v in VARIANTS:
            va = values(a, v, k) if v in a["variants"] else None
            vb = values(b, v, k) if v in b["variants"] else None
            if va is not None or vb is not None:
                print(f"{k:16s} {v:9s} first: {fmt(va)} | second: {fmt(vb)}")

    def gain(c):
        return values(c, "ossid", "det_map50") - values(c, "baseline", "det_map50")

    lines = {
        "gain first": gain(a),
        "gain second": gain(b),
        "second - first gain": gain(b) - gain(a),
        "ossid second - first": values(b, "ossid", "det_map50") - values(a, "ossid", "det_map50"),
        "baseline second - first": values(b, "baseline", "det_map50")
        - values(a, "baseline", "det_map50"),
        "ms ossid second / first": values(b, "ossid", "ms_per_frame")
        / values(a, "ossid", "ms_per_frame"),
        "ms baseline second / first": values(b, "baseline", "ms_per_frame")
        / values(a, "baseline", "ms_per_frame"),
    }
    if "zephyr" in b["variants"]:
        lines["6D ossid - zephyr (second)"] = values(b, "ossid", "pose_det_ap") - values(
            b, "zephyr", "pose_det_ap"
        )
    out = {}
    for name, arr in lines.items():
        iv = interval_of_mean(arr.tolist(), 10000, np.random.default_rng(0))
        out[name] = {"mean": iv.value, "ci95": list(iv.ci95), "values": arr.tolist()}
        lo, hi = iv.ci95
        print(
            f"{name:28s} {iv.value:+.2f} [{lo:+.2f}, {hi:+.2f}] per stream {np.round(arr, 2).tolist()}"
        )
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
