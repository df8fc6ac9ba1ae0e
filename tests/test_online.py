"""The online loop with scripted components: acceptance, finetune triggers, test-then-train,
the no-ground-truth guard and resume."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
import torch

from ossid.common import rle
from ossid.detection import Detections
from ossid.online import Label, TargetRecord, run_online, run_transductive
from ossid.pose import DepthAgreement, EstimateResult
from sim.bop import Target
from sim.transforms import make_T
from tests.helpers import paper_adapt

H, W = 24, 32


@dataclass
class Obs:
    scene_id: int
    im_id: int
    rgb: np.ndarray
    depth_mm: np.ndarray
    K: np.ndarray


class FakeStream:
    def __init__(self, n_frames=20, objs=(1, 2)):
        self._t = [Target(0, i, o, 1) for i in range(n_frames) for o in objs]

    def targets(self):
        return list(self._t)

    def observation(self, s, i):
        return Obs(s, i, np.zeros((H, W, 3), np.uint8), np.ones((H, W), np.float32), np.eye(3))


class FakeDetector:
    def __init__(self, log, fail_at=None):
        self.log, self.fail_at, self.calls = log, fail_at, 0

    def detect(self, rgb, obj_id):
        if self.fail_at is not None and self.calls == self.fail_at:
            raise KeyboardInterrupt("killed")
        self.calls += 1
        self.log.append(("detect", obj_id))
        box = torch.tensor([[2.0, 2.0, 10.0, 10.0]])
        return Detections(
            box, torch.tensor([0.9]), torch.zeros(1, H, W, dtype=torch.bool), torch.tensor([0])
        )

    def refresh(self):
        self.log.append(("refresh",))


class ScriptedPose:
    """Score of target k: scores[k % len(scores)], confidence likewise (default: the score)."""

    def __init__(self, scores, confidences=None):
        self.scores, self.confidences, self.k = scores, confidences or scores, 0

    def estimate(self, o, obj_id, region):
        s = self.scores[self.k % len(self.scores)]
        c = self.confidences[self.k % len(self.confidences)]
        self.k += 1
        return EstimateResult(make_T(np.eye(3), [0, 0, 1.0]), s, 5, {}, confidence=c)


class Coloured(ScriptedPose):
    """ScriptedPose whose poses alternate colour agreement 0.9 / 0.2 (odd / even targets)."""

    def estimate(self, o, obj_id, region):
        est = super().estimate(o, obj_id, region)
        agree = 9 if self.k % 2 else 2
        est.agreement = DepthAgreement(10, 10, 0, 0, 0, colour_points=10, colour_agree=agree)
        return est


class FakeLabeler:
    def label(self, o, obj_id, T, frame, min_visib=None):
        m = np.zeros((H, W), bool)
        m[2:10, 2:10] = True
        return Label(frame, o.scene_id, o.im_id, obj_id, [2, 2, 10, 10], rle(m), 0)

    def gt_label(self, gt, o, obj_id, frame):
        gt.touch()
        return self.label(o, obj_id, None, frame)


class FakeFinetuner:
    def __init__(self, log):
        self.log, self.epochs = log, []

    def epoch(self, labels, round_index):
        self.epochs.append([lb.frame for lb in labels])
        self.log.append(("finetune", len(labels)))
        return {}

    def set_lr(self, lr):
        self.lr = lr

    def state_dict(self):
        return {"epochs": list(self.epochs)}

    def load_state_dict(self, d):
        self.epochs = list(d["epochs"])


class RaisingGT:
    def __getattr__(self, name):
        raise AssertionError(f"ground truth touched: {name}")

    def touch(self):
        raise AssertionError("ground truth touched")


def run(
    variant="ossid",
    every=4,
    scores=(30.0,),
    threshold=10.0,
    n_frames=20,
    confidences=None,
    accept_on="confidence",
    **kw,
):
    log = []
    ft = FakeFinetuner(log)
    cfg = paper_adapt(
        variant=variant,
        rounds={"every": every},
        accept={"threshold": threshold, "quantity": accept_on},
    )
    state = run_online(
        FakeStream(n_frames),
        cfg,
        FakeDetector(log),
        ScriptedPose(list(scores), confidences and list(confidences)),
        FakeLabeler(),
        ft,
        **kw,
    )
    return state, ft, log


def test_labels_only_above_the_threshold():
    state, _, _ = run(scores=[5.0, 15.0, 10.0, 20.0], threshold=10.0)
    accepted = [r.labelled for r in state.records]
    assert accepted == [s > 10.0 for s in [5.0, 15.0, 10.0, 20.0] * 10]
    assert len(state.labels) == sum(accepted)


@pytest.mark.parametrize("accept_on", ["confidence", "score"])
def test_acceptance_thresholds_the_configured_quantity(accept_on):
    scores, confidences = [0.1, 0.9, 0.2, 0.8], [0.9, 0.1, 0.8, 0.2]
    state, _, _ = run(scores=scores, confidences=confidences, threshold=0.5, accept_on=accept_on)
    chosen = confidences if accept_on == "confidence" else scores
    assert [r.labelled for r in state.records] == [v > 0.5 for v in chosen * 10]
    assert [r.pose.confidence for r in state.records[:4]] == confidences


@pytest.mark.parametrize("accept_on", ["confidence", "joint"])
def test_full_frame_poses_meet_their_own_bar(accept_on):
    """Warm-up targets (posed on the full frame) are accepted above full_frame_threshold,
    the detector's crops above threshold; unset, one bar serves both."""
    confidences = [0.55, 0.65, 0.75]
    regions = []

    class Pose(ScriptedPose):
        def estimate(self, o, obj_id, region):
            regions.append(region)
            return super().estimate(o, obj_id, region)

    def labelled(full_bar):
        cfg = paper_adapt(
            variant="ossid",
            accept={
                "threshold": 0.5,
                "score_threshold": 0.0,
                "quantity": accept_on,
                "full_frame_threshold": full_bar,
            },
            policy={"warmup_targets": 6},
        )
        regions.clear()
        state = run_online(
            FakeStream(6), cfg, FakeDetector([]), Pose([1.0], confidences), FakeLabeler(), None
        )
        return [r.labelled for r in state.records], [r is None for r in regions]

    got, full = labelled(0.7)
    assert full == [True] * 6 + [False] * 6
    assert got == [c > 0.7 for c in confidences] * 2 + [c > 0.5 for c in confidences] * 2
    assert labelled(None)[0] == [c > 0.5 for c in confidences] * 4


