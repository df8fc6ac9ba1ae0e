"""Simulator throughput: a 10-object YCB stream at 640x480 written as BOP.

Prints one JSON line last: physics_ms_per_scene, render_ms_per_frame (RGB-D + full and
visible masks), write_ms_per_frame (medians), and fps with 1 and 2 worker processes
(frames / wall clock of `generate`, each run in a fresh process). `fps_1_worker` uses the
default threading (llvmpipe and the PNG encoder use both cores); `fps_1_worker_1_thread`
pins one worker to one rasteriser thread, the per-worker setting of the 2-worker run.

    python bench/sim_throughput.py [--frames 100] [--scenes 4] [--scene-frames 25] [--shading pbr]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from sim.config import GenerateConfig
from sim.configlib import load_config
from sim.generate import generate, prepare_root


def _overrides(args, scenes: int, frames: int) -> list[str]:
    return [
        "objects.count=10",
        "distractors.count=0",
        f"render.shading={args.shading}",
        "camera.preset=ycbv",
        "sensor.depth.enabled=false",
        "sensor.rgb.enabled=false",
        f"scenes={scenes}",
        f"frames={frames}",
    ]


def child(args) -> None:
    """Times one `generate` run in this fresh process (after a warm-up of the asset cache)."""
    cfg = load_config(GenerateConfig, args.config, _overrides(args, args.scenes, args.scene_frames))
    prepare_root(cfg, Path(args.child))
    t0 = time.perf_counter()
    stats = generate(cfg, args.child, workers=args.workers)
    wall = time.perf_counter() - t0
    print(
        json.dumps(
            {
                "frames": sum(s.frames for s in stats),
                "wall_s": wall,
                "physics_ms": [s.physics_s * 1e3 for s in stats],
            }
        )
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--frames", type=int, default=100, help="frames of the single-stream run")
    ap.add_argument("--scenes", type=int, default=4, help="scenes of the 1- and 2-worker runs")
    ap.add_argument("--scene-frames", type=int, default=25, help="frames per scene there")
    ap.add_argument("--config", default="scenes/ycbv_novel.yaml")
    ap.add_argument("--shading", default="pbr", choices=["pbr", "fast"])
    ap.add_argument("--workers", type=int, default=1, help=argparse.SUPPRESS)
    ap.add_argument("--child", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        return child(args)
    tmp = Path(tempfile.mkdtemp(prefix="ossid-bench-"))
    try:
        cfg = load_config(GenerateConfig, args.config, _overrides(args, 1, args.frames))
        prepare_root(cfg, tmp / "stream")  # warms the asset cache and writes models first
        stats = generate(cfg, tmp / "stream")[0]
        render = statistics.median(stats.render_ms[1:])  # frame 0 pays texture uploads
        write = statistics.median(stats.write_ms)
        runs = {}
        for name, workers, env in (
            ("1", 1, {}),
            ("1_thread", 1, {"LP_NUM_THREADS": "1"}),
            ("2", 2, {}),
        ):
            out = subprocess.run(
                [
                    sys.executable,
                    __file__,
                    "--child",
                    str(tmp / f"run_{name}"),
                    "--workers",
                    str(workers),
                    "--config",
                    args.config,
                    "--shading",
                    args.shading,
                    "--scenes",
                    str(args.scenes),
                    "--scene-frames",
                    str(args.scene_frames),
                ],
                env={**os.environ, **env},
                check=True,
                capture_output=True,
                text=True,
            )
            runs[name] = json.loads(out.stdout.strip().splitlines()[-1])
        fps = {k: r["frames"] / r["wall_s"] for k, r in runs.items()}
        physics = statistics.median(ms for r in runs.values() for ms in r["physics_ms"])
        result = {
            "machine": f"{platform.node()} {platform.machine()} {os.cpu_count()} cores",
            "frames_stream": stats.frames,
            "objects": 10,
            "shading": args.shading,
            "physics_ms_per_scene": round(physics, 1),
            "render_ms_per_frame": round(render, 1),
            "write_ms_per_frame": round(write, 1),
            "render_plus_write_ms": round(render + write, 1),
            "fps_1_worker": round(fps["1"], 2),
            "fps_1_worker_1_thread": round(fps["1_thread"], 2),
            "fps_2_workers": round(fps["2"], 2),
            "speedup_2_workers": round(fps["2"] / fps["1"], 2),
            "speedup_2_workers_vs_1_thread": round(fps["2"] / fps["1_thread"], 2),
        }
        print(json.dumps(result))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
