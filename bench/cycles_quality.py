"""Cycles' quality against its time per frame: the settings of the photoreal streams (issue 39).

    python bench/cycles_quality.py [--scene ycbv_novel] [--seed 4243] [--frames 1]
        [--settings 1:none,1:intel,4:none,4:intel,16:none,16:intel] [--reference 128:none]
        [--threads 1] [--out runs/cycles_quality]

Renders the first ``--frames`` frames of one scene (sensor noise off, so the images are the
renderer's) with Cycles at each ``samples:denoiser`` setting and at a reference setting (many
samples, no denoiser: the converged image as closely as this machine affords), and reports
per setting the median time a frame (the worker's scene set-up excluded) and the image's
PSNR (dB) and mean absolute error (uint8 levels) against the reference, over the frames.
Writes a side-by-side PNG of one crop per setting; prints a table and a JSON line last.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np
from PIL import Image

from ossid.configs import load_named
from sim.config import GenerateConfig
from sim.generate.sampling import build_scene, object_table
from sim.photoreal import BlenderRenderer, BlenderSettings


def parse_setting(text: str) -> tuple[int, str]:
    samples, _, denoiser = text.partition(":")
    return int(samples), denoiser or "none"


def render_frames(scene, assets, samples: int, denoiser: str, threads: int, frames: int):
    """(images (frames, H, W, 3) uint8, seconds a frame, each) at one setting."""
    settings = BlenderSettings(samples=samples, denoiser=denoiser, threads=threads)
    images, times = [], []
    with BlenderRenderer(scene.intrinsics, settings) as b:
        b.set_scene(scene.objects, assets, scene.environment)
        for T in scene.T_world_cams[:frames]:
            t0 = time.perf_counter()
            images.append(b.render(T).rgb)
            times.append(time.perf_counter() - t0)
    return np.stack(images), times


def psnr(a: np.ndarray, b: np.ndarray) -> float:
    mse = float(np.mean((a.astype(np.float64) - b.astype(np.float64)) ** 2))
    return float("inf") if mse == 0 else 10.0 * np.log10(255.0**2 / mse)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scene", default="ycbv_novel")
    ap.add_argument("--seed", type=int, default=4243)
    ap.add_argument("--frames", type=int, default=1)
    ap.add_argument("--settings", default="1:none,1:intel,4:none,4:intel,16:none,16:intel")
    ap.add_argument("--reference", default="128:none")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out", default="runs/cycles_quality")
    args = ap.parse_args()

    cfg = load_named(
        GenerateConfig,
        args.scene,
        "scenes",
        [
            f"seed={args.seed}",
            "scenes=1",
            f"frames={max(args.frames, 2)}",
            "sensor.depth.enabled=false",
            "sensor.rgb.enabled=false",
        ],
    )
    scene, assets = build_scene(cfg, 0, *object_table(cfg))
    ref_s, ref_d = parse_setting(args.reference)
    ref, ref_t = render_frames(scene, assets, ref_s, ref_d, args.threads, args.frames)
    rows = [{"setting": args.reference, "ms": 1000 * float(np.median(ref_t)), "psnr_db": None}]
    crops = [ref[0, 120:360, 160:480]]
    for text in args.settings.split(","):
        s, d = parse_setting(text)
        imgs, t = render_frames(scene, assets, s, d, args.threads, args.frames)
        rows.append(
            {
                "setting": text,
                "ms": 1000 * float(np.median(t)),
                "psnr_db": float(np.mean([psnr(a, b) for a, b in zip(imgs, ref)])),
                "mae": float(np.mean(np.abs(imgs.astype(float) - ref.astype(float)))),
            }
        )
        crops.append(imgs[0, 120:360, 160:480])
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.concatenate(crops, 1)).save(out / "settings.png")
    print(f"reference {args.reference}: {rows[0]['ms']:.0f} ms a frame")
    print("| samples:denoiser | ms a frame | PSNR against the reference (dB) | MAE (levels) |")
    print("|---|---|---|---|")
    for r in rows[1:]:
        print(f"| {r['setting']} | {r['ms']:.0f} | {r['psnr_db']:.1f} | {r['mae']:.2f} |")
    print(
        json.dumps(
            {
                "bench": "cycles_quality",
                "machine": platform.processor() or platform.machine(),
                "frames": args.frames,
                "threads": args.threads,
                "reference": args.reference,
                "rows": rows,
                "crops": str(out / "settings.png"),
            }
        )
    )


if __name__ == "__main__":
    main()
