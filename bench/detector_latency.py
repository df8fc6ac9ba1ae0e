"""Detector latency: median ms per 640x480 frame with 10 and with 160 templates.

Batch 1 (one scene), 2 torch threads, templates encoded once beforehand (as per object in
use: template features do not depend on the frame); includes the resize to the detector's
input scale (0.5, as the shipped weights: 640x480 frames run at 320x240), NMS, and the masks
of the top-10 detections at frame resolution. ``ms_*_templates`` are at that scale; the
``full_res_*`` keys time the same at scale 1 for reference. Weights do not change the cost,
so an untrained model is timed unless --weights (whose recorded scale is then used).

    python bench/detector_latency.py [--repeats 7] [--weights FILE]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time

import torch

from ossid.detection import TemplateDetector, detect, load_detector


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--weights")
    args = ap.parse_args()
    torch.set_num_threads(2)
    model, scale = TemplateDetector().eval(), 0.5
    if args.weights:
        loaded = load_detector(args.weights)
        model, scale = loaded.model, loaded.scale
    gen = torch.Generator().manual_seed(0)
    scene = torch.rand(3, 480, 640, generator=gen)
    result = {
        "machine": f"{platform.node()} {platform.machine()} {os.cpu_count()} cores",
        "threads": torch.get_num_threads(),
        "scale": scale,
    }
    for n in (10, 160):
        with torch.no_grad():
            code = model.encode_templates(torch.rand(n, 4, 128, 128, generator=gen))
        for key, s in ((f"ms_{n}_templates", scale), (f"full_res_ms_{n}_templates", 1.0)):
            detect(model, scene, code, scale=s)  # warm-up
            times = []
            for _ in range(args.repeats):
                t0 = time.perf_counter()
                detect(model, scene, code, scale=s)
                times.append((time.perf_counter() - t0) * 1e3)
            result[key] = round(statistics.median(times), 1)
    result["ratio_160_to_10"] = round(result["ms_160_templates"] / result["ms_10_templates"], 2)
    print(json.dumps(result))


if __name__ == "__main__":
    main()
