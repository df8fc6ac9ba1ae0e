"""Labels carried between the frames of a static scene (ossid.online.propagate): the camera
motion recovered from poses with a known answer, outvoted wrong poses, and the loop's
carried labels (checked with the frame's own bars, never from a frame without agreement)."""

from __future__ import annotations

import numpy as np
import pytest

from ossid.online import carried_pose, relative_motion, run_online
from sim.bop import Target
from sim.configlib import ConfigError
from sim.transforms import make_T
from tests.helpers import assert_close, paper_adapt
from tests.test_online import FakeDetector, FakeLabeler, FakeStream


def rot(axis, deg):
    a = np.radians(deg)
    x, y, z = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) + np.sin(a) * K + (1 - np.cos(a)) * K @ K


MOTION = make_T(rot([0.3, 1.0, 0.2], 4.0), [0.03, -0.01, 0.02])  # frame f's camera to g's
POSES_F = {
    1: make_T(rot([1, 0, 0], 30), [0.10, 0.02, 0.80]),
    2: make_T(rot([0, 1, 0], 70), [-0.08, 0.05, 0.75]),
    3: make_T(rot([0, 0, 1], 120), [0.02, -0.09, 0.90]),
}


def test_the_motion_two_frames_agree_on_is_the_cameras():
    poses_g = {o: MOTION @ T for o, T in POSES_F.items()}
    assert_close(relative_motion(poses_g, POSES_F), MOTION, atol=1e-9)
    # an object carried by the motion lands on its pose in the other frame
    assert_close(carried_pose(MOTION, POSES_F[3]), poses_g[3], atol=1e-9)


def test_a_wrong_pose_is_outvoted_and_too_few_agreeing_objects_give_none():
    poses_g = {o: MOTION @ T for o, T in POSES_F.items()}
    # object 1 posed wrong in g: 10 cm off and turned; 2 and 3 still agree with each other
    poses_g[1] = make_T(rot([0, 0, 1], 25), [0.0, 0.0, 0.1]) @ poses_g[1]
    assert_close(relative_motion(poses_g, POSES_F), MOTION, atol=1e-9)
    # only objects 1 and 2 shared, and they disagree: no motion is trusted
    two = {o: poses_g[o] for o in (1, 2)}
    assert relative_motion(two, POSES_F) is None
    assert relative_motion(two, POSES_F, min_agree=1) is not None
    # one shared object can never reach two agreeing
    assert relative_motion({2: poses_g[2]}, POSES_F) is None
    # the tolerance is in metres: a 1.5 cm error passes 2 cm, not 1 cm
    off = {o: T.copy() for o, T in poses_g.items() if o != 1}
    off[3][:3, 3] += [0.015, 0.0, 0.0]
    assert relative_motion(off, POSES_F, tol_m=0.02) is not None
    assert relative_motion(off, POSES_F, tol_m=0.01) is None


class StaticScene:
    """Poses of a static scene seen by a camera moving by MOTION each frame; the target
    (frame, object) pairs in ``rejected`` get a low confidence from the estimator, and
    ``check`` (the carried pose's bars) answers from the pose it is given."""

    def __init__(self, rejected=(), wrong=(), nudged=()):
        self.rejected, self.wrong, self.checked = set(rejected), set(wrong), []
        self.nudged, self.refined = set(nudged), []

    def true_pose(self, im_id, obj_id):
        return np.linalg.matrix_power(MOTION, im_id) @ POSES_F[obj_id]

    def estimate(self, o, obj_id, region):
        from ossid.pose import EstimateResult

        T = self.true_pose(o.im_id, obj_id)
        if (o.im_id, obj_id) in self.wrong:
            T = make_T(np.eye(3), [0.0, 0.0, 0.3]) @ T
        if (o.im_id, obj_id) in self.nudged:  # 6 mm off: within the motion's tolerance
            T = make_T(np.eye(3), [0.006, 0.0, 0.0]) @ T
        conf = 0.1 if (o.im_id, obj_id) in self.rejected else 0.9
        return EstimateResult(T, 0.0, 5, {}, confidence=conf)

    def check(self, o, obj_id, T):
        self.checked.append((o.im_id, obj_id))
        right = np.linalg.norm(T[:3, 3] - self.true_pose(o.im_id, obj_id)[:3, 3]) < 1e-6
        return 0.0, 0.9 if right else 0.1, 1.0

    def refine(self, o, obj_id, T, max_corr_m):
        """ICP's answer here: the true pose where it lies within ``max_corr_m``."""
        self.refined.append((o.im_id, obj_id, max_corr_m))
        true = self.true_pose(o.im_id, obj_id)
        return true if np.linalg.norm(T[:3, 3] - true[:3, 3]) < max_corr_m else T


