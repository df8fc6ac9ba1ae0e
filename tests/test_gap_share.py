"""bench/gap_share.py: the gap share against hand-computed answers, and its --oracle merge."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SCRIPT = REPO / "bench" / "gap_share.py"


def _results(seeds, variants: dict) -> dict:
    cell = {
        "levels": {"x": 1},
        "variants": {v: {"det_map50": {"values": vals}} for v, vals in variants.items()},
    }
    return {"seeds": seeds, "cells": [cell]}


def _run(tmp_path, *files_and_flags) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(SCRIPT), *map(str, files_and_flags)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )


def test_the_gap_share_of_known_means(tmp_path):
    # means: baseline 10, OSSID 16, oracle 30 -> 30%; every stream alike -> a point interval
    f = tmp_path / "a.json"
    f.write_text(
        json.dumps(_results([1, 2], {"baseline": [10, 10], "ossid": [16, 16], "oracle": [30, 30]}))
    )
    out = _run(tmp_path, f)
    assert out.returncode == 0, out.stderr
    (row,) = json.loads(out.stdout.strip().splitlines()[-1])
    assert row["gap_share"] == pytest.approx(30.0) and row["ci95"] == pytest.approx([30.0, 30.0])


def test_the_oracle_comes_from_a_file_on_the_same_seeds_only(tmp_path):
    a, o, bad = tmp_path / "a.json", tmp_path / "o.json", tmp_path / "bad.json"
    a.write_text(json.dumps(_results([1, 2], {"baseline": [10, 20], "ossid": [15, 25]})))
    o.write_text(json.dumps(_results([1, 2], {"oracle": [30, 40]})))
    bad.write_text(json.dumps(_results([3, 4], {"oracle": [30, 40]})))
    out = _run(tmp_path, a, "--oracle", o)
    assert out.returncode == 0, out.stderr
    (row,) = json.loads(out.stdout.strip().splitlines()[-1])
    assert row["gap_share"] == pytest.approx(100 * (20 - 15) / (35 - 15))
    refused = _run(tmp_path, a, "--oracle", bad)
    assert refused.returncode == 2 and "seeds" in refused.stderr


def test_each_file_takes_the_oracle_of_its_own_seeds(tmp_path):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    a.write_text(json.dumps(_results([1, 2], {"baseline": [10, 10], "ossid": [16, 16]})))
    b.write_text(json.dumps(_results([3, 4], {"baseline": [20, 20], "ossid": [30, 30]})))
    oa, ob = tmp_path / "oa.json", tmp_path / "ob.json"
    oa.write_text(json.dumps(_results([1, 2], {"oracle": [30, 30]})))
    ob.write_text(json.dumps(_results([3, 4], {"oracle": [40, 40]})))
    out = _run(tmp_path, a, b, "--pool", "0,0", "--oracle", ob, "--oracle", oa)
    assert out.returncode == 0, out.stderr
    pooled = json.loads(out.stdout.strip().splitlines()[-1])
    # means over the 4 streams: baseline 15, OSSID 23, oracle 35 -> 40%
    assert pooled["gap_share"] == pytest.approx(40.0) and pooled["streams"] == 4
    assert _run(tmp_path, a, b, "--pool", "0,0", "--oracle", oa).returncode == 2


def test_paired_cells_give_per_variant_differences_over_the_same_streams(tmp_path):
    f = tmp_path / "a.json"
    two = _results([1, 2], {"baseline": [10, 20], "ossid": [15, 25]})
    two["cells"].append(
        {
            "levels": {"x": 2},
            "variants": {
                "baseline": {"det_map50": {"values": [10, 20]}},
                "ossid": {"det_map50": {"values": [19, 27]}},
            },
        }
    )
    f.write_text(json.dumps(two))
    out = _run(tmp_path, f, "--paired", "0,1")
    assert out.returncode == 0, out.stderr
    rows = json.loads(out.stdout.strip().splitlines()[-1])
    assert rows["baseline"]["difference"] == 0 and rows["baseline"]["ci95"] == [0, 0]
    assert rows["ossid"]["difference"] == pytest.approx(3.0)  # (4 + 2) / 2
    assert rows["ossid"]["ci95"][0] >= 2.0 and rows["ossid"]["ci95"][1] <= 4.0
    assert _run(tmp_path, f, f, "--paired", "0,1").returncode == 2
    for bad in ("0", "0,5", "a,b", "0,-1"):
        refused = _run(tmp_path, f, "--paired", bad)
        assert refused.returncode == 2 and repr(bad) in refused.stderr, refused.stderr


def test_the_pool_reports_variant_means_and_label_precision(tmp_path):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    for path, prec, count in ((a, [90, 100], [10, 30]), (b, [80, 90], [20, 40])):
        r = _results([1, 2], {"baseline": [10, 10], "ossid": [16, 16], "oracle": [30, 30]})
        ossid = r["cells"][0]["variants"]["ossid"]
        ossid.update(label_precision={"values": prec}, labels={"values": count}, targets=50)
        path.write_text(json.dumps(r))
    out = _run(tmp_path, a, b, "--pool", "0,0")
    assert out.returncode == 0, out.stderr
    pooled = json.loads(out.stdout.strip().splitlines()[-1])
    assert pooled["means"]["oracle"]["mean"] == pytest.approx(30.0)
    labels = pooled["labels"]
    assert labels["precision"] == pytest.approx(90.0) and labels["per_stream"] == 25
    # weighted: (900 + 3000 + 1600 + 3600) / 100 labels
    assert labels["precision_weighted"] == pytest.approx(91.0) and labels["targets"] == 100
