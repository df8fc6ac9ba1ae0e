"""``ossid analyze gap-share`` (:mod:`ossid.analysis.gap_share`): the gap share against
hand-computed answers, its --oracle merge, --pool and --paired."""

from __future__ import annotations

import json

import pytest

from ossid.analysis import gap_share, label_summary
from ossid.cli.main import main


def _results(seeds, variants: dict) -> dict:
    cell = {
        "levels": {"x": 1},
        "variants": {v: {"det_map50": {"values": vals}} for v, vals in variants.items()},
    }
    return {"seeds": seeds, "cells": [cell]}


def _run(capsys, *args) -> tuple[int, str, str]:
    """(exit code, stdout, stderr) of ``ossid analyze gap-share ARGS``."""
    try:
        rc = main(["analyze", "gap-share", *map(str, args)])
    except SystemExit as exc:  # an argument error
        rc = exc.code
    out = capsys.readouterr()
    return rc, out.out, out.err


def _last_json(stdout: str):
    return json.loads(stdout.strip().splitlines()[-1])


def test_the_gap_share_of_known_means(tmp_path, capsys):
    # means: baseline 10, OSSID 16, oracle 30 -> 30%; every stream alike -> a point interval
    f = tmp_path / "a.json"
    f.write_text(
        json.dumps(_results([1, 2], {"baseline": [10, 10], "ossid": [16, 16], "oracle": [30, 30]}))
    )
    rc, out, err = _run(capsys, f)
    assert rc == 0, err
    (row,) = _last_json(out)
    assert row["gap_share"] == pytest.approx(30.0) and row["ci95"] == pytest.approx([30.0, 30.0])
    assert "gap share 30.0% [30.0, 30.0] (2 streams)" in out


def test_the_gap_share_of_two_streams_draws_from_their_four_resamples():
    # streams (base, ossid, oracle): (0, 5, 10) share 50%, (0, 9, 10) share 90%; a draw of
    # both: (7 - 0) / (10 - 0) = 70%; the interval spans the single-stream draws
    g = gap_share([0, 0], [5, 9], [10, 10], n_boot=2000, seed=0)
    assert g.value == pytest.approx(70.0) and g.streams == 2 and g.draws == 2000
    assert g.ci95 == pytest.approx((50.0, 90.0))
    # no gap at all: no share, and no finite draw to make an interval of
    none = gap_share([3, 3], [4, 5], [3, 3], n_boot=100)
    assert none.value is None and none.ci95 == (None, None)


def test_the_oracle_comes_from_a_file_on_the_same_seeds_only(tmp_path, capsys):
    a, o, bad = tmp_path / "a.json", tmp_path / "o.json", tmp_path / "bad.json"
    a.write_text(json.dumps(_results([1, 2], {"baseline": [10, 20], "ossid": [15, 25]})))
    o.write_text(json.dumps(_results([1, 2], {"oracle": [30, 40]})))
    bad.write_text(json.dumps(_results([3, 4], {"oracle": [30, 40]})))
    rc, out, err = _run(capsys, a, "--oracle", o)
    assert rc == 0, err
    (row,) = _last_json(out)
    assert row["gap_share"] == pytest.approx(100 * (20 - 15) / (35 - 15))
    rc, _, err = _run(capsys, a, "--oracle", bad)
    assert rc == 2 and "seeds" in err


def test_each_file_takes_the_oracle_of_its_own_seeds(tmp_path, capsys):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    a.write_text(json.dumps(_results([1, 2], {"baseline": [10, 10], "ossid": [16, 16]})))
    b.write_text(json.dumps(_results([3, 4], {"baseline": [20, 20], "ossid": [30, 30]})))
    oa, ob = tmp_path / "oa.json", tmp_path / "ob.json"
    oa.write_text(json.dumps(_results([1, 2], {"oracle": [30, 30]})))
    ob.write_text(json.dumps(_results([3, 4], {"oracle": [40, 40]})))
    rc, out, err = _run(capsys, a, b, "--pool", "0,0", "--oracle", ob, "--oracle", oa)
    assert rc == 0, err
    pooled = _last_json(out)
    # means over the 4 streams: baseline 15, OSSID 23, oracle 35 -> 40%
    assert pooled["gap_share"] == pytest.approx(40.0) and pooled["streams"] == 4
    assert _run(capsys, a, b, "--pool", "0,0", "--oracle", oa)[0] == 2


def test_paired_cells_give_per_variant_differences_over_the_same_streams(tmp_path, capsys):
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
    rc, out, err = _run(capsys, f, "--paired", "0,1")
    assert rc == 0, err
    rows = _last_json(out)
    assert rows["baseline"]["difference"] == 0 and rows["baseline"]["ci95"] == [0, 0]
    assert rows["ossid"]["difference"] == pytest.approx(3.0)  # (4 + 2) / 2
    assert rows["ossid"]["ci95"][0] >= 2.0 and rows["ossid"]["ci95"][1] <= 4.0
    assert _run(capsys, f, f, "--paired", "0,1")[0] == 2
    for bad in ("0", "0,5", "a,b", "0,-1"):
        rc, _, err = _run(capsys, f, "--paired", bad)
        assert rc == 2 and repr(bad) in err, err


def test_the_pool_reports_variant_means_and_label_precision(tmp_path, capsys):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    for path, prec, count in ((a, [90, 100], [10, 30]), (b, [80, 90], [20, 40])):
        r = _results([1, 2], {"baseline": [10, 10], "ossid": [16, 16], "oracle": [30, 30]})
        ossid = r["cells"][0]["variants"]["ossid"]
        ossid.update(label_precision={"values": prec}, labels={"values": count}, targets=50)
        path.write_text(json.dumps(r))
    rc, out, err = _run(capsys, a, b, "--pool", "0,0")
    assert rc == 0, err
    pooled = _last_json(out)
    assert pooled["means"]["oracle"]["mean"] == pytest.approx(30.0)
    labels = pooled["labels"]
    assert labels["precision"] == pytest.approx(90.0) and labels["per_stream"] == 25
    # weighted: (900 + 3000 + 1600 + 3600) / 100 labels
    assert labels["precision_weighted"] == pytest.approx(91.0) and labels["targets"] == 100


def test_a_stream_without_labels_weighs_nothing_in_the_precision():
    # stream 2 made no labels (precision None): precision over streams 1 and 3 only
    s = label_summary(
        [{"label_precision": {"values": [80, None, 100]}, "labels": {"values": [10, 0, 30]}}]
    )
    assert s.precision == pytest.approx(90.0) and s.streams == 2
    assert s.per_stream == pytest.approx(40 / 3)
    assert s.precision_weighted == pytest.approx((800 + 3000) / 40)
    assert label_summary([{"labels": {"values": [1]}}]) is None  # no precision recorded


def test_a_file_without_the_variants_is_an_argument_error(tmp_path, capsys):
    f = tmp_path / "a.json"
    f.write_text(json.dumps(_results([1], {"baseline": [1.0], "ossid": [2.0]})))
    rc, _, err = _run(capsys, f)
    assert rc == 2 and "oracle" in err
    rc, _, err = _run(capsys, tmp_path / "missing.json")
    assert rc == 2 and "missing.json" in err