def stream(n_frames):
    s = FakeStream(n_frames, objs=(1, 2, 3))
    s._t = [Target(0, i, o, 1) for i in range(n_frames) for o in (1, 2, 3)]
    return s


def run(pose, n_frames=3, **adapt):
    cfg = paper_adapt(variant="ossid", **adapt, accept={"threshold": 0.5, "quantity": "confidence"})
    return run_online(stream(n_frames), cfg, FakeDetector([]), pose, FakeLabeler(), None)


def test_the_loop_carries_a_rejected_targets_label_from_an_earlier_frame():
    # object 3 is rejected in frames 1 and 2; frames 0 and 1 agree on the motion (objects 1, 2)
    pose = StaticScene(rejected=[(1, 3), (2, 3)])
    off = run(pose)
    assert [r.labelled for r in off.records] == [True, True, True, True, True, False] + [
        True,
        True,
        False,
    ]
    assert pose.checked == []
    pose = StaticScene(rejected=[(1, 3), (2, 3)])
    state = run(pose, carry={"frames": 1})
    carried = [(r.im_id, r.obj_id) for r in state.records if r.carried]
    assert carried == [(1, 3)]  # frame 2's source, frame 1, has no own pose of object 3
    assert pose.checked == [(1, 3)]
    assert len(state.labels) == 8
    # frame 1's labels: its own two, then the carried one, made before frame 2's
    lb = state.labels[5]
    assert (lb.frame, lb.im_id, lb.obj_id) == (5, 1, 3)
    # its record keeps the target's own (rejected) pose
    r = state.records[5]
    assert r.labelled and r.carried and r.pose.confidence == pytest.approx(0.1)
    # two frames back, frame 2 reaches frame 0's pose of object 3
    pose = StaticScene(rejected=[(1, 3), (2, 3)])
    state = run(pose, carry={"frames": 2})
    assert [(r.im_id, r.obj_id) for r in state.records if r.carried] == [(1, 3), (2, 3)]


def test_a_carried_pose_must_pass_the_frames_bars_and_the_motion_must_be_agreed():
    # frame 1's object 2 posed wrong: objects 1 and 2 disagree, so nothing is carried
    pose = StaticScene(rejected=[(1, 3)], wrong=[(1, 2)])
    state = run(pose, n_frames=2, carry={"frames": 1})
    assert not any(r.carried for r in state.records)
    assert pose.checked == []

    class Fails(StaticScene):
        def check(self, o, obj_id, T):
            super().check(o, obj_id, T)
            return 0.0, 0.1, 1.0  # the frame's bar rejects the carried pose

    pose = Fails(rejected=[(1, 3)])
    state = run(pose, n_frames=2, carry={"frames": 1})
    assert pose.checked == [(1, 3)] and not any(r.carried for r in state.records)
    # without the bars, the carried pose is trusted as its source was: never checked
    pose = Fails(rejected=[(1, 3)])
    state = run(pose, n_frames=2, carry={"frames": 1, "filters": False})
    assert pose.checked == [] and [(r.im_id, r.obj_id) for r in state.records if r.carried] == [
        (1, 3)
    ]
    # and still never where the motion is not agreed
    pose = Fails(rejected=[(1, 3)], wrong=[(1, 2)])
    state = run(pose, n_frames=2, carry={"frames": 1, "filters": False})
    assert not any(r.carried for r in state.records)


def test_a_carried_pose_is_refined_before_the_frames_bars_where_asked():
    # object 3's only accepted pose (frame 0) is 6 mm off: carried into frame 1 it fails the
    # bars; refined onto frame 1 first (ICP's correspondences up to 1 cm), it passes
    pose = StaticScene(rejected=[(1, 3)], nudged=[(0, 3)])
    state = run(pose, n_frames=2, carry={"frames": 1})
    assert pose.checked == [(1, 3)] and pose.refined == []
    assert not any(r.carried for r in state.records)
    pose = StaticScene(rejected=[(1, 3)], nudged=[(0, 3)])
    state = run(pose, n_frames=2, carry={"frames": 1, "icp_m": 0.01})
    assert pose.refined == [(1, 3, 0.01)] and pose.checked == [(1, 3)]
    assert [(r.im_id, r.obj_id) for r in state.records if r.carried] == [(1, 3)]
    # correspondences up to 5 mm do not reach the object: the pose stays off and is rejected
    pose = StaticScene(rejected=[(1, 3)], nudged=[(0, 3)])
    state = run(pose, n_frames=2, carry={"frames": 1, "icp_m": 0.005})
    assert pose.refined == [(1, 3, 0.005)] and not any(r.carried for r in state.records)


