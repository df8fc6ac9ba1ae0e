"""Which signal tells a library query's object apart from an absent one (issue 49, item 2):
the area under the ROC curve, shown (visible >= 10%) against absent queries, of the detector's
top-box score and of the pose's confidence and score, over finished OSSID runs of an
experiment folder whose records carry no presence decision (the stage off). Ground truth,
for this analysis only.

    python docs/results/issue49_presence_dev/signals.py runs/lib_dev0
"""

import glob
import json
import sys
from pathlib import Path

import numpy as np

from ossid.analysis import query_rows
from ossid.online import GroundTruthStore


def auc(pos, neg) -> float:
    """P(a shown query's value > an absent one's), ties half (Mann-Whitney)."""
    pos, neg = np.asarray(pos, float), np.asarray(neg, float)
    if not len(pos) or not len(neg):
        return float("nan")
    both = np.concatenate([pos, neg])
    order = both.argsort(kind="stable")
    ranks = np.empty(len(both))
    ranks[order] = np.arange(1, len(both) + 1)
    for v in np.unique(both):  # average ranks of ties
        tie = both == v
        ranks[tie] = ranks[tie].mean()
    return float((ranks[: len(pos)].sum() - len(pos) * (len(pos) + 1) / 2) / (len(pos) * len(neg)))


def main(exp: Path) -> None:
    rows = []
    for rec in sorted(glob.glob(str(exp / "runs" / "*" / "ossid-*" / "records.json"))):
        recs = json.loads(Path(rec).read_text())
        if any(r.get("presence") for r in recs):
            continue
        gt = GroundTruthStore(exp / "data" / Path(rec).parent.parent.name)
        rows += list(zip(recs, query_rows(recs, gt)))
    print(f"{len(rows)} queries of OSSID runs without presence decisions")  # noqa: T201 (an analysis script: its output)
    groups = {
        "all": lambda r: True,
        "pretrained weights": lambda r: r["pretrained_detector"],
        "finetuned weights": lambda r: not r["pretrained_detector"],
    }
    signals = {
        "detector top score": lambda r: r["score"] if r["box"] is not None else 0.0,
        "pose confidence": lambda r: r["pose_confidence"] or 0.0,
        "pose score": lambda r: r["pose_score"] if r["pose_score"] is not None else -99.0,
    }
    out = {}
    for g, sel in groups.items():
        mine = [(r, q) for r, q in rows if sel(r)]
        shown = [r for r, q in mine if q.presence == "shown"]
        absent = [r for r, q in mine if q.presence == "absent"]
        out[g] = {"shown": len(shown), "absent": len(absent)}
        for s, f in signals.items():
            out[g][s] = auc([f(r) for r in shown], [f(r) for r in absent])
        print(g, json.dumps(out[g]))  # noqa: T201 (an analysis script: its output)
    print(json.dumps(out))  # noqa: T201 (an analysis script: its output)


if __name__ == "__main__":
    main(Path(sys.argv[1]))
