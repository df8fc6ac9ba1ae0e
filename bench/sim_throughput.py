"""Simulator throughput: a 10-object YCB stream at 640x480 written as BOP.

Prints one JSON line last: physics_ms_per_scene, render_ms_per_frame (RGB-D + full and
visible masks), write_ms_per_frame (medians), and fps with 1 and 2 worker processes
(frames / wall clock of `generate`, each run in a fresh process). `fps_1_worker` uses the
default threading (llvmpipe and the PNG encoder use both cores); `fps_1_worker_1_thread`
pins one worker to one rasteriser thread, the per-worker setting of the 2-worker run.

``--backend ray`` adds the same runs on a local Ray instance with 1 and 2 CPUs (one scene
task per CPU, one rasteriser thread each; scene files sent to the driver, or written by the
tasks with ``--shared-fs``): fps with and without Ray's start and stop, Ray's overhead per
scene against the local run with the same parallelism, where a scene's time goes (in the
task, packing, the driver's writing), and the resident memory of Ray's head processes
(gcs_server and raylet; their helpers: monitor, log monitor, dashboard and agents, which Ray
starts when its `default` extra's packages are installed) and of its workers, sampled every
0.2 s.

    python bench/sim_throughput.py [--frames 100] [--scenes 4] [--scene-frames 25] [--shading pbr]
        [--backend local|ray] [--shared-fs]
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

from ossid.configs import load_named
from sim.config import GenerateConfig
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


class MemorySampler:
    """Peak resident memory (MiB) of this process's descendants, by Ray role, every 0.2 s."""

    HEAD = ("gcs_server", "raylet")

    def __init__(self):
        import threading

        self.peak = {"head": 0.0, "head_helpers": 0.0, "workers": 0.0}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _sample(self) -> None:
        import psutil

        now = dict.fromkeys(self.peak, 0.0)
        for p in psutil.Process().children(recursive=True):
            try:
                name, cmd, rss = p.name(), " ".join(p.cmdline()), p.memory_info().rss
            except psutil.Error:
                continue
            if name in self.HEAD:
                role = "head"
            elif (name.startswith("ray::") and not name.endswith("Agent")) or (
                "default_worker.py" in cmd
            ):
                role = "workers"  # ray::IDLE, ray::run_scene_task
            else:  # autoscaler monitor, log monitor, dashboard, its agents
                role = "head_helpers"
            now[role] += rss / 2**20
        for k, v in now.items():
            self.peak[k] = max(self.peak[k], v)

    def _run(self) -> None:
        while not self._stop.wait(0.2):
            self._sample()

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join()


def child(args) -> None:
    """Times one `generate` run in this fresh process (after a warm-up of the asset cache)."""
    cfg = load_named(
        GenerateConfig, args.config, "scenes", _overrides(args, args.scenes, args.scene_frames)
    )
    prepare_root(cfg, Path(args.child))
    result = {}
    if args.backend == "ray":
        from sim.generate import RayOptions, RaySession

        opts = RayOptions(num_cpus=args.workers, shared_fs=args.shared_fs)
        t0 = time.perf_counter()
        with MemorySampler() as mem:
            with RaySession(opts) as session:
                t1 = time.perf_counter()
                stats = generate(cfg, args.child, ray_options=opts)
                t2 = time.perf_counter()
            t3 = time.perf_counter()
        wall, result["ray_init_s"], result["ray_shutdown_s"] = t3 - t0, session.init_s, t3 - t2
        result["wall_without_start_stop_s"] = t2 - t1
        result["memory_mib"] = mem.peak
        result["ray"] = [s.ray for s in stats]
    else:
        t0 = time.perf_counter()
        stats = generate(cfg, args.child, workers=args.workers)
        wall = time.perf_counter() - t0
    result.update(
        frames=sum(s.frames for s in stats),
        wall_s=wall,
        physics_ms=[s.physics_s * 1e3 for s in stats],
    )
    print(json.dumps(result))


