"""Simulator throughput: a 10-object YCB stream at 640x480 written as BOP.

Prints one JSON line last with physics_ms_per_scene, render_ms_per_frame (RGB-D + full and
visible masks), write_ms_per_frame, fps_1_worker and fps_2_workers (medians / wall clock).

    python bench/sim_throughput.py [--frames 100] [--scenes 4]
"""

from __future__ import annotations

import argparse
import json
import platform
import shutil
import statistics
import tempfile
import time
from pathlib import Path

from sim.config import GenerateConfig
from sim.configlib import load_config
from sim.generate import generate, prepare_root


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--frames", type=int, default=100, help="frames of the single-stream run")
    ap.add_argument("--scenes", type=int, default=4, help="scenes of the 1- and 2-worker runs")
    ap.add_argument("--scene-frames", type=int, default=25, help="frames per scene there")
    ap.add_argument("--config", default="scenes/ycbv_novel.yaml")
    args = ap.parse_args()
    base = [
        "objects.count=10",
        "distractors.count=0",
        "render.shading=pbr",
        "camera.preset=ycbv",
        "sensor.depth.enabled=false",
        "sensor.rgb.enabled=false",
    ]
    tmp = Path(tempfile.mkdtemp(prefix="ossid-bench-"))
    try:
        # Warm the asset cache and write models first: not part of the per-frame figures.
        cfg = load_config(GenerateConfig, args.config, base + ["scenes=1", f"frames={args.frames}"])
        prepare_root(cfg, tmp / "warm")
        stats = generate(cfg, tmp / "stream")[0]
        render = statistics.median(stats.render_ms[1:])  # frame 0 pays texture uploads
        write = statistics.median(stats.write_ms)
        fps = {}
        for workers in (1, 2):
            cfg = load_config(
                GenerateConfig,
                args.config,
                base + [f"scenes={args.scenes}", f"frames={args.scene_frames}"],
            )
            prepare_root(cfg, tmp / f"w{workers}")
            t0 = time.perf_counter()
            all_stats = generate(cfg, tmp / f"w{workers}", workers=workers)
            wall = time.perf_counter() - t0
            fps[workers] = sum(s.frames for s in all_stats) / wall
            physics = statistics.median(s.physics_s * 1e3 for s in all_stats)
        result = {
            "machine": f"{platform.node()} {platform.processor() or platform.machine()}",
            "frames_stream": stats.frames,
            "objects": 10,
            "physics_ms_per_scene": round(physics, 1),
            "render_ms_per_frame": round(render, 1),
            "write_ms_per_frame": round(write, 1),
            "render_plus_write_ms": round(render + write, 1),
            "fps_1_worker": round(fps[1], 2),
            "fps_2_workers": round(fps[2], 2),
            "speedup_2_workers": round(fps[2] / fps[1], 2),
        }
        print(json.dumps(result))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
