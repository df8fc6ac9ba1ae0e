"""bench/paired_streams.py: per-stream differences matched by seed across files, pooled."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "bench" / "paired_streams.py"


def _results(seeds, cells: list[list[float]]) -> dict:
    return {
        "seeds": seeds,
        "cells": [{"variants": {"ossid": {"det_map50": {"values": v}}}} for v in cells],
    }


def _run(tmp_path, *args) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(SCRIPT), *map(str, args)], capture_output=True, text=True
    )


def test_differences_are_matched_by_seed_and_pooled(tmp_path):
    # file A lists the seeds in another order: B - A must follow the seeds, not positions
    a = tmp_path / "a.json"
    b = tmp_path / "b.json"
    c = tmp_path / "c.json"
    a.write_text(json.dumps(_results([2, 1], [[0.0, 0.0], [20.0, 10.0]])))
    b.write_text(json.dumps(_results([1, 2], [[13.0, 24.0]])))
    c.write_text(json.dumps(_results([7], [[5.0]])))
    d = tmp_path / "d.json"
    d.write_text(json.dumps(_results([7], [[1.0]])))
    out = _run(tmp_path, f"{b}:0", f"{a}:1", f"{c}:0", f"{d}:0")
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout.strip().splitlines()[-1])
    # seed 1: 13 - 10 = 3, seed 2: 24 - 20 = 4, seed 7: 5 - 1 = 4
    assert res["streams"] == 3
    assert res["difference"] == pytest.approx(11 / 3)
    assert 3.0 <= res["ci95"][0] <= res["ci95"][1] <= 4.0
    assert res["up"] == 3 and res["down"] == 0


def test_files_of_other_streams_or_bad_cells_are_refused(tmp_path):
    a = tmp_path / "a.json"
    b = tmp_path / "b.json"
    a.write_text(json.dumps(_results([1, 2], [[1.0, 2.0]])))
    b.write_text(json.dumps(_results([1, 3], [[1.0, 2.0]])))
    bad = _run(tmp_path, f"{b}:0", f"{a}:0")
    assert bad.returncode == 2 and "different streams" in bad.stderr
    bad = _run(tmp_path, f"{a}:5", f"{a}:0")
    assert bad.returncode == 2 and "1 cells" in bad.stderr
    bad = _run(tmp_path, str(a), f"{a}:0")
    assert bad.returncode == 2 and "FILE:CELL" in bad.stderr
