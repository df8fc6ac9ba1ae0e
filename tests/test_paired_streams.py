"""``ossid analyze paired`` (:mod:`ossid.analysis.paired`): per-stream differences matched by
seed across files, pooled."""

from __future__ import annotations

import json

import pytest

from ossid.analysis import pair_differences, paired_cells
from ossid.cli.main import main


def _results(seeds, cells: list[list[float]]) -> dict:
    return {
        "seeds": seeds,
        "cells": [{"variants": {"ossid": {"det_map50": {"values": v}}}} for v in cells],
    }


def _run(capsys, *args) -> tuple[int, str, str]:
    try:
        rc = main(["analyze", "paired", *map(str, args)])
    except SystemExit as exc:  # an argument error
        rc = exc.code
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_differences_are_matched_by_seed_and_pooled(tmp_path, capsys):
    # file A lists the seeds in another order: B - A must follow the seeds, not positions
    a = tmp_path / "a.json"
    b = tmp_path / "b.json"
    c = tmp_path / "c.json"
    a.write_text(json.dumps(_results([2, 1], [[0.0, 0.0], [20.0, 10.0]])))
    b.write_text(json.dumps(_results([1, 2], [[13.0, 24.0]])))
    c.write_text(json.dumps(_results([7], [[5.0]])))
    d = tmp_path / "d.json"
    d.write_text(json.dumps(_results([7], [[1.0]])))
    rc, out, err = _run(capsys, f"{b}:0", f"{a}:1", f"{c}:0", f"{d}:0")
    assert rc == 0, err
    res = json.loads(out.strip().splitlines()[-1])
    # seed 1: 13 - 10 = 3, seed 2: 24 - 20 = 4, seed 7: 5 - 1 = 4
    assert res["streams"] == 3
    assert res["difference"] == pytest.approx(11 / 3)
    assert 3.0 <= res["ci95"][0] <= res["ci95"][1] <= 4.0
    assert res["up"] == 3 and res["down"] == 0
    assert f"{b}:0 - {a}:1: +3.0, +4.0" in out
    (first, _) = pair_differences([f"{b}:0", f"{a}:1", f"{c}:0", f"{d}:0"], "ossid", "det_map50")
    assert first.seeds == [1, 2] and first.differences == [3.0, 4.0]


def test_files_of_other_streams_or_bad_cells_are_refused(tmp_path, capsys):
    a = tmp_path / "a.json"
    b = tmp_path / "b.json"
    a.write_text(json.dumps(_results([1, 2], [[1.0, 2.0]])))
    b.write_text(json.dumps(_results([1, 3], [[1.0, 2.0]])))
    rc, _, err = _run(capsys, f"{b}:0", f"{a}:0")
    assert rc == 2 and "different streams" in err
    rc, _, err = _run(capsys, f"{a}:5", f"{a}:0")
    assert rc == 2 and "1 cells" in err
    rc, _, err = _run(capsys, str(a), f"{a}:0")
    assert rc == 2 and "FILE:CELL" in err
    rc, _, err = _run(capsys, f"{a}:0")
    assert rc == 2 and "pairs" in err


def test_two_cells_of_one_file_differ_per_variant():
    results = {
        "cells": [
            {"variants": {"a": {"m": {"values": [1.0, 2.0]}}, "b": {"m": {"values": [0.0, 0.0]}}}},
            {"variants": {"a": {"m": {"values": [4.0, 4.0]}}}},
        ]
    }
    out = paired_cells(results, 0, 1, "m")
    # only the variant both cells ran: (3 + 2) / 2; a draw of one stream twice gives 3 or 2
    assert list(out) == ["a"] and out["a"]["difference"] == pytest.approx(2.5)
    assert out["a"]["ci95"] == pytest.approx([2.0, 3.0]) and out["a"]["streams"] == 2
    with pytest.raises(ValueError, match="2 cells"):
        paired_cells(results, 0, 2, "m")
