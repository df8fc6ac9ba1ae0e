"""The same OSSID run twice in one process, the second beside two CPU-bound processes, gives
the same records, labels and weights: the loop feeds its own outputs back, so a last-bit
difference (a threaded reduction whose split follows the load) would become a label."""

from __future__ import annotations

import hashlib
import json
import multiprocessing as mp
import time
from contextlib import contextmanager

from ossid.testbed import run_variant

TIMES = ("t_detector", "t_pose", "t_finetune")


def _burn(stop) -> None:
    x = 0
    while not stop.is_set():
        x = (x * 1103515245 + 12345) % 2**31


@contextmanager
def cpu_load(n: int):
    """``n`` processes spinning on the CPU while inside."""
    ctx = mp.get_context("spawn")
    stop = ctx.Event()
    procs = [ctx.Process(target=_burn, args=(stop,), daemon=True) for _ in range(n)]
    for p in procs:
        p.start()
    time.sleep(0.5)
    try:
        yield
    finally:
        stop.set()
        for p in procs:
            p.join(10)


def outputs(res) -> dict:
    records = [{k: v for k, v in r.items() if k not in TIMES} for r in res.records]
    files = {
        name: hashlib.sha256((res.out / name).read_bytes()).hexdigest()
        for name in ("labels.json", "detections.json")
        if (res.out / name).is_file()
    }
    return {"records": records, "files": files, "map": res.metrics["det_map50"]}


def test_an_ossid_run_repeats_exactly_beside_other_work(ossid_stream_factory, tmp_path):
    stream = ossid_stream_factory(frames=6)
    overrides = ["adapt.rounds.every=2"]
    # each run in its own folder: the pose cache beside a run's outputs would give the second
    # the first one's searches
    first = run_variant(stream, "ossid", overrides, out=tmp_path / "alone" / "run")
    with cpu_load(2):
        second = run_variant(stream, "ossid", overrides, out=tmp_path / "loaded" / "run")
    a, b = outputs(first), outputs(second)
    assert any(r["labelled"] for r in a["records"])  # the loop labelled, so rounds ran
    assert max(r["round"] for r in a["records"]) >= 1
    assert a == b
    rounds = [
        [
            {k: v for k, v in x.items() if k != "seconds"}
            for x in json.loads((r.out / "rounds.json").read_text())
        ]
        for r in (first, second)
    ]
    assert rounds[0] == rounds[1]
    weights = [
        hashlib.sha256((r.out / "detector_final.pt").read_bytes()).digest() for r in (first, second)
    ]
    assert weights[0] == weights[1]