class MaskLabeler:
    """Labels whose visible mask is a square at a column set per object (``cols``)."""

    def __init__(self, cols):
        self.cols = cols

    def label(self, o, obj_id, T, frame, min_visib=None):
        from ossid.common import rle
        from ossid.online import Label

        m = np.zeros((32, 32), bool)
        c = self.cols[obj_id]
        m[4:12, c : c + 8] = True
        return Label(frame, o.scene_id, o.im_id, obj_id, [c, 4, c + 8, 12], rle(m), 0)


def run_masks(cols, **adapt):
    cfg = paper_adapt(variant="ossid", **adapt, accept={"threshold": 0.5, "quantity": "confidence"})
    pose = StaticScene(rejected=[(1, 3)])
    return run_online(stream(2), cfg, FakeDetector([]), pose, MaskLabeler(cols), None)


def test_a_carried_label_on_an_own_labels_pixels_is_dropped():
    # object 3's carried mask covers 6 of object 2's 8 columns in frame 1 (over the smaller
    # mask: 0.75); apart, it is kept
    apart = {1: 0, 2: 10, 3: 20}
    onto = {1: 0, 2: 10, 3: 12}
    on = dict(carry={"frames": 1, "filters": False}, resolve={"overlap": 0.5})
    state = run_masks(apart, **on)
    assert [(r.im_id, r.obj_id) for r in state.records if r.carried] == [(1, 3)]
    state = run_masks(onto, **on)
    assert not any(r.carried for r in state.records) and len(state.labels) == 5
    dropped = [(r.im_id, r.obj_id) for r in state.records if r.conflict_dropped]
    assert dropped == [(1, 3)]
    # a looser bar (more than 0.75 of the smaller mask) keeps it; without the test too
    state = run_masks(onto, **{**on, "resolve": {"overlap": 0.8}})
    assert [(r.im_id, r.obj_id) for r in state.records if r.carried] == [(1, 3)]
    state = run_masks(onto, carry={"frames": 1, "filters": False})
    assert [(r.im_id, r.obj_id) for r in state.records if r.carried] == [(1, 3)]
    assert not any(r.conflict_dropped for r in state.records)


class Scored(StaticScene):
    """The true poses, each with a pose score set per object (``scores``)."""

    def __init__(self, scores, **kw):
        super().__init__(**kw)
        self.scores = scores

    def estimate(self, o, obj_id, region):
        est = super().estimate(o, obj_id, region)
        est.score = self.scores[obj_id]
        return est


def run_own(cols, scores, n_frames=2, **adapt):
    cfg = paper_adapt(variant="ossid", **adapt, accept={"threshold": 0.5, "quantity": "confidence"})
    return run_online(
        stream(n_frames), cfg, FakeDetector([]), Scored(scores), MaskLabeler(cols), None
    )


def test_own_labels_claiming_one_objects_pixels_keep_the_better_scored_pose():
    # objects 2 and 3 claim 6 of each other's 8 columns (0.75 of the smaller mask) in every
    # frame; object 3's pose scores higher, so object 2's own labels are dropped
    onto = {1: 0, 2: 10, 3: 12}
    state = run_own(onto, {1: 0.0, 2: 1.0, 3: 5.0}, resolve={"own": 0.5})
    assert [(r.im_id, r.obj_id) for r in state.records if r.labelled] == [
        (0, 1),
        (0, 3),
        (1, 1),
        (1, 3),
    ]
    assert [(lb.im_id, lb.obj_id) for lb in state.labels] == [(0, 1), (0, 3), (1, 1), (1, 3)]
    dropped = [r for r in state.records if r.conflict_dropped]
    assert [(r.im_id, r.obj_id) for r in dropped] == [(0, 2), (1, 2)]
    assert all(r.pose.verdicts["own_overlap"] is False and r.label_box is None for r in dropped)
    assert state.records[2].pose.verdicts["own_overlap"] is True
    assert state.new_labels == 4
    # the other way round when object 2 scores higher; a tie keeps the earlier target
    state = run_own(onto, {1: 0.0, 2: 9.0, 3: 5.0}, resolve={"own": 0.5})
    assert [r.obj_id for r in state.records if r.conflict_dropped] == [3, 3]
    state = run_own(onto, {1: 0.0, 2: 5.0, 3: 5.0}, resolve={"own": 0.5})
    assert [r.obj_id for r in state.records if r.conflict_dropped] == [3, 3]
    # a bar above the overlap, masks apart, or the check off: all six kept
    for cols, resolve in ((onto, {"own": 0.8}), ({1: 0, 2: 10, 3: 20}, {"own": 0.5}), (onto, {})):
        state = run_own(cols, {1: 0.0, 2: 1.0, 3: 5.0}, resolve=resolve)
        assert len(state.labels) == 6 and not any(r.conflict_dropped for r in state.records)


