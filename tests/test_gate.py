"""The round gate (ossid.online.gate): held-back labels judge a round, a round that detects
them worse is undone, the held-back labels train in the next round, and resume keeps it."""

from __future__ import annotations

import pytest
import torch

from ossid.detection import Detections
from ossid.online import load_state, run_online, top_hit
from sim.configlib import ConfigError
from tests.helpers import paper_adapt
from tests.test_online import FakeLabeler, FakeStream, H, ScriptedPose, W

GOOD = [2.0, 2.0, 10.0, 10.0]  # FakeLabeler's label box
BAD = [20.0, 14.0, 30.0, 22.0]  # IoU 0 with it


class Weights:
    """The fake detector's 'weights': whether its top box is the labels' box."""

    def __init__(self, good=True):
        self.good = good


class WeightDetector:
    def __init__(self, w: Weights, fail_at=None):
        self.w, self.calls, self.fail_at = w, 0, fail_at

    def detect(self, rgb, obj_id):
        if self.fail_at is not None and self.calls == self.fail_at:
            raise KeyboardInterrupt("killed")
        self.calls += 1
        box = torch.tensor([GOOD if self.w.good else BAD])
        return Detections(
            box, torch.tensor([0.9]), torch.zeros(1, H, W, dtype=torch.bool), torch.tensor([0])
        )

    def refresh(self):
        pass


class ScriptedFinetuner:
    """Round r leaves the weights good or bad as ``script[r]`` says (the last entry repeats);
    its state (weights and the rounds' training sets) round-trips through state_dict."""

    def __init__(self, w: Weights, script):
        self.w, self.script, self.epochs = w, script, []

    def epoch(self, labels, round_index):
        self.epochs.append([lb.frame for lb in labels])
        self.w.good = self.script[min(len(self.epochs) - 1, len(self.script) - 1)]
        return {}

    def state_dict(self):
        return {"good": self.w.good, "epochs": [list(e) for e in self.epochs]}

    def load_state_dict(self, d):
        self.w.good, self.epochs = d["good"], [list(e) for e in d["epochs"]]


def run(script, start_good=True, gate=2, every=4, n_frames=8, **kw):
    w = Weights(start_good)
    ft = ScriptedFinetuner(w, script)
    cfg = paper_adapt(finetune_every=every, threshold=10.0, gate_labels=gate, **kw)
    state = run_online(
        FakeStream(n_frames), cfg, WeightDetector(w), ScriptedPose([30.0]), FakeLabeler(), ft
    )
    return state, ft, w


def timeless(round_log):
    """The round log without its measured seconds."""
    out = []
    for r in round_log:
        r = {k: v for k, v in r.items() if k != "seconds"}
        if "gate" in r:
            r["gate"] = {k: v for k, v in r["gate"].items() if k != "gate_seconds"}
        out.append(r)
    return out


def test_top_hit_is_box_iou_at_least_one_half():
    assert top_hit(GOOD, GOOD)
    assert not top_hit(BAD, GOOD)
    assert not top_hit(None, GOOD)
    # [2, 2, 10, 10] against [2, 2, 10, 18]: IoU 64 / 128 = 0.5 exactly: a hit
    assert top_hit([2.0, 2.0, 10.0, 18.0], GOOD)
    assert not top_hit([2.0, 2.0, 10.0, 18.1], GOOD)


def test_a_round_that_detects_the_held_back_labels_worse_is_undone():
    # every round makes the detector miss: each is judged on 2 held-back labels it now misses
    # (the current weights hit both), so each is undone and the detector stays good
    state, ft, w = run(script=[False])
    gates = [r["gate"] for r in state.round_log]
    assert len(gates) == 4  # 2 targets a frame, a round per 4 labels: after frames 1, 3, 5, 7
    assert all(g["held"] == 2 and g["hits_before"] == 2 for g in gates)
    assert all(g["hits_after"] == 0 and not g["kept"] for g in gates)
    assert w.good
    assert all(r.box == GOOD for r in state.records)  # no target saw the undone weights
    assert ft.epochs == []  # the training sets were rolled back with the weights


