"""What a stream regime looks like: mean visible box size, objects per frame, occlusion.

    python bench/regime_stats.py DATA [DATA ...]

For each BOP dataset (e.g. one generated from scenes/ycbv_novel.yaml and one from
scenes/lmo_like.yaml): per frame, the targets (ground-truth instances), the visible targets
(the BOP test targets' rule: visible fraction >= 0.1), the distractors (untargeted clutter,
scene_gt_distractors.json) and, over the visible targets, the visible box size
(sqrt(w * h) of bbox_visib, px) and the visible fraction. One JSON line per dataset, the
last line all of them.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np


def regime_stats(root: Path, split: str = "test", min_visib: float = 0.1) -> dict:
    sides, fracs, per_frame, visible, distract = [], [], [], [], []
    for scene in sorted(p for p in (root / split).iterdir() if p.is_dir()):
        info = json.loads((scene / "scene_gt_info.json").read_text())
        dfile = scene / "scene_gt_distractors.json"
        dis = json.loads(dfile.read_text()) if dfile.is_file() else {}
        for im, insts in info.items():
            per_frame.append(len(insts))
            distract.append(len(dis.get(im, [])))
            vis = [g for g in insts if g["visib_fract"] >= min_visib]
            visible.append(len(vis))
            for g in vis:
                w, h = g["bbox_visib"][2], g["bbox_visib"][3]
                sides.append(float(np.sqrt(max(w, 0) * max(h, 0))))
                fracs.append(g["visib_fract"])
    return {
        "data": str(root),
        "frames": len(per_frame),
        "targets_per_frame": float(np.mean(per_frame)),
        "visible_targets_per_frame": float(np.mean(visible)),
        "distractors_per_frame": float(np.mean(distract)),
        "objects_per_frame": float(np.mean(per_frame) + np.mean(distract)),
        "visible_box_px_mean": float(np.mean(sides)),
        "visible_box_px_median": float(np.median(sides)),
        "visib_fract_mean": float(np.mean(fracs)),
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("data", nargs="+")
    p.add_argument("--split", default="test")
    args = p.parse_args(argv)
    rows = [regime_stats(Path(d), args.split) for d in args.data]
    for r in rows:
        print(json.dumps(r))
    print(json.dumps({"regimes": rows}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
