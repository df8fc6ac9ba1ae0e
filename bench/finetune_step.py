"""One finetune step of the shipped detector, module by module, under several round
settings side by side: where a round's time goes, and what cheap rounds save.

A batch of ``--batch`` random frames at the finetune input (320 x 240: 640 x 480 at the
shipped scale 0.5) with 128 px templates, one box (~64 x 60 px) and mask each, trained as
:class:`ossid.online.Finetuner` does (:func:`ossid.online.batch_losses`, Adam with AMSGrad).
Each ``--settings`` entry is a comma-separated list of :class:`ossid.online.FinetuneConfig`
fields (``full``: the defaults, whole frames; e.g. ``window=160,full_frames=1,freeze_at=2``,
``bf16=1``, ``mask_crop=1.5``; ``layout=nchw``: the contiguous layout the detector ran in
before issue 48), each on its own copy of the weights; the steps run in turns
(one step of each setting, then the next), so that the machine's load falls on all alike.
Forward and backward time per top-level module by hooks (a module whose inputs need no
gradient shows no backward: its weights' gradients are inside its successor's figure),
median over ``--steps`` steps after two warm-up steps each.

    python bench/finetune_step.py [--threads 2] [--steps 6] [--batch 8]
        [--settings freeze_at=2,layout=nchw freeze_at=2 ...]

Prints a block per setting and a JSON line last (per setting: ms per step, per sample, per
module; the ratio of each to the first).
"""

from __future__ import annotations

import argparse
import copy
import json
import platform
import statistics
import time
from dataclasses import fields, replace

import torch

from ossid.detection import ObjectDetector
from ossid.online import FinetuneConfig, batch_losses, freeze_backbone
from ossid.templates import TemplateConfig


def parse_setting(text: str) -> tuple[FinetuneConfig, str]:
    """``(config, layout)``: ``layout=nchw`` runs the model in the contiguous layout (the
    detector runs NHWC, ``torch.channels_last``, since issue 48)."""
    cfg, layout = FinetuneConfig(), "nhwc"
    if text == "full":
        return cfg, layout
    types = {f.name: f.type for f in fields(FinetuneConfig)}
    for part in text.split(","):
        key, value = part.split("=")
        if key == "layout":
            if value not in ("nchw", "nhwc"):
                raise SystemExit(f"--settings {text!r}: layout is nchw or nhwc")
            layout = value
            continue
        if key not in types:
            raise SystemExit(f"--settings {text!r}: {key!r} is not a FinetuneConfig field")
        t = types[key]
        if "bool" in str(t):
            v = value.lower() in ("1", "true", "yes")
        elif "float" in str(t):
            v = float(value)
        else:
            v = int(value)
        cfg = replace(cfg, **{key: v})
    return cfg, layout


def hooked(model, spent: dict) -> None:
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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--weights", default="weights/detector_pretrain.pt")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--steps", type=int, default=6)
    ap.add_argument("--batch", type=int, default=8)
    ap.add_argument("--settings", nargs="+", default=["full", "window=160,freeze_at=2"])
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    od = ObjectDetector(args.weights, 10, TemplateConfig(n_inplane=6))
    g = torch.Generator().manual_seed(0)
    b = args.batch
    h, w = round(480 * od.scale / 16) * 16, round(640 * od.scale / 16) * 16
    items = []
    for _ in range(b):
        x0 = float(torch.randint(0, w - 64, (1,), generator=g))
        y0 = float(torch.randint(0, h - 60, (1,), generator=g))
        m = torch.zeros(h, w, dtype=torch.bool)
        m[int(y0) : int(y0) + 60, int(x0) : int(x0) + 64] = True
        box = torch.tensor([x0, y0, x0 + 64, y0 + 60])
        items.append(
            (torch.rand(3, h, w, generator=g), torch.rand(4, 128, 128, generator=g), box, m)
        )
    runs = []
    for text in args.settings:
        cfg, layout = parse_setting(text)
        model = copy.deepcopy(od.model)
        if layout == "nchw":
            model = model.to(memory_format=torch.contiguous_format)
        model.train()
        freeze_backbone(model, cfg.freeze_at)
        spent: dict[str, list[float]] = {}
        hooked(model, spent)
        opt = torch.optim.Adam(model.parameters(), lr=1e-3, amsgrad=True)
        runs.append({"name": text, "cfg": cfg, "model": model, "opt": opt, "spent": spent,
                     "times": [], "gen": torch.Generator().manual_seed(1)})  # fmt: skip

    def step(r):
        losses = batch_losses(r["model"], items, r["cfg"], r["gen"])
        r["opt"].zero_grad()
        losses["total"].backward()
        r["opt"].step()

    for _ in range(2):
        for r in runs:
            step(r)
    for r in runs:
        for v in r["spent"].values():
            v[0] = v[1] = 0.0
    for _ in range(args.steps):
        for r in runs:
            t0 = time.perf_counter()
            step(r)
            r["times"].append(time.perf_counter() - t0)
    n = args.steps
    out = {}
    base = None
    for r in runs:
        modules = {k: {"fwd_ms": round(f / n * 1e3, 1), "bwd_ms": round(bw / n * 1e3, 1)}
                   for k, (f, bw) in r["spent"].items()}  # fmt: skip
        ms = statistics.median(r["times"]) * 1e3
        base = base or ms
        print(f"== {r['name']}: {ms:.1f} ms a step ({ms / b:.1f} a sample), {base / ms:.2f}x")
        for k, v in modules.items():
            print(f"  {k:16s} forward {v['fwd_ms']:7.1f} ms   backward {v['bwd_ms']:7.1f} ms")
        out[r["name"]] = {
            "ms_per_step_median": round(ms, 1),
            "ms_per_sample": round(ms / b, 1),
            "speedup_vs_first": round(base / ms, 2),
            "modules": modules,
        }
    print(
        json.dumps(
            {
                "machine": f"{platform.node()} {platform.processor() or platform.machine()}",
                "threads": args.threads,
                "batch": b,
                "input_hw": [h, w],
                "steps": n,
                "settings": out,
            }
        )
    )


if __name__ == "__main__":
    main()
