"""The full frame on every N-th frame (``zephyr_every``): the stream keeps frames 0, N, 2N,
... (a uniform subsample) and their targets only; the zephyr variant runs and is scored on
them alone, its key changes and no other variant's does; the side-by-side table of an
experiment's results says how many frames each variant was scored on."""

from __future__ import annotations

from dataclasses import replace

import pytest

from ossid.experiment import side_by_side_md
from ossid.online import Stream
from ossid.run import RunConfig, variant_key, variant_stream
from sim.configlib import ConfigError
from tests.test_target_settings import dataset  # noqa: F401  (the fixture)


def test_every_keeps_every_nth_frame_and_its_targets(dataset):  # noqa: F811
    whole = Stream(dataset, "test", targets="library")
    assert whole.frames() == [(1, 0), (1, 3), (2, 1)]
    half = Stream(dataset, "test", targets="library", every=2)
    assert half.frames() == [(1, 0), (2, 1)]
    assert [(t.scene_id, t.im_id) for t in half.targets()] == [(1, 0), (2, 1)]
    assert Stream(dataset, "test", max_frames=2, targets="library", every=2).frames() == [(1, 0)]
    # it pickles with its subsample (a worker process opens the same stream)
    import pickle

    assert pickle.loads(pickle.dumps(half)).frames() == half.frames()
    with pytest.raises(ValueError, match="every"):
        Stream(dataset, "test", every=0)


def test_only_the_zephyr_variant_reads_it(dataset):  # noqa: F811
    exp = RunConfig(data=str(dataset), targets="library")
    sub = replace(exp, zephyr_every=2)
    assert variant_stream(sub, "zephyr").frames() == [(1, 0), (2, 1)]
    for v in ("baseline", "ossid", "oracle"):
        assert variant_stream(sub, v).frames() == [(1, 0), (1, 3), (2, 1)]
    meta = {}
    for v in ("baseline", "ossid", "oracle"):
        assert variant_key(sub, v, meta) == variant_key(exp, v, meta)
    assert variant_key(sub, "zephyr", meta) != variant_key(exp, "zephyr", meta)
    with pytest.raises(ConfigError, match="zephyr_every"):
        RunConfig(zephyr_every=0)


def test_the_zephyr_variant_runs_and_is_scored_on_its_frames_only(ossid_stream_factory, tmp_path):
    from ossid.testbed import TINY_ADAPT, run_variant

    stream = ossid_stream_factory(frames=4, seed=3)
    res = run_variant(stream, "zephyr", [*TINY_ADAPT, "zephyr_every=2"], out=tmp_path / "z")
    assert sorted({r["im_id"] for r in res.records}) == [0, 2]
    assert res.metrics["frames"] == 2
    rows = (tmp_path / "z" / "results.csv").read_text().splitlines()[1:]
    assert rows and {int(r.split(",")[1]) for r in rows} == {0, 2}


def test_the_side_by_side_table_has_a_row_per_variant_with_its_frames():
    def summary(mean):
        return {"mean": mean, "ci95": [mean - 1, mean + 1], "median": mean, "n": 2}

    keys = ("det_map50", "pose_det_ap", "pose_ar", "labels", "label_precision")
    keys += ("inference_ms_per_frame", "training_ms_per_frame")
    variants = {
        "baseline": {**{k: summary(10.0) for k in keys}, "frames": 100, "targets": 2100},
        "zephyr": {**{k: summary(20.0) for k in keys}, "frames": 10, "targets": 210},
    }
    results = {
        "variants": ["baseline", "zephyr"],
        "cells": [{"levels": {"scene": "a"}, "variants": variants}],
    }
    lines = side_by_side_md(results)
    assert "### scene = 'a'" in lines
    rows = [ln for ln in lines if ln.startswith("| baseline") or ln.startswith("| zephyr")]
    assert rows[0].endswith("| 100 | 2100 |") and rows[1].endswith("| 10 | 210 |")
    assert "20.0 [19.0, 21.0]" in rows[1]
