"""Probe of the finetune recipe's first rounds, without posing: the labels of an existing
run (its ``state.pt``: OSSID's pseudo-labels or the oracle's), replayed round by round into
a fresh pretrained detector with one finetune setting, and the detector scored after each
round on every ``snapshot_eval_stride``-th frame of the stream (the whole-stream snapshot).
Development streams only (issue 14: every first round cost whole-stream mAP).

    python bench/first_rounds.py scenes/adapt_dev.yaml --labels runs/dev/X/ossid/state.pt \
        --rounds 3 --setting adam_1e-3 [--setting ...]

Prints a line per (setting, round) and a JSON line last.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from dataclasses import replace
from pathlib import Path

import torch

from ossid.detection import ObjectDetector
from ossid.experiment import ExperimentConfig, snapshot_metrics
from ossid.online import (
    FinetuneConfig,
    Finetuner,
    GroundTruthStore,
    Label,
    Stream,
    TemplateBank,
    round_labels,
)
from ossid.templates import TemplateConfig
from sim.configlib import load_config

SETTINGS = {
    # name: FinetuneConfig overrides
    "adam_1e-3": {"lr": 1e-3},
    "adam_1e-4": {"lr": 1e-4},
    "adam_1e-3_warm50": {"lr": 1e-3, "warmup_steps": 50},
    "adam_1e-3_warm200": {"lr": 1e-3, "warmup_steps": 200},
    "adam_1e-3_heads": {"lr": 1e-3, "train": "heads"},
    "adam_1e-3_neg1": {"lr": 1e-3, "negatives": 1},
    "adam_1e-3_neg2": {"lr": 1e-3, "negatives": 2},
    "adam_1e-3_warm50_neg1": {"lr": 1e-3, "warmup_steps": 50, "negatives": 1},
    "adam_3e-3_heads": {"lr": 3e-3, "train": "heads"},
    "adam_3e-4_heads": {"lr": 3e-4, "train": "heads"},
    "adam_1e-3_heads_neg1": {"lr": 1e-3, "train": "heads", "negatives": 1},
}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("config", type=Path)
    ap.add_argument("--labels", type=Path, required=True, help="a run's VARIANT/state.pt")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--every", type=int, default=32, help="labels per round")
    ap.add_argument("--round-samples", type=int, default=128)
    ap.add_argument("--setting", action="append", choices=sorted(SETTINGS), required=True)
    args = ap.parse_args()
    exp = load_config(ExperimentConfig, args.config, [])
    torch.set_num_threads(int(os.environ.get("OSSID_THREADS", "2")))
    blob = torch.load(args.labels, map_location="cpu", weights_only=True)
    labels = [Label.from_dict(d) for d in blob["state"]["labels"]]
    stream = Stream(exp.data, exp.split, exp.max_frames)
    gt = GroundTruthStore(exp.data, exp.split)
    frame_objects: dict = {}
    for t in stream.targets():
        frame_objects.setdefault((t.scene_id, t.im_id), []).append(t.obj_id)
    out = []
    for name in args.setting:
        od = ObjectDetector(
            exp.detector, exp.adapt.n_templates, TemplateConfig(n_inplane=exp.adapt.n_inplane)
        )
        bank = TemplateBank(stream.names, od.template_cfg, exp.adapt.n_templates)
        for o in sorted({t.obj_id for t in stream.targets()}):
            bank.set(o)
        cfg = replace(
            FinetuneConfig(exp.adapt.batch, 1e-3, exp.adapt.weight_decay, od.scale, 0),
            **SETTINGS[name],
        )
        ft = Finetuner(
            od.model,
            stream.rgb,
            bank,
            cfg,
            frame_objects=lambda s, i: frame_objects.get((s, i), []),
        )
        curve = [snapshot_metrics(exp, od, stream, gt)["map50"]]
        print(f"{name} round 0: {curve[-1]:.1f}", flush=True)
        for r in range(args.rounds):
            seen = labels[: (r + 1) * args.every]
            t0 = time.perf_counter()
            ft.epoch(round_labels(seen, args.every, args.round_samples, 0, r), r)
            od.refresh()
            secs = time.perf_counter() - t0
            curve.append(snapshot_metrics(exp, od, stream, gt)["map50"])
            print(f"{name} round {r + 1}: {curve[-1]:.1f} ({secs:.1f} s)", flush=True)
        out.append({"setting": name, "map50": curve})
    print(json.dumps({"labels": str(args.labels), "rounds": args.rounds, "results": out}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
