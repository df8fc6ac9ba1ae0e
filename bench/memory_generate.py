"""Long-run memory of generation: many small scenes in one process, RSS sampled every
``--every`` scenes. Growth after the first sample should stay small (renderers, pybullet
clients, GL contexts and caches released or reused).

    python bench/memory_generate.py --scenes 500 --every 50 [--scene ycbv_novel]

Prints one line per sample and a JSON line last (RSS in MiB per sample, growth after the
first sample in percent).
"""

from __future__ import annotations

import argparse
import json
import resource
import sys
import tempfile
import time
from pathlib import Path

SMALL = [
    "camera.width=160",
    "camera.height=120",
    "camera.fx=180",
    "camera.fy=180",
    "camera.cx=79.5",
    "camera.cy=59.5",
    "camera.radius_m=[0.6, 0.8]",
    "objects.count=[3, 5]",
    "distractors.count=[1, 2]",
]


def rss_mib() -> float:
    """Resident set size now (Linux /proc), MiB."""
    with open("/proc/self/statm") as f:
        pages = int(f.read().split()[1])
    return pages * resource.getpagesize() / 2**20


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenes", type=int, default=500)
    ap.add_argument("--frames", type=int, default=2)
    ap.add_argument("--every", type=int, default=50)
    ap.add_argument("--out", help="dataset folder (default: a temporary one)")
    ap.add_argument("--scene", default="ycbv_novel", help="scene config: a shipped name or YAML")
    args = ap.parse_args()
    from ossid.configs import load_named
    from sim.config import GenerateConfig
    from sim.generate import generate

    cfg = load_named(
        GenerateConfig,
        args.scene,
        "scenes",
        SMALL + [f"scenes={args.scenes}", f"frames={args.frames}", "seed=9090"],
    )
    out = Path(args.out or tempfile.mkdtemp(prefix="memory_generate_")) / "data"
    samples = []
    t0 = time.perf_counter()

    def on_scene(stats) -> None:
        n = len(samples_done) + 1
        samples_done.append(stats.scene_id)
        if n % args.every == 0:
            samples.append({"scenes": n, "rss_mib": rss_mib(), "s": time.perf_counter() - t0})
            print(f"{n} scenes: RSS {samples[-1]['rss_mib']:.0f} MiB", flush=True)

    samples_done: list[int] = []
    generate(cfg, out, workers=1, on_scene_done=on_scene)
    first, last = samples[0]["rss_mib"], samples[-1]["rss_mib"]
    print(
        json.dumps(
            {
                "scenes": args.scenes,
                "frames": args.frames,
                "every": args.every,
                "samples": samples,
                "growth_after_first_pct": 100.0 * (last - first) / first,
                "peak_rss_mib_ru_maxrss": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                "out": str(out),
            }
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
