"""OSSID's online self-supervised adaptation (the paper's Algorithm 1) and its variants.

For each frame in stream order and each target object of the frame: detect with the current
detector; crop = union of the boxes scoring >= 0.5 plus the top box, each enlarged 1.2x;
estimate the pose inside the crop; when its confidence (depth agreement, comparable across
targets; or, with ``accept_on: score``, the scorer's score) exceeds the threshold calibrated on
pretrain objects, make a
pseudo-label (render the pose; visible mask = rendered depth within 15 mm of the observed
depth, box = its tight box; template nearest the *pseudo-label's* viewpoint) and add it to
F; after every ``finetune_every`` new labels, finetune one epoch over all of F. Every
target's detection and pose are recorded before any finetune that includes its frame.
With ``min_object_labels`` = N (the object guard, off by default), an object the current
weights have trained on fewer than N labels of is detected by the pretrained weights
instead (its record and its crop), so rounds on the stream's other objects do not cost it.

The loop sees a :class:`Stream` (images, intrinsics, target object ids, object models and
templates: what a robot would have) and never the ground truth; only the ``oracle`` variant
is handed a ground-truth store, through the one ``gt`` argument of :func:`run_online`.
"""

from __future__ import annotations

import logging
import threading
import time
from dataclasses import asdict, dataclass, field
from functools import partial
from pathlib import Path

import numpy as np
import torch

from ossid.common import rle
from ossid.online.config import ACCEPTING, LEARNING, AdaptConfig, passes_bars
from ossid.online.conflicts import conflicting_labels
from ossid.online.finetune import Finetuner, round_labels
from ossid.online.gate import gated_round
from ossid.online.label_noise import corrupt_label, noise_draws
from ossid.online.labels import Label
from ossid.online.propagate import carry_labels
from ossid.pose import Region, ossid_crop
from sim.atomic import atomic_torch_save

log = logging.getLogger(__name__)


@dataclass
class TargetRecord:
    """What the loop output for one (frame, object) target, before training on its frame:
    the top-1 detection (``box`` [x0, y0, x1, y1] pixels, ``score``, ``mask_rle`` COCO RLE),
    the pose (``R``, ``t_mm``, ``pose_score``, ``pose_confidence``, ``pose_appearance``: the
    colour agreement; None without one), whether a label was made,
    and seconds spent (detector, pose, finetune charged to this target)."""

    frame: int
    scene_id: int
    im_id: int
    obj_id: int
    box: list[float] | None = None
    score: float = 0.0
    mask_rle: dict | None = None
    R: list[float] | None = None
    t_mm: list[float] | None = None
    pose_score: float | None = None
    pose_confidence: float | None = None
    pose_appearance: float | None = None
    # the share of the posed model behind the frame's support plane (``support_threshold``
    # set; None otherwise)
    pose_below: float | None = None
    pose_cached: bool = False
    # detected by the pretrained weights (``min_object_labels``: too few of the object's
    # labels trained yet)
    pretrained_detector: bool = False
    labelled: bool = False
    conflict_dropped: bool = False  # its label was dropped at the frame end (a conflict)
    # its label is a pose carried from an earlier frame (``propagate_frames``); R and t_mm
    # stay the target's own pose
    carried: bool = False
    label_box: list[float] | None = None
    round: int = 0  # finetune rounds completed before this target
    t_detector: float = 0.0
    t_pose: float = 0.0
    t_finetune: float = 0.0


@dataclass
class LoopState:
    """Everything a resumed run needs (saved after every finetune round)."""

    next_target: int = 0
    records: list[TargetRecord] = field(default_factory=list)
    labels: list[Label] = field(default_factory=list)
    new_labels: int = 0
    rounds: int = 0
    round_log: list[dict] = field(default_factory=list)
    held: int = 0  # the newest labels the last round held back for its gate (not trained)
    # the first this many of ``labels`` are the ones the current weights were trained on
    trained_labels: int = 0

    def trained_counts(self) -> dict[int, int]:
        """Per object id: how many of its labels the current weights were trained on."""
        counts: dict[int, int] = {}
        for lb in self.labels[: self.trained_labels]:
            counts[lb.obj_id] = counts.get(lb.obj_id, 0) + 1
        return counts


