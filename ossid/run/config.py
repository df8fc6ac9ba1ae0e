"""The contracts of one dataset's run: what ``ossid adapt RECIPE`` reads (:class:`RunConfig`:
the dataset, the weights, the variants and the ``adapt:`` settings) and what one variant's loop
gives before it is written and scored (:class:`VariantRun`)."""

from __future__ import annotations

from dataclasses import dataclass, field

from ossid.configs import shipped_file
from ossid.online import (
    RENAMED_SETTINGS,
    TARGET_SETTINGS,
    VARIANTS,
    AdaptConfig,
    LoopState,
    Stream,
)
from ossid.pose import pose_config
from sim.configlib import ConfigError


@dataclass(frozen=True)
class RunConfig:
    """A run of the online loop on one dataset: its data, weights, variants and ``adapt:``
    settings. The defaults are the ``ossid`` recipe (``scenes/recipes/ossid.yaml``).
    ``detector`` and ``scorer`` are paths; a relative ``weights/...`` path that the working
    directory lacks is the package's shipped file."""

    name: str = "ossid"
    data: str = "runs/demo/data"
    split: str = "test"
    max_frames: int | None = None
    # what the loop is told to look for in each frame (ossid.online.setting_targets): listed
    # (BOP 2019's per-image object list, made from ground truth: a hint), inventory (every
    # object of the scene's inventory.json: a hint, the simulator's own state) or library
    # (every object of the dataset's models: BOP 2024's 6D detection)
    targets: str = "listed"
    variants: tuple[str, ...] = ("baseline", "zephyr", "ossid", "oracle")
    detector: str = "weights/detector_pretrain.pt"
    scorer: str = "weights/scorer_pretrain.pt"
    icp: bool = False
    # the full frame's sampling (ZePHyR-like variant, warm-up, conf-filter fallback,
    # transductive labels): coarse, or equal (the crop's; ossid.pose.FULL_FRAME_SAMPLING)
    full_frame_sampling: str = "coarse"
    # the full-frame variant (zephyr, which learns nothing: its frames are independent) runs
    # and is scored on every N-th frame of the stream only (frames 0, N, 2N, ...: a uniform
    # subsample, for its cost; the other variants run every frame); 1: every frame
    zephyr_every: int = 1
    pose_cache: bool = True  # variants share identical pose searches (RUN_DIR/pose_cache)
    snapshot_eval_stride: int = 10  # snapshot mAP on every 10th frame of the stream
    # the progress curve (each round's detector scored on the stream: map_vs_images.png);
    # false skips it (experiments that need only the online figures)
    snapshot_curve: bool = True
    adapt: AdaptConfig = field(default_factory=AdaptConfig)

    def __post_init__(self) -> None:
        for key in ("detector", "scorer"):  # a frozen dataclass: resolved once, here
            object.__setattr__(self, key, str(shipped_file(getattr(self, key))))
        pose_config(self.icp, self.full_frame_sampling)  # validates
        if not self.zephyr_every >= 1:
            raise ConfigError("zephyr_every", self.zephyr_every, "must be >= 1")
        if not self.snapshot_eval_stride >= 1:
            raise ConfigError("snapshot_eval_stride", self.snapshot_eval_stride, "must be >= 1")
        if self.max_frames is not None and not self.max_frames >= 1:
            raise ConfigError("max_frames", self.max_frames, "must be >= 1 (or null: all)")
        if self.targets in RENAMED_SETTINGS:
            new = RENAMED_SETTINGS[self.targets]
            raise ConfigError("targets", self.targets, f"now called {new!r} (see docs/method.md)")
        if self.targets not in TARGET_SETTINGS:
            raise ConfigError("targets", self.targets, "must be listed, inventory or library")
        bad = [v for v in self.variants if v not in VARIANTS]
        if bad:
            raise ConfigError("variants", bad, f"not in {', '.join(VARIANTS)}")


@dataclass(frozen=True)
class VariantRun:
    """What one variant's loop gave on one dataset, before it is written and scored: the
    loop's final state (records, labels, rounds), the ``adapt:`` settings it ran with (the
    variant and the calibrated acceptance bars filled in), its wall time in seconds and the
    stream it saw."""

    state: LoopState
    cfg: AdaptConfig
    wall_s: float
    stream: Stream