def test_appearance_bar_rejects_poses_of_disagreeing_colour():
    """With accept.colour set, a pose is accepted only when its colour agreement
    exceeds it as well; unset, the colour is not read."""
    from ossid.online import accepts

    cfg = paper_adapt(variant="ossid", accept={"threshold": 0.5, "quantity": "confidence"})
    assert accepts(cfg.accept, 0.9, 0.0, appearance=0.0)
    cfg = paper_adapt(
        variant="ossid", accept={"threshold": 0.5, "quantity": "confidence", "colour": 0.6}
    )
    assert accepts(cfg.accept, 0.9, 0.0, appearance=0.7)
    assert not accepts(cfg.accept, 0.9, 0.0, appearance=0.6)
    assert not accepts(cfg.accept, 0.4, 0.0, appearance=0.9)

    state = run_online(
        FakeStream(3), cfg, FakeDetector([]), Coloured([1.0], [0.9]), FakeLabeler(), None
    )
    assert [r.labelled for r in state.records] == [True, False] * 3
    assert [r.pose.appearance for r in state.records[:2]] == [0.9, 0.2]


@pytest.mark.parametrize("value", [-0.1, 1.5])
def test_appearance_bar_outside_the_unit_interval_is_rejected(value):
    from sim.configlib import ConfigError

    with pytest.raises(ConfigError, match="accept.colour"):
        paper_adapt(accept={"colour": value})


def test_unknown_acceptance_quantity_is_rejected_by_name():
    from sim.configlib import ConfigError

    with pytest.raises(ConfigError, match="accept.quantity"):
        paper_adapt(accept={"quantity": "vibes"})


