"""The domain-gap figures between two cells (ossid.analysis.shift) on hand-made results
with known answers, and ``ossid analyze shift``."""

from __future__ import annotations

import json

import pytest

from ossid.analysis import level_strength, shift_figures, shift_rows


def cell(i, level, base, ossid):
    return {
        "id": f"cell{i:03d}",
        "levels": {"scene.render.backend": level},
        "variants": {
            "baseline": {"det_map50": {"values": base}},
            "ossid": {"det_map50": {"values": ossid}},
        },
    }


RESULTS = {
    "seeds": [1, 2, 3],
    "cells": [
        cell(0, "pyrender", [50.0, 60.0, 70.0], [60.0, 70.0, 80.0]),
        cell(1, "blenderproc", [30.0, 40.0, 50.0], [55.0, 65.0, 75.0]),
    ],
}


def test_the_figures_of_a_constant_shift_are_exact():
    f = shift_figures(RESULTS, 0, 1, n_boot=200)
    assert f.streams == 3 and f.source_levels == {"scene.render.backend": "pyrender"}
    # every stream drops 20, gains 10 (source) and 25 (shifted): each interval is its point
    for name, want in (
        ("drop", 20.0),
        ("gain_source", 10.0),
        ("gain_target", 25.0),
        ("recovered", 125.0),  # 25 of the 20 lost
        ("closed", 75.0),  # (25 - 10) / 20
        ("residual", 5.0),  # OSSID 70 -> 65
    ):
        iv = getattr(f, name)
        assert iv.value == pytest.approx(want), name
        assert iv.ci95 == pytest.approx((want, want)), name
    assert f.means["baseline_target"].value == pytest.approx(40.0)


def test_ratios_are_of_means_and_undefined_without_a_drop():
    r = json.loads(json.dumps(RESULTS))
    r["cells"][1]["variants"]["baseline"]["det_map50"]["values"] = [40.0, 40.0, 40.0]
    f = shift_figures(r, 0, 1, n_boot=500)
    assert f.drop.value == pytest.approx(20.0)  # (50 + 60 + 70) / 3 - 40
    assert f.recovered.value == pytest.approx(100 * (65.0 - 40.0) / 20.0)
    lo, hi = f.drop.ci95
    assert 10.0 <= lo < 20.0 < hi <= 30.0  # the streams' drops are 10, 20 and 30
    r["cells"][1]["variants"]["baseline"]["det_map50"]["values"] = [50.0, 60.0, 70.0]
    f = shift_figures(r, 0, 1, n_boot=200)
    assert f.drop.value == 0.0 and f.recovered.value is None and f.closed.value is None


def test_bad_cells_are_refused():
    with pytest.raises(ValueError, match="two different cell indices"):
        shift_figures(RESULTS, 0, 0)
    with pytest.raises(ValueError, match="two different cell indices"):
        shift_figures(RESULTS, 0, 2)
    r = json.loads(json.dumps(RESULTS))
    del r["cells"][1]["variants"]["ossid"]
    with pytest.raises(ValueError, match="has no ossid det_map50"):
        shift_figures(r, 0, 1)
    assert [x.target for x in shift_rows(RESULTS, 1, n_boot=100)] == [0]
    r = json.loads(json.dumps(RESULTS))
    r["cells"][0]["variants"]["baseline"]["det_map50"]["values"][1] = float("nan")
    with pytest.raises(ValueError, match="undefined on some stream"):
        shift_figures(r, 0, 1)


@pytest.mark.parametrize(
    "levels, want",
    [
        ({"scene": "my_scenes/shifts/light_2.yaml"}, ("light", 2.0)),
        ({"scene": "sensor_1"}, ("sensor", 1.0)),
        ({"scene.render.backend": "blenderproc"}, ("blenderproc", 1.0)),
    ],
)
def test_level_strength(levels, want):
    assert level_strength(levels) == want


def test_the_cli_prints_the_figures_and_writes_the_plot(tmp_path, capsys):
    from ossid.cli import main

    path = tmp_path / "results.json"
    path.write_text(json.dumps(RESULTS))
    png = tmp_path / "shift.png"
    assert main(["analyze", "shift", str(path), "--draws", "200", "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert "drop +20.0 [+20.0, +20.0]" in out and "recovered +125.0%" in out
    assert json.loads(out.strip().splitlines()[-1])[0]["closed"]["value"] == pytest.approx(75.0)
    assert png.stat().st_size > 1000
    with pytest.raises(SystemExit) as e:
        main(["analyze", "shift", str(path), "--target", "5"])
    assert e.value.code == 2 and "got 0,5" in capsys.readouterr().err
