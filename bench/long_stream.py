"""Does the loop slow down or grow over a long stream? One variant over one long stream (a
single static scene, e.g. 500 frames), the wall time of every frame and the process's
resident memory along the way.

    python bench/long_stream.py --data DATA [--config ossid] [--variant ossid] \
        [--window 50] [--threads 2] [--out runs/long_stream] [key=value ...]

The pose cache is off (every search computed). A frame's wall time runs from the end of the
previous frame's last target to the end of its own (its finetune round, snapshot and
carried labels included). Prints one JSON line last: ``ms_first`` and ``ms_last`` (median ms
per frame over the first and the last ``--window`` frames), ``growth`` (their ratio),
``rss_mib`` (resident MiB after frames 1, window, half the stream, the last), ``rounds``,
``labels`` and ``wall_s``; ``rss_mib_trimmed``: the resident MiB at the end after glibc's
``malloc_trim(0)`` (memory the allocator held but no object used: a large drop means the
growth is the allocator's free lists or arenas, not live objects), and
``rss_mib_collected_trimmed`` after a garbage collection and another trim; and
``malloc_arena_max`` (the environment's ``MALLOC_ARENA_MAX``, e.g. 2, or null). The resident
MiB after every frame go to ``OUT/rss_mib.json``.
"""

from __future__ import annotations

import argparse
import ctypes
import gc
import json
import os
import platform
import statistics
import time
from dataclasses import replace
from pathlib import Path

import torch

from ossid.configs import load_named
from ossid.online import Stream
from ossid.run import RunConfig, adapt_variant


def rss_mib() -> float:
    """This process's resident set size (MiB), from /proc."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def trimmed_rss_mib() -> tuple[float | None, float | None]:
    """The resident MiB after glibc's ``malloc_trim(0)``, then after ``gc.collect()`` and
    another trim; (None, None) off glibc."""
    try:
        trim = ctypes.CDLL("libc.so.6").malloc_trim
    except (OSError, AttributeError):
        return None, None
    trim(0)
    first = rss_mib()
    gc.collect()
    trim(0)
    return first, rss_mib()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="ossid")
    ap.add_argument("--variant", default="ossid")
    ap.add_argument("--data", required=True)
    ap.add_argument("--window", type=int, default=50)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default="runs/long_stream")
    args, overrides = ap.parse_known_args()
    torch.set_num_threads(args.threads)
    exp = load_named(RunConfig, args.config, "recipes", overrides)
    exp = replace(exp, data=args.data, pose_cache=False, snapshot_curve=False)
    targets = Stream(exp.data, exp.split, targets=exp.targets).targets()
    last_of_frame = {
        k for k in range(len(targets))
        if k + 1 == len(targets)
        or (targets[k + 1].scene_id, targets[k + 1].im_id)
        != (targets[k].scene_id, targets[k].im_id)
    }  # fmt: skip
    ends: list[float] = []
    rss: list[float] = []

    def progress(done: int, total: int) -> None:
        if done - 1 in last_of_frame:
            ends.append(time.perf_counter())
            rss.append(rss_mib())

    t0 = time.perf_counter()
    res = adapt_variant(exp, args.variant, Path(args.out) / args.variant, progress)
    wall = time.perf_counter() - t0
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "rss_mib.json").write_text(json.dumps([round(x, 1) for x in rss]))
    trimmed = trimmed_rss_mib()
    starts = [t0, *ends[:-1]]
    ms = [1000 * (e - s) for s, e in zip(starts, ends)]
    w = min(args.window, len(ms) // 2)
    first, last = statistics.median(ms[1 : w + 1]), statistics.median(ms[-w:])
    n = len(ms)
    print(
        json.dumps(
            {
                "machine": f"{platform.node()} {platform.processor() or platform.machine()}",
                "config": args.config,
                "variant": args.variant,
                "data": args.data,
                "frames": n,
                "window": w,
                "ms_first": round(first, 1),
                "ms_last": round(last, 1),
                "growth": round(last / first, 3),
                "rss_mib": {
                    str(i + 1): round(rss[i], 1) for i in sorted({0, w - 1, n // 2 - 1, n - 1})
                },
                "rss_mib_trimmed": None if trimmed[0] is None else round(trimmed[0], 1),
                "rss_mib_collected_trimmed": None if trimmed[1] is None else round(trimmed[1], 1),
                "malloc_arena_max": os.environ.get("MALLOC_ARENA_MAX"),
                "rounds": res.state.rounds,
                "labels": len(res.state.labels),
                "wall_s": round(wall, 1),
            }
        )
    )


if __name__ == "__main__":
    main()
