"""A small simulated stream in memory, for users' own end-to-end tests.

:func:`make_stream` renders a stream from a scene config and a seed (into a BOP folder, by
the same generator as ``ossid generate``, then read into memory) and returns a
:class:`SimStream`: the frames a method sees (:class:`Frame`: rgb, depth, K and the target
object ids) and, kept apart, the ground truth (:class:`GroundTruth`), so a test can hand a
method the frames only and score it against the truth after.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ossid.configs import TINY_SCENE, load_named
from sim.bop import BopGroundTruth, BopObservations, model_names
from sim.config import GenerateConfig
from sim.configlib import load_config, to_dict
from sim.generate import generate

#: what :func:`make_stream` applies by default: the tiny version's scene (128 x 96 frames,
#: 3 objects and a distractor, no sensor noise; ossid.configs.TINY_SCENE) but its frame count
TINY = tuple(o for o in TINY_SCENE if not o.startswith("frames="))
DEFAULT_CONFIG = "ycbv_novel"


@dataclass(frozen=True)
class Frame:
    """One image as a method sees it: ``rgb`` (H, W, 3) uint8, ``depth_mm`` (H, W) float32
    millimetres (0: no reading), ``K`` (3, 3) float64 pixels, ``targets`` the object ids to
    find (the BOP test targets of the image)."""

    scene_id: int
    im_id: int
    rgb: np.ndarray
    depth_mm: np.ndarray
    K: np.ndarray
    targets: tuple[int, ...]


@dataclass(frozen=True)
class Instance:
    """One object instance's truth: ``T_cam_obj`` (4, 4) float64, metres, model to camera;
    ``mask_visib`` (H, W) bool, its visible pixels; ``bbox_visib`` (x, y, w, h) pixels;
    ``visib_fract`` the visible share of its projected pixels."""

    obj_id: int
    T_cam_obj: np.ndarray
    mask_visib: np.ndarray
    bbox_visib: tuple[int, int, int, int] | None
    visib_fract: float | None


@dataclass(frozen=True)
class GroundTruth:
    """The truth of every frame, by ``(scene_id, im_id)``."""

    instances: dict[tuple[int, int], list[Instance]] = field(default_factory=dict)

    def of(self, scene_id: int, im_id: int, obj_id: int | None = None) -> list[Instance]:
        """The instances of one frame (of one object, given ``obj_id``)."""
        found = self.instances.get((scene_id, im_id), [])
        return [g for g in found if obj_id is None or g.obj_id == obj_id]


@dataclass(frozen=True)
class SimStream:
    """A stream in memory: ``frames`` in stream order, ``truth`` apart, ``names`` object id to
    asset name, and ``root``, the BOP dataset on disk it was read from (what
    :func:`ossid.testbed.run_variant` runs on)."""

    frames: list[Frame]
    truth: GroundTruth
    names: dict[int, str]
    root: Path
    config: GenerateConfig

    def __len__(self) -> int:
        return len(self.frames)


def stream_config(
    config: str | Path | GenerateConfig | None = None,
    seed: int = 0,
    scenes: int = 1,
    frames: int = 3,
    overrides: list[str] | tuple[str, ...] | None = None,
) -> GenerateConfig:
    """The scene config :func:`make_stream` generates: ``config`` (a YAML path, a shipped
    scene's name, a config, or None: the novel-object streams, ``ycbv_novel``), with ``overrides`` (None:
    :data:`TINY`; pass ``[]`` for the config as it is) and the seed, scene and frame counts."""
    extra = list(TINY if overrides is None else overrides)
    if isinstance(config, GenerateConfig):
        cfg = config
        if extra:
            cfg = load_config(GenerateConfig, None, extra, base=to_dict(config))
    else:
        cfg = load_named(GenerateConfig, config or DEFAULT_CONFIG, "scenes", extra)
    return replace(cfg, seed=seed, scenes=scenes, frames=frames)


def read_stream(root: str | Path, config: GenerateConfig | None = None) -> SimStream:
    """Reads a BOP dataset (one :func:`make_stream` or ``ossid generate`` wrote) into memory."""
    root = Path(root)
    split = config.output.split if config is not None else "test"
    obs, gt = BopObservations(root, split), BopGroundTruth(root, split)
    by_frame: dict[tuple[int, int], list[int]] = {}
    for t in obs.targets():
        by_frame.setdefault((t.scene_id, t.im_id), []).append(t.obj_id)
    frames, truth = [], {}
    for s, i in sorted(by_frame):
        o = obs.observation(s, i)
        frames.append(Frame(s, i, o.rgb, o.depth_mm, o.K, tuple(sorted(by_frame[(s, i)]))))
        truth[(s, i)] = [
            Instance(
                g.obj_id,
                g.T_cam_obj_m,
                gt.mask_visib(s, i, g.gt_index),
                g.bbox_visib,
                g.visib_fract,
            )
            for g in gt.instances(s, i)
        ]
    return SimStream(frames, GroundTruth(truth), model_names(root), root, config)


def make_stream(
    config: str | Path | GenerateConfig | None = None,
    seed: int = 0,
    scenes: int = 1,
    frames: int = 3,
    overrides: list[str] | tuple[str, ...] | None = None,
    root: str | Path | None = None,
) -> SimStream:
    """Generates a stream (:func:`stream_config`'s config) into ``root`` (None: a new
    temporary folder) and reads it into memory. Same arguments, same bytes: a folder that
    already holds this stream is reused (``ossid generate``'s resume rule)."""
    cfg = stream_config(config, seed, scenes, frames, overrides)
    root = Path(root) if root is not None else Path(tempfile.mkdtemp(prefix="ossid_stream_"))
    generate(cfg, root)
    return read_stream(root, cfg)
