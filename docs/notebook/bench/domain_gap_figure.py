# Made docs/domain_gap.jpg (README, issue 39: `runs/domain_gap --cells 0 2`, ec9ed34; before it
# `runs/domain_shift`, f54720b); moved from bench/ by issue 47, its import now ossid.figures.
"""The domain gap's qualitative figure (issue 39): one frame of a finished `domain_shift` or
`domain_gap` experiment, one row a cell (e.g. pyrender on top, Cycles below), with the
pretrained detector's boxes (left) and OSSID's (right) on each.

    python docs/notebook/bench/domain_gap_figure.py runs/domain_shift --out docs/domain_gap.jpg
    python docs/notebook/bench/domain_gap_figure.py runs/domain_gap --cells 0 2 \
        --names "rasteriser" "Cycles, unseen table clutter" --out docs/domain_gap.jpg

Each row is :func:`ossid.figures.plot_before_after` of one cell (the last
frame of the cell's first stream: the same frame, poses and camera in both rows); the rows are
stacked into one JPEG. The ground truth is read for the figure only. Prints a JSON line last.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

import numpy as np
from PIL import Image

from ossid.figures import experiment_before_after, plot_before_after


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", help="a finished domain_shift experiment folder")
    ap.add_argument("--out", default="docs/domain_gap.jpg")
    ap.add_argument("--width", type=int, default=1400, help="the figure's width, pixels")
    ap.add_argument("--cells", type=int, nargs="*", help="the cells drawn, in order (default all)")
    ap.add_argument("--names", nargs="*", help="a row title per drawn cell (default its level)")
    args = ap.parse_args()
    run = Path(args.run)
    results = json.loads((run / "results.json").read_text())
    n_cells = len(results["cells"])
    if args.cells and not all(0 <= k < n_cells for k in args.cells):
        ap.error(f"--cells {args.cells}: {run / 'results.json'} has cells 0..{n_cells - 1}")
    if args.names and len(args.names) != len(args.cells or range(n_cells)):
        ap.error(
            f"--names gives {len(args.names)} title(s) for {len(args.cells or range(n_cells))} row(s)"
        )
    rows, frames = [], []
    with tempfile.TemporaryDirectory() as tmp:
        cells = args.cells if args.cells else range(n_cells)
        for row, k in enumerate(cells):
            level = next(iter(results["cells"][k]["levels"].values()))
            data = experiment_before_after(run, results, cell=k)
            frames.append([data.scene_id, data.im_id, level])
            name = "Cycles" if level == "blenderproc" else str(level)
            if args.names:
                name = args.names[row]
            png = plot_before_after(
                data,
                Path(tmp) / f"{k}.png",
                titles=(f"pretrained detector, {name}", f"OSSID, {name}"),
            )
            img = Image.open(png).convert("RGB")
            h = round(img.height * args.width / img.width)
            rows.append(np.asarray(img.resize((args.width, h), Image.LANCZOS)))
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.concatenate(rows, 0)).save(out, quality=85)
    print(json.dumps({"bench": "domain_gap_figure", "out": str(out), "frames": frames}))


if __name__ == "__main__":
    main()
