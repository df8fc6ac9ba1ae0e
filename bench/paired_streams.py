"""One variant's per-stream difference between two recipes run in different experiments on
the same streams (matched by seed), pooled over several such pairs, with a 95% bootstrap
interval over the pooled streams (``bench/gap_share.py``'s ``mean_ci``; ``--paired`` there
compares two cells of one file).

    python bench/paired_streams.py B.json:CELL A.json:CELL [B2.json:CELL A2.json:CELL ...]
        [--variant ossid] [--metric det_map50] [--draws 10000]

Each pair gives B minus A per stream; the two files of a pair must hold the same seeds.
Prints each pair's per-stream differences, the pooled line and a JSON line last.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import sys
from pathlib import Path

import numpy as np

_spec = importlib.util.spec_from_file_location(
    "gap_share", Path(__file__).with_name("gap_share.py")
)
gap_share = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(gap_share)


def per_seed(ref: str, variant: str, metric: str) -> dict[int, float]:
    """``FILE:CELL`` -> {seed: the variant's metric on that stream}."""
    path, _, cell = ref.rpartition(":")
    if not path or not cell.isdigit():
        raise ValueError(f"{ref!r}: give FILE:CELL (a cell index of the results file)")
    results = json.loads(Path(path).read_text())
    cells = results["cells"]
    if int(cell) >= len(cells):
        raise ValueError(f"{ref!r}: the file has {len(cells)} cells")
    values = cells[int(cell)]["variants"][variant][metric]["values"]
    return dict(zip(results["seeds"], values))


def paired(refs: list[str], variant: str, metric: str) -> list[tuple[list[int], list[float]]]:
    """Per pair (B, A): the seeds and B - A per stream."""
    out = []
    for b_ref, a_ref in zip(refs[::2], refs[1::2]):
        b, a = per_seed(b_ref, variant, metric), per_seed(a_ref, variant, metric)
        if sorted(a) != sorted(b):
            raise ValueError(f"{b_ref} and {a_ref} hold different streams (seeds)")
        seeds = sorted(a)
        out.append((seeds, [b[s] - a[s] for s in seeds]))
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("refs", nargs="+", help="B.json:CELL A.json:CELL, repeated")
    ap.add_argument("--variant", default="ossid")
    ap.add_argument("--metric", default="det_map50")
    ap.add_argument("--draws", type=int, default=10000)
    args = ap.parse_args()
    if len(args.refs) % 2:
        ap.error("give the files in pairs: B.json:CELL A.json:CELL")
    try:
        pairs = paired(args.refs, args.variant, args.metric)
    except (ValueError, KeyError, OSError) as err:
        ap.error(str(err))
    for (b_ref, a_ref), (_, d) in zip(zip(args.refs[::2], args.refs[1::2]), pairs):
        print(f"{b_ref} - {a_ref}: " + ", ".join(f"{v:+.1f}" for v in d))
    d = np.array([v for _, ds in pairs for v in ds])
    lo, hi = gap_share.mean_ci(d, args.draws)
    up, down = int((d > 0).sum()), int((d < 0).sum())
    print(f"pooled {len(d)} streams: {d.mean():+.1f} [{lo:+.1f}, {hi:+.1f}] ({up} up, {down} down)")
    out = {"streams": len(d), "difference": float(d.mean()), "ci95": [lo, hi]}
    print(json.dumps(dict(out, up=up, down=down)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
