"""The settings of the online loop (:class:`AdaptConfig`, the ``adapt:`` block of a recipe),
in one section per stage of the label pipeline (docs/method.md):

- ``crop``: the pose region the detector's boxes make (:mod:`ossid.online.policies`);
- ``accept``: the filters a pose passes to become a pseudo-label (:mod:`ossid.online.filters`);
- ``carry``: labels carried across the frames of a static scene, refined and admitted
  (:mod:`ossid.online.carry`);
- ``resolve``: the frame resolver, one pixel one object (:mod:`ossid.online.resolver`);
- ``rounds``: when and how the detector trains (:mod:`ossid.online.rounds`); ``policy``:
  which detector answers and where the pose is searched; ``presence``: which queries are
  searched at all (:mod:`ossid.online.presence`); ``oracle`` and ``transductive``: those variants' own settings.

The defaults are the ``ossid`` recipe (``scenes/recipes/ossid.yaml``; a test keeps
them equal). A flat key of the settings before the sections (``crop_score``) is refused
with a message naming its new place (:data:`MOVED`); the settings of ablations no shipped
recipe uses were removed (:data:`REMOVED`; their figures: docs/notebook/ablations.md).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from sim.configlib import ConfigError

VARIANTS = ("baseline", "zephyr", "ossid", "ossid_conf_filter", "oracle", "transductive")
ACCEPTING = ("ossid", "ossid_conf_filter", "transductive")  # variants that accept poses
LEARNING = ("ossid", "ossid_conf_filter", "oracle")  # variants that finetune online
ACCEPT_ON = ("confidence", "score", "joint")
NOISE_KINDS = ("other_object", "random_box", "dilate")  # ossid.online.label_noise


def _check(cond: bool, key: str, value, reason: str) -> None:
    if not cond:
        raise ConfigError(key, value, reason)


@dataclass(frozen=True)
class CropConfig:
    """The pose region: the top box and every box scoring at or above ``score``, each
    enlarged ``enlarge`` times; at most ``boxes`` of them (ranked by score), and at most
    ``trained_boxes`` for an object the finetuned weights detect (the object guard passed
    it: ``policy.min_object_labels`` of its labels trained on; without the guard, once a
    round has trained on any of its labels). With ``cascade``, the top box alone is searched
    first (:func:`ossid.online.sources.cascade_search`); with ``trust``, an object whose
    finetuned top box was confirmed by accepted poses searches it alone
    (:mod:`ossid.online.trust`)."""

    score: float = 0.2  # boxes at or above join the region (with the top box)
    enlarge: float = 1.2  # each box's sides scaled by this about its centre
    boxes: int | None = None  # at most this many boxes, best first (None: every one)
    trained_boxes: int | None = None  # the cap for a trained object (None: ``boxes``)
    # search the top box's region first and keep its pose where it passes every acceptance
    # filter (``accept``); the whole region only where it does not
    cascade: bool = True
    # an object (in its scene) whose finetuned top box gave accepted poses in this many
    # frames, its last searched frame's included, is searched in its top box alone, no
    # fallback to the whole region; None: never (every query cascades)
    trust: int | None = None

    def validate(self) -> None:
        _check(self.enlarge >= 1.0, "enlarge", self.enlarge, "must be >= 1")
        _check(self.trust is None or self.trust >= 1, "trust", self.trust, "must be >= 1 or null")
        for key in ("boxes", "trained_boxes"):
            v = getattr(self, key)
            _check(v is None or v >= 1, key, v, "must be >= 1 or null")


@dataclass(frozen=True)
class AcceptConfig:
    """The filters of a pose (the loop's own, and a carried one with ``carry.filters``):
    each gives a verdict, the record keeps them all, and a label needs every one."""

    # the pose quantity thresholded: confidence | score | joint (confidence above threshold
    # and score above score_threshold: geometry and the scorer's colour-aware score)
    quantity: str = "joint"
    threshold: float | None = 0.1  # the bar of `on`; None: the scorer's calibrated value
    score_threshold: float | None = -25.0  # joint only; None: the scorer's calibrated value
    # the confidence bar for poses searched on the full frame (warm-up, the conf filter's
    # fallback, transductive's labels; calibrate with ``ossid calibrate-scorer --region
    # full``); None: threshold
    full_frame_threshold: float | None = None
    # the pose's colour agreement (ossid.pose.confidence: the share of depth inliers whose
    # observed colour matches the model's) must exceed this; None: not checked
    colour: float | None = 0.5
    # at most this share of the posed model's surface sample may lie behind the frame's
    # support plane (its depth's largest plane, the table) by more than support_margin_m;
    # None: not checked
    support: float | None = 0.2
    support_margin_m: float = 0.01
    min_px: int = 100  # a label's visible mask needs this many pixels

    def validate(self) -> None:
        _check(
            self.quantity in ACCEPT_ON,
            "quantity",
            self.quantity,
            f"not one of {', '.join(ACCEPT_ON)}",
        )
        for key in ("colour", "support"):
            v = getattr(self, key)
            _check(v is None or 0.0 <= v <= 1.0, key, v, "must be in [0, 1]")
        _check(
            self.support_margin_m >= 0.0, "support_margin_m", self.support_margin_m, "must be >= 0"
        )
        _check(self.min_px > 0, "min_px", self.min_px, "must be positive")


@dataclass(frozen=True)
class CarryConfig:
    """Labels carried between the frames of a static scene: at a frame end, an object
    accepted in one of the scene's last ``frames`` frames but not in this one gets that pose,
    carried by the camera motion that at least ``agree`` objects accepted in both frames
    agree on (within ``tol_m``)."""

    frames: int = 50  # how far back a source frame may lie; 0: off
    tol_m: float = 0.02
    agree: int = 2
    # the carried pose goes through accept's filters on this frame; false: trusted as its
    # source pose was
    filters: bool = False
    # refined by point-to-point ICP (Open3D) onto this frame's depth inside its projected
    # box (enlarged 1.5x), correspondences up to this distance, before its label is made;
    # None: not refined
    icp_m: float | None = 0.01
    # a carried label is made only where at least this share of the model's silhouette in
    # the frame (rendered at the carried pose, inside the image) is visible (its visible mask
    # over the silhouette): a pose carried onto an object hidden in this frame makes none;
    # None: not checked
    min_visib: float | None = None
    # the output pose (results.csv) of a target whose label is a carried one is the carried
    # pose (refined), scored as its source pose was, in place of the target's own pose (which
    # failed a filter there): one object, one place in a static scene; false: its own pose.
    # Issue 49, development streams 5830-5835 (library, 6 x 20), OSSID paired against false:
    # pose AR +1.5 [+0.6, +2.2], 6D AP +0.8 [+0.2, +1.3]
    output: bool = True

    def validate(self) -> None:
        _check(self.frames >= 0, "frames", self.frames, "must be >= 0")
        _check(self.tol_m > 0.0, "tol_m", self.tol_m, "must be positive")
        _check(self.agree >= 1, "agree", self.agree, "must be >= 1")
        v = self.icp_m
        _check(v is None or 0.0 < v <= 0.1, "icp_m", v, "must be in (0, 0.1] m")
        v = self.min_visib
        _check(v is None or 0.0 < v <= 1.0, "min_visib", v, "must be in (0, 1]")


@dataclass(frozen=True)
class ResolveConfig:
    """The frame resolver: one pixel belongs to one object."""

    # a carried label whose visible mask overlaps a label already kept in its frame (the
    # frame's own labels first, then the carried ones in turn) by this share of the smaller
    # mask or more is dropped; None: not checked
    overlap: float | None = 0.1
    # the frame's own labels against each other, before any label is carried into it: in
    # the order of their poses' scores (the scorer's, best first), an own label whose visible
    # mask overlaps a kept own label by this share of the smaller mask or more is dropped
    # (two poses claim one object's pixels: one of them is on the wrong object, most often
    # the pose of an object the frame does not show); None: not checked
    own: float | None = 0.5

    def validate(self) -> None:
        for key in ("overlap", "own"):
            v = getattr(self, key)
            _check(v is None or 0.0 < v <= 1.0, key, v, "must be in (0, 1]")


@dataclass(frozen=True)
class RoundsConfig:
    """Finetune rounds: Adam (AMSGrad), optimizer state kept between rounds."""

    # a round starts at the first frame end after this many new labels
    every: int = 32
    # samples per round: the labels new since the last round plus a seeded draw of older
    # ones up to this count; None: one epoch over all labels so far (the paper's)
    samples: int | None = 128
    lr: float = 1e-3
    weight_decay: float = 1e-6
    batch: int = 8
    # rounds train a copy of the detector in a thread (the loop goes on with the old
    # weights); its weights are adopted at the start of the ``lag``-th frame after the one
    # whose end started it (the loop waits there if the round is still running), so that a
    # run's outputs do not depend on the machine's speed
    background: bool = False
    lag: int = 2
    # where a background round trains: "thread" (in the loop's process, sharing its torch
    # threads) or "process" (a worker process with ``threads`` torch threads of its own)
    backend: str = "thread"
    threads: int = 1
    # the mask head trained on each label's box enlarged this many times only (its logits
    # elsewhere held at background): the head runs at stride 4 and is ~28% of a step
    # (bench/finetune_step.py); None: on the whole frame, as in pretraining
    mask_crop: float | None = None
    # cheap rounds: samples as windows of this many input pixels a side around their label
    # (more where the box is larger; at the detector's input scale, the corner drawn on the
    # stride-16 grid); None: every sample a whole frame, as in pretraining
    window: int | None = None
    # with ``window``: the first this many samples of each batch stay whole frames (the
    # negatives: the frame's background and other objects)
    full_frames: int = 1
    # the scene backbone's first stages frozen in rounds: 1 the stem, 2 the stem and the
    # stride-4 block (3% of the weights; Detectron2's freeze_at=2); 0 none (issue 48, dev
    # 5820-5825: 2 against 0, finetune 919 -> 663 ms a frame, mAP -0.5 [-4.3, +3.2])
    freeze_at: int = 2
    # rounds under bfloat16 autocast (losses in float32)
    bf16: bool = False
    # template negatives: per label, this many other objects' templates trained not to fire
    # on its box (the label proves no other object is there; ossid.detection.negative_loss);
    # 0: none. Issue 36 removed a flat ``negatives`` tried in the listed setting (offline, no
    # gain); it returns here for settings without a list, where absent objects are queried
    negatives: int = 0

    def validate(self) -> None:
        _check(self.negatives >= 0, "negatives", self.negatives, "must be >= 0")
        for key in ("every", "lr", "batch"):
            _check(getattr(self, key) > 0, key, getattr(self, key), "must be positive")
        _check(
            self.samples is None or self.samples > 0, "samples", self.samples, "must be positive"
        )
        _check(self.weight_decay >= 0, "weight_decay", self.weight_decay, "must be >= 0")
        _check(self.lag >= 1, "lag", self.lag, "must be >= 1")
        _check(
            self.backend in ("thread", "process"), "backend", self.backend, "not thread or process"
        )
        _check(self.threads >= 1, "threads", self.threads, "must be >= 1")
        _check(
            self.mask_crop is None or self.mask_crop >= 1.0,
            "mask_crop",
            self.mask_crop,
            "must be >= 1 (the box enlarged) or null",
        )
        _check(
            self.window is None or (self.window >= 32 and self.window % 16 == 0),
            "window",
            self.window,
            "must be a multiple of 16, >= 32, or null",
        )
        _check(self.full_frames >= 0, "full_frames", self.full_frames, "must be >= 0")
        _check(self.freeze_at in (0, 1, 2), "freeze_at", self.freeze_at, "must be 0, 1 or 2")


@dataclass(frozen=True)
class PresenceConfig:
    """Whether a query's object is there, judged by the loop alone before its search
    (:mod:`ossid.online.presence`): in a scene, an object whose pose was searched in at
    least ``after`` frames and never passed the filters is judged absent; its next queries run
    neither the detector nor the pose search and output nothing, but every ``explore``-th
    of them is searched anyway (an object uncovered later is found again). In the
    ``listed`` target setting the list says every queried object is there and nothing is
    skipped."""

    # searched frames without an accepted pose before an object is judged absent in its
    # scene; None: off (every query searched). Issue 49, development streams 5830-5835
    # (library, 6 x 20): 3 against off, OSSID's inference -2106 ms a frame [-2466, -1711],
    # pose AR -0.1 [-1.2, +1.3], detection AP with false positives, streams pooled, +5.1
    after: int | None = 3
    # every explore-th query judged absent is searched anyway; 0: never
    explore: int = 4
    # each next exploration this many times further on than the last (2: the 4th, 12th,
    # 28th query judged absent, ...); 1: every explore-th. Issue 49, dev5830 (library,
    # 6 x 20), 2 against 1: OSSID's inference -428 ms a frame [-598, -253], pose AR -0.5
    # [-1.2, -0.0]
    explore_backoff: float = 2.0
    # where an explored query's pose is searched: region (the detector's whole region, with
    # the cascade) | top (its top box alone: where the adapted detector puts the object)
    explore_region: str = "region"

    def validate(self) -> None:
        _check(self.after is None or self.after >= 1, "after", self.after, "must be >= 1 or null")
        _check(self.explore >= 0, "explore", self.explore, "must be >= 0")
        _check(self.explore_backoff >= 1.0, "explore_backoff", self.explore_backoff, "must be >= 1")
        _check(
            self.explore_region in ("region", "top"),
            "explore_region",
            self.explore_region,
            "not one of region, top",
        )


@dataclass(frozen=True)
class PolicyConfig:
    """Which detector answers and where the pose is searched."""

    # the object guard: objects the finetuned weights have trained on fewer labels of than
    # this are detected by the pretrained weights instead (their crops and records too);
    # counted from the loop's own labels; 0: the finetuned weights for all
    min_object_labels: int = 3
    # the authors' --finetune_warmup: ossid variants pose the first N targets on the full
    # frame (the detector's crop is not trusted yet); their detections are still recorded
    warmup_targets: int = 0
    # ossid_conf_filter: the pose is searched in the crop only when the top box scores above
    # this (else on the full frame)
    conf_filter: float = 0.5

    def validate(self) -> None:
        for key in ("min_object_labels", "warmup_targets"):
            _check(getattr(self, key) >= 0, key, getattr(self, key), "must be >= 0")


@dataclass(frozen=True)
class OracleConfig:
    """The oracle: the same loop trained on ground-truth labels (a bound, not a method)."""

    # the share of targets it labels (a seeded draw per target; 1: all)
    fraction: float = 1.0
    # label-noise control (ossid.online.label_noise): this share of its labels (a seeded draw
    # per target) is made wrong, the way `noise` names: other_object (another object's mask
    # and box in the frame), random_box, or dilate (the mask grown just past box IoU 0.5)
    label_noise: float = 0.0
    noise: str = "other_object"
    # it also estimates poses (its AR); false: detection and finetune only
    pose: bool = True

    def validate(self) -> None:
        _check(0.0 <= self.fraction <= 1.0, "fraction", self.fraction, "must be in [0, 1]")
        _check(0.0 <= self.label_noise <= 1.0, "label_noise", self.label_noise, "must be in [0, 1]")
        _check(
            self.noise in NOISE_KINDS, "noise", self.noise, f"not one of {', '.join(NOISE_KINDS)}"
        )


@dataclass(frozen=True)
class TransductiveConfig:
    """The transductive variant: all labels of the stream first, then epochs over them."""

    epochs: int = 50
    lr_drops: tuple[int, ...] = (20, 40)  # the lr is divided by 10 at these epochs
    full_frame: bool = True  # the paper's: labels from full-frame poses

    def validate(self) -> None:
        _check(self.epochs >= 0, "epochs", self.epochs, "must be >= 0")


@dataclass(frozen=True)
class AdaptConfig:
    """The online loop's settings, a section per stage (module docstring). The defaults
    are the ``ossid`` recipe; ``paper`` holds the paper's Algorithm 1. Every field, its unit
    and valid values: docs/config.md."""

    variant: str = "ossid"
    n_templates: int = 10
    # in-plane rotations of the detector's inference template set (42 views x n_inplane, of
    # which n_templates are matched; finetune labels use the nearest of those same ones)
    n_inplane: int = 6
    # a label's visible mask: the rendered pose's pixels whose depth lies within this of
    # the observed depth
    visib_delta_mm: float = 15.0
    seed: int = 0
    crop: CropConfig = field(default_factory=CropConfig)
    accept: AcceptConfig = field(default_factory=AcceptConfig)
    carry: CarryConfig = field(default_factory=CarryConfig)
    resolve: ResolveConfig = field(default_factory=ResolveConfig)
    rounds: RoundsConfig = field(default_factory=RoundsConfig)
    policy: PolicyConfig = field(default_factory=PolicyConfig)
    presence: PresenceConfig = field(default_factory=PresenceConfig)
    oracle: OracleConfig = field(default_factory=OracleConfig)
    transductive: TransductiveConfig = field(default_factory=TransductiveConfig)

    def __post_init__(self) -> None:
        _check(
            self.variant in VARIANTS, "variant", self.variant, f"not one of {', '.join(VARIANTS)}"
        )
        for key in ("n_templates", "n_inplane", "visib_delta_mm"):
            _check(getattr(self, key) > 0, key, getattr(self, key), "must be positive")
        for sub in (
            self.crop,
            self.accept,
            self.carry,
            self.resolve,
            self.rounds,
            self.policy,
            self.oracle,
            self.transductive,
        ):
            name = next(k for k, v in SECTIONS.items() if isinstance(sub, v))
            try:
                sub.validate()
            except ConfigError as err:
                raise err.located(name) from None


SECTIONS = {
    "crop": CropConfig,
    "accept": AcceptConfig,
    "carry": CarryConfig,
    "resolve": ResolveConfig,
    "rounds": RoundsConfig,
    "policy": PolicyConfig,
    "presence": PresenceConfig,
    "oracle": OracleConfig,
    "transductive": TransductiveConfig,
}

#: the flat keys before the sections -> their place now (refused with this message)
MOVED = {
    "crop_score": "crop.score",
    "crop_enlarge": "crop.enlarge",
    "conf_filter": "policy.conf_filter",
    "accept_on": "accept.quantity",
    "threshold": "accept.threshold",
    "score_threshold": "accept.score_threshold",
    "full_frame_threshold": "accept.full_frame_threshold",
    "appearance_threshold": "accept.colour",
    "support_threshold": "accept.support",
    "support_margin_m": "accept.support_margin_m",
    "min_label_px": "accept.min_px",
    "propagate_frames": "carry.frames",
    "propagate_tol_m": "carry.tol_m",
    "propagate_agree": "carry.agree",
    "propagate_bars": "carry.filters",
    "propagate_icp_m": "carry.icp_m",
    "propagate_overlap": "resolve.overlap",
    "finetune_every": "rounds.every",
    "round_samples": "rounds.samples",
    "lr": "rounds.lr",
    "weight_decay": "rounds.weight_decay",
    "batch": "rounds.batch",
    "background_finetune": "rounds.background",
    "min_object_labels": "policy.min_object_labels",
    "warmup_targets": "policy.warmup_targets",
    "oracle_fraction": "oracle.fraction",
    "oracle_label_noise": "oracle.label_noise",
    "oracle_noise": "oracle.noise",
    "oracle_pose": "oracle.pose",
    "transductive_epochs": "transductive.epochs",
    "transductive_lr_drops": "transductive.lr_drops",
    "transductive_full_frame": "transductive.full_frame",
}
#: the settings of ablations no shipped recipe or experiment used, removed (issue 36); git
#: keeps them (commit 862743f) and docs/notebook/ablations.md lists each with its figure
REMOVED = (
    "conflict_overlap",
    "conflict_keep",
    "replay_data",
    "replay_split",
    "replay_samples",
    "distill",
    "distill_weight",
    "finetune_layers",
    "negatives",
    "lr_warmup_steps",
    "gate_labels",
    "round_epochs",
    "oracle_finetune_every",
    "oracle_lr",
)
AdaptConfig.moved_keys = MOVED
AdaptConfig.removed_keys = dict.fromkeys(
    REMOVED, "an ablation not adopted; docs/notebook/ablations.md, commit 862743f"
)
