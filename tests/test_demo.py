"""``ossid demo``: its experiment file, its flags, its table, and its tiny version end to end."""

from __future__ import annotations

import argparse
import json

import pytest

from ossid.cli import main
from ossid.cli.demo import DEMO_EXPERIMENT, demo_overrides, demo_table
from ossid.configs import shipped
from ossid.experiment import load_experiment


def _stat(mean, lo, hi, values=()):
    return {"mean": mean, "ci95": [lo, hi], "median": mean, "n": len(values), "values": values}


def _results(gain: tuple[float, float, float]) -> dict:
    variant = {
        "det_map50": _stat(40.0, 30.0, 50.0),
        "pose_ar": _stat(30.0, 25.0, 35.0),
        "labels": _stat(0.0, 0.0, 0.0),
        "label_precision": _stat(None, None, None),
        "ms_per_frame": _stat(1000.0, 900.0, 1100.0),
        "targets": 321,
    }
    ossid = dict(variant, labels=_stat(120.0, 100.0, 140.0), label_precision=_stat(97.5, 95, 99))
    return {
        "streams": 4,
        "seeds": [12000, 12001, 12002, 12003],
        "cells": [
            {
                "variants": {"baseline": variant, "ossid": ossid, "oracle": variant},
                "differences": {
                    "ossid-baseline:det_map50": _stat(*gain),
                    "ossid-baseline:pose_ar": _stat(1.0, -1.0, 3.0),
                },
            }
        ],
    }


def test_the_table_says_whether_the_gains_interval_lies_above_0():
    table = demo_table(_results((6.0, 2.0, 12.0)))
    assert (
        "| OSSID (pseudo-labels, online) | 40.0 [30.0, 50.0] | 30.0 [25.0, 35.0] | 120 |" in table
    )
    assert "97.5 [95.0, 99.0]" in table and "321 targets" in table
    assert "| ossid-baseline | +6.0 [+2.0, +12.0] | +1.0 [-1.0, +3.0] |" in table
    assert "+6.0 mAP; its 95% interval [+2.0, +12.0] over 4 streams lies above 0" in table
    assert "zephyr" not in table.lower()  # a variant the run lacks has no row
    assert "[-1.0, +14.0] over 4 streams includes 0: these streams do NOT show a gain" in (
        demo_table(_results((6.0, -1.0, 14.0)))
    )
    assert "[-6.0, -1.0] over 4 streams lies below 0" in demo_table(_results((-3.0, -6.0, -1.0)))


def test_the_flags_override_the_demo_file():
    base = load_experiment(DEMO_EXPERIMENT)
    args = argparse.Namespace(streams=2, frames=7, seed=123)
    exp = load_experiment(DEMO_EXPERIMENT, demo_overrides(args, base.cfg.scene_overrides))
    assert exp.cfg.streams == 2 and exp.seeds() == [123, 124]
    scene, base_scene = exp.cells[0].scene, base.cells[0].scene
    assert scene.frames == 7 != base_scene.frames
    assert scene.objects == base_scene.objects and scene.camera == base_scene.camera
    none = argparse.Namespace(streams=None, frames=None, seed=None)
    assert demo_overrides(none, base.cfg.scene_overrides) == []


def test_the_demo_design_and_its_seeds_which_no_other_shipped_experiment_uses():
    exp = load_experiment(DEMO_EXPERIMENT)
    assert set(exp.cfg.variants) == {"baseline", "zephyr", "ossid", "oracle"}
    assert "ossid-baseline" in exp.cfg.differences and len(exp.cells) == 1
    adapt = exp.cells[0].run.adapt
    assert exp.cells[0].run.name == "ossid"  # the shipped recipe
    assert adapt.carry.frames == 50 and adapt.policy.min_object_labels == 3
    assert (exp.cells[0].scene.frames, exp.cfg.streams) == (50, 6)  # issue 48's design
    others = [load_experiment(n).seeds() for n in shipped("experiments") if n != "demo"]
    assert not set(exp.seeds()) & {s for seeds in others for s in seeds}
    # the earlier held-out runs' seeds (4 x 45 frames, 4 x 32, 5 x 32)
    earlier = set(range(12000, 12004)) | set(range(12100, 12104)) | set(range(12200, 12205))
    earlier |= set(range(12500, 12505))  # the object_guard design's
    earlier |= set(range(13300, 13305))  # the 5 x 32 design's with `ossid` (demo_ossid)
    assert not set(exp.seeds()) & earlier


@pytest.mark.parametrize(
    "flag, value, needle",
    [
        ("--streams", "0", "'streams'"),
        ("--frames", "0", "'scene.frames'"),
        ("--seed", "-1", "'seed'"),
    ],
)
def test_bad_flags_exit_2_naming_the_file_and_key_and_write_nothing(
    tmp_path, capsys, flag, value, needle
):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), flag, value]) == 2
    err = capsys.readouterr().err
    assert needle in err and "demo.yaml" in err and value in err
    assert not out.exists()


def test_the_tiny_demo_runs_end_to_end_and_prints_its_table(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--tiny", "--out", str(out), "--workers", "1"]) == 0
    printed = capsys.readouterr().out
    res = json.loads((out / "results.json").read_text())
    assert demo_table(res) in printed
    assert (out / "contact_sheet.png").stat().st_size > 0
    for name in ("learning_curve.png", "before_after.png"):
        figure = out / name
        assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
        assert str(figure) in printed
    cell = res["cells"][0]
    assert len(cell["variants"]["ossid"]["det_map50"]["values"]) == res["streams"]