def _ray_figures(runs: dict, scenes: int) -> dict:
    """Ray's figures beside the local runs of the same parallelism."""
    out = {}
    for w, local in (("1", "1_thread"), ("2", "2")):
        r, loc = runs[f"ray_{w}"], runs[local]
        out[f"fps_ray_{w}_workers"] = round(r["frames"] / r["wall_s"], 2)
        out[f"fps_ray_{w}_workers_without_start_stop"] = round(
            r["frames"] / r["wall_without_start_stop_s"], 2
        )
        out[f"ray_{w}_overhead_ms_per_scene"] = round(
            (r["wall_without_start_stop_s"] - loc["wall_s"]) / scenes * 1e3, 1
        )
        # time a CPU slot spent outside scene tasks (scheduling, worker start and imports,
        # transfers, the driver's writing), per scene; for 1 worker the tasks run one by one
        busy = sum(t["scene_s"] + t["pack_s"] for t in r["ray"])
        out[f"ray_{w}_outside_tasks_ms_per_scene"] = round(
            (r["wall_without_start_stop_s"] * int(w) - busy) / scenes * 1e3, 1
        )
        out[f"ray_{w}_start_s"] = round(r["ray_init_s"], 2)
        out[f"ray_{w}_stop_s"] = round(r["ray_shutdown_s"], 2)
        out[f"ray_{w}_peak_rss_mib"] = {k: round(v, 1) for k, v in r["memory_mib"].items()}
    per_scene = [t for w in ("1", "2") for t in runs[f"ray_{w}"]["ray"]]
    for key in ("scene_s", "pack_s", "unpack_s"):
        out[f"ray_task_{key.replace('_s', '_ms')}_median"] = round(
            statistics.median(t[key] for t in per_scene) * 1e3, 1
        )
    out["ray_mib_per_scene"] = round(statistics.median(t["bytes"] for t in per_scene) / 2**20, 2)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--frames", type=int, default=100, help="frames of the single-stream run")
    ap.add_argument("--scenes", type=int, default=4, help="scenes of the 1- and 2-worker runs")
    ap.add_argument("--scene-frames", type=int, default=25, help="frames per scene there")
    ap.add_argument("--config", default="ycbv_novel", help="scene config: a shipped name or YAML")
    ap.add_argument("--shading", default="pbr", choices=["pbr", "fast"])
    ap.add_argument("--backend", default="local", choices=["local", "ray"])
    ap.add_argument("--shared-fs", action="store_true", help="Ray tasks write the scenes")
    ap.add_argument("--workers", type=int, default=1, help=argparse.SUPPRESS)
    ap.add_argument("--child", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        return child(args)
    tmp = Path(tempfile.mkdtemp(prefix="ossid-bench-"))
    try:
        cfg = load_named(GenerateConfig, args.config, "scenes", _overrides(args, 1, args.frames))
        prepare_root(cfg, tmp / "stream")  # warms the asset cache and writes models first
        stats = generate(cfg, tmp / "stream")[0]
        render = statistics.median(stats.render_ms[1:])  # frame 0 pays texture uploads
        write = statistics.median(stats.write_ms)
        runs = {}
        plan = [
            ("1", 1, {}, "local"),
            ("1_thread", 1, {"LP_NUM_THREADS": "1"}, "local"),
            ("2", 2, {}, "local"),
        ]
        if args.backend == "ray":
            plan += [("ray_1", 1, {}, "ray"), ("ray_2", 2, {}, "ray")]
        for name, workers, env, backend in plan:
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
                    "--backend",
                    backend,
                ]
                + (["--shared-fs"] if args.shared_fs else []),
                env={**os.environ, **env},
                check=True,
                capture_output=True,
                text=True,
            )
            runs[name] = json.loads(out.stdout.strip().splitlines()[-1])
        fps = {k: r["frames"] / r["wall_s"] for k, r in runs.items()}
        physics = statistics.median(
            ms for k, r in runs.items() if not k.startswith("ray") for ms in r["physics_ms"]
        )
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
        if args.backend == "ray":
            result["scenes"], result["scene_frames"] = args.scenes, args.scene_frames
            result["ray_files_via"] = "shared_fs" if args.shared_fs else "driver"
            result.update(_ray_figures(runs, args.scenes))
        print(json.dumps(result))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
