"""Finetune rounds with and without the finetuner's frame cache, side by side in one process.

The labels of a finished run (its ``state.pt``), replayed round by round as the loop makes
them (a round per ``--every`` new labels of at most ``--samples`` samples) into a fresh copy
of the shipped detector, once with the frame cache (``ossid.online.finetune.FrameCache``)
and once without it (size 0: every sample reads and resizes its frame), alternating for
``--repeats`` pairs. Checks that both give the same weights.

    python bench/finetune_frames.py --data runs/X/data/D --labels runs/X/runs/D/oracle-K/state.pt

Prints a line per pass and a JSON line last (median seconds of all rounds, their ratio).
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time

import torch

from ossid.detection import ObjectDetector
from ossid.online import (
    FinetuneConfig,
    Finetuner,
    FrameCache,
    Label,
    Stream,
    TemplateBank,
    round_labels,
)
from ossid.online.finetune import FRAME_CACHE_FRAMES
from ossid.templates import TemplateConfig


def one_pass(args, stream, labels, cache_frames: int) -> tuple[float, list[torch.Tensor]]:
    torch.manual_seed(0)
    od = ObjectDetector(args.weights, 10, TemplateConfig(n_inplane=6))
    bank = TemplateBank(stream.names, od.template_cfg, 10)
    ft = Finetuner(od.model, stream.rgb, bank, FinetuneConfig(lr=1e-3, scale=od.scale))
    ft.frame_cache = FrameCache(cache_frames)
    total, rounds = 0.0, 0
    for n in range(args.every, len(labels) + 1, args.every):
        chosen = round_labels(labels[:n], args.every, args.samples, 0, rounds)
        t0 = time.perf_counter()
        ft.epoch(chosen, rounds)
        total += time.perf_counter() - t0
        rounds += 1
    return total, [p.detach().clone() for p in od.model.parameters()]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", required=True, help="the run's stream dataset")
    ap.add_argument("--labels", required=True, help="a finished run's state.pt")
    ap.add_argument("--weights", default="weights/detector_pretrain.pt")
    ap.add_argument("--every", type=int, default=16, help="new labels per round (the demo's)")
    ap.add_argument("--samples", type=int, default=64, help="samples per round (the demo's)")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    torch.set_num_threads(1)  # as a worker of a 2-worker experiment on 2 cores
    blob = torch.load(args.labels, map_location="cpu", weights_only=True)
    labels = [Label.from_dict(d) for d in blob["state"]["labels"]]
    stream = Stream(args.data)
    times = {"cache": [], "no_cache": []}
    weights = {}
    for r in range(args.repeats):
        for name, size in (("cache", FRAME_CACHE_FRAMES), ("no_cache", 0)):
            seconds, w = one_pass(args, stream, labels, size)
            times[name].append(seconds)
            weights[name] = w
            print(f"pass {r} {name}: {seconds:.2f} s of rounds ({len(labels)} labels)")
    same = all(torch.equal(a, b) for a, b in zip(weights["cache"], weights["no_cache"]))
    med = {k: statistics.median(v) for k, v in times.items()}
    print(
        json.dumps(
            {
                "labels": len(labels),
                "rounds": len(labels) // args.every,
                "median_s_cache": round(med["cache"], 3),
                "median_s_no_cache": round(med["no_cache"], 3),
                "ratio_no_cache_over_cache": round(med["no_cache"] / med["cache"], 3),
                "same_weights": same,
                "repeats": args.repeats,
                "machine": platform.node(),
            }
        )
    )


if __name__ == "__main__":
    main()
