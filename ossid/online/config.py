"""The settings of the online loop (:class:`AdaptConfig`, the ``adapt:`` block of an
experiment config) and its acceptance rule."""

from __future__ import annotations

from dataclasses import dataclass

from ossid.online.conflicts import CONFLICT_KEEP
from sim.configlib import ConfigError

VARIANTS = ("baseline", "zephyr", "ossid", "ossid_conf_filter", "oracle", "transductive")
ACCEPTING = ("ossid", "ossid_conf_filter", "transductive")  # variants that accept poses
LEARNING = ("ossid", "ossid_conf_filter", "oracle")  # variants that finetune online
ACCEPT_ON = ("confidence", "score", "joint")
NOISE_KINDS = ("other_object", "random_box", "dilate")  # ossid.online.label_noise


@dataclass(frozen=True)
class AdaptConfig:
    """The online loop's settings. The defaults are the ``ossid`` recipe
    (``ossid/configs/recipes/ossid.yaml``, a test keeps them equal); ``paper`` holds the
    paper's Algorithm 1. Every field, its unit and valid values: docs/config.md."""

    variant: str = "ossid"
    n_templates: int = 10
    # in-plane rotations of the detector's inference template set (42 views x n_inplane, of
    # which n_templates are matched; finetune labels use the nearest of those same ones).
    # 6 measured better than the pretraining's upright set (1) on the development stream
    n_inplane: int = 6
    crop_score: float = 0.2  # boxes at or above join the crop (with the top box)
    crop_enlarge: float = 1.2
    conf_filter: float = 0.5  # ossid_conf_filter: crop only when the top score exceeds this
    # the pose quantity thresholded: confidence | score | joint (confidence above threshold
    # and score above score_threshold: geometry and the scorer's colour-aware score)
    accept_on: str = "joint"
    threshold: float | None = 0.1  # pose acceptance; None: the scorer's calibrated value
    score_threshold: float | None = -25.0  # joint only; None: the scorer's calibrated value
    # appearance in the acceptance: a pose is accepted only when its colour agreement
    # (ossid.pose.confidence: the share of depth inliers whose observed colour matches the
    # model's) exceeds this; None: no appearance check
    appearance_threshold: float | None = 0.5
    # physical plausibility (ossid.pose.support): a pose is accepted only when at most this
    # share of the posed model's surface sample lies behind the frame's support plane (the
    # largest plane of its depth, the table) by more than support_margin_m: a model fitted
    # flat onto the table has its body inside it; None: not checked
    support_threshold: float | None = 0.2
    support_margin_m: float = 0.01
    # labels of different objects of one frame whose masks overlap by this share of the
    # smaller mask or more claim the same pixels (ossid.online.conflicts); None: not checked. conflict_keep: best (the
    # pose with the highest colour agreement keeps its label) or none (all are dropped)
    conflict_overlap: float | None = None
    conflict_keep: str = "best"
    # labels carried between the frames of a static scene (ossid.online.propagate): at each
    # frame end, an object accepted in one of the scene's last propagate_frames frames but
    # not in this one gets that pose, carried by the camera motion that at least
    # propagate_agree objects accepted in both frames agree on (within propagate_tol_m), and
    # it becomes a label if it passes this frame's bars (propagate_bars false: without them,
    # trusted as its source pose was); 0: off
    propagate_frames: int = 50
    propagate_tol_m: float = 0.02
    propagate_agree: int = 2
    propagate_bars: bool = False
    # a carried label whose visible mask overlaps a label already made in its frame (the
    # frame's own labels first) by this share of the smaller mask or more is dropped: one
    # pixel belongs to one object, and the frame's own poses outrank a carried one; None:
    # not checked
    propagate_overlap: float | None = 0.1
    # a carried pose is refined by point-to-point ICP (Open3D) onto this frame's depth
    # inside its projected box (enlarged 1.5x), correspondences up to this distance, before
    # its label is made: the camera motion carries a pose within propagate_tol_m, and the
    # label's box is the refined pose's visible mask; None: not refined
    propagate_icp_m: float | None = 0.01
    # the confidence bar for poses searched on the full frame (warm-up, the conf filter's
    # fallback, transductive's labels: more wrong objects to fit than a crop offers; calibrate
    # with ``ossid calibrate-scorer --region full``); None: threshold
    full_frame_threshold: float | None = None
    finetune_every: int = 32
    # the oracle labels every target, so its rounds (one epoch over all labels each) cost
    # quadratically more than ossid's; None: the same as finetune_every
    oracle_finetune_every: int | None = None
    # the oracle's learning rate (it learns from every target's correct label, a different
    # regime from a few pseudo-labels); None: lr
    oracle_lr: float | None = None
    # the oracle labels this fraction of targets (a seeded draw per target; 1: all): how
    # the gain depends on the label count, with correct labels
    oracle_fraction: float = 1.0
    # label-noise control (ossid.online.label_noise): this fraction of the oracle's labels
    # (a seeded draw per target) is made wrong, the way oracle_noise names: other_object
    # (another object's mask and box in the frame), random_box, or dilate (the mask grown
    # just past box IoU 0.5)
    oracle_label_noise: float = 0.0
    oracle_noise: str = "other_object"
    # whether the oracle also estimates poses (its AR); false: detection and finetune only,
    # for experiments on the detector's learning (no pose AR for the oracle then)
    oracle_pose: bool = True
    batch: int = 8
    lr: float = 1e-3
    weight_decay: float = 1e-6
    visib_delta_mm: float = 15.0
    min_label_px: int = 100  # smaller pseudo-label masks are dropped
    background_finetune: bool = False
    # the authors' --finetune_warmup: ossid variants pose the first N targets on the full
    # frame (the detector's crop is not trusted yet); their detections are still recorded
    warmup_targets: int = 0
    # samples per finetune round: the labels new since the last round plus a seeded draw of
    # older ones up to this count; None: one epoch over all labels so far (the paper's)
    round_samples: int | None = 128
    # passes over each round's samples (1: one, the paper's epoch; more: more steps per label
    # when labels are few)
    round_epochs: int = 1
    # pretraining samples (pretrain objects, their ground truth) added to every finetune
    # round against forgetting (ossid.online.replay); replay_data None: none
    replay_data: str | None = None
    replay_split: str = "train_pbr"
    replay_samples: int = 0
    # distillation against forgetting: per label, this many unlabelled objects of its frame
    # keep the pretrained detector's outputs (ossid.online.finetune); 0: off
    distill: int = 0
    distill_weight: float = 1.0
    # the finetune's parameters: all, or heads (fusion and prediction heads; the scene and
    # template encoders stay as pretrained)
    finetune_layers: str = "all"
    # template negatives per label: other objects' templates must not fire on its box; 0: off
    negatives: int = 0
    # the finetune lr rises linearly over this many first optimizer steps; 0: off
    lr_warmup_steps: int = 0
    # the round gate (ossid.online.gate): the newest this many labels of each round are held
    # back from it, and its weights are kept only if their top boxes hit those labels at least
    # as often as the weights before; 0: off (every round kept)
    gate_labels: int = 0
    # objects the finetuned weights have trained on fewer labels of than this are detected by
    # the pretrained weights instead (their crops and records too): a round that learned the
    # stream's other objects often makes the detector fire on those for this one. Counted
    # from the loop's own labels (pseudo-labels for OSSID); 0: the finetuned weights for all
    min_object_labels: int = 3
    transductive_epochs: int = 50
    transductive_lr_drops: tuple[int, ...] = (20, 40)
    transductive_full_frame: bool = True  # the paper's: labels from full-frame poses
    seed: int = 0

    def __post_init__(self) -> None:
        if self.variant not in VARIANTS:
            raise ConfigError("variant", self.variant, f"not one of {', '.join(VARIANTS)}")
        if self.finetune_layers not in ("all", "heads"):
            raise ConfigError("finetune_layers", self.finetune_layers, "not one of all, heads")
        for key in ("negatives", "lr_warmup_steps"):
            if getattr(self, key) < 0:
                raise ConfigError(key, getattr(self, key), "must be >= 0")
        if self.accept_on not in ACCEPT_ON:
            raise ConfigError("accept_on", self.accept_on, f"not one of {', '.join(ACCEPT_ON)}")
        for key in (
            "n_templates",
            "n_inplane",
            "finetune_every",
            "batch",
            "lr",
            "min_label_px",
            "round_epochs",
        ):
            if not getattr(self, key) > 0:
                raise ConfigError(key, getattr(self, key), "must be positive")
        for key in ("oracle_finetune_every", "round_samples", "oracle_lr"):
            value = getattr(self, key)
            if value is not None and not value > 0:
                raise ConfigError(key, value, "must be positive")
        if self.transductive_epochs < 0:
            raise ConfigError("transductive_epochs", self.transductive_epochs, "must be >= 0")
        if self.distill < 0 or self.distill_weight < 0:
            raise ConfigError("distill", (self.distill, self.distill_weight), "must be >= 0")
        if not 0.0 <= self.oracle_fraction <= 1.0:
            raise ConfigError("oracle_fraction", self.oracle_fraction, "must be in [0, 1]")
        if not 0.0 <= self.oracle_label_noise <= 1.0:
            raise ConfigError("oracle_label_noise", self.oracle_label_noise, "must be in [0, 1]")
        if self.oracle_noise not in NOISE_KINDS:
            raise ConfigError(
                "oracle_noise", self.oracle_noise, f"not one of {', '.join(NOISE_KINDS)}"
            )
        if self.replay_samples < 0:
            raise ConfigError("replay_samples", self.replay_samples, "must be >= 0")
        if self.appearance_threshold is not None and not 0.0 <= self.appearance_threshold <= 1.0:
            raise ConfigError(
                "appearance_threshold", self.appearance_threshold, "must be in [0, 1]"
            )
        if self.support_threshold is not None and not 0.0 <= self.support_threshold <= 1.0:
            raise ConfigError("support_threshold", self.support_threshold, "must be in [0, 1]")
        if not self.support_margin_m >= 0.0:
            raise ConfigError("support_margin_m", self.support_margin_m, "must be >= 0")
        if self.conflict_overlap is not None and not 0.0 < self.conflict_overlap <= 1.0:
            raise ConfigError("conflict_overlap", self.conflict_overlap, "must be in (0, 1]")
        if self.conflict_keep not in CONFLICT_KEEP:
            raise ConfigError(
                "conflict_keep", self.conflict_keep, f"not one of {', '.join(CONFLICT_KEEP)}"
            )
        if self.propagate_frames < 0:
            raise ConfigError("propagate_frames", self.propagate_frames, "must be >= 0")
        if not self.propagate_tol_m > 0.0:
            raise ConfigError("propagate_tol_m", self.propagate_tol_m, "must be positive")
        if self.propagate_agree < 1:
            raise ConfigError("propagate_agree", self.propagate_agree, "must be >= 1")
        if self.propagate_overlap is not None and not 0.0 < self.propagate_overlap <= 1.0:
            raise ConfigError("propagate_overlap", self.propagate_overlap, "must be in (0, 1]")
        if self.propagate_icp_m is not None and not 0.0 < self.propagate_icp_m <= 0.1:
            raise ConfigError("propagate_icp_m", self.propagate_icp_m, "must be in (0, 0.1] m")
        if self.propagate_frames and self.conflict_overlap is not None:
            raise ConfigError(
                "propagate_frames",
                self.propagate_frames,
                "carried labels and conflict_overlap do not combine (set one)",
            )
        if self.gate_labels < 0:
            raise ConfigError("gate_labels", self.gate_labels, "must be >= 0")
        every = (self.finetune_every, self.oracle_finetune_every or self.finetune_every)
        if self.gate_labels and not self.gate_labels < min(every):
            raise ConfigError(
                "gate_labels", self.gate_labels, "must be below finetune_every (and the oracle's)"
            )
        if self.gate_labels and self.background_finetune:
            raise ConfigError(
                "gate_labels", self.gate_labels, "the gate needs background_finetune: false"
            )
        if self.warmup_targets < 0:
            raise ConfigError("warmup_targets", self.warmup_targets, "must be >= 0")
        if self.min_object_labels < 0:
            raise ConfigError("min_object_labels", self.min_object_labels, "must be >= 0")


