"""Data-parallel pretraining step time: 1 process against N gloo processes on this machine.

One optimiser step of the detector on a global batch of ``--batch`` synthetic samples at the
pretraining resolution (random scenes and templates, one box and mask each: the network's
cost does not depend on the pixels), as ``ossid pretrain-detector`` runs it: the batch split
across the processes, the loss normalised by all-reduced counts, DDP's gradient all-reduce.
Each process count runs in its own ``launch`` with ``cpu_count / N`` torch threads per
process. Also times a bare all-reduce of the gradients' size (gloo, loopback), the cost a
step pays on a network instead.

Prints one JSON line last: params, gradient MiB, median ms per step and samples/s per process
count, the speedup, and the all-reduce time.

    python bench/ddp_step.py [--batch 8] [--steps 8] [--nproc 1,2] [--width 320] [--height 240]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import tempfile
import time
from pathlib import Path

import torch

from ossid.detection import (
    DistContext,
    PretrainConfig,
    detection_loss,
    initial_model,
    launch,
    shard_of_global_batch,
)


def synthetic_batch(cfg: PretrainConfig, template_size: int, seed: int):
    """(scenes, templates, boxes, masks) of ``cfg.batch`` samples, the same in every process."""
    g = torch.Generator().manual_seed(seed)
    B, H, W = cfg.batch, cfg.height, cfg.width
    scenes = torch.rand(B, 3, H, W, generator=g)
    templates = torch.rand(B, 4, template_size, template_size, generator=g)
    wh = torch.rand(B, 2, generator=g) * torch.tensor([W / 3, H / 3]) + 16
    x0y0 = torch.rand(B, 2, generator=g) * (torch.tensor([W, H]) - wh)
    boxes = torch.cat([x0y0, x0y0 + wh], 1).floor()
    masks = torch.zeros(B, H, W)
    for i, (x0, y0, x1, y1) in enumerate(boxes.int().tolist()):
        masks[i, y0:y1, x0:x1] = 1
    return scenes, templates, boxes, masks


def _worker(ctx: DistContext, cfg: PretrainConfig, template_size: int, steps: int, out: str):
    from torch.nn.parallel import DistributedDataParallel

    model = initial_model(cfg)
    net = DistributedDataParallel(model) if ctx.distributed else model
    opt = torch.optim.Adam(model.parameters(), lr=cfg.lr, amsgrad=True)
    batch = synthetic_batch(cfg, template_size, seed=0)
    mine = [i for _, i in shard_of_global_batch(list(range(cfg.batch)), ctx.world, ctx.rank)]
    scenes, templates, boxes, masks = (x[mine] for x in batch)
    times = []
    for step in range(steps + 2):  # 2 warm-up steps
        ctx.barrier()
        t0 = time.perf_counter()
        losses = detection_loss(net(scenes, templates), boxes, masks, reduce_sum=ctx.all_reduce_sum)
        opt.zero_grad()
        (losses["total"] * ctx.world).backward()
        opt.step()
        ctx.barrier()
        if step >= 2:
            times.append(time.perf_counter() - t0)
    allreduce = []
    if ctx.distributed:
        flat = torch.zeros(sum(p.numel() for p in model.parameters()))
        for _ in range(5):
            ctx.barrier()
            t0 = time.perf_counter()
            ctx.all_reduce_sum(flat)
            allreduce.append(time.perf_counter() - t0)
    if ctx.is_main:
        Path(out).write_text(
            json.dumps(
                {
                    "ms_per_step": statistics.median(times) * 1e3,
                    "allreduce_ms": statistics.median(allreduce) * 1e3 if allreduce else None,
                    "params": sum(p.numel() for p in model.parameters()),
                    "threads": torch.get_num_threads(),
                }
            )
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--batch", type=int, default=8, help="global batch")
    ap.add_argument("--steps", type=int, default=8, help="timed steps (after 2 warm-up steps)")
    ap.add_argument("--nproc", default="1,2", help="process counts to compare")
    ap.add_argument("--width", type=int, default=320)
    ap.add_argument("--height", type=int, default=240)
    ap.add_argument("--template-size", type=int, default=128)
    args = ap.parse_args()
    cfg = PretrainConfig(batch=args.batch, width=args.width, height=args.height)
    counts = [int(n) for n in args.nproc.split(",")]
    runs = {}
    with tempfile.TemporaryDirectory() as tmp:
        for n in counts:
            out = Path(tmp) / f"{n}.json"
            if n == 1:  # like the spawned processes: cpu_count / n threads
                torch.set_num_threads(os.cpu_count() or 1)
            launch(n, _worker, cfg, args.template_size, args.steps, str(out))
            runs[n] = json.loads(out.read_text())
    base = runs[counts[0]]["ms_per_step"]
    result = {
        "machine": f"{platform.node()} {platform.machine()} {os.cpu_count()} cores",
        "global_batch": args.batch,
        "input": f"{args.width}x{args.height}",
        "params": runs[counts[0]]["params"],
        "gradient_mib": round(runs[counts[0]]["params"] * 4 / 2**20, 2),
    }
    for n, r in runs.items():
        result[f"ms_per_step_{n}_proc"] = round(r["ms_per_step"], 1)
        result[f"samples_per_s_{n}_proc"] = round(args.batch / r["ms_per_step"] * 1e3, 2)
        result[f"threads_per_proc_{n}"] = r["threads"]
        if n != counts[0]:
            result[f"speedup_{n}_proc"] = round(base / r["ms_per_step"], 2)
        if r["allreduce_ms"] is not None:
            result[f"gradient_allreduce_ms_{n}_proc"] = round(r["allreduce_ms"], 2)
    print(json.dumps(result))


if __name__ == "__main__":
    main()