def run_online(
    stream,
    cfg: AdaptConfig,
    detector,
    pose,
    labeler,
    finetuner: Finetuner | None,
    gt=None,
    checkpoint: Path | None = None,
    progress=None,
    on_round=None,
    pretrained=None,
) -> LoopState:
    """Runs one variant over ``stream`` (see :class:`ossid.online.stream.Stream`).

    ``detector``: ``.detect(rgb, obj_id) -> Detections`` and ``.refresh()``; ``pose``:
    ``.estimate(observation, obj_id, region) -> EstimateResult``; ``labeler``:
    ``.label(observation, obj_id, T_cam_obj) -> Label | None`` (pseudo-labels) and, for the
    oracle only, ``.gt_labels(gt, frame, obj_id)``; ``finetuner``: one-epoch finetunes over
    the labels (None: no training). ``checkpoint``: a file the state is saved to after every
    round and resumed from. ``on_round(state)`` after each finetune (snapshots).
    ``pretrained``: a detector like ``detector`` that keeps the pretrained weights; with
    ``cfg.min_object_labels`` = N > 0 it detects the objects the current weights were trained
    on fewer than N labels of (required then, for the variants that finetune)."""
    if cfg.variant == "oracle" and gt is None:
        raise ValueError("the oracle variant needs the ground-truth store")
    missing = cfg.threshold is None or (cfg.accept_on == "joint" and cfg.score_threshold is None)
    if missing and cfg.variant in ACCEPTING:
        raise ValueError(
            f"variant {cfg.variant} needs a pose acceptance threshold: calibrate the scorer "
            "(ossid calibrate-scorer) or set adapt.threshold (and adapt.score_threshold)"
        )
    state = (
        load_state(checkpoint, finetuner)[0] if checkpoint and checkpoint.exists() else LoopState()
    )
    targets = stream.targets()
    every = cfg.finetune_every
    if cfg.variant == "oracle" and cfg.oracle_finetune_every is not None:
        every = cfg.oracle_finetune_every
    if cfg.variant == "oracle" and cfg.oracle_lr is not None and finetuner is not None:
        finetuner.set_lr(cfg.oracle_lr)
    bg: dict = {}
    oracle_pick = oracle_draws(cfg, len(targets))
    noisy = noise_draws(cfg.seed, cfg.oracle_label_noise, len(targets))
    skip_pose = cfg.variant == "oracle" and not cfg.oracle_pose
    guard = cfg.min_object_labels > 0 and finetuner is not None and cfg.variant in LEARNING
    if guard and pretrained is None:
        raise ValueError("adapt.min_object_labels needs the pretrained detector (pretrained=)")
    trained = state.trained_counts()
    for k in range(state.next_target, len(targets)):
        t = targets[k]
        o = stream.observation(t.scene_id, t.im_id)
        rec = TargetRecord(k, t.scene_id, t.im_id, t.obj_id, round=state.rounds)
        if bg.get("done") and (k == 0 or _frame(targets[k - 1]) != _frame(t)):
            _swap_background(bg, detector, finetuner, state, checkpoint, on_round)
            trained = state.trained_counts()
        region = None
        full_frame = (cfg.variant in ("ossid", "ossid_conf_filter") and k < cfg.warmup_targets) or (
            cfg.variant == "transductive" and cfg.transductive_full_frame
        )
        if cfg.variant != "zephyr" and not (cfg.variant == "transductive" and full_frame):
            use = detector
            if guard and trained.get(t.obj_id, 0) < cfg.min_object_labels:
                use, rec.pretrained_detector = pretrained, True
            t0 = time.perf_counter()
            d = use.detect(o.rgb, t.obj_id)
            rec.t_detector = time.perf_counter() - t0
            if len(d.boxes):
                rec.box = [float(v) for v in d.boxes[0]]
                rec.score = float(d.scores[0])
                rec.mask_rle = rle(d.masks[0].numpy())
                crop = cfg.variant != "ossid_conf_filter" or rec.score > cfg.conf_filter
                if crop and not full_frame:
                    region = Region(
                        mask=ossid_crop(
                            d.boxes.numpy(),
                            d.scores.numpy(),
                            o.rgb.shape[:2],
                            cfg.crop_score,
                            cfg.crop_enlarge,
                        )
                    )
        label, est = None, None
        if not skip_pose:
            t0 = time.perf_counter()
            est = pose.estimate(o, t.obj_id, region)
            rec.t_pose = time.perf_counter() - t0
            if est.times.get("cached"):  # a shared identical search: its measured time counts
                rec.t_pose, rec.pose_cached = est.times["total"], True
        if est is not None and est.T_cam_obj is not None:
            T = est.T_cam_obj
            rec.R, rec.t_mm = T[:3, :3].reshape(-1).tolist(), (T[:3, 3] * 1000).tolist()
            rec.pose_score = float(est.score)
            rec.pose_confidence = float(est.confidence)
            rec.pose_appearance = float(est.appearance)
            accepted = False
            if cfg.variant in ACCEPTING:
                t0 = time.perf_counter()
                accepted, rec.pose_below = passes_bars(
                    cfg,
                    pose,
                    o,
                    t.obj_id,
                    T,
                    est.confidence,
                    est.score,
                    est.appearance,
                    full_frame=region is None,
                )
                rec.t_pose += time.perf_counter() - t0  # the support test is part of its cost
            if cfg.variant == "zephyr":  # no detector: its box is the projected pose
                shown = labeler.label(o, t.obj_id, T, frame=k)
                if shown is not None:
                    rec.box, rec.score, rec.mask_rle = shown.box, float(est.score), shown.mask_rle
            elif cfg.variant in ACCEPTING and accepted:
                label = labeler.label(o, t.obj_id, T, frame=k)
        if cfg.variant == "oracle" and oracle_pick[k]:
            label = labeler.gt_label(gt, o, t.obj_id, frame=k)
            if label is not None and noisy[k]:
                rng = np.random.default_rng([cfg.seed, 13, k])
                label = corrupt_label(
                    label, cfg.oracle_noise, gt, o.rgb.shape[:2], rng, cfg.min_label_px
                )
        if label is not None and cfg.variant != "baseline":
            rec.labelled, rec.label_box = True, list(label.box)
            state.labels.append(label)
            state.new_labels += 1
        state.records.append(rec)
        # rounds start between frames only: every target of a frame is detected and posed
        # before any training on a label from that frame
        frame_ends = k + 1 == len(targets) or _frame(targets[k + 1]) != _frame(t)
        if frame_ends and cfg.propagate_frames and cfg.variant in ACCEPTING:
            carry_labels(state, cfg, pose, labeler, o)
        if frame_ends and cfg.conflict_overlap is not None and cfg.variant in ACCEPTING:
            _drop_frame_conflicts(state, cfg)
        train_now = (
            finetuner is not None
            and cfg.variant in LEARNING
            and state.new_labels >= every
            and frame_ends
        )
        if train_now:
            n_new, state.new_labels = state.new_labels, 0
            # with a gate, the newest gate_labels labels judge the round instead of training
            # in it (ossid.online.gate); the last round's held-back ones are new to this one
            n_held = cfg.gate_labels
            pool = state.labels[: len(state.labels) - n_held]
            n_train = n_new + state.held - n_held
            held, state.held = state.labels[len(pool) :], n_held
            round_set = round_labels(pool, n_train, cfg.round_samples, cfg.seed, state.rounds)
            if cfg.background_finetune:
                if not bg.get("thread"):
                    _start_background(bg, finetuner, state, round_set, cfg.round_epochs)
            else:
                t0 = time.perf_counter()
                train = partial(train_round, finetuner, round_set, state.rounds, cfg.round_epochs)
                gate = None
                if held:
                    gate = gated_round(train, finetuner, detector, stream, held, state.records)
                else:
                    train()
                    detector.refresh()
                if gate is None or gate["kept"]:
                    state.trained_labels = len(pool)
                    trained = state.trained_counts()
                rec.t_finetune = time.perf_counter() - t0
                _finish_round(state, rec, finetuner, checkpoint, on_round, k, gate)
        if progress:
            progress(k + 1, len(targets))
    if bg.get("thread"):
        bg["thread"].join()
        _swap_background(bg, detector, finetuner, state, checkpoint, on_round)
    state.next_target = len(targets)
    return state


