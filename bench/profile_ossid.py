"""Where one ``ossid`` recipe run spends its time: py-spy samples of the whole job (the
loop, its finetune rounds, snapshots and the evaluation), each sample put in the stage of
the deepest stack frame that names one (:data:`STAGES`), next to the loop's own timers.

    python bench/profile_ossid.py --data DATA [--config ossid] [--variant ossid] \
        [--max-frames 50] [--rate 50] [--threads 2] [--out runs/profile] [key=value ...]

Needs py-spy (``pip install py-spy``). Runs the variant once in a child process under
``py-spy record --format raw`` (every thread: a background round shows as its own), with no
pose cache (every search computed). Prints the stage table (seconds, share, ms per frame)
and one JSON line last: ``stages`` (stage -> seconds), ``wall_s``, ``frames``,
``ms_per_frame_wall`` (the loop's wall over its frames), ``loop_timers`` (ms per frame of
the records' detector / pose / finetune, as ``ossid experiment`` reports them) and the
detector's time split by which weights answered (pretrained: the object guard).
"""

from __future__ import annotations

import argparse
import json
import platform
import re
import subprocess
import sys
import time
from collections import defaultdict
from dataclasses import replace
from pathlib import Path

# (stage, regular expression on "function (file)") from the most specific: a sample's stage
# is the first rule matching any frame of its stack, the stack read from the innermost
# frame outward within each rule's turn. Carried-label work is told apart by its caller.
STAGES = [
    ("carried labels: ICP", r"refine_pose .*online/carry"),
    ("carried labels: render", r"carry_frame_labels.*\n.*label \(.*online/labels"),
    ("carried labels: motion, overlap", r"carry_frame_labels "),
    (
        "finetune: data (frames, templates, augmentation)",
        r"(_frame|_item|photometric) .*(online/finetune|detection/augment)",
    ),
    ("finetune: forward/backward/step", r"epoch .*online/finetune"),
    ("snapshots and checkpoints", r"(on_round|save_state|atomic_torch_save) "),
    ("detector: scene backbone", r"frame_features .*detection/inference"),
    ("detector: correlation, boxes, masks", r"detect .*detection/inference"),
    ("detector: templates", r"(template_set|encode_templates|refresh) .*detection"),
    ("region", r"(pose_region|ossid_crop) "),
    ("pose: frame context", r"from_frame .*pose/features"),
    ("pose: PPF voting and clustering", r"geometric_hypotheses .*pose/hypotheses"),
    ("pose: SIFT and PnP", r"appearance_hypotheses .*pose/hypotheses"),
    ("pose: free-space pruning", r"free_space_violation .*pose/hypotheses"),
    ("pose: scoring", r"score .*pose/estimator"),
    ("pose: ICP", r"icp_refine .*pose/estimator"),
    ("pose: confidence", r"depth_agreement .*pose/confidence"),
    ("pose: other", r"generate_hypotheses|estimate .*pose/estimator"),
    ("filters: support plane", r"support_below .*online/adapters"),
    ("filters: other", r"verdicts .*online/filters"),
    ("label render", r"label .*online/labels"),
    ("frame loading", r"(observation|rgb|depth) .*online/stream"),
    ("evaluation", r"(evaluate|score_run|coco|metrics|detection_map).*(experiment|evaluation)"),
    (
        "setup (weights, templates, models)",
        r"(warm_up|load_scorer|ObjectDetector|for_dataset|prepare) ",
    ),
    ("loop: other", r"run_online "),
]
RULES = [(name, re.compile(rx)) for name, rx in STAGES]


def stage_of(frames: list[str]) -> str:
    """The stage of one sample's stack (outermost frame first)."""
    inner = list(reversed(frames))
    joined = "\n".join(frames)
    for name, rx in RULES:
        if "\\n" in rx.pattern:
            if rx.search(joined):
                return name
        elif any(rx.search(f) for f in inner):
            return name
    return "other (imports, interpreter)"


