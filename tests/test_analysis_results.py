"""An experiment's ``results.json`` carries, per cell, the gap share OSSID closes (with its
95% interval over the streams) and OSSID's label precision, when the variants they need ran
(:func:`ossid.analysis.cell_headline` in :func:`ossid.experiment.aggregate`)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import pytest

from ossid.analysis import cell_headline, gap_share
from ossid.experiment import aggregate, results_md

MAP = {  # per variant, det_map50 of streams 0, 1, 2
    "baseline": [10.0, 20.0, 30.0],
    "ossid": [16.0, 22.0, 39.0],
    "oracle": [30.0, 30.0, 45.0],
}
LABELS = {"ossid": ([90.0, float("nan"), 100.0], [10, 0, 30])}  # precision, count per stream


def _summary(v: str, k: int) -> dict:
    prec, count = LABELS.get(v, ([float("nan")] * 3, [0, 0, 0]))
    return {
        "det_map50": MAP[v][k],
        "seg_miou": 1.0,
        "pose_ar": 2.0,
        "label_precision": prec[k],
        "labels": count[k],
        "ms_per_frame": 5.0,
        "pose_ms_per_frame": 3.0,
        "targets": 7,
        "frames": 2,
        "wall_s": 1.0,
    }


def _aggregate(variants: list[str]) -> dict:
    cell = SimpleNamespace(index=0, id="c0", levels={"x": 1})
    cfg = SimpleNamespace(
        name="t", description="", variants=variants, differences=[], ratios=[], streams=3
    )
    cfg.factors = [SimpleNamespace(key="x", levels=[1], axis="x")]
    exp = SimpleNamespace(cells=[cell], cfg=cfg, source="t.yaml", seeds=lambda: [5, 6, 7])
    plan = {0: {k: {v: (f"/e/runs/d{k}", v, "key") for v in variants} for k in range(3)}}
    summaries = {(f"/e/runs/d{k}", v, "key"): _summary(v, k) for k in range(3) for v in variants}
    return aggregate(exp, {"summaries": summaries, "plan": plan, "wall_s": 3.0})


def test_results_carry_the_gap_share_and_ossids_label_precision():
    (cell,) = _aggregate(["baseline", "ossid", "oracle"])["cells"]
    g = cell["gap_share"]
    # means: baseline 20, OSSID 25.67, oracle 35 -> 100 * 5.67 / 15 = 37.8%
    assert g["value"] == pytest.approx(100 * (77 / 3 - 20) / (35 - 20))
    assert g["metric"] == "det_map50" and g["streams"] == 3 and g["draws"] == 10000
    assert g["ci95"][0] <= g["value"] <= g["ci95"][1]
    # the same figure `ossid analyze gap-share` prints from these values (same draws)
    again = gap_share(MAP["baseline"], MAP["ossid"], MAP["oracle"])
    assert (g["value"], tuple(g["ci95"])) == (again.value, again.ci95)
    lp = cell["label_precision"]
    # stream 1 made no labels (NaN precision): over streams 0 and 2, and weighted by labels
    assert lp["variant"] == "ossid" and lp["streams"] == 2
    assert lp["precision"] == pytest.approx(95.0)
    assert lp["precision_weighted"] == pytest.approx((900 + 3000) / 40)
    assert lp["per_stream"] == pytest.approx(40 / 3) and lp["targets"] == 21
    md = results_md(_aggregate(["baseline", "ossid", "oracle"]))
    assert "## Gap share and OSSID's labels" in md
    assert f"| 1 | {g['value']:.1f} [" in md


def test_without_the_oracle_there_is_no_gap_share_and_without_ossid_no_labels():
    (cell,) = _aggregate(["baseline", "ossid"])["cells"]
    assert "gap_share" not in cell and cell["label_precision"]["precision"] == 95.0
    (cell,) = _aggregate(["baseline", "oracle"])["cells"]
    assert "gap_share" not in cell and "label_precision" not in cell
    assert "Gap share" not in results_md(_aggregate(["baseline", "oracle"]))


def test_the_headline_skips_streams_a_variant_has_no_value_on():
    variants = {
        "baseline": {"det_map50": {"values": [10.0, None, 30.0]}},
        "ossid": {"det_map50": {"values": [20.0, 5.0, 30.0]}},
        "oracle": {"det_map50": {"values": [30.0, 9.0, math.nan]}},
    }
    # only stream 0 has all three: (20 - 10) / (30 - 10)
    g = cell_headline(variants)["gap_share"]
    assert g["value"] == pytest.approx(50.0) and g["streams"] == 1
    assert g["ci95"] == pytest.approx([50.0, 50.0])
