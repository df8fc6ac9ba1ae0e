"""Plain-data contracts between the simulator's stages.

config -> :class:`Scene` (plain data) -> physics (writes poses back) -> renderer -> :class:`Frame`
-> BOP writer. Units: metres, OpenCV camera frames, poses ``T_<to>_<from>`` (4x4 float64).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole camera: ``K`` (3, 3) float64 in pixels, image ``width`` x ``height``."""

    width: int
    height: int
    K: np.ndarray

    @property
    def fx(self) -> float:
        return float(self.K[0, 0])

    @property
    def fy(self) -> float:
        return float(self.K[1, 1])

    @property
    def cx(self) -> float:
        return float(self.K[0, 2])

    @property
    def cy(self) -> float:
        return float(self.K[1, 2])


@dataclass
class SceneObject:
    """One object instance placed in a scene.

    ``T_world_obj``: (4, 4) pose in metres, world z up, table top at z = 0.
    ``obj_id``: the dataset's BOP object id (1-based); distractors carry the id they have in
    their own split's table and are not written as ground truth targets.
    ``hsv_shift``: per-scene appearance jitter (hue in turns, saturation and value as
    multiplicative offsets), zero when the environment does not jitter appearance.
    """

    name: str
    obj_id: int
    T_world_obj: np.ndarray
    is_distractor: bool = False
    hsv_shift: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Light:
    """A light: ``kind`` is ``point`` (at ``position_m``) or ``directional`` (pointing from
    ``position_m`` to the world origin). ``color`` RGB in [0, 1]; ``intensity`` in pyrender units
    (point: candela-like, falls off with the squared distance; directional: lux-like)."""

    kind: str
    position_m: tuple[float, float, float]
    color: tuple[float, float, float]
    intensity: float


@dataclass(frozen=True)
class Environment:
    """Everything around the objects: table, background, lights.

    Textures are procedural and named by ``(pattern, seed)``, so a scene can be rebuilt
    from this record alone.
    """

    table_size_m: tuple[float, float]
    table_texture: tuple[str, int]
    table_kind: str  # "slab", "plane" or "none"
    background: str
    background_texture: tuple[str, int]
    background_color: tuple[float, float, float]
    ambient: float
    lights: tuple[Light, ...]
    # printed-sheet patches over the table's and the walls' textures (sim.textures.add_clutter)
    table_clutter: float = 0.0
    background_clutter: float = 0.0


@dataclass
class Scene:
    """A stream: settled objects on a table, seen by ``len(T_world_cams)`` camera poses.

    ``T_world_cams``: list of (4, 4) OpenCV camera-to-world poses in metres.
    ``removed``: objects physics took out of the scene, with the reason, e.g.
    ``("011_banana", "left the table")``; they are never rendered or written.
    """

    scene_id: int
    seed: int
    intrinsics: Intrinsics
    objects: list[SceneObject]
    environment: Environment
    T_world_cams: list[np.ndarray] = field(default_factory=list)
    removed: list[tuple[str, str]] = field(default_factory=list)
    physics_steps: int = 0  # simulation steps it took to settle (all rounds)


@dataclass
class InstanceGT:
    """Ground truth of one object instance in one frame, as the simulator made it (what the
    BOP writer writes; a dataset read back gives :class:`sim.bop.reader.AnnotatedInstance`).

    ``T_cam_obj``: (4, 4) metres, OpenCV camera. ``mask``: (H, W) bool, the object's full
    silhouette ignoring occluders, inside the image. ``mask_visib``: (H, W) bool, its visible
    pixels.
    """

    name: str
    obj_id: int
    T_cam_obj: np.ndarray
    mask: np.ndarray
    mask_visib: np.ndarray
    is_distractor: bool = False
    # The full silhouette measured beyond the image border (pixels, [x, y, w, h] in image
    # coordinates); None means "use ``mask``", which stops at the border.
    px_count_all: int | None = None
    bbox_obj: list[int] | None = None


@dataclass
class Frame:
    """One rendered RGB-D frame with exact ground truth.

    ``rgb``: (H, W, 3) uint8. ``depth_m``: (H, W) float32 camera z in metres, 0 where there
    is no depth. ``K``: (3, 3) float64. ``T_world_cam``: (4, 4) OpenCV camera-to-world.
    """

    im_id: int
    rgb: np.ndarray
    depth_m: np.ndarray
    K: np.ndarray
    T_world_cam: np.ndarray
    instances: list[InstanceGT]