@pytest.mark.parametrize("every", [1, 3, 7, 32])
def test_finetune_at_the_first_frame_end_with_n_new_labels(every):
    state, ft, _ = run(every=every, n_frames=20)  # 20 frames x 2 targets, all accepted
    per_round = 2 * -(-every // 2)  # whole frames of 2 labels until `every` are new
    n_rounds = 40 // per_round
    assert len(ft.epochs) == n_rounds
    assert [len(e) for e in ft.epochs] == [per_round * (k + 1) for k in range(n_rounds)]
    # rounds recorded on the targets: finetunes completed before each one
    assert [r.round for r in state.records] == [k // per_round for k in range(40)]


def test_rounds_start_only_between_frames():
    state, ft, log = run(every=3, n_frames=12)
    detected_frames, seen = [], 0
    for e in log:
        if e[0] == "detect":
            seen += 1
        elif e[0] == "finetune":
            assert seen % 2 == 0, "a round started inside a frame"
            detected_frames.append(seen // 2)
    assert detected_frames == [2, 4, 6, 8, 10, 12]
    # both targets of a frame saw the same detector
    for a, b in zip(state.records[::2], state.records[1::2]):
        assert a.round == b.round


def test_warmup_targets_are_posed_on_the_full_frame():
    regions = []

    class Spy(ScriptedPose):
        def estimate(self, o, obj_id, region):
            regions.append(region)
            return super().estimate(o, obj_id, region)

    log = []
    state = run_online(
        FakeStream(5),
        paper_adapt(variant="ossid", accept={"threshold": 1.0}, policy={"warmup_targets": 3}),
        FakeDetector(log),
        Spy([5.0]),
        FakeLabeler(),
        FakeFinetuner(log),
    )
    assert [r is None for r in regions] == [True] * 3 + [False] * 7
    assert all(r.detection.box is not None for r in state.records)  # detections still recorded


def test_a_round_budget_keeps_the_new_labels_and_draws_older_ones():
    from ossid.online import round_labels

    labels = [Label(k, 0, k, 1, [0, 0, 1, 1], {}, 0) for k in range(50)]
    assert round_labels(labels, 8, None, 0, 3) == labels
    assert round_labels(labels[:20], 8, 32, 0, 3) == labels[:20]
    got = round_labels(labels, 8, 20, 0, 3)
    assert len(got) == 20 and got[-8:] == labels[-8:]
    old = [lb.frame for lb in got[:-8]]
    assert len(set(old)) == 12 and max(old) < 42
    assert got == round_labels(labels, 8, 20, 0, 3)  # seeded
    assert got != round_labels(labels, 8, 20, 0, 4)
    assert round_labels(labels, 30, 20, 0, 3) == labels[-20:]


def test_frames_are_evaluated_before_training_on_them():
    state, ft, log = run(every=5)
    # every finetune sees only labels of targets already recorded, and a target's detection
    # happens before any finetune whose labels include its frame
    events = [e[0] for e in log]
    n_detect = 0
    for e in log:
        if e[0] == "detect":
            n_detect += 1
        elif e[0] == "finetune":
            assert e[1] <= n_detect
    assert events.count("refresh") == len(ft.epochs)
    # the i-th round trains on labels of whole frames already detected: FakeStream has two
    # targets a frame, so a round starts after an even number of detections, and its labels
    # (frame = target index) all come before that point
    detected_at_round = []
    n_detect = 0
    for e in log:
        n_detect += e[0] == "detect"
        if e[0] == "finetune":
            detected_at_round.append(n_detect)
    assert len(detected_at_round) == len(ft.epochs) >= 2
    for n, epoch_frames in zip(detected_at_round, ft.epochs):
        assert n % 2 == 0 and max(epoch_frames) < n


def test_the_ossid_variant_never_touches_ground_truth():
    state, _, _ = run("ossid", gt=RaisingGT())
    assert len(state.labels) == 40
    with pytest.raises(AssertionError, match="ground truth touched"):
        run("oracle", gt=RaisingGT())


def test_baseline_and_zephyr_never_train():
    for v in ("baseline", "zephyr"):
        state, ft, log = run(v)
        assert ft.epochs == [] and state.rounds == 0
    _, _, log = run("zephyr")
    assert not any(e[0] == "detect" for e in log)  # zephyr: full frame, no detector


def test_conf_filter_crops_only_confident_detections():
    class Low(FakeDetector):
        def detect(self, rgb, obj_id):
            d = super().detect(rgb, obj_id)
            return Detections(d.boxes, torch.tensor([0.3]), d.masks, d.template)

    regions = []

    class Spy(ScriptedPose):
        def estimate(self, o, obj_id, region):
            regions.append(region)
            return super().estimate(o, obj_id, region)

    for variant, expect_crop in (("ossid_conf_filter", False), ("ossid", True)):
        regions.clear()
        run_online(
            FakeStream(2),
            paper_adapt(variant=variant, accept={"threshold": 1.0}),
            Low([]),
            Spy([5.0]),
            FakeLabeler(),
            FakeFinetuner([]),
        )
        assert all((r is not None) == expect_crop for r in regions)


def test_a_killed_run_resumes_to_the_same_result(tmp_path):
    ref, ref_ft, _ = run(every=3, scores=[20.0, 5.0, 30.0])
    ck = tmp_path / "state.pt"
    cfg = paper_adapt(rounds={"every": 3}, accept={"threshold": 10.0})
    pose = ScriptedPose([20.0, 5.0, 30.0])
    ft = FakeFinetuner([])
    with pytest.raises(KeyboardInterrupt):
        run_online(
            FakeStream(20),
            cfg,
            FakeDetector([], fail_at=23),
            pose,
            FakeLabeler(),
            ft,
            checkpoint=ck,
        )
    assert ck.exists()
    # a fresh process: new components, the scripted pose continues from the checkpointed target
    from ossid.online import load_state

    resumed_at = load_state(ck, None)[0].next_target
    pose2 = ScriptedPose([20.0, 5.0, 30.0])
    pose2.k = resumed_at
    ft2 = FakeFinetuner([])
    state = run_online(
        FakeStream(20), cfg, FakeDetector([]), pose2, FakeLabeler(), ft2, checkpoint=ck
    )
    assert [r.labelled for r in state.records] == [r.labelled for r in ref.records]
    assert [r.round for r in state.records] == [r.round for r in ref.records]
    assert ft2.epochs == ref_ft.epochs


@pytest.mark.parametrize("full_frame", [True, False])
def test_transductive_labels_everything_first_then_trains_then_evaluates(full_frame):
    log, regions = [], []

    class Spy(ScriptedPose):
        def estimate(self, o, obj_id, region):
            regions.append(region)
            return super().estimate(o, obj_id, region)

    ft = FakeFinetuner(log)
    cfg = paper_adapt(
        variant="transductive",
        accept={"threshold": 10.0},
        transductive={"epochs": 5, "full_frame": full_frame},
    )
    state = run_transductive(FakeStream(4), cfg, FakeDetector(log), Spy([20.0]), FakeLabeler(), ft)
    kinds = [e[0] for e in log]
    first_ft = kinds.index("finetune")
    # the labelling pass: full-frame poses without the detector (the paper's), or crops of
    # the pretrained detector; all frames before any training
    assert kinds[:first_ft].count("detect") == (0 if full_frame else 8)
    assert [r is None for r in regions[:8]] == [full_frame] * 8
    assert kinds.count("finetune") == 5 and kinds[first_ft + 5 :].count("detect") == 8
    assert all(r is not None for r in regions[8:])  # the evaluation pass crops
    assert len(state.records) == 8 and all(r.labelled for r in state.records)


def test_transductive_resumes_after_a_kill_in_training_without_posing_again(tmp_path):
    class DyingFT(FakeFinetuner):
        def __init__(self, log, die_at=None):
            super().__init__(log)
            self.die_at = die_at

        def epoch(self, labels, round_index):
            if round_index == self.die_at:
                raise KeyboardInterrupt("killed")
            self.epochs.append((round_index, [lb.frame for lb in labels]))
            return {}

    cfg = paper_adapt(
        variant="transductive", accept={"threshold": 10.0}, transductive={"epochs": 5}
    )
    ref_ft = DyingFT([])
    ref = run_transductive(
        FakeStream(4), cfg, FakeDetector([]), ScriptedPose([20.0]), FakeLabeler(), ref_ft
    )
    ck = tmp_path / "state.pt"
    with pytest.raises(KeyboardInterrupt):
        run_transductive(
            FakeStream(4), cfg, FakeDetector([]), ScriptedPose([20.0]), FakeLabeler(),
            DyingFT([], die_at=3), checkpoint=ck,
        )  # fmt: skip
    pose = ScriptedPose([20.0])
    ft = DyingFT([])
    state = run_transductive(
        FakeStream(4), cfg, FakeDetector([]), pose, FakeLabeler(), ft, checkpoint=ck
    )
    assert ft.epochs == ref_ft.epochs  # epochs 0-2 restored, 3-4 trained now
    assert pose.k == 8  # only the evaluation pass posed: the labelling pass was restored
    assert [r.labelled for r in state.records] == [r.labelled for r in ref.records]


def test_background_finetune_trains_the_same_number_of_rounds():
    class CloneableFT(FakeFinetuner):
        def clone(self):
            return CloneableFT(self.log)

        def adopt(self, other):
            self.epochs += other.epochs

    log = []
    ft = CloneableFT(log)
    cfg = paper_adapt(rounds={"every": 4, "background": True}, accept={"threshold": 1.0})
    state = run_online(
        FakeStream(20), cfg, FakeDetector(log), ScriptedPose([5.0]), FakeLabeler(), ft
    )
    # a round starts every 4 new labels unless one is still running; all finish by the end
    assert 1 <= state.rounds <= 10 and len(ft.epochs) == state.rounds
    assert all(r["background"] for r in state.round_log)
    assert state.round_log[-1]["after_target"] <= len(state.records) - 1


def test_background_rounds_are_adopted_lag_frames_after_they_start_whatever_their_speed():
    import time

    class SleepyFT(FakeFinetuner):
        def __init__(self, log, sleep):
            super().__init__(log)
            self.sleep = sleep

        def clone(self):
            return SleepyFT(self.log, self.sleep)

        def epoch(self, labels, round_index):
            time.sleep(self.sleep)
            super().epoch(labels, round_index)

        def adopt(self, other):
            self.epochs += other.epochs

    runs = []
    for sleep in (0.0, 0.05):
        cfg = paper_adapt(
            rounds={"every": 4, "background": True, "lag": 3}, accept={"threshold": 1.0}
        )
        state = run_online(
            FakeStream(20, objs=(1,)), cfg, FakeDetector([]), ScriptedPose([5.0]), FakeLabeler(),
            SleepyFT([], sleep),
        )  # fmt: skip
        runs.append(state)
    fast, slow = runs
    assert [r.round for r in fast.records] == [r.round for r in slow.records]
    assert [e["after_target"] for e in fast.round_log] == [
        e["after_target"] for e in slow.round_log
    ]
    # one target a frame: the round started at the end of frame 3 (the 4th label) is
    # adopted at the start of frame 3 + 3 = 6, so target 6 is the first to see it
    assert [r.round for r in fast.records][:8] == [0, 0, 0, 0, 0, 0, 1, 1]
    assert slow.records[6].timing.finetune > 0.0  # the loop waited for the slow round there


def test_a_background_round_that_fails_raises_its_error_in_the_loop():
    class FailingFT(FakeFinetuner):
        def clone(self):
            return FailingFT(self.log)

        def epoch(self, labels, round_index):
            raise ValueError("bad label in the training thread")

    cfg = paper_adapt(rounds={"every": 4, "background": True}, accept={"threshold": 1.0})
    with pytest.raises(RuntimeError, match="background finetune round failed") as info:
        run_online(
            FakeStream(20), cfg, FakeDetector([]), ScriptedPose([5.0]), FakeLabeler(), FailingFT([])
        )
    assert isinstance(info.value.__cause__, ValueError)  # the thread's own error, chained


def test_stream_frames_are_read_safely_from_two_threads():
    """The loop and the background finetune read frames at once: each read returns the frame
    asked for. The test forces the bad interleaving: right after one thread caches its frame,
    it waits for the other to cache another; with the cache locked the other cannot, so the
    wait times out and each thread gets its own frame (unlocked, the first gets the second's)."""
    import threading

    from ossid.online import Stream

    wrote = threading.Event()

    class InterleavedStream(Stream):
        @property
        def _last(self):
            return self.__dict__.get("last")

        @_last.setter
        def _last(self, value):
            self.__dict__["last"] = value
            if value is not None and value[0] == (0, 0):
                wrote.wait(timeout=0.2)  # let the other reader run now
            elif value is not None:
                wrote.set()

    class Obs1:
        def observation(self, s, i):
            return Obs(s, i, np.full((1, 1, 3), i, np.uint8), None, None)

    stream = InterleavedStream.__new__(InterleavedStream)
    stream._last, stream._lock, stream.obs = None, threading.Lock(), Obs1()
    got = {}

    def reader(i):
        got[i] = int(stream.rgb(0, i)[0, 0, 0])

    a = threading.Thread(target=reader, args=(0,))
    a.start()
    b = threading.Thread(target=reader, args=(1,))
    b.start()
    a.join()
    b.join()
    assert got == {0: 0, 1: 1}


class CountingEstimator:
    """Stands in for PoseEstimator: counts calls, answers a pose that encodes the call."""

    def __init__(self):
        self.calls = 0

    def estimate(self, o, obj, region, ctx):
        self.calls += 1
        T = make_T(np.eye(3), [0, 0, float(self.calls)])
        return EstimateResult(T, 1.5, 3, {"total": 0.25, "ppf": 0.2}, confidence=0.7)


class FakeObjects:
    def get(self, obj_id):
        return obj_id


def test_pose_cache_computes_identical_searches_once_and_keeps_their_time(tmp_path, monkeypatch):
    import time

    import ossid.online.adapters as adapters
    from ossid.online import LoopPose
    from ossid.pose import PoseCache, Region

    built = []

    def fake_context(rgb, depth_m, K):  # a frame's features: 20 ms, counted
        built.append(1)
        time.sleep(0.02)
        return "ctx"

    monkeypatch.setattr(adapters.FrameContext, "from_frame", staticmethod(fake_context))
    est = CountingEstimator()
    o = FakeStream(1).observation(0, 0)
    box_a, box_b = Region(box=(2, 2, 10, 10)), Region(box=(3, 2, 10, 10))
    first = LoopPose(est, FakeObjects(), PoseCache(tmp_path)).estimate(o, 1, box_a)
    # another variant (a new LoopPose on the same directory) asks the same and a new search
    other = LoopPose(est, FakeObjects(), PoseCache(tmp_path))
    again, new, full = other.estimate(o, 1, box_a), other.estimate(o, 1, box_b), None
    full = other.estimate(o, 1, None)
    assert est.calls == 3 and other.cache.hits == 1 and other.cache.misses == 2
    assert np.array_equal(again.T_cam_obj, first.T_cam_obj) and again.confidence == 0.7
    # the frame's first search is a hit: charged its stored time plus the frame's context
    assert again.times["cached"] and again.times["total"] == 0.25 + again.times["frame_context"]
    assert again.times["frame_context"] >= 0.02 and len(built) == 2  # once per LoopPose
    assert new.T_cam_obj[2, 3] == 2.0 and full.T_cam_obj[2, 3] == 3.0

    # the loop charges a hit what a miss pays: the search's measured time, and the frame's
    # features once per frame
    cfg = paper_adapt(variant="baseline", accept={"threshold": 0.0})
    built.clear()
    fresh = LoopPose(est, FakeObjects(), PoseCache(tmp_path))
    state = run_online(FakeStream(2), cfg, FakeDetector([]), fresh, FakeLabeler(), None)
    misses_built = len(built)
    fresh = LoopPose(est, FakeObjects(), PoseCache(tmp_path))
    state2 = run_online(FakeStream(2), cfg, FakeDetector([]), fresh, FakeLabeler(), None)
    assert [r.pose.cached for r in state.records] == [False] * 4
    assert len(built) - misses_built == misses_built == 2  # frames 0 and 1, in both runs
    assert all(r.pose.cached for r in state2.records)
    firsts = [r for r in state2.records if r.obj_id == 1]  # each frame's first target
    assert all(r.timing.pose >= 0.25 + 0.02 for r in firsts)
    assert all(r.timing.pose == 0.25 for r in state2.records if r.obj_id == 2)
    assert [r.pose.t_mm for r in state2.records] == [r.pose.t_mm for r in state.records]


class PermissiveGT:
    def touch(self):
        pass


def test_oracle_rounds_follow_the_rounds_schedule():
    expected = 4
    ft = FakeFinetuner([])
    cfg = paper_adapt(variant="oracle", rounds={"every": 4}, accept={"threshold": 1.0})
    run_online(
        FakeStream(20),
        cfg,
        FakeDetector([]),
        ScriptedPose([0.0]),
        FakeLabeler(),
        ft,
        PermissiveGT(),
    )
    # the oracle labels all 40 targets, whatever the pose scores
    assert [len(e) for e in ft.epochs] == [expected * (k + 1) for k in range(40 // expected)]


def test_the_oracle_labels_its_seeded_fraction_of_targets():
    from ossid.online.loop import oracle_draws

    cfg = paper_adapt(variant="oracle", seed=3, oracle={"fraction": 0.25})
    pick = oracle_draws(cfg, 4000)
    assert np.array_equal(pick, oracle_draws(cfg, 4000))  # the same draw every run
    assert abs(pick.mean() - 0.25) < 0.03
    assert oracle_draws(paper_adapt(variant="oracle"), 10).all()
    state, _, _ = run("oracle", gt=PermissiveGT(), n_frames=40)
    assert all(r.labelled for r in state.records)
    log = []
    cfg = paper_adapt(
        variant="oracle",
        seed=3,
        oracle={"fraction": 0.25},
        rounds={"every": 5},
        accept={"threshold": 1.0},
    )
    part = run_online(
        FakeStream(40), cfg, FakeDetector(log), ScriptedPose([1.0]), FakeLabeler(),
        FakeFinetuner(log), gt=PermissiveGT(),
    )  # fmt: skip
    assert [r.labelled for r in part.records] == list(oracle_draws(cfg, 80))


def test_the_cascade_keeps_the_top_box_pose_where_it_passes_and_searches_the_region_else():
    from types import SimpleNamespace

    from ossid.online import cascade_search
    from ossid.pose import Region

    top = Region(mask=np.pad(np.ones((2, 2), bool), ((0, 4), (0, 4))))
    region = Region(mask=np.pad(np.ones((4, 4), bool), ((0, 2), (0, 2))))

    class TwoRegionPose:
        def __init__(self, top_confidence):
            self.top_confidence, self.searched = top_confidence, []

        def estimate(self, o, obj_id, reg):
            self.searched.append("top" if reg is top else "region")
            c = self.top_confidence if reg is top else 0.9
            return SimpleNamespace(
                T_cam_obj=np.eye(4), confidence=c, score=1.0, appearance=1.0,
                times={"total": 0.0},
            )  # fmt: skip

    acc = paper_adapt(
        accept={"quantity": "confidence", "threshold": 0.5, "colour": None, "support": None}
    ).accept
    for top_confidence, searched, answer in (
        (0.8, ["top"], "top"),
        (0.2, ["top", "region"], "region"),
    ):
        pose, rec = TwoRegionPose(top_confidence), TargetRecord(0, 0, 0, 1)
        est = cascade_search(pose, None, 1, top, region, rec, acc)
        assert pose.searched == searched and rec.pose.cascade == answer
        assert est.confidence == (top_confidence if answer == "top" else 0.9)
    # a region that is the top box's is searched once
    pose, rec = TwoRegionPose(0.2), TargetRecord(0, 0, 0, 1)
    cascade_search(pose, None, 1, top, Region(mask=top.mask.copy()), rec, acc)
    assert pose.searched == ["top"] and rec.pose.cascade == "top"


def test_a_kept_top_box_pose_is_judged_once_and_labelled():
    """With the cascade on, a top-box pose that passes every filter is labelled on the
    cascade's verdicts (the support test runs once a target, not twice); one that fails
    sends the search to the whole region, whose pose is judged again."""

    class TwoBoxes(FakeDetector):
        def detect(self, rgb, obj_id):
            boxes = torch.tensor([[2.0, 2.0, 10.0, 10.0], [18.0, 12.0, 28.0, 20.0]])
            return Detections(
                boxes, torch.tensor([0.9, 0.5]), torch.zeros(2, H, W, dtype=torch.bool),
                torch.tensor([0, 0]),
            )  # fmt: skip

    class SupportPose(ScriptedPose):
        def __init__(self, scores):
            super().__init__(scores)
            self.support_calls = 0

        def support_below(self, o, obj_id, T, margin_m):
            self.support_calls += 1
            return 0.0

    accept = {"quantity": "confidence", "threshold": 0.5, "colour": None, "support": 0.5}
    crop = {"score": 0.2, "cascade": True}
    for scores, searches, cascades in (([0.9], 4, ["top"] * 4), ([0.2, 0.9], 8, ["region"] * 4)):
        cfg = paper_adapt(accept=accept, crop=crop, carry={"frames": 0})
        pose = SupportPose(scores)
        state = run_online(FakeStream(2), cfg, TwoBoxes([]), pose, FakeLabeler(), FakeFinetuner([]))
        assert pose.k == searches and [r.pose.cascade for r in state.records] == cascades
        assert pose.support_calls == searches  # each searched pose judged exactly once
        assert all(r.labelled for r in state.records)
        assert all(r.pose.verdicts == {"bar": True, "support": True, "min_px": True}
                   for r in state.records)  # fmt: skip
