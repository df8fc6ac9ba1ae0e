"""OSSID's online self-supervised adaptation (the paper's Algorithm 1) and its variants: the
label pipeline's stages composed, frame by frame.

For each frame in stream order and each target object of the frame (:func:`label_target`):
the policies (:mod:`ossid.online.policies`) pick the detector (the object guard) and the pose
region (the detector's crop, or the full frame: :func:`detect_target`); the pose source
searches it (:mod:`ossid.online.sources`: :func:`search_target`); for the variants that
accept poses, the filters judge it (:mod:`ossid.online.filters`) and an accepted pose is
rendered into a pseudo-label (visible mask = rendered depth within ``visib_delta_mm`` of the
observed depth, box = its tight box, template nearest the label's viewpoint;
:mod:`ossid.online.labels`: :func:`accept_pose`). At a frame end (:func:`end_frame`) the
frame's own labels are judged against each other (:mod:`ossid.online.resolver`), then poses
accepted in earlier frames of the scene are carried to the targets this frame did not accept
(:mod:`ossid.online.carry`: source, refiner, filters, resolver); then a round
(:class:`ossid.online.rounds.Rounds`) starts once ``rounds.every`` new labels came. Every
target's detection and pose are recorded (:class:`TargetRecord`, with each filter's verdict)
before any round that includes its frame.

The loop sees a :class:`Stream` (images, intrinsics, target object ids, object models and
templates: what a robot would have) and never the ground truth; only the ``oracle`` variant
is handed a ground-truth store, through the one ``gt`` argument of :func:`run_online`.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ossid.common import rle
from ossid.online.carry import carry_frame_labels
from ossid.online.config import AdaptConfig
from ossid.online.filters import verdicts
from ossid.online.finetune import Finetuner
from ossid.online.label_noise import noise_draws
from ossid.online.labels import Label
from ossid.online.policies import (
    SPECS,
    VariantSpec,
    guarded_detector,
    pose_region,
    runs_detector,
    searches_full_frame,
    top_box_region,
    trained_object,
)
from ossid.online.presence import PresenceMemory, presence_active
from ossid.online.resolver import resolve_frame_own
from ossid.online.rounds import Rounds
from ossid.online.sources import cascade_search, oracle_label, search_pose
from ossid.online.state import LoopState, TargetRecord, load_state, pose_lists
from ossid.online.trust import TOP_ONLY, TrustMemory

log = logging.getLogger(__name__)

__all__ = [
    "LoopParts",
    "accept_pose",
    "check_ready",
    "detect_target",
    "end_frame",
    "frame_of",
    "frame_ordinals",
    "frame_records",
    "label_target",
    "oracle_draws",
    "run_online",
    "search_target",
]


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
    (pseudo-labels) and, for the oracle only, ``.gt_label(gt, observation, obj_id, frame)``;
    ``finetuner``: one-epoch finetunes over the labels (None: no training). ``checkpoint``: a
    file the state is saved to after every round and resumed from. ``on_round(state)`` after
    each finetune (snapshots). ``pretrained``: a detector like ``detector`` that keeps the
    pretrained weights; with ``cfg.policy.min_object_labels`` = N > 0 it detects the objects
    the current weights were trained on fewer than N labels of (required then, for the
    variants that finetune)."""
    guard = check_ready(cfg, gt, finetuner, pretrained)
    resume = checkpoint is not None and checkpoint.exists()
    state = load_state(checkpoint, finetuner)[0] if resume else LoopState()
    targets = stream.targets()
    parts = LoopParts(cfg, SPECS[cfg.variant], detector, pretrained, pose, labeler, gt, guard)
    parts.draw(len(targets))
    active = presence_active(cfg.presence, getattr(stream, "setting", "listed"), parts.spec.accepts)
    presence = PresenceMemory.from_records(cfg.presence, active, state.records)
    trust = TrustMemory.from_records(cfg.crop.trust if parts.spec.accepts else None, state.records)
    rounds = Rounds(cfg, finetuner, detector, state, frame_ordinals(targets), checkpoint, on_round)
    try:
        for k in range(state.next_target, len(targets)):
            t = targets[k]
            o = stream.observation(t.scene_id, t.im_id)
            first = k == 0 or frame_of(targets[k - 1]) != frame_of(t)
            waited = rounds.adopt_due(k) if first else 0.0
            decision = presence.judge(t.scene_id, t.obj_id)
            if decision == "absent":  # nothing searched, nothing output
                rec, label = (
                    TargetRecord(k, t.scene_id, t.im_id, t.obj_id, round=state.rounds),
                    None,
                )
            else:
                top_only = trust.top_only(cfg.presence, decision, t.scene_id, t.obj_id)
                rec, label = label_target(parts, k, t, o, rounds.trained, state.rounds, top_only)
            rec.presence = decision if active else None
            rec.timing.finetune = waited
            if label is not None:
                rec.labelled, rec.label_box = True, list(label.box)
                state.labels.append(label)
                state.new_labels += 1
            state.records.append(rec)
            # rounds start between frames only: every target of a frame is detected and posed
            # before any training on a label from that frame
            if k + 1 == len(targets) or frame_of(targets[k + 1]) != frame_of(t):
                end_frame(parts, state, o)
                ended = frame_records(state.records, t)
                presence.end_frame(ended)
                trust.end_frame(ended)
                rounds.after_frame(k, rec)
            if progress:
                progress(k + 1, len(targets))
        rounds.finish()
    finally:
        rounds.close()
    state.next_target = len(targets)
    return state