def test_a_round_that_detects_them_better_is_kept():
    state, ft, w = run(script=[True], start_good=False)
    g = state.round_log[0]["gate"]
    assert (g["hits_before"], g["hits_after"], g["kept"]) == (0, 2, True)
    assert w.good
    later = [r for r in state.records if r.round >= 1]
    assert later and all(r.box == GOOD for r in later)
    assert len(ft.epochs) == 4


def test_a_tie_keeps_the_round():
    state, _, _ = run(script=[True])  # good before, good after: 2 == 2
    assert all(r["gate"]["kept"] for r in state.round_log)


def test_held_back_labels_train_in_the_next_round_not_their_own():
    state, ft, _ = run(script=[True])
    held_frames = []
    for r, trained in zip(state.round_log, ft.epochs):
        newest = [lb.frame for lb in state.labels[: r["labels"]]][-2:]
        assert not set(newest) & set(trained)  # the round's 2 newest labels judge it
        held_frames.append(newest)
    for newest, nxt in zip(held_frames, ft.epochs[1:]):
        assert set(newest) <= set(nxt)  # and train in the round after


def test_held_back_labels_count_as_new_in_a_budgeted_round():
    # a round budget of 4 samples: the round's new labels (2 held back last time + 2 of the
    # 4 new since) fill it, so no older label is drawn
    state, ft, _ = run(script=[True], round_samples=4)
    assert ft.epochs[0] == [0, 1]
    for r_prev, trained in zip(state.round_log, ft.epochs[1:]):
        k = r_prev["labels"]
        assert trained == [lb.frame for lb in state.labels[k - 2 : k + 2]]


def test_without_a_gate_every_round_trains_on_all_labels_and_logs_no_gate():
    state, ft, _ = run(script=[False], gate=0)
    assert all("gate" not in r for r in state.round_log)
    assert [len(e) for e in ft.epochs] == [4, 8, 12, 16]


def test_a_killed_gated_run_resumes_to_the_same_result(tmp_path):
    script = [False, True, False, True]
    ref, ref_ft, _ = run(script=script, start_good=False)
    ck = tmp_path / "state.pt"
    cfg = paper_adapt(finetune_every=4, threshold=10.0, gate_labels=2)
    w = Weights(False)
    with pytest.raises(KeyboardInterrupt):
        run_online(
            FakeStream(8),
            cfg,
            WeightDetector(w, fail_at=11),
            ScriptedPose([30.0]),
            FakeLabeler(),
            ScriptedFinetuner(w, script),
            checkpoint=ck,
        )
    state0 = load_state(ck, None)[0]
    assert 0 < state0.next_target < 16 and state0.held == 2
    w2 = Weights(False)
    ft2 = ScriptedFinetuner(w2, script)
    state = run_online(
        FakeStream(8),
        cfg,
        WeightDetector(w2),
        ScriptedPose([30.0]),
        FakeLabeler(),
        ft2,
        checkpoint=ck,
    )
    assert timeless(state.round_log) == timeless(ref.round_log)
    assert [g["kept"] for g in (r["gate"] for r in ref.round_log)] == [True, True, False, False]
    assert [r.box for r in state.records] == [r.box for r in ref.records]
    assert ft2.epochs == ref_ft.epochs


@pytest.mark.parametrize(
    "kw",
    [
        {"gate_labels": -1},
        {"gate_labels": 4},  # not below finetune_every
        {"gate_labels": 2, "oracle_finetune_every": 2},
        {"gate_labels": 2, "background_finetune": True},
    ],
)
def test_bad_gate_settings_are_rejected_by_name(kw):
    with pytest.raises(ConfigError, match="gate_labels"):
        paper_adapt(finetune_every=4, **kw)
