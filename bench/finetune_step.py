"""One finetune step of the shipped detector, module by module: where a round's time goes.

A batch of ``--batch`` random frames at the finetune input (320 x 240: 640 x 480 at the
shipped scale 0.5) with 128 px templates, one box and mask each, trained as
:class:`ossid.online.Finetuner` does (``detection_loss``, Adam with AMSGrad). Forward and
backward time per top-level module by hooks (a module whose inputs need no gradient shows
no backward: its weights' gradients are inside its successor's figure), median over
``--steps`` steps after two warm-up steps (``--mask-crop E``: the mask head in each box
enlarged E times only, ``ossid.online.finetune.windowed_forward``), and the share of the step's self time in
convolutions (``torch.profiler``).

    python bench/finetune_step.py [--threads 2] [--steps 6] [--batch 8] [--mask-crop 1.5]

Prints a line per module and a JSON line last (ms per step, per module, conv share).
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time

import torch

from ossid.detection import ObjectDetector, detection_loss
from ossid.online.finetune import windowed_forward
from ossid.templates import TemplateConfig


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--weights", default="weights/detector_pretrain.pt")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--steps", type=int, default=6)
    ap.add_argument("--batch", type=int, default=8)
    ap.add_argument(
        "--mask-crop", type=float, help="the mask head in each box enlarged N times only"
    )
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    od = ObjectDetector(args.weights, 10, TemplateConfig(n_inplane=6))
    model = od.model
    model.train()
    g = torch.Generator().manual_seed(0)
    b = args.batch
    h, w = round(480 * od.scale / 16) * 16, round(640 * od.scale / 16) * 16
    scenes = torch.rand(b, 3, h, w, generator=g)
    templates = torch.rand(b, 4, 128, 128, generator=g)
    boxes = torch.tensor([[w * 0.3, h * 0.3, w * 0.5, h * 0.55]] * b)
    masks = torch.zeros(b, h, w, dtype=torch.bool)
    masks[:, int(h * 0.3) : int(h * 0.55), int(w * 0.3) : int(w * 0.5)] = True
    opt = torch.optim.Adam(model.parameters(), lr=1e-3, amsgrad=True)
    spent: dict[str, list[float]] = {}

    def hook(name, mod):
        def pre(m, _):
            m.t_fwd = time.perf_counter()

        def post(m, _i, _o):
            spent[name][0] += time.perf_counter() - m.t_fwd

        def bpre(m, _):
            m.t_bwd = time.perf_counter()

        def bpost(m, _gi, _go):
            spent[name][1] += time.perf_counter() - m.t_bwd

        spent[name] = [0.0, 0.0]
        mod.register_forward_pre_hook(pre)
        mod.register_forward_hook(post)
        mod.register_full_backward_pre_hook(bpre)
        mod.register_full_backward_hook(bpost)

    for name, child in model.named_children():
        hook(name, child)

    def step():
        if args.mask_crop is None:
            out = model(scenes, templates)
        else:
            out = windowed_forward(model, scenes, templates, boxes, args.mask_crop)
        losses = detection_loss(out, boxes, masks)
        opt.zero_grad()
        losses["total"].backward()
        opt.step()

    step()
    step()
    for v in spent.values():
        v[0] = v[1] = 0.0
    times = []
    for _ in range(args.steps):
        t0 = time.perf_counter()
        step()
        times.append(time.perf_counter() - t0)
    n = args.steps
    modules = {k: {"fwd_ms": round(f / n * 1e3, 1), "bwd_ms": round(bw / n * 1e3, 1)}
               for k, (f, bw) in spent.items()}  # fmt: skip
    for k, v in modules.items():
        print(f"{k:16s} forward {v['fwd_ms']:7.1f} ms   backward {v['bwd_ms']:7.1f} ms")
    from torch.profiler import ProfilerActivity, profile

    with profile(activities=[ProfilerActivity.CPU]) as prof:
        step()
    rows = prof.key_averages()
    total = sum(r.self_cpu_time_total for r in rows)
    conv = sum(r.self_cpu_time_total for r in rows if "convolution" in r.key)
    print(
        json.dumps(
            {
                "machine": f"{platform.node()} {platform.processor() or platform.machine()}",
                "threads": args.threads,
                "batch": b,
                "mask_crop": args.mask_crop,
                "input_hw": [h, w],
                "ms_per_step_median": round(statistics.median(times) * 1e3, 1),
                "ms_per_sample": round(statistics.median(times) * 1e3 / b, 1),
                "conv_share_of_self_time": round(conv / total, 3),
                "modules": modules,
            }
        )
    )


if __name__ == "__main__":
    main()
