"""The share of the baseline-to-oracle gap OSSID closes, per cell of an experiment's
``results.json``, with a 95% bootstrap interval over its streams (paired: one draw of
streams for all three variants).

    python bench/gap_share.py runs/exp_appearance_heldout/results.json [--metric det_map50]

Prints a line per cell and a JSON line last.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np


def gap_share(base, ossid, oracle, n_boot: int = 10000, seed: int = 0):
    """(point, (lo, hi)) of 100 (mean ossid - mean base) / (mean oracle - mean base)."""
    base, ossid, oracle = (np.asarray(v, float) for v in (base, ossid, oracle))
    idx = np.random.default_rng(seed).integers(0, len(base), (n_boot, len(base)))

    def share(i):
        b = base[i].mean(-1)
        return 100.0 * (ossid[i].mean(-1) - b) / (oracle[i].mean(-1) - b)

    point = float(share(np.arange(len(base))[None])[0])
    lo, hi = np.percentile(share(idx), [2.5, 97.5])
    return point, (float(lo), float(hi))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results")
    ap.add_argument("--metric", default="det_map50")
    args = ap.parse_args()
    res = json.loads(open(args.results).read())
    out = []
    for cell in res["cells"]:
        v = {k: cell["variants"][k][args.metric]["values"] for k in ("baseline", "ossid", "oracle")}
        point, (lo, hi) = gap_share(v["baseline"], v["ossid"], v["oracle"])
        print(
            f"{cell['levels']}: gap share {point:.1f}% [{lo:.1f}, {hi:.1f}] ({len(v['ossid'])} streams)"
        )
        out.append({"levels": cell["levels"], "gap_share": point, "ci95": [lo, hi]})
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
