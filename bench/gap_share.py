"""The share of the baseline-to-oracle gap OSSID closes, per cell of an experiment's
``results.json``, with a 95% bootstrap interval over its streams (paired: one draw of
streams for all three variants).

    python bench/gap_share.py runs/exp_appearance_heldout/results.json [--metric det_map50]
    python bench/gap_share.py A/results.json B/results.json --pool 0,0

``--pool``: one cell index per file, their streams pooled (independent streams of one
recipe), with OSSID - baseline and its interval over the pooled streams too, each variant's
pooled mean, and OSSID's labels a stream and their precision (over streams, and weighted by
labels) where the results hold them.
``--paired I,J``: cells I and J of one file (the same streams), each variant of J minus the
same variant of I, per stream, with a bootstrap interval over the streams:

    python bench/gap_share.py runs/exp_schedule_heldout/results.json --paired 0,1

``--oracle FILE`` (repeatable): the oracle's per-stream values from another experiment's
results on the very same streams (its first cell holding the oracle), for each file run
without it, from the oracle file of the same seeds (the oracle, detection only, reads no
crop setting: one run per stream serves every crop cell):

    python bench/gap_share.py docs/experiments/crop_heldout2/results.json \
        --oracle docs/experiments/crop_heldout2_oracle/results.json
    python bench/gap_share.py docs/experiments/crop_heldout/results.json \
        docs/experiments/crop_heldout2/results.json --pool 1,1 \
        --oracle docs/experiments/crop_heldout2_oracle/results.json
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


def mean_ci(d: np.ndarray, n_boot: int) -> tuple[float, float]:
    """95% bootstrap interval of the mean of the per-stream ``d`` (seed 0)."""
    idx = np.random.default_rng(0).integers(0, len(d), (n_boot, len(d)))
    lo, hi = np.percentile(d[idx].mean(-1), [2.5, 97.5])
    return float(lo), float(hi)


def label_summary(variants: list[dict], n_boot: int) -> dict | None:
    """Pooled labels of OSSID's runs: per stream, precision (mean over streams, its 95%
    interval, and weighted by each stream's label count) and the targets behind them; None
    when the results hold no label figures."""
    if not all("label_precision" in v and "labels" in v for v in variants):
        return None
    prec = np.asarray(sum((v["label_precision"]["values"] for v in variants), []), float)
    count = np.asarray(sum((v["labels"]["values"] for v in variants), []), float)
    lo, hi = mean_ci(prec, n_boot)
    return {
        "per_stream": float(count.mean()),
        "precision": float(prec.mean()),
        "precision_ci95": [lo, hi],
        "precision_weighted": float((prec * count).sum() / count.sum()),
        "targets": int(sum(v.get("targets", 0) for v in variants)),
    }


def paired(ap, args) -> int:
    """Per variant, cell J minus cell I over the same streams (mean and 95% interval)."""
    if len(args.results) != 1:
        ap.error("--paired compares two cells of one results file")
    cells = json.loads(open(args.results[0]).read())["cells"]
    try:
        i, j = (int(k) for k in args.paired.split(","))
        if min(i, j) < 0:
            raise IndexError(i, j)  # negative indices would count from the end
        cells[i], cells[j]
    except (ValueError, IndexError):
        ap.error(f"--paired {args.paired!r}: two cell indices I,J of the {len(cells)} cells")
    a, b = cells[i]["variants"], cells[j]["variants"]
    out = {}
    for name in (v for v in a if v in b):
        d = np.subtract(b[name][args.metric]["values"], a[name][args.metric]["values"])
        lo, hi = mean_ci(d, args.draws)
        out[name] = {
            "difference": float(d.mean()),
            "ci95": [lo, hi],
            "streams": len(d),
        }
        print(
            f"{name}: cell {j} - cell {i} {d.mean():+.1f} [{lo:+.1f}, {hi:+.1f}] ({len(d)} streams)"
        )
    print(json.dumps(out))
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", nargs="+")
    ap.add_argument("--metric", default="det_map50")
    ap.add_argument("--pool", help="a cell index per results file: pool their streams")
    ap.add_argument(
        "--oracle",
        action="append",
        default=[],
        help="results.json of the oracle on the same streams",
    )
    ap.add_argument("--paired", help="I,J: cell J minus cell I of one file, per variant")
    ap.add_argument("--draws", type=int, default=10000, help="bootstrap draws (10000)")
    args = ap.parse_args()
    if args.paired:
        return paired(ap, args)
    files = [json.loads(open(f).read()) for f in args.results]
    if args.oracle:
        others = [json.loads(open(p).read()) for p in args.oracle]
        for f in files:
            if all("oracle" in c["variants"] for c in f["cells"]):
                continue  # a file with its own oracle keeps it
            other = next((o for o in others if o["seeds"] == f["seeds"]), None)
            if other is None:
                seeds = "; ".join(str(o["seeds"]) for o in others)
                ap.error(f"--oracle: seeds {seeds} are not those of {f['seeds']}")
            source = next(c for c in other["cells"] if "oracle" in c["variants"])
            for c in f["cells"]:
                c["variants"].setdefault("oracle", source["variants"]["oracle"])
    if args.pool:
        picks = [int(k) for k in args.pool.split(",")]
        if len(picks) != len(files):
            ap.error("--pool needs one cell index per results file")
        cells = [f["cells"][k] for f, k in zip(files, picks)]
        names = ("baseline", "ossid") + (
            ("oracle",) if all("oracle" in c["variants"] for c in cells) else ()
        )
        v = {k: sum((c["variants"][k][args.metric]["values"] for c in cells), []) for k in names}
        d = np.subtract(v["ossid"], v["baseline"])
        dlo, dhi = mean_ci(d, args.draws)
        line = f"pooled {len(d)} streams: ossid - baseline {d.mean():+.1f} [{dlo:+.1f}, {dhi:+.1f}]"
        pooled = {"streams": len(d), "difference": float(d.mean()), "difference_ci95": [dlo, dhi]}
        if "oracle" in v:  # the gap share needs the oracle in every pooled cell
            point, (lo, hi) = gap_share(v["baseline"], v["ossid"], v["oracle"], args.draws)
            line += f", gap share {point:.1f}% [{lo:.1f}, {hi:.1f}]"
            pooled.update(gap_share=point, ci95=[lo, hi])
        print(line)
        pooled["means"] = {}
        for k in names:
            m = np.asarray(v[k], float)
            lo, hi = mean_ci(m, args.draws)
            pooled["means"][k] = {"mean": float(m.mean()), "ci95": [lo, hi]}
            print(f"  {k} {args.metric} {m.mean():.1f} [{lo:.1f}, {hi:.1f}]")
        labels = label_summary([c["variants"]["ossid"] for c in cells], args.draws)
        if labels:
            pooled["labels"] = labels
            lo, hi = labels["precision_ci95"]
            print(
                f"  ossid labels {labels['per_stream']:.0f} a stream, precision"
                f" {labels['precision']:.1f}% [{lo:.1f}, {hi:.1f}] over streams,"
                f" {labels['precision_weighted']:.1f}% weighted by labels;"
                f" {labels['targets']} targets"
            )
        print(json.dumps(pooled))
        return 0
    out = []
    for cell in (c for f in files for c in f["cells"]):
        v = {k: cell["variants"][k][args.metric]["values"] for k in ("baseline", "ossid", "oracle")}
        point, (lo, hi) = gap_share(v["baseline"], v["ossid"], v["oracle"], args.draws)
        print(
            f"{cell['levels']}: gap share {point:.1f}% [{lo:.1f}, {hi:.1f}] ({len(v['ossid'])} streams)"
        )
        out.append({"levels": cell["levels"], "gap_share": point, "ci95": [lo, hi]})
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
