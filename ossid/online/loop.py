"""OSSID's online self-supervised adaptation (the paper's Algorithm 1) and its variants: the
label pipeline's stages composed, frame by frame.

For each frame in stream order and each target object of the frame: the policies
(:mod:`ossid.online.policies`) pick the detector (the object guard) and the pose region
(the detector's crop, or the full frame); the pose source searches it
(:mod:`ossid.online.sources`); for the variants that accept poses, the filters judge it
(:mod:`ossid.online.filters`) and an accepted pose is rendered into a pseudo-label (visible
mask = rendered depth within ``visib_delta_mm`` of the observed depth, box = its tight box,
template nearest the label's viewpoint; :mod:`ossid.online.labels`). At a frame end, poses
accepted in earlier frames of the scene are carried to the targets this frame did not
accept, refined (:mod:`ossid.online.refiners`), filtered and admitted by the frame resolver
(:mod:`ossid.online.resolver`). A round (:mod:`ossid.online.finetune`) starts at a frame
end once ``rounds.every`` new labels came. Every target's detection and pose are recorded
(:class:`TargetRecord`, with each filter's verdict) before any round that includes its frame.

The loop sees a :class:`Stream` (images, intrinsics, target object ids, object models and
templates: what a robot would have) and never the ground truth; only the ``oracle`` variant
is handed a ground-truth store, through the one ``gt`` argument of :func:`run_online`.
"""

from __future__ import annotations

import logging
import threading
import time
from pathlib import Path

import numpy as np

from ossid.common import rle, unrle
from ossid.online.config import AdaptConfig
from ossid.online.filters import verdicts
from ossid.online.finetune import Finetuner, round_labels
from ossid.online.label_noise import noise_draws
from ossid.online.labels import Label
from ossid.online.policies import (
    SPECS,
    guarded_detector,
    pose_region,
    runs_detector,
    searches_full_frame,
    top_box_region,
    trained_object,
    trains_now,
)
from ossid.online.refiners import refine_pose
from ossid.online.resolver import FrameResolver, resolve_own
from ossid.online.round_worker import RoundWorker
from ossid.online.sources import carried_candidates, cascade_search, oracle_label, search_pose
from ossid.online.state import LoopState, TargetRecord, load_state, save_state