def test_a_dropped_own_label_is_no_source_of_carried_labels():
    # object 2 is dropped in frame 0 (object 3 scores higher on its pixels) and has no pose
    # accepted in frame 1: nothing of it is carried into frame 1
    onto = {1: 0, 2: 10, 3: 12}

    class Gone(Scored):
        def estimate(self, o, obj_id, region):
            est = super().estimate(o, obj_id, region)
            if o.im_id == 1 and obj_id == 2:
                est.confidence = 0.1
            return est

    cfg = paper_adapt(
        variant="ossid",
        accept={"threshold": 0.5, "quantity": "confidence"},
        carry={"frames": 1, "filters": False},
        resolve={"own": 0.5},
    )
    pose = Gone({1: 0.0, 2: 1.0, 3: 5.0})
    state = run_online(stream(2), cfg, FakeDetector([]), pose, MaskLabeler(onto), None)
    assert not any(r.carried for r in state.records)
    # without the own check, frame 0's pose of object 2 is carried into frame 1
    cfg = paper_adapt(
        variant="ossid",
        accept={"threshold": 0.5, "quantity": "confidence"},
        carry={"frames": 1, "filters": False},
    )
    pose = Gone({1: 0.0, 2: 1.0, 3: 5.0})
    state = run_online(stream(2), cfg, FakeDetector([]), pose, MaskLabeler(onto), None)
    assert [(r.im_id, r.obj_id) for r in state.records if r.carried] == [(1, 2)]


def test_the_frame_resolver_judges_carried_labels_against_the_own_labels_kept():
    # object 2's own labels cover half of object 1's and score lower: dropped in both
    # frames. Object 3, rejected in frame 1, is carried from frame 0 onto half of object 2's
    # pixels only: with object 2's label gone it is admitted; object 1's mask would not stop it
    cols = {1: 0, 2: 4, 3: 8}
    cfg = paper_adapt(
        variant="ossid",
        accept={"threshold": 0.5, "quantity": "confidence"},
        carry={"frames": 1, "filters": False, "agree": 1},  # object 1 alone gives the motion
        resolve={"own": 0.5, "overlap": 0.5},
    )
    pose = Scored({1: 5.0, 2: 1.0, 3: 0.0}, rejected=[(1, 3)])
    state = run_online(stream(2), cfg, FakeDetector([]), pose, MaskLabeler(cols), None)
    assert [(r.im_id, r.obj_id) for r in state.records if r.conflict_dropped] == [(0, 2), (1, 2)]
    assert [(r.im_id, r.obj_id) for r in state.records if r.carried] == [(1, 3)]
    assert [(lb.im_id, lb.obj_id) for lb in state.labels] == [(0, 1), (0, 3), (1, 1), (1, 3)]
    # object 3 on half of object 1's kept label instead (under the own bar 0.9, over the
    # frame resolver's 0.5): kept in frame 0, its carried label dropped in frame 1
    cfg = paper_adapt(
        variant="ossid",
        accept={"threshold": 0.5, "quantity": "confidence"},
        carry={"frames": 1, "filters": False, "agree": 1},
        resolve={"own": 0.9, "overlap": 0.5},
    )
    pose = Scored({1: 5.0, 2: 1.0, 3: 0.0}, rejected=[(1, 3)])
    labeler = MaskLabeler({1: 0, 2: 20, 3: 4})
    state = run_online(stream(2), cfg, FakeDetector([]), pose, labeler, None)
    assert not any(r.carried for r in state.records)
    assert [(r.im_id, r.obj_id) for r in state.records if r.conflict_dropped] == [(1, 3)]


