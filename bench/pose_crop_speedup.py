"""Pose estimation inside a crop vs on the full frame: median time per frame and BOP AR.

The same frames and targets, estimated in one process (side by side): inside a crop
(``gt-box``: each instance's visible box enlarged 1.2x, the upper bound of cropping; or
``detector`` with --detector WEIGHTS: OSSID's crop), with and without ICP (``--icp both``),
with other PPF reference strides (``--ref-strides 10,20``: ``crop_stride10_ms``, ...),
and on the full frame in each ``--full-sampling`` mode (``equal``: sampled as the crop, the
paper's comparison; ``coarse``: resampled above 5000 points). Time per frame = the sum over
the frame's targets (the results CSV's BOP ``time``). Prints one JSON line last: ``crop_ms``,
``crop_ar``, ``full_equal_ms``, ..., ``speedup`` (full equal / crop), ``speedup_coarse``.

    python bench/pose_crop_speedup.py --data DIR [--scorer weights/scorer_pretrain.pt]
        [--crop gt-box|detector --detector W] [--max-images 20] [--icp no|yes|both]
        [--full-sampling equal,coarse]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import tempfile
from dataclasses import replace
from pathlib import Path

import torch

from ossid.evaluation import evaluate_poses, write_results_csv
from ossid.pose import estimate_dataset, pose_config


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
    ap.add_argument("--icp", default="no", choices=["no", "yes", "both"], help="ICP in the crop")
    ap.add_argument("--full-sampling", default="equal,coarse", help="full-frame modes to run")
    ap.add_argument(
        "--ref-strides",
        default="",
        help="also the crop with these PPF reference strides (comma-separated; shipped: 5)",
    )
    args = ap.parse_args()
    torch.set_num_threads(2)
    result = {"machine": f"{platform.node()} {platform.machine()} {os.cpu_count()} cores"}
    icps = {"no": [False], "yes": [True], "both": [False, True]}[args.icp]
    runs = [("crop_icp" if icp else "crop", args.crop, pose_config(icp)) for icp in icps]
    for stride in filter(None, args.ref_strides.split(",")):
        cfg = pose_config(False)
        hyp = replace(cfg.hypotheses, ppf_ref_stride=int(stride))
        runs.append((f"crop_stride{stride}", args.crop, replace(cfg, hypotheses=hyp)))
    runs += [
        (f"full_{mode}", "full", pose_config(False, mode))
        for mode in args.full_sampling.split(",")
        if mode
    ]
    with tempfile.TemporaryDirectory() as tmp:
        for name, region, cfg in runs:
            rows, timing = estimate_dataset(
                args.data,
                args.scorer,
                region,
                args.split,
                args.detector if region == "detector" else None,
                cfg,
                max_images=args.max_images,
            )
            csv = Path(tmp) / f"{name}.csv"
            write_results_csv(csv, rows)
            ev = evaluate_poses(args.data, csv, args.split, images=images_of(args))
            result[f"{name}_ms"] = round(per_frame_ms(rows), 1)
            result[f"{name}_ar"] = round(ev["ar"], 1)
            result[f"{name}_ar_parts"] = [round(ev[k], 1) for k in ("ar_vsd", "ar_mssd", "ar_mspd")]
            result[f"{name}_stage_ms_per_frame"] = stage_ms_per_frame(timing)
    crop = result.get("crop_ms") or result.get("crop_icp_ms")
    for mode in ("equal", "coarse"):
        if f"full_{mode}_ms" in result:
            key = "speedup" if mode == "equal" else "speedup_coarse"
            result[key] = round(result[f"full_{mode}_ms"] / crop, 2)
    result["crop"] = args.crop
    result["images"] = args.max_images
    print(json.dumps(result))


if __name__ == "__main__":
    main()