def passes_bars(
    cfg: AdaptConfig,
    pose,
    o,
    obj_id: int,
    T_cam_obj,
    confidence: float,
    score: float,
    appearance: float,
    full_frame: bool = False,
) -> tuple[bool, float | None]:
    """:func:`accepts` for a pose ``T_cam_obj`` ((4, 4), metres) of ``obj_id`` in the
    observation ``o``, with the support test measured first where it is on (``pose``: the
    loop's :class:`ossid.online.LoopPose`). Returns (accepted, the share of the model behind
    the support plane, or None without the test)."""
    below = None
    if cfg.support_threshold is not None:
        below = pose.support_below(o, obj_id, T_cam_obj, cfg.support_margin_m)
    ok = accepts(
        cfg,
        confidence,
        score,
        full_frame=full_frame,
        appearance=appearance,
        below=0.0 if below is None else below,
    )
    return ok, below


def accepts(
    cfg: AdaptConfig,
    confidence: float,
    score: float,
    full_frame: bool = False,
    appearance: float = 1.0,
    below: float = 0.0,
) -> bool:
    """Whether a pose of this confidence, score and colour agreement (``appearance``, read
    only with ``appearance_threshold`` set) becomes a pseudo-label; ``full_frame``: it was
    searched on the whole frame (then ``full_frame_threshold`` is the bar, when set);
    ``below``: the share of the posed model behind the support plane (read only with
    ``support_threshold`` set)."""
    if cfg.appearance_threshold is not None and not appearance > cfg.appearance_threshold:
        return False
    if cfg.support_threshold is not None and not below <= cfg.support_threshold:
        return False
    bar = cfg.threshold
    if full_frame and cfg.full_frame_threshold is not None:
        bar = cfg.full_frame_threshold
    if cfg.accept_on == "confidence":
        return confidence > bar
    if cfg.accept_on == "score":
        return score > bar
    return confidence > bar and score > cfg.score_threshold
