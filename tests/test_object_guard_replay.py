"""bench/object_guard_replay.py: its count of trained labels agrees with the loop's guard, and
it leaves out runs made with the guard or the round gate."""

from __future__ import annotations

import importlib.util
import json
from dataclasses import asdict
from pathlib import Path
from types import SimpleNamespace

from tests.test_object_guard import run

SCRIPT = Path(__file__).resolve().parents[1] / "bench" / "object_guard_replay.py"
spec = importlib.util.spec_from_file_location("object_guard_replay", SCRIPT)
replay = importlib.util.module_from_spec(spec)
spec.loader.exec_module(replay)


def test_the_replayed_count_picks_the_targets_the_loop_guarded():
    # a plain run's records, replayed at N = 3, pick exactly the targets a guarded run (the
    # same stream and labels) sent to the pretrained weights
    plain, _, _ = run(k=0)
    guarded, _, _ = run(k=3)
    recs = [SimpleNamespace(**asdict(r)) for r in plain.records]
    counts = replay.trained_before(recs)
    assert [c < 3 for c in counts] == [r.pretrained_detector for r in guarded.records]
    assert counts[:4] == [0, 0, 0, 0] and counts[-2:] == [6, 0]  # object 2: never labelled


def test_runs_with_the_guard_or_the_gate_on_are_left_out(tmp_path):
    def folder(name, records, rounds):
        d = tmp_path / name
        d.mkdir()
        (d / "records.json").write_text(json.dumps(records))
        (d / "rounds.json").write_text(json.dumps(rounds))
        return d

    assert replay.plain(folder("a", [{"pretrained_detector": False}], [{"round": 1}]))
    assert replay.plain(folder("b", [{}], []))  # records from before the guard existed
    assert not replay.plain(folder("c", [{"pretrained_detector": True}], []))
    assert not replay.plain(folder("d", [{}], [{"round": 1, "gate": {"kept": True}}]))
    assert not replay.plain(tmp_path / "missing")
