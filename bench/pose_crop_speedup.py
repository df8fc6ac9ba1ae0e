"""Pose estimation inside a crop vs on the full frame: median time per frame and BOP AR.

The same frames and targets, estimated twice in one process (side by side): with the full
frame, and inside a crop (``gt-box``: each instance's visible box enlarged 1.2x, the upper
bound of cropping; or ``detector`` with --detector WEIGHTS: OSSID's crop). Time per frame =
the sum over the frame's targets (the results CSV's BOP ``time``). Prints one JSON line last:
``full_ms``, ``crop_ms``, ``speedup``, ``full_ar``, ``crop_ar``.

    python bench/pose_crop_speedup.py --data DIR [--scorer weights/scorer_pretrain.pt]
        [--crop gt-box|detector --detector W] [--max-images 20]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import tempfile
from pathlib import Path

import torch

from ossid.evaluation import evaluate_poses, write_results_csv
from ossid.pose import estimate_dataset


def per_frame_ms(rows) -> float:
    times = {(r.scene_id, r.im_id): r.time_s for r in rows}
    return 1000 * statistics.median(times.values()) if times else float("nan")


def stage_ms_per_frame(timing: list[dict]) -> dict:
    """Median over frames of each stage's summed time (ms) over the frame's targets."""
    frames: dict = {}
    for r in timing:
        f = frames.setdefault((r["scene_id"], r["im_id"]), {})
        for k, v in r.items():
            if k not in ("scene_id", "im_id", "obj_id", "n_hypotheses"):
                f[k] = f.get(k, 0.0) + 1000 * v
    keys = sorted({k for f in frames.values() for k in f})
    return {k: round(statistics.median(f.get(k, 0.0) for f in frames.values()), 1) for k in keys}


def images_of(args) -> set[tuple[int, int]]:
    """The (scene_id, im_id) estimate_dataset visits with ``max_images`` (the first N)."""
    from sim.bop import open_bop

    obs, _ = open_bop(args.data, args.split)
    ims = sorted({(t.scene_id, t.im_id) for t in obs.targets()})
    return set(ims[: args.max_images])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--data", required=True)
    ap.add_argument("--split", default="test")
    ap.add_argument("--scorer", default="weights/scorer_pretrain.pt")
    ap.add_argument("--crop", default="gt-box", choices=["gt-box", "detector"])
    ap.add_argument("--detector", default="weights/detector_pretrain.pt")
    ap.add_argument("--max-images", type=int, default=20)
    args = ap.parse_args()
    torch.set_num_threads(2)
    result = {"machine": f"{platform.node()} {platform.machine()} {os.cpu_count()} cores"}
    with tempfile.TemporaryDirectory() as tmp:
        for name, region in (("crop", args.crop), ("full", "full")):
            rows, timing = estimate_dataset(
                args.data,
                args.scorer,
                region,
                args.split,
                args.detector if region == "detector" else None,
                max_images=args.max_images,
            )
            csv = Path(tmp) / f"{name}.csv"
            write_results_csv(csv, rows)
            ev = evaluate_poses(args.data, csv, args.split, images=images_of(args))
            result[f"{name}_ms"] = round(per_frame_ms(rows), 1)
            result[f"{name}_ar"] = round(ev["ar"], 1)
            result[f"{name}_ar_parts"] = [round(ev[k], 1) for k in ("ar_vsd", "ar_mssd", "ar_mspd")]
            result[f"{name}_stage_ms_per_frame"] = stage_ms_per_frame(timing)
    result["speedup"] = round(result["full_ms"] / result["crop_ms"], 2)
    result["crop"] = args.crop
    result["images"] = args.max_images
    print(json.dumps(result))


if __name__ == "__main__":
    main()