def test_resolve_own_ranks_by_score_over_the_smaller_mask():
    from ossid.online import resolve_own

    big = np.zeros((10, 10), bool)
    big[:, :6] = True  # 60 px
    small = np.zeros((10, 10), bool)
    small[:4, 4:8] = True  # 16 px, 8 inside big: 0.5 of the smaller
    apart = np.zeros((10, 10), bool)
    apart[8:, 8:] = True
    assert resolve_own([big, small, apart], [1.0, 2.0, 0.0], 0.5) == [False, True, True]
    assert resolve_own([big, small, apart], [1.0, 2.0, 0.0], 0.51) == [True, True, True]
    assert resolve_own([big, small, apart], [3.0, 2.0, 0.0], 0.5) == [True, False, True]
    assert resolve_own([], [], 0.5) == []


def test_the_filters_measure_the_support_plane_only_where_it_is_on():
    from ossid.online import verdicts

    class Support:
        def __init__(self, below):
            self.below, self.calls = below, 0

        def support_below(self, o, obj_id, T, margin_m):
            self.calls += 1
            return self.below

    acc = paper_adapt(accept={"threshold": 0.5, "quantity": "confidence"}).accept
    pose = Support(0.9)
    assert verdicts(acc, pose, None, 1, np.eye(4), 0.9, 0.0, 1.0) == ({"bar": True}, None)
    assert pose.calls == 0
    acc = paper_adapt(accept={"threshold": 0.5, "quantity": "confidence", "support": 0.2}).accept
    both = {"bar": True, "support": False}
    assert verdicts(acc, pose, None, 1, np.eye(4), 0.9, 0.0, 1.0) == (both, 0.9)
    ok = {"bar": True, "support": True}
    assert verdicts(acc, Support(0.1), None, 1, np.eye(4), 0.9, 0.0, 1.0) == (ok, 0.1)
    low = {"bar": False, "support": True}
    assert verdicts(acc, Support(0.1), None, 1, np.eye(4), 0.4, 0.0, 1.0) == (low, 0.1)
    acc = paper_adapt(accept={"threshold": 0.5, "quantity": "confidence", "colour": 0.6}).accept
    assert verdicts(acc, pose, None, 1, np.eye(4), 0.9, 0.0, 0.5)[0] == {
        "bar": True,
        "colour": False,
    }


def test_carried_labels_are_validated_and_keyed_only_when_on():
    with pytest.raises(ConfigError, match="resolve.overlap"):
        paper_adapt(carry={"frames": 2}, resolve={"overlap": 0.0})
    with pytest.raises(ConfigError, match="carry.icp_m"):
        paper_adapt(carry={"frames": 2, "icp_m": 0.0})
    with pytest.raises(ConfigError, match="carry.icp_m"):
        paper_adapt(carry={"frames": 2, "icp_m": 0.5})
    with pytest.raises(ConfigError, match="carry.frames"):
        paper_adapt(carry={"frames": -1})
    with pytest.raises(ConfigError, match="carry.tol_m"):
        paper_adapt(carry={"tol_m": 0.0})
    with pytest.raises(ConfigError, match="resolve.own"):
        paper_adapt(resolve={"own": 1.5})
    with pytest.raises(ConfigError, match="carry.min_visib"):
        paper_adapt(carry={"min_visib": 0.0})
    from ossid.run.runner import variant_adapt_settings

    off = variant_adapt_settings(paper_adapt(carry={"tol_m": 0.05}), "ossid")
    assert off["carry.frames"] == 0 and "carry.tol_m" not in off  # off: only the switch
    assert [k for k in off if k.startswith("resolve.")] == ["resolve.own"]  # read carry off
    on = variant_adapt_settings(paper_adapt(carry={"frames": 3, "tol_m": 0.05}), "ossid")
    assert on["carry.frames"] == 3 and on["carry.tol_m"] == 0.05
    assert on["carry.filters"] is True and on["resolve.overlap"] is None
    icp = paper_adapt(carry={"frames": 3, "icp_m": 0.01})
    assert variant_adapt_settings(icp, "ossid")["carry.icp_m"] == 0.01
    assert on["carry.icp_m"] is None
    assert "carry.icp_m" not in variant_adapt_settings(paper_adapt(carry={"icp_m": 0.01}), "ossid")
    overlap = paper_adapt(carry={"frames": 3}, resolve={"overlap": 0.1})
    assert variant_adapt_settings(overlap, "ossid")["resolve.overlap"] == 0.1
    assert "resolve.overlap" not in variant_adapt_settings(
        paper_adapt(resolve={"overlap": 0.1}), "ossid"
    )
    # the oracle reads no carried-label setting, the baseline none either
    for v in ("oracle", "baseline", "zephyr"):
        keys = variant_adapt_settings(paper_adapt(carry={"frames": 3}), v)
        assert not any(k.startswith(("carry.", "resolve.")) for k in keys), v