def parse_raw(path: Path, rate: int) -> tuple[dict[str, float], dict[str, float]]:
    """Seconds per stage and per thread from py-spy's raw (collapsed) output."""
    stages: dict[str, float] = defaultdict(float)
    threads: dict[str, float] = defaultdict(float)
    for line in path.read_text().splitlines():
        stack, _, count = line.rpartition(" ")
        if not stack:
            continue
        frames = stack.split(";")
        sec = int(count) / rate
        thread = frames[0] if frames[0].startswith(("thread", "process")) else "main"
        threads[thread] += sec
        stages[stage_of(frames)] += sec
    return dict(stages), dict(threads)


def child(args, overrides: list[str]) -> None:
    """Runs the variant (in the process py-spy samples) and writes its loop figures."""
    import torch

    from ossid.configs import load_named
    from ossid.run import RunConfig, adapt_variant, timing

    torch.set_num_threads(args.threads)
    exp = load_named(RunConfig, args.config, "recipes", overrides)
    exp = replace(exp, data=args.data, max_frames=args.max_frames, pose_cache=False)
    out = Path(args.out)
    t0 = time.perf_counter()
    res = adapt_variant(exp, args.variant, out / args.variant)
    wall = time.perf_counter() - t0
    recs = res.state.records
    frames = len({(r.scene_id, r.im_id) for r in recs})
    guard = {
        f"detector_ms_{kind}": round(
            1000 * sum(r.timing.detector for r in recs if r.detection.pretrained == pre) / frames, 1
        )
        for kind, pre in (("pretrained", True), ("finetuned", False))
    }
    summary = {
        "wall_s": round(wall, 1),
        "frames": frames,
        "targets": len(recs),
        "labels": len(res.state.labels),
        "rounds": res.state.rounds,
        "ms_per_frame_wall": round(1000 * wall / frames, 1),
        "loop_timers": {k: round(v, 1) for k, v in timing(recs, frames).items()},
        **guard,
    }
    (out / "loop.json").write_text(json.dumps(summary))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="ossid")
    ap.add_argument("--variant", default="ossid")
    ap.add_argument("--data", required=True)
    ap.add_argument("--max-frames", type=int, default=50)
    ap.add_argument("--rate", type=int, default=50, help="py-spy samples per second")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default="runs/profile")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args, overrides = ap.parse_known_args()
    if args.child:
        child(args, overrides)
        return
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    raw = out / "pyspy_raw.txt"
    cmd = [sys.executable, __file__, "--child", *sys.argv[1:]]
    spy = [
        str(Path(sys.executable).with_name("py-spy")),
        "record",
        "--format",
        "raw",
        "--threads",
        "-r",
        str(args.rate),
        "-o",
        str(raw),
        "--",
        *cmd,
    ]
    t0 = time.perf_counter()
    subprocess.run(spy, check=True, stdout=subprocess.DEVNULL)
    total = time.perf_counter() - t0
    stages, threads = parse_raw(raw, args.rate)
    loop = json.loads((out / "loop.json").read_text())
    frames = loop["frames"]
    sampled = sum(stages.values())
    print(f"{'stage':52s} {'s':>8s} {'share':>6s} {'ms/frame':>9s}")
    for name, sec in sorted(stages.items(), key=lambda kv: -kv[1]):
        print(f"{name:52s} {sec:8.1f} {100 * sec / sampled:5.1f}% {1000 * sec / frames:9.1f}")
    print(
        json.dumps(
            {
                "machine": f"{platform.node()} {platform.processor() or platform.machine()}",
                "config": args.config,
                "variant": args.variant,
                "data": args.data,
                "process_wall_s": round(total, 1),
                "sampled_s": round(sampled, 1),
                "threads_s": {k: round(v, 1) for k, v in threads.items()},
                "stages": {
                    k: round(v, 2) for k, v in sorted(stages.items(), key=lambda kv: -kv[1])
                },
                **loop,
            }
        )
    )


if __name__ == "__main__":
    main()