log = logging.getLogger(__name__)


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
    ``.label(observation, obj_id, T_cam_obj, frame, min_visib=None) -> Label | None``
    (pseudo-labels) and, for the
    oracle only, ``.gt_labels(gt, frame, obj_id)``; ``finetuner``: one-epoch finetunes over
    the labels (None: no training). ``checkpoint``: a file the state is saved to after every
    round and resumed from. ``on_round(state)`` after each finetune (snapshots).
    ``pretrained``: a detector like ``detector`` that keeps the pretrained weights; with
    ``cfg.policy.min_object_labels`` = N > 0 it detects the objects the current weights were
    trained on fewer than N labels of (required then, for the variants that finetune)."""
    spec = SPECS[cfg.variant]
    if spec.oracle and gt is None:
        raise ValueError("the oracle variant needs the ground-truth store")
    acc = cfg.accept
    missing = acc.threshold is None or (acc.quantity == "joint" and acc.score_threshold is None)
    if missing and spec.accepts:
        raise ValueError(
            f"variant {cfg.variant} needs a pose acceptance threshold: calibrate the scorer "
            "(ossid calibrate-scorer) or set adapt.accept.threshold (and score_threshold)"
        )
    state = (
        load_state(checkpoint, finetuner)[0] if checkpoint and checkpoint.exists() else LoopState()
    )
    targets = stream.targets()
    bg: dict = {}
    oracle_pick = oracle_draws(cfg, len(targets))
    noisy = noise_draws(cfg.seed, cfg.oracle.label_noise, len(targets))
    skip_pose = spec.oracle and not cfg.oracle.pose
    guard = cfg.policy.min_object_labels > 0 and finetuner is not None and spec.learns
    if guard and pretrained is None:
        raise ValueError(
            "adapt.policy.min_object_labels needs the pretrained detector (pretrained=)"
        )
    trained = state.trained_counts()
    frame_no = _frame_ordinals(targets)
    try:
        for k in range(state.next_target, len(targets)):
            t = targets[k]
            o = stream.observation(t.scene_id, t.im_id)
            first = k == 0 or _frame(targets[k - 1]) != _frame(t)
            waited = 0.0  # a background round still running at its adoption frame: the wait
            if bg.get("running") and first and frame_no[k] >= bg["adopt_at"]:
                waited = _swap_background(bg, detector, finetuner, state, checkpoint, on_round)
                trained = state.trained_counts()
            rec = TargetRecord(k, t.scene_id, t.im_id, t.obj_id, round=state.rounds)
            rec.t_finetune = waited
            region = top = None
            full_frame = searches_full_frame(cfg, k)
            if runs_detector(cfg, full_frame):
                use = detector
                if guarded_detector(cfg, trained, t.obj_id, guard):
                    use, rec.pretrained_detector = pretrained, True
                t0 = time.perf_counter()
                d = use.detect(o.rgb, t.obj_id)
                rec.t_detector = time.perf_counter() - t0
                if len(d.boxes):
                    rec.box = [float(v) for v in d.boxes[0]]
                    rec.score = float(d.scores[0])
                    rec.mask_rle = rle(d.masks[0].numpy())
                    known = trained_object(trained, t.obj_id, rec.pretrained_detector)
                    region = pose_region(cfg, d, rec.score, o.rgb.shape[:2], full_frame, known)
                    if cfg.crop.cascade and region is not None:
                        top = top_box_region(cfg, d, o.rgb.shape[:2])
            label = None
            if skip_pose:
                est = None
            elif top is not None:
                est = cascade_search(pose, o, t.obj_id, top, region, rec, acc)
            else:
                est = search_pose(pose, o, t.obj_id, region, rec)
            if est is not None and est.T_cam_obj is not None:
                T = est.T_cam_obj
                rec.R, rec.t_mm = T[:3, :3].reshape(-1).tolist(), (T[:3, 3] * 1000).tolist()
                rec.pose_score = float(est.score)
                rec.pose_confidence = float(est.confidence)
                rec.pose_appearance = float(est.appearance)
                if spec.shows_pose:  # no detector: its box is the projected pose
                    shown = labeler.label(o, t.obj_id, T, frame=k)
                    if shown is not None:
                        rec.box, rec.score, rec.mask_rle = (
                            shown.box,
                            float(est.score),
                            shown.mask_rle,
                        )
                elif spec.accepts:
                    if rec.verdicts is None:  # (the cascade judged a kept top-box pose)
                        t0 = time.perf_counter()
                        rec.verdicts, rec.pose_below = verdicts(
                            acc,
                            pose,
                            o,
                            t.obj_id,
                            T,
                            est.confidence,
                            est.score,
                            est.appearance,
                            full_frame=region is None,
                        )
                        rec.t_pose += time.perf_counter() - t0  # the support test: its cost
                    if all(rec.verdicts.values()):
                        label = labeler.label(o, t.obj_id, T, frame=k)
                        rec.verdicts["min_px"] = label is not None
            if spec.oracle and oracle_pick[k]:
                label = oracle_label(
                    cfg.oracle, labeler, gt, o, t.obj_id, k, noisy[k], cfg.seed, acc.min_px
                )
            if label is not None:
                rec.labelled, rec.label_box = True, list(label.box)
                state.labels.append(label)
                state.new_labels += 1
            state.records.append(rec)
            # rounds start between frames only: every target of a frame is detected and posed
            # before any training on a label from that frame
            frame_ends = k + 1 == len(targets) or _frame(targets[k + 1]) != _frame(t)
            own_masks = None
            if frame_ends and cfg.resolve.own is not None and spec.accepts:
                own_masks = resolve_frame_own(state, cfg.resolve.own)
            if frame_ends and cfg.carry.frames and spec.accepts:
                carry_frame_labels(state, cfg, pose, labeler, o, own_masks)
            if trains_now(cfg, state.new_labels, frame_ends, finetuner is not None):
                n_new, state.new_labels = state.new_labels, 0
                round_set = round_labels(
                    state.labels, n_new, cfg.rounds.samples, cfg.seed, state.rounds
                )
                if cfg.rounds.background:
                    if not bg.get("running"):
                        _start_background(bg, cfg, finetuner, state, round_set)
                        bg["adopt_at"] = frame_no[k] + cfg.rounds.lag
                else:
                    t0 = time.perf_counter()
                    train_round(finetuner, round_set, state.rounds)
                    detector.refresh()
                    state.trained_labels = len(state.labels)
                    trained = state.trained_counts()
                    rec.t_finetune = time.perf_counter() - t0
                    _finish_round(state, rec, finetuner, checkpoint, on_round, k)
            if progress:
                progress(k + 1, len(targets))
        if bg.get("running"):
            _swap_background(bg, detector, finetuner, state, checkpoint, on_round)
    finally:  # the round worker process, if one was made
        if bg.get("worker") is not None:
            bg["worker"].close()
    state.next_target = len(targets)
    return state


def frame_own_labels(state: LoopState) -> list[tuple[TargetRecord, Label]]:
    """The (record, label) pairs of the last frame's own labels, in target order (the
    frame's records are the last ones; its labels the last ones appended, before any label
    is carried into it)."""
    frame = (state.records[-1].scene_id, state.records[-1].im_id)
    recs = []
    for r in reversed(state.records):
        if (r.scene_id, r.im_id) != frame:
            break
        if r.labelled and not r.carried:
            recs.append(r)
    recs.reverse()
    return list(zip(recs, state.labels[len(state.labels) - len(recs) :]))


def resolve_frame_own(state: LoopState, overlap: float) -> list[np.ndarray]:
    """At a frame end, before labels are carried into it: the frame's own labels judged
    against each other (:func:`ossid.online.resolver.resolve_own`, ranked by pose score).
    A dropped label leaves ``state.labels``; its record is unlabelled, with the verdict
    ``own_overlap`` False and ``conflict_dropped``, so it is no source of carried labels.
    Returns the kept labels' masks, (H, W) bool each, in ``state.labels``' order (the frame
    resolver of :func:`carry_frame_labels` takes them instead of decoding them again)."""
    pairs = frame_own_labels(state)
    masks = [unrle(lb.mask_rle).astype(bool) for _, lb in pairs]
    if len(pairs) < 2:
        return masks
    keep = resolve_own(masks, [r.pose_score for r, _ in pairs], overlap)
    if all(keep):
        return masks
    del state.labels[len(state.labels) - len(pairs) :]
    for (r, lb), kept in zip(pairs, keep):
        r.verdicts = {**(r.verdicts or {}), "own_overlap": kept}
        if kept:
            state.labels.append(lb)
        else:
            r.labelled, r.label_box, r.conflict_dropped = False, None, True
            state.new_labels -= 1
    return [m for m, kept in zip(masks, keep) if kept]


def carry_frame_labels(
    state: LoopState, cfg: AdaptConfig, pose, labeler, o, own_masks: list | None = None
) -> None:
    """At a frame end: the carried pipeline for the frame's targets it did not accept. Each
    carried candidate (:func:`ossid.online.sources.carried_candidates`) is refined
    (:mod:`ossid.online.refiners`), checked by the filters with ``carry.filters``
    (:mod:`ossid.online.filters`; without, trusted as its source pose was), rendered into a
    label that keeps ``accept.min_px`` pixels, and admitted by the frame resolver
    (:mod:`ossid.online.resolver`) behind the frame's own labels. Its record keeps the
    source, the carried pose and each verdict; the time is charged to its target.
    ``own_masks``: the frame's own label masks when the caller has them decoded
    (:func:`resolve_frame_own`'s return), else they are decoded here."""
    n_frame = 0
    for r in reversed(state.records):
        if (r.scene_id, r.im_id) != (o.scene_id, o.im_id):
            break
        n_frame += r.labelled
    own: list = []
    if cfg.resolve.overlap is not None and own_masks is not None:
        own = own_masks
    elif cfg.resolve.overlap is not None:
        own = [
            unrle(lb.mask_rle).astype(bool) for lb in state.labels[len(state.labels) - n_frame :]
        ]
    resolver = FrameResolver(cfg.resolve.overlap, own)
    for cand in carried_candidates(state.records, o.scene_id, cfg.carry):
        r, src = cand.record, cand.source
        t0 = time.perf_counter()
        T = refine_pose(pose, o, r.obj_id, cand.T_cam_obj, cfg.carry.icp_m)
        r.carry_source = [src.scene_id, src.im_id, src.frame]
        r.carry_R, r.carry_t_mm = T[:3, :3].reshape(-1).tolist(), (T[:3, 3] * 1000).tolist()
        checks: dict[str, bool] = {}
        if cfg.carry.filters:
            score, confidence, appearance = pose.check(o, r.obj_id, T)
            checks, _ = verdicts(cfg.accept, pose, o, r.obj_id, T, confidence, score, appearance)
        label = None
        if all(checks.values()):
            label = labeler.label(o, r.obj_id, T, frame=r.frame, min_visib=cfg.carry.min_visib)
            checks["min_px"] = label is not None
        if label is not None and cfg.resolve.overlap is not None:
            checks["overlap"] = resolver.admit(unrle(label.mask_rle).astype(bool))
            if not checks["overlap"]:
                label, r.conflict_dropped = None, True
        r.carry_verdicts = checks
        r.t_pose += time.perf_counter() - t0
        if label is not None:
            r.labelled, r.carried, r.label_box = True, True, list(label.box)
            state.labels.append(label)
            state.new_labels += 1


def train_round(finetuner, labels: list[Label], round_index: int) -> None:
    """One finetune round: a pass over the round's ``labels`` in its seeded order."""
    finetuner.epoch(labels, round_index)


def oracle_draws(cfg: AdaptConfig, n_targets: int) -> np.ndarray:
    """(n_targets,) bool: which targets the oracle labels (all unless ``oracle.fraction``
    < 1: a draw seeded by ``seed``, the same for every run of the stream)."""
    if cfg.oracle.fraction >= 1.0:
        return np.ones(n_targets, bool)
    return np.random.default_rng([cfg.seed, 7]).random(n_targets) < cfg.oracle.fraction


def _frame_ordinals(targets) -> list[int]:
    """Per target: the ordinal of its frame in the stream (0, 0, 1, 1, 1, 2, ...)."""
    out, n = [], -1
    for k, t in enumerate(targets):
        n += k == 0 or _frame(targets[k - 1]) != _frame(t)
        out.append(n)
    return out


def _frame(target) -> tuple[int, int]:
    return (target.scene_id, target.im_id)


def _finish_round(state: LoopState, rec: TargetRecord, finetuner, checkpoint, on_round, k):
    state.rounds += 1
    entry = {
        "round": state.rounds,
        "labels": len(state.labels),
        "after_target": k,
        "seconds": rec.t_finetune,
    }
    state.round_log.append(entry)
    state.next_target = k + 1
    if on_round:  # the round's snapshot first: a state that names a round has its snapshot
        on_round(state)
    if checkpoint:
        save_state(checkpoint, state, finetuner)


def _start_background(bg: dict, cfg: AdaptConfig, finetuner: Finetuner, state: LoopState, labels):
    """Starts a round on the current weights; inference keeps them meanwhile. With
    ``rounds.backend`` thread: a copy of the model trains in a thread, which shares the
    process's torch threads (``torch.set_num_threads`` is not per thread) and its interpreter
    lock; process: the run's :class:`~ossid.online.round_worker.RoundWorker` trains it (made at
    the first round, closed by :func:`run_online`)."""
    labels = list(labels)
    rnd = state.rounds
    bg.update({"running": True, "n_labels": len(state.labels)})
    if cfg.rounds.backend == "process":
        if bg.get("worker") is None:
            bg["worker"] = RoundWorker(finetuner, cfg.rounds.threads)
        bg["worker"].submit(finetuner, labels, rnd)
        return
    shadow = finetuner.clone()

    def work():
        t0 = time.perf_counter()
        try:
            train_round(shadow, labels, rnd)
        except BaseException as e:  # re-raised by _swap_background in the loop's thread
            bg["error"] = e
        bg["seconds"] = time.perf_counter() - t0

    bg.update({"shadow": shadow, "thread": threading.Thread(target=work)})
    bg["thread"].start()


def _background_result(bg: dict, finetuner: Finetuner) -> float:
    """Waits for the running round and gives ``finetuner`` its weights and optimizer state;
    returns the seconds the round trained."""
    if bg.get("thread") is None:  # the worker process's round
        state, seconds = bg["worker"].result()
        finetuner.load_state_dict(state)
        return seconds
    bg["thread"].join()
    if bg.get("error") is not None:
        err = bg.pop("error")
        raise RuntimeError("the background finetune round failed") from err
    finetuner.adopt(bg["shadow"])
    return bg["seconds"]


def _swap_background(bg: dict, detector, finetuner, state: LoopState, checkpoint, on_round):
    """Adopts the background round's weights at a frame boundary (waiting for it to end);
    returns the seconds waited."""
    t0 = time.perf_counter()
    try:
        seconds = _background_result(bg, finetuner)
    finally:
        for key in ("running", "thread", "shadow", "error"):
            bg.pop(key, None)
    waited = time.perf_counter() - t0
    detector.refresh()
    state.trained_labels = bg["n_labels"]
    state.rounds += 1
    state.round_log.append(
        {
            "round": state.rounds,
            "labels": bg["n_labels"],
            "seconds": seconds,
            "background": True,
            "after_target": len(state.records) - 1,
        }
    )
    state.next_target = len(state.records)
    if on_round:  # snapshot before state, as in _finish_round
        on_round(state)
    if checkpoint:
        save_state(checkpoint, state, finetuner)
    return waited