def _drop_frame_conflicts(state: LoopState, cfg: AdaptConfig) -> None:
    """At a frame end: drops the frame's pseudo-labels that claim another object's label's
    pixels (:mod:`ossid.online.conflicts`); their records keep ``conflict_dropped``."""
    frame = (state.records[-1].scene_id, state.records[-1].im_id)
    recs = []
    for r in reversed(state.records):
        if (r.scene_id, r.im_id) != frame:
            break
        if r.labelled:
            recs.append(r)
    recs.reverse()
    if len(recs) < 2:
        return
    labels = state.labels[-len(recs) :]
    drop = conflicting_labels(
        [lb.mask_rle for lb in labels],
        [lb.obj_id for lb in labels],
        [(r.pose_appearance or 0.0, r.pose_confidence or 0.0) for r in recs],
        cfg.conflict_overlap,
        cfg.conflict_keep,
    )
    for i in drop:
        recs[i].labelled, recs[i].conflict_dropped = False, True
    state.labels[-len(recs) :] = [lb for i, lb in enumerate(labels) if i not in drop]
    state.new_labels -= len(drop)


def train_round(finetuner, labels: list[Label], round_index: int, epochs: int = 1) -> None:
    """One finetune round: ``epochs`` passes over the round's ``labels``, each in its own
    seeded order (the first pass seeded as a one-pass round is, so epochs 1 is the plain
    round)."""
    for e in range(epochs):
        finetuner.epoch(labels, round_index if e == 0 else round_index + 100_003 * e)


