"""Scoring a finished run later: ``ossid evaluate RUN_DIR --data DIR``.

A run on a stream without ground truth (a robot's own recording) writes each variant's
records, labels and rounds unscored; given the same stream with ground truth (the dataset
the recording was made from, or annotations added since), this scores them exactly as
``ossid adapt`` would have, and writes the run's table, intervals and figures."""

from __future__ import annotations

import json
import logging
from dataclasses import replace
from pathlib import Path

from ossid.online import Label, LoopState, TargetRecord
from ossid.run.config import RunConfig, VariantRun
from ossid.run.runner import variant_stream
from ossid.run.scoring import (
    evaluate_variant,
    has_ground_truth,
    variant_line,
    write_report,
)
from ossid.run.snapshots import snapshot_curve
from sim.atomic import atomic_write_text
from sim.configlib import load_config

log = logging.getLogger(__name__)


def evaluate_run(run_dir: str | Path, data: str | Path, echo=log.info) -> dict:
    """Scores every finished variant of ``run_dir`` against ``data`` (a dataset with ground
    truth whose test targets are the run's); rewrites each ``VARIANT/metrics.json`` and the
    run's report. Returns the metrics by variant."""
    out = Path(run_dir)
    resolved = out / "config_resolved.json"
    if not resolved.is_file():
        raise FileNotFoundError(f"{resolved}: not a run folder of `ossid adapt`")
    exp = replace(load_config(RunConfig, str(resolved), []), data=str(data))
    if not has_ground_truth(data, exp.split):
        raise ValueError(
            f"{Path(data) / exp.split}: no ground truth (scene_gt.json) to score against"
        )
    metrics, curves, scatter = {}, {}, {}
    for v in exp.variants:
        stream = variant_stream(exp, v)
        expected = [(t.scene_id, t.im_id, t.obj_id) for t in stream.targets()]
        vd = out / v
        done = vd / "metrics.json"
        if not done.is_file():
            echo(f"{v}: not run in {out}; skipped")
            continue
        before = json.loads(done.read_text())
        records = [TargetRecord.from_dict(r) for r in json.loads((vd / "records.json").read_text())]
        if [(r.scene_id, r.im_id, r.obj_id) for r in records] != expected:
            raise ValueError(
                f"{data}: its test targets are not the ones {vd} ran on (another stream?)"
            )
        state = LoopState(
            next_target=len(records),
            records=records,
            labels=[Label.from_dict(d) for d in json.loads((vd / "labels.json").read_text())],
            rounds=before["rounds"],
            round_log=json.loads((vd / "rounds.json").read_text()),
        )
        accept = replace(
            exp.adapt.accept,
            threshold=before["threshold"],
            score_threshold=before["score_threshold"],
            full_frame_threshold=before.get("full_frame_threshold"),
        )
        cfg = replace(exp.adapt, variant=v, accept=accept)
        res = VariantRun(state, cfg, before["wall_s"], stream)
        m = evaluate_variant(exp, vd, res)
        scatter[v] = m.pop("score_vs_error")
        if v != "zephyr":
            curves[v] = snapshot_curve(exp, vd)
            m["map_curve"] = curves[v]
        m["settings_key"] = before["settings_key"]
        m["scored_against"] = str(data)
        atomic_write_text(
            done, json.dumps({**m, "score_vs_error": scatter[v]}, indent=1, default=float)
        )
        metrics[v] = m
        echo(variant_line(v, m))
    if not metrics:
        raise ValueError(f"{out}: no finished variant to score")
    return write_report(exp, out, metrics, curves, scatter, echo)