@dataclass
class LoopParts:
    """What :func:`run_online` composes for one variant: its settings and what the variant
    does (``spec``), the detector (and the pretrained one of the object guard, ``guard``
    on), the pose source, the labeler and, for the oracle, the ground-truth store; the
    per-target draws of the oracle's labels (:meth:`draw`)."""

    cfg: AdaptConfig
    spec: VariantSpec
    detector: object
    pretrained: object
    pose: object
    labeler: object
    gt: object = None
    guard: bool = False
    oracle_pick: np.ndarray | None = None
    noisy: np.ndarray | None = None

    def draw(self, n_targets: int) -> None:
        """The seeded draws over the stream's targets: which the oracle labels, and which of
        its labels are made wrong (``adapt.oracle``)."""
        self.oracle_pick = oracle_draws(self.cfg, n_targets)
        self.noisy = noise_draws(self.cfg.seed, self.cfg.oracle.label_noise, n_targets)


def check_ready(cfg: AdaptConfig, gt, finetuner, pretrained) -> bool:
    """Refuses a variant that lacks what it needs (ValueError naming it): the oracle its
    ground truth, the accepting variants their acceptance bars, the object guard its
    pretrained detector. Returns whether the object guard is on."""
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
    guard = cfg.policy.min_object_labels > 0 and finetuner is not None and spec.learns
    if guard and pretrained is None:
        raise ValueError(
            "adapt.policy.min_object_labels needs the pretrained detector (pretrained=)"
        )
    return guard


def label_target(
    parts: LoopParts, k: int, t, o, trained: dict[int, int], rounds: int, top_only=None
) -> tuple[TargetRecord, Label | None]:
    """Target ``k`` (``t``: its scene, image and object; ``o``: its frame's observation): its
    record (detection, pose, verdicts, time) and its label, if it makes one (the accepted
    pose's, or the oracle's). ``trained``: object id -> labels the current weights trained
    on; ``rounds``: rounds completed before it; ``top_only``: why the top box alone may be
    searched (:func:`detect_target`)."""
    obj_id = t.obj_id
    rec = TargetRecord(k, t.scene_id, t.im_id, obj_id, round=rounds)
    region, top = detect_target(parts, rec, o, trained, top_only)
    est = search_target(parts, rec, o, region, top)
    label = None
    if est is not None and est.T_cam_obj is not None:
        T = est.T_cam_obj
        rec.pose.R, rec.pose.t_mm = pose_lists(T)
        rec.pose.score = float(est.score)
        rec.pose.confidence = float(est.confidence)
        rec.pose.appearance = float(est.appearance)
        if parts.spec.shows_pose:  # no detector: its box is the projected pose
            shown = parts.labeler.label(o, obj_id, T, frame=k)
            if shown is not None:
                d = rec.detection
                d.box, d.score, d.mask_rle = shown.box, float(est.score), shown.mask_rle
        elif parts.spec.accepts:
            label = accept_pose(parts, rec, o, est, full_frame=region is None)
    if parts.spec.oracle and parts.oracle_pick[k]:
        cfg = parts.cfg
        label = oracle_label(
            cfg.oracle,
            parts.labeler,
            parts.gt,
            o,
            obj_id,
            k,
            parts.noisy[k],
            cfg.seed,
            cfg.accept.min_px,
        )
    return rec, label


