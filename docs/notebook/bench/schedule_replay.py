"""A finished experiment's variant tasks replayed on N workers in two start orders: when the
last one would end (a model of the local pool, not a rerun).

Each task's duration is its loop wall (``wall_s`` of ``runs/DATA/VARIANT-KEY/metrics.json``,
measured while the other worker ran beside it; scoring and snapshots are not in it). Tasks
are handed, in order, to whichever worker frees first, as ``concurrent.futures`` does. The
orders: ``by_stream`` (:data:`ossid.experiment.SCHEDULE`, streams in folder order: the order
before issue 37) and ``largest_first`` (within a variant, the streams with the most targets
first: :func:`ossid.experiment.scheduled` with sizes, the order now).

    python bench/schedule_replay.py runs/set14 [--workers 2]

Prints one JSON line: the makespan of each order and the even split (total / workers).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ossid.experiment import SCHEDULE


def makespan(durations: list[float], workers: int) -> float:
    free = [0.0] * workers
    for d in durations:
        i = free.index(min(free))
        free[i] += d
    return max(free)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("experiment", type=Path, help="a finished experiment's folder")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    tasks = []
    for f in sorted(args.experiment.glob("runs/*/*/metrics.json")):
        m = json.loads(f.read_text())
        variant = f.parent.name.rsplit("-", 1)[0]
        tasks.append((variant, f.parent.parent.name, m["wall_s"], m["targets"]))
    rank = {v: i for i, v in enumerate(SCHEDULE)}
    by_stream = sorted(tasks, key=lambda t: (rank.get(t[0], len(SCHEDULE)), t[1]))
    largest = sorted(tasks, key=lambda t: (rank.get(t[0], len(SCHEDULE)), -t[3]))
    total = sum(t[2] for t in tasks)
    print(
        json.dumps(
            {
                "experiment": str(args.experiment),
                "tasks": len(tasks),
                "workers": args.workers,
                "task_s": round(total, 1),
                "even_split_s": round(total / args.workers, 1),
                "by_stream_s": round(makespan([t[2] for t in by_stream], args.workers), 1),
                "largest_first_s": round(makespan([t[2] for t in largest], args.workers), 1),
            }
        )
    )


if __name__ == "__main__":
    main()
