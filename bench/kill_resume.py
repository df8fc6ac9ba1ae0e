"""Kill-and-resume, repeated: SIGKILL `ossid generate` or `ossid adapt` at seeded random
moments (writes included), re-run the same command each time, and compare the final outputs
with an uninterrupted run's.

    python bench/kill_resume.py --target generate --kills 20
    python bench/kill_resume.py --target adapt --kills 20 [--scene ycbv_novel] [--recipe ossid]

generate: every file of the dataset must be byte-identical. adapt: results.csv, records.json,
labels.json, detections.json and each variant's metrics.json must be identical in every field
but the measured times (two uninterrupted runs differ there too: seconds per stage, wall
time). Prints one line per kill and a JSON line last.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
MINI = [
    "camera.width=160",
    "camera.height=120",
    "camera.fx=180",
    "camera.fy=180",
    "camera.cx=79.5",
    "camera.cy=59.5",
    "camera.radius_m=[0.6, 0.8]",
    "objects.count=[3, 4]",
    "distractors.count=[1, 1]",
]
TIME_KEYS = {
    "t_detector",
    "t_pose",
    "t_finetune",
    "wall_s",
    "seconds",
    "_total_wall_s",
    "ms_per_frame",
    "ms_breakdown",
    "time",
}


def generate_cmd(out: Path, scenes: int, frames: int, scene: str = "ycbv_novel") -> list[str]:
    """``ossid generate`` of ``scene`` (a shipped scene config's name, or a YAML path)."""
    sizes = [f"scenes={scenes}", f"frames={frames}", "seed=4242"]
    return [
        sys.executable,
        "-m",
        "ossid.cli",
        "generate",
        scene,
        "--out",
        str(out),
        *MINI,
        *sizes,
    ]


def adapt_cmd(
    data: Path, out: Path, variants: str = "ossid, transductive", recipe: str = "ossid"
) -> list[str]:
    """``ossid adapt`` of ``recipe`` (a shipped recipe's name, or a YAML path) on ``data``."""
    return [
        sys.executable,
        "-m",
        "ossid.cli",
        "adapt",
        recipe,
        "--data",
        str(data),
        "--out",
        str(out),
        f"variants=[{variants}]",
        "adapt.policy.warmup_targets=4",
        "adapt.rounds.every=4",
        "adapt.rounds.samples=16",
        "adapt.transductive.epochs=3",
        "adapt.transductive.lr_drops=[2]",
        "adapt.accept.threshold=0.3",
        "snapshot_eval_stride=2",
    ]


def run(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, cwd=REPO, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def strip_times(v):
    if isinstance(v, dict):
        return {k: strip_times(x) for k, x in v.items() if k not in TIME_KEYS}
    if isinstance(v, list):
        return [strip_times(x) for x in v]
    return v


def tree_hashes(root: Path, names=None) -> dict[str, str]:
    return {
        str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(root.rglob("*"))
        if p.is_file() and (names is None or p.name in names)
    }


def adapt_outputs(run_dir: Path) -> dict:
    """The run's outputs without measured times."""
    out = {}
    for p in sorted(run_dir.glob("*/*")):
        rel = str(p.relative_to(run_dir))
        if p.name in ("records.json", "labels.json", "detections.json", "metrics.json"):
            out[rel] = strip_times(json.loads(p.read_text()))
        elif p.name == "results.csv":
            rows = list(csv.DictReader(p.open()))
            out[rel] = [{k: v for k, v in r.items() if k != "time"} for r in rows]
    return out


def trial(cmd: list[str], delay: float) -> bool:
    """Starts ``cmd``, SIGKILLs it after ``delay`` seconds, then runs it again to the end.
    Returns whether the kill happened (False: it finished first)."""
    p = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        p.wait(timeout=delay)
        killed = False
    except subprocess.TimeoutExpired:
        os.kill(p.pid, signal.SIGKILL)
        p.wait()
        killed = True
    run(cmd)
    return killed


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--target", choices=["generate", "adapt"], required=True)
    ap.add_argument("--kills", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--scenes", type=int, default=4)
    ap.add_argument("--frames", type=int, default=4)
    ap.add_argument("--work", help="work folder (default: a temporary one)")
    ap.add_argument("--variants", default="ossid, transductive", help="adapt: the variants run")
    ap.add_argument("--scene", default="ycbv_novel", help="scene config: a shipped name or YAML")
    ap.add_argument("--recipe", default="ossid", help="adapt: a shipped recipe's name or YAML")
    args = ap.parse_args()
    work = Path(args.work or tempfile.mkdtemp(prefix="kill_resume_"))
    work.mkdir(parents=True, exist_ok=True)

    def log(line):
        print(line, flush=True)

    import numpy as np

    rng = np.random.default_rng(args.seed)
    if args.target == "generate":
        ref = work / "ref"
        shutil.rmtree(ref, ignore_errors=True)
        t_ref = run(generate_cmd(ref, args.scenes, args.frames, args.scene))
        expected = tree_hashes(ref)

        def make(k):
            return generate_cmd(work / f"killed_{k:02d}", args.scenes, args.frames, args.scene)

        def outputs(k):
            return tree_hashes(work / f"killed_{k:02d}")
    else:
        data = work / "data"
        if not (data / "ossid_dataset.json").is_file():
            run(generate_cmd(data, args.scenes, args.frames, args.scene))
        # separate parents: each run's pose cache (RUN_DIR/../pose_cache) is its own
        ref = work / "ref" / "run"
        shutil.rmtree(ref.parent, ignore_errors=True)
        t_ref = run(adapt_cmd(data, ref, args.variants, args.recipe))
        expected = adapt_outputs(ref)

        def make(k):
            return adapt_cmd(data, work / f"killed_{k:02d}" / "run", args.variants, args.recipe)

        def outputs(k):
            return adapt_outputs(work / f"killed_{k:02d}" / "run")

    log(f"uninterrupted: {t_ref:.1f} s")
    killed = identical = 0
    differing: list[str] = []
    k = 0
    while killed < args.kills and k < 3 * args.kills:  # until --kills kills happened
        k += 1
        shutil.rmtree(work / f"killed_{k:02d}", ignore_errors=True)
        delay = float(rng.uniform(0.02, 1.0) * t_ref)
        hit = trial(make(k), delay)
        got = outputs(k)
        same = got == expected
        killed += hit
        identical += same and hit
        if not same:
            differing += [
                f"{k}:{n}"
                for n in sorted(set(got) | set(expected))
                if got.get(n) != expected.get(n)
            ]
        log(
            f"trial {k}: {'SIGKILL' if hit else 'finished first'} at {delay:.1f} s; "
            f"resumed output {'identical' if same else 'DIFFERENT'}"
        )
        shutil.rmtree(work / f"killed_{k:02d}", ignore_errors=True)
    same = not differing
    counts = {"trials": k, "killed": killed, "identical_after_kill": identical}
    print(
        json.dumps(
            {
                "target": args.target,
                "kills": args.kills,
                **counts,
                "uninterrupted_s": t_ref,
                "identical": same,
                "differing": differing[:20],
                "work": str(work),
            }
        )
    )
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