def detect_target(
    parts: LoopParts, rec: TargetRecord, o, trained: dict[int, int], top_only: str | None = None
):
    """The detector's part of target ``rec``: the object guard's choice of weights, the
    top-1 detection recorded, and the pose search's region (None: the full frame) and, with
    ``crop.cascade``, the top box's region searched first (else None). ``top_only``
    "explored" (a query the presence stage explores, ``presence.explore_region`` top) or
    "trusted" (:mod:`ossid.online.trust`; the finetuned weights answering): the region is
    the top box's alone and nothing cascades (``rec.pose.cascade`` "top_only")."""
    cfg, k, obj_id = parts.cfg, rec.frame, rec.obj_id
    full_frame = searches_full_frame(cfg, k)
    if not runs_detector(cfg, full_frame):
        return None, None
    use = parts.detector
    if guarded_detector(cfg, trained, obj_id, parts.guard):
        use, rec.detection.pretrained = parts.pretrained, True
    t0 = time.perf_counter()
    d = use.detect(o.rgb, obj_id)
    rec.timing.detector = time.perf_counter() - t0
    if not len(d.boxes):
        return None, None
    det = rec.detection
    det.box, det.score = [float(v) for v in d.boxes[0]], float(d.scores[0])
    det.mask_rle = rle(d.masks[0].numpy())
    known = trained_object(trained, obj_id, det.pretrained)
    region = pose_region(cfg, d, det.score, o.rgb.shape[:2], full_frame, known)
    alone = top_only == "explored" or (top_only == "trusted" and not det.pretrained)
    if alone and region is not None:
        rec.pose.cascade = TOP_ONLY
        return top_box_region(cfg, d, o.rgb.shape[:2]), None
    top = None
    if cfg.crop.cascade and region is not None:
        top = top_box_region(cfg, d, o.rgb.shape[:2])
    return region, top


def search_target(parts: LoopParts, rec: TargetRecord, o, region, top):
    """The pose source's part: no search for an oracle that poses nothing
    (``oracle.pose`` false), the cascade with a top box's region, else the search of
    ``region`` (None: the full frame). Returns the estimate (None: no search)."""
    if parts.spec.oracle and not parts.cfg.oracle.pose:
        return None
    if top is not None:
        return cascade_search(parts.pose, o, rec.obj_id, top, region, rec, parts.cfg.accept)
    return search_pose(parts.pose, o, rec.obj_id, region, rec)


def accept_pose(parts: LoopParts, rec: TargetRecord, o, est, full_frame: bool) -> Label | None:
    """The filters' part: every filter's verdict on the pose (unless the cascade already
    judged the kept top-box pose), and its label where all pass and it keeps
    ``accept.min_px`` pixels (verdict ``min_px``). The filters' time is the pose's."""
    p = rec.pose
    if p.verdicts is None:
        t0 = time.perf_counter()
        p.verdicts, p.below = verdicts(
            parts.cfg.accept,
            parts.pose,
            o,
            rec.obj_id,
            est.T_cam_obj,
            est.confidence,
            est.score,
            est.appearance,
            full_frame=full_frame,
        )
        rec.timing.pose += time.perf_counter() - t0  # the support test: its cost
    if not all(p.verdicts.values()):
        return None
    label = parts.labeler.label(o, rec.obj_id, est.T_cam_obj, frame=rec.frame)
    p.verdicts["min_px"] = label is not None
    return label


def end_frame(parts: LoopParts, state: LoopState, o) -> None:
    """At a frame end, for the variants that accept poses: the frame's own labels judged
    against each other (``resolve.own``), then the labels carried into it (``carry``)."""
    cfg = parts.cfg
    if not parts.spec.accepts:
        return
    own_masks = None
    if cfg.resolve.own is not None:
        own_masks = resolve_frame_own(state, cfg.resolve.own)
    if cfg.carry.frames:
        carry_frame_labels(state, cfg, parts.pose, parts.labeler, o, own_masks)


def oracle_draws(cfg: AdaptConfig, n_targets: int) -> np.ndarray:
    """(n_targets,) bool: which targets the oracle labels (all unless ``oracle.fraction``
    < 1: a draw seeded by ``seed``, the same for every run of the stream)."""
    if cfg.oracle.fraction >= 1.0:
        return np.ones(n_targets, bool)
    return np.random.default_rng([cfg.seed, 7]).random(n_targets) < cfg.oracle.fraction


def frame_ordinals(targets) -> list[int]:
    """Per target: the ordinal of its frame in the stream (0, 0, 1, 1, 1, 2, ...)."""
    out, n = [], -1
    for k, t in enumerate(targets):
        n += k == 0 or frame_of(targets[k - 1]) != frame_of(t)
        out.append(n)
    return out


def frame_records(records: list[TargetRecord], target) -> list[TargetRecord]:
    """The records of ``target``'s frame at the end of ``records`` (the frame just ended)."""
    key, out = frame_of(target), []
    for r in reversed(records):
        if (r.scene_id, r.im_id) != key:
            break
        out.append(r)
    return out[::-1]


def frame_of(target) -> tuple[int, int]:
    """A target's frame: (scene_id, im_id)."""
    return (target.scene_id, target.im_id)