def oracle_draws(cfg: AdaptConfig, n_targets: int) -> np.ndarray:
    """(n_targets,) bool: which targets the oracle labels (all unless ``oracle_fraction``
    < 1: a draw seeded by ``seed``, the same for every run of the stream)."""
    if cfg.oracle_fraction >= 1.0:
        return np.ones(n_targets, bool)
    return np.random.default_rng([cfg.seed, 7]).random(n_targets) < cfg.oracle_fraction


def _frame(target) -> tuple[int, int]:
    return (target.scene_id, target.im_id)


def _finish_round(
    state: LoopState, rec: TargetRecord, finetuner, checkpoint, on_round, k, gate=None
):
    state.rounds += 1
    entry = {
        "round": state.rounds,
        "labels": len(state.labels),
        "after_target": k,
        "seconds": rec.t_finetune,
    }
    if gate is not None:
        entry["gate"] = gate
    state.round_log.append(entry)
    state.next_target = k + 1
    if on_round:  # the round's snapshot first: a state that names a round has its snapshot
        on_round(state)
    if checkpoint:
        save_state(checkpoint, state, finetuner)


def _start_background(
    bg: dict, finetuner: Finetuner, state: LoopState, labels, epochs: int = 1
) -> None:
    """Finetunes a copy of the model in a thread; inference keeps the old weights meanwhile."""
    shadow = finetuner.clone()
    labels = list(labels)
    rnd = state.rounds

    def work():
        t0 = time.perf_counter()
        try:
            train_round(shadow, labels, rnd, epochs)
        except BaseException as e:  # re-raised by _swap_background in the loop's thread
            bg["error"] = e
        bg["seconds"] = time.perf_counter() - t0
        bg["done"] = True

    bg.update(
        {
            "shadow": shadow,
            "done": False,
            "n_labels": len(state.labels),
            "thread": threading.Thread(target=work),
        }
    )
    bg["thread"].start()


def _swap_background(bg: dict, detector, finetuner, state: LoopState, checkpoint, on_round):
    """Adopts the finished background round's weights (at a target boundary)."""
    bg["thread"].join()
    if bg.get("error") is not None:
        err = bg["error"]
        bg.clear()
        raise RuntimeError("the background finetune round failed") from err
    finetuner.adopt(bg["shadow"])
    detector.refresh()
    state.trained_labels = bg["n_labels"]
    state.rounds += 1
    state.round_log.append(
        {
            "round": state.rounds,
            "labels": bg["n_labels"],
            "seconds": bg["seconds"],
            "background": True,
            "after_target": len(state.records) - 1,
        }
    )
    bg.clear()
    state.next_target = len(state.records)
    if on_round:  # snapshot before state, as in _finish_round
        on_round(state)
    if checkpoint:
        save_state(checkpoint, state, finetuner)


def save_state(
    path: Path, state: LoopState, finetuner: Finetuner | None, extra: dict | None = None
) -> None:
    """Writes ``state`` (and the finetuner's model and optimizer, and ``extra``: plain
    values) atomically to ``path``, for :func:`load_state`."""
    blob = {
        "state": {
            "next_target": state.next_target,
            "records": [asdict(r) for r in state.records],
            "labels": [lb.to_dict() for lb in state.labels],
            "new_labels": state.new_labels,
            "rounds": state.rounds,
            "round_log": state.round_log,
            "held": state.held,
            "trained_labels": state.trained_labels,
        },
        "finetuner": finetuner.state_dict() if finetuner else None,
        "extra": extra or {},
    }
    atomic_torch_save(blob, path)


def load_state(path: Path, finetuner: Finetuner | None) -> tuple[LoopState, dict]:
    """The state saved by :func:`save_state` (the finetuner restored in place) and its extra."""
    blob = torch.load(path, map_location="cpu", weights_only=True)
    s = blob["state"]
    if finetuner is not None and blob["finetuner"] is not None:
        finetuner.load_state_dict(blob["finetuner"])
    log.info("resuming %s at target %d (round %d)", path, s["next_target"], s["rounds"])
    state = LoopState(
        next_target=s["next_target"],
        records=[TargetRecord(**r) for r in s["records"]],
        labels=[Label.from_dict(d) for d in s["labels"]],
        new_labels=s["new_labels"],
        rounds=s["rounds"],
        round_log=s["round_log"],
        held=s.get("held", 0),
        trained_labels=s.get("trained_labels", 0),
    )
    return state, blob.get("extra", {})
