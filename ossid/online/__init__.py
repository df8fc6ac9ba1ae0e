"""OSSID's online loop (Algorithm 1) and what it calls: the stream, labels, the finetuner and
the adapters of the detector and the pose estimator."""

from ossid.online.adapters import LoopDetector, LoopPose
from ossid.online.config import (
    ACCEPT_ON,
    ACCEPTING,
    LEARNING,
    NOISE_KINDS,
    VARIANTS,
    AdaptConfig,
    accepts,
    passes_bars,
)
from ossid.online.conflicts import CONFLICT_KEEP, conflicting_labels, mask_overlap
from ossid.online.finetune import (
    FinetuneConfig,
    Finetuner,
    FrameCache,
    round_labels,
    trained_parameters,
)
from ossid.online.gate import gated_round, held_out_hits, top_hit
from ossid.online.label_noise import (
    box_mask,
    corrupt_label,
    dilated,
    dilation_radius,
    noise_draws,
    random_box,
)
from ossid.online.labels import Label, Labeler, TemplateBank
from ossid.online.loop import (
    LoopState,
    TargetRecord,
    load_state,
    oracle_draws,
    run_online,
    save_state,
    train_round,
)
from ossid.online.propagate import accepted_poses, carried_pose, carry_labels, relative_motion
from ossid.online.replay import ReplaySource
from ossid.online.stream import GroundTruthStore, Stream
from ossid.online.transductive import run_transductive

__all__ = [
    "accepted_poses",
    "carried_pose",
    "carry_labels",
    "relative_motion",
    "ACCEPT_ON",
    "ACCEPTING",
    "LEARNING",
    "CONFLICT_KEEP",
    "AdaptConfig",
    "FinetuneConfig",
    "Finetuner",
    "FrameCache",
    "GroundTruthStore",
    "Label",
    "Labeler",
    "NOISE_KINDS",
    "LoopDetector",
    "LoopPose",
    "LoopState",
    "ReplaySource",
    "Stream",
    "TargetRecord",
    "TemplateBank",
    "VARIANTS",
    "accepts",
    "passes_bars",
    "conflicting_labels",
    "mask_overlap",
    "box_mask",
    "corrupt_label",
    "dilated",
    "dilation_radius",
    "gated_round",
    "held_out_hits",
    "noise_draws",
    "random_box",
    "load_state",
    "oracle_draws",
    "round_labels",
    "run_online",
    "run_transductive",
    "save_state",
    "top_hit",
    "train_round",
    "trained_parameters",
]
