"""The VM's ceiling for two processes: a pure-interpreter loop (no memory traffic) and a
memory-streaming numpy sum, each alone then two at once; prints one JSON line.

(As it ran in measure4.sh, its ``run`` written plainly: a spawn pool of ``k`` processes,
each timing one call.)"""

import json
import multiprocessing as mp
import time

import numpy as np


def spin(n=30_000_000):
    t0 = time.perf_counter()
    s = 0
    for i in range(n):
        s += i
    return time.perf_counter() - t0


def stream(reps=40):
    a = np.ones(64 * 2**20 // 8)  # 64 MiB: beyond the L3
    t0 = time.perf_counter()
    for _ in range(reps):
        a.sum()
    return time.perf_counter() - t0


def run(fn, k):
    with mp.get_context("spawn").Pool(k) as p:
        return [r.get() for r in [p.apply_async(fn) for _ in range(k)]]


if __name__ == "__main__":
    out = {}
    for name, fn in (("interpreter", spin), ("memory", stream)):
        one = run(fn, 1)[0]
        two = run(fn, 2)
        out[name] = {
            "alone_s": round(one, 2),
            "pair_s": [round(x, 2) for x in two],
            "throughput_2_over_1": round(2 * one / max(two), 2),
        }
    print(json.dumps(out))  # noqa: T201 (a measurement script: its JSON line is the output)
