"""OSSID loop timing, alone and side by side: ms per frame of zephyr (full frame), baseline
and ossid with finetuning in the loop (sync), in a background thread, or in a worker
process (``rounds.backend: process``, ``--process-threads`` torch threads), on the first frames
of a stream, with no pose cache (every search computed) and one variant at a time.

Per variant: ms per frame split into detector / pose / finetune (finetune charged to the
frame that ran it; a background round is charged to no frame, but it shares the CPU with
inference, which the detector and pose times then show), the wall time and labels. Prints one
JSON line last: ``ms_zephyr``, ``ms_baseline``, ``ms_ossid_sync``, ``ms_ossid_background``,
``ms_ossid_process``, ``zephyr_over_ossid`` (ratio, sync), ``wall_sync_s``,
``wall_background_s``, ``wall_process_s``.

    python bench/adapt_timing.py --data DATA [--config ossid] --max-frames 20 \
        [--finetune-every 16] [--threads 2] [--lag 2] [--process-threads 1] \
        [--rows zephyr,baseline,ossid_sync,ossid_background,ossid_process]

Keys of rows not run are absent.
"""

from __future__ import annotations

import argparse
import json
import platform
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import torch

from ossid.configs import load_named
from ossid.run import RunConfig, adapt_variant, timing


def one(
    exp: RunConfig, variant: str, out: Path, backend: str | None, threads: int, lag: int
) -> dict:
    """One variant's run; ``backend`` None: rounds in the loop, else where they run."""
    rounds = replace(
        exp.adapt.rounds,
        background=backend is not None,
        backend=backend or "thread",
        threads=threads,
        lag=lag,
    )
    exp = replace(exp, adapt=replace(exp.adapt, rounds=rounds))
    t0 = time.perf_counter()
    res = adapt_variant(exp, variant, out)
    wall = time.perf_counter() - t0
    state = res.state
    n_frames = len({(r.scene_id, r.im_id) for r in state.records})
    return {
        **{f"ms_{k}": round(v, 1) for k, v in timing(state.records, n_frames).items()},
        "wall_s": round(wall, 1),
        "frames": n_frames,
        "targets": len(state.records),
        "labels": len(state.labels),
        "rounds": state.rounds,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="ossid", help="a shipped recipe's name or YAML")
    ap.add_argument("--data", help="the stream dataset (overrides the config's data)")
    ap.add_argument("--max-frames", type=int, default=20)
    ap.add_argument("--finetune-every", type=int, default=16)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--process-threads", type=int, default=1, help="the round worker's")
    ap.add_argument(
        "--full-frame-sampling", choices=("coarse", "equal"), help="the zephyr row's (config's)"
    )
    ap.add_argument("--lag", type=int, default=2, help="background rounds: adopted N frames on")
    ap.add_argument("--rows", default="zephyr,baseline,ossid_sync,ossid_background")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    exp = load_named(RunConfig, args.config, "recipes", [])
    exp = replace(
        exp,
        data=args.data or exp.data,
        max_frames=args.max_frames,
        pose_cache=False,
        full_frame_sampling=args.full_frame_sampling or exp.full_frame_sampling,
        adapt=replace(exp.adapt, rounds=replace(exp.adapt.rounds, every=args.finetune_every)),
    )
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for name, variant, backend in (
            ("zephyr", "zephyr", None),
            ("baseline", "baseline", None),
            ("ossid_sync", "ossid", None),
            ("ossid_background", "ossid", "thread"),
            ("ossid_process", "ossid", "process"),
        ):
            if name not in args.rows.split(","):
                continue
            rows[name] = one(exp, variant, tmp / name, backend, args.process_threads, args.lag)
            print(name, json.dumps(rows[name]), flush=True)
    summary = {
        "machine": f"{platform.node()} {platform.processor() or platform.machine()}",
        "threads": args.threads,
        "max_frames": args.max_frames,
        "finetune_every": args.finetune_every,
        "process_threads": args.process_threads,
        "lag": args.lag,
        "full_frame_sampling": args.full_frame_sampling or exp.full_frame_sampling,
        "rows": rows,
    }
    for name in rows:
        summary[f"ms_{name}"] = rows[name]["ms_total"]
    if "zephyr" in rows and "ossid_sync" in rows:
        summary["zephyr_over_ossid"] = round(
            rows["zephyr"]["ms_total"] / rows["ossid_sync"]["ms_total"], 2
        )
    for name in ("ossid_sync", "ossid_background", "ossid_process"):
        if name in rows:
            summary[f"wall_{name.split('_')[1]}_s"] = rows[name]["wall_s"]
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
