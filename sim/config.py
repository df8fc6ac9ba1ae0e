"""The generation config: what `ossid generate CONFIG` reads (see README, "Config reference").

Ranges are ``[min, max]`` pairs (a single number means a fixed value); each scene draws its
values uniformly from them with the scene's own RNG.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from sim.configlib import ConfigError, to_dict
from sim.sensor import SensorConfig
from sim.textures import TABLE_PATTERNS

CAMERA_PRESETS = {
    # name: (width, height, fx, fy, cx, cy)
    "ycbv": (640, 480, 1066.778, 1067.487, 312.9869, 241.3109),
    "lmo": (640, 480, 572.4114, 573.57043, 325.2611, 242.04899),
}


def _check_range(key: str, rng: tuple, lo: float | None = None, hi: float | None = None) -> None:
    if rng[0] > rng[1]:
        raise ConfigError(key, list(rng), "range minimum exceeds its maximum")
    if lo is not None and rng[0] < lo:
        raise ConfigError(key, list(rng), f"must be >= {lo}")
    if hi is not None and rng[1] > hi:
        raise ConfigError(key, list(rng), f"must be <= {hi}")


@dataclass(frozen=True)
class ObjectsConfig:
    """Target objects: ``split`` is a named split of sim/data/splits.yaml, ``bop:<models dir>``
    or ``meshes:<folder>``; ``count`` objects per scene, drawn without replacement."""

    split: str = "ycbv"
    count: tuple[int, int] = (4, 8)
    face_budget: int = 3000

    def validate(self) -> None:
        _check_range("count", self.count, lo=1, hi=200)  # segmentation ids fit in 8 bits
        if self.face_budget < 100:
            raise ConfigError("face_budget", self.face_budget, "must be >= 100")


@dataclass(frozen=True)
class DistractorsConfig:
    """Objects from another split that occlude but are not ground-truth targets."""

    split: str | None = None
    count: tuple[int, int] = (0, 0)

    def validate(self) -> None:
        _check_range("count", self.count, lo=0, hi=50)
        if self.count[1] > 0 and not self.split:
            raise ConfigError("split", self.split, "distractors need a split when count > 0")


@dataclass(frozen=True)
class AppearanceConfig:
    """Per-scene, per-object jitter of the objects' fixed appearance (0 = none)."""

    hue_jitter: float = 0.0
    saturation_jitter: float = 0.0
    value_jitter: float = 0.0

    def validate(self) -> None:
        for k in ("hue_jitter", "saturation_jitter", "value_jitter"):
            v = getattr(self, k)
            if not 0.0 <= v <= 1.0:
                raise ConfigError(k, v, "must be in [0, 1]")


@dataclass(frozen=True)
class TableConfig:
    size_m: tuple[float, float] = (1.0, 0.8)
    textures: tuple[str, ...] = ("wood", "checker", "marble", "tiles", "noise", "fabric")
    kind: str = "slab"  # "plane" (a textured quad) or "slab" (a 4 cm thick table top)
    # printed-sheet patches over the texture: 40 x clutter of them (0: none; a texture shift
    # no pretraining scene has)
    clutter: float = 0.0

    def validate(self) -> None:
        if not 0.0 <= self.clutter <= 1.0:
            raise ConfigError("clutter", self.clutter, "must be in [0, 1]")
        if min(self.size_m) <= 0.1:
            raise ConfigError("size_m", list(self.size_m), "table sides must exceed 0.1 m")
        if not self.textures:
            raise ConfigError("textures", [], "needs at least one texture pattern")
        for t in self.textures:
            if t not in TABLE_PATTERNS:
                raise ConfigError(
                    "textures", t, f"unknown pattern; known: {', '.join(TABLE_PATTERNS)}"
                )
        if self.kind not in ("plane", "slab"):
            raise ConfigError("kind", self.kind, "must be 'plane' or 'slab'")


@dataclass(frozen=True)
class BackgroundConfig:
    kind: str = "room"  # "room" (textured floor and walls) or "color" (a flat background)
    textures: tuple[str, ...] = ("plain", "noise", "tiles", "marble")
    color: tuple[float, float, float] = (0.0, 0.0, 0.0)
    clutter: float = 0.0  # as table.clutter, over the floor and walls

    def validate(self) -> None:
        if not 0.0 <= self.clutter <= 1.0:
            raise ConfigError("clutter", self.clutter, "must be in [0, 1]")
        if self.kind not in ("room", "color"):
            raise ConfigError("kind", self.kind, "must be 'room' or 'color'")
        if self.kind == "room" and not self.textures:
            raise ConfigError("textures", [], "a room needs at least one texture pattern")
        if any(not 0.0 <= c <= 1.0 for c in self.color):
            raise ConfigError("color", list(self.color), "RGB values must lie in [0, 1]")
        for t in self.textures:
            if t not in TABLE_PATTERNS:
                raise ConfigError(
                    "textures", t, f"unknown pattern; known: {', '.join(TABLE_PATTERNS)}"
                )


@dataclass(frozen=True)
class PhysicsConfig:
    time_step_s: float = 1.0 / 240.0
    max_time_s: float = 6.0
    linear_velocity_threshold: float = 0.005  # m/s: below this (and the angular one) = at rest
    angular_velocity_threshold: float = 0.05  # rad/s
    drop_height_m: tuple[float, float] = (0.05, 0.35)
    drop_radius_m: float = 0.15  # objects start within this distance of the table centre
    lateral_friction: float = 0.6
    rolling_friction: float = 0.002
    spinning_friction: float = 0.002
    restitution: float = 0.1
    max_penetration_m: float = 0.004  # deeper contacts count as interpenetration
    density_kg_m3: float = 400.0

    def validate(self) -> None:
        for k in (
            "time_step_s",
            "max_time_s",
            "linear_velocity_threshold",
            "angular_velocity_threshold",
            "density_kg_m3",
            "max_penetration_m",
        ):
            if getattr(self, k) <= 0:
                raise ConfigError(k, getattr(self, k), "must be > 0")
        _check_range("drop_height_m", self.drop_height_m, lo=0.0)
        if self.drop_radius_m < 0:
            raise ConfigError("drop_radius_m", self.drop_radius_m, "must be >= 0")


@dataclass(frozen=True)
class CameraConfig:
    """Intrinsics (a preset, optionally overridden) and the camera path of each stream.

    ``trajectory``: a smooth arc around the pile, azimuth sweeping ``arc_deg`` over the stream
    while elevation and radius vary smoothly within their ranges (YCB-Video-like clips).
    ``random_views``: independent views on a shell (BlenderProc-like).
    """

    preset: str = "lmo"
    width: int | None = None
    height: int | None = None
    fx: float | None = None
    fy: float | None = None
    cx: float | None = None
    cy: float | None = None
    mode: str = "trajectory"
    radius_m: tuple[float, float] = (0.55, 0.9)
    elevation_deg: tuple[float, float] = (25.0, 65.0)
    arc_deg: tuple[float, float] = (60.0, 150.0)
    lookat_jitter_m: float = 0.03
    znear_m: float = 0.05
    zfar_m: float = 6.0

    def validate(self) -> None:
        if self.preset not in CAMERA_PRESETS:
            raise ConfigError("preset", self.preset, f"known presets: {', '.join(CAMERA_PRESETS)}")
        if self.mode not in ("trajectory", "random_views"):
            raise ConfigError("mode", self.mode, "must be 'trajectory' or 'random_views'")
        for k in ("width", "height", "fx", "fy"):
            v = getattr(self, k)
            if v is not None and v <= 0:
                raise ConfigError(k, v, "must be > 0")
        if not 0 < self.znear_m < self.zfar_m:
            raise ConfigError("znear_m", self.znear_m, f"must lie in (0, zfar_m={self.zfar_m})")
        w, h, *_ = self.intrinsics_values()
        for k, size in (("cx", w), ("cy", h)):
            v = getattr(self, k)
            if v is not None and not 0 <= v <= size:
                raise ConfigError(k, v, f"principal point must lie in the image [0, {size}]")
        # A camera at or below the table plane, or further than the far plane, never sees it.
        _check_range("elevation_deg", self.elevation_deg)
        if self.elevation_deg[0] <= 0 or self.elevation_deg[1] > 90:
            raise ConfigError(
                "elevation_deg",
                list(self.elevation_deg),
                "must lie in (0, 90] degrees or the camera never sees the table top",
            )
        _check_range("radius_m", self.radius_m)
        if self.radius_m[0] <= self.znear_m or self.radius_m[1] >= self.zfar_m:
            raise ConfigError(
                "radius_m",
                list(self.radius_m),
                f"must lie between znear_m ({self.znear_m}) and zfar_m ({self.zfar_m})",
            )
        _check_range("arc_deg", self.arc_deg, lo=0.0, hi=360.0)
        if self.lookat_jitter_m < 0:
            raise ConfigError("lookat_jitter_m", self.lookat_jitter_m, "must be >= 0")

    def intrinsics_values(self) -> tuple[int, int, float, float, float, float]:
        """(width, height, fx, fy, cx, cy). Overriding only width/height resizes the preset
        image: focal lengths and principal point scale with it (same field of view)."""
        w, h, fx, fy, cx, cy = CAMERA_PRESETS[self.preset]
        sx, sy = (self.width or w) / w, (self.height or h) / h
        return (
            self.width or w,
            self.height or h,
            self.fx if self.fx is not None else fx * sx,
            self.fy if self.fy is not None else fy * sy,
            self.cx if self.cx is not None else cx * sx,
            self.cy if self.cy is not None else cy * sy,
        )


@dataclass(frozen=True)
class LightingConfig:
    count: tuple[int, int] = (1, 3)
    intensity: tuple[float, float] = (2.0, 6.0)  # point-light intensity as seen from ~1 m
    color_jitter: float = 0.15  # max deviation of each RGB channel from white
    distance_m: tuple[float, float] = (0.8, 2.0)
    elevation_deg: tuple[float, float] = (30.0, 85.0)
    ambient: tuple[float, float] = (0.15, 0.45)
    # each light's colour temperature, kelvin, drawn in this range (a black body's colour,
    # brightest channel 1, times the jitter above); None: white before the jitter. Drawn from
    # its own generator: the scene's other draws are the same with it or without
    temperature_k: tuple[float, float] | None = None

    def validate(self) -> None:
        _check_range("count", self.count, lo=0, hi=4)  # pyrender shades with at most 4 point lights
        if self.temperature_k is not None:
            _check_range("temperature_k", self.temperature_k, lo=1000.0, hi=40000.0)
        _check_range("intensity", self.intensity, lo=0.0)
        _check_range("distance_m", self.distance_m, lo=0.05)
        _check_range("elevation_deg", self.elevation_deg, lo=-90.0, hi=90.0)
        _check_range("ambient", self.ambient, lo=0.0)
        if not 0.0 <= self.color_jitter <= 1.0:
            raise ConfigError("color_jitter", self.color_jitter, "must be in [0, 1]")


@dataclass(frozen=True)
class RenderConfig:
    # "pyrender": the fast rasteriser (default). "blenderproc": Cycles path tracing through
    # BlenderProc, in a worker process per generating process (the extra ossid-sim[photoreal];
    # sim.photoreal), with the same scene and pyrender's ground-truth masks
    backend: str = "pyrender"
    gl_platform: str = "egl"  # or "osmesa" (needs libosmesa6 and PyOpenGL >= 3.1.5)
    # "pbr": pyrender's PBR shader (bit-reproducible: tests/test_generate.py). "fast": our
    # Lambert + Blinn-Phong shader, ~7 ms/frame cheaper in the benchmark, but the first frame a
    # process renders may differ from run to run by one grey level on a few pixels (seen; cause
    # not found), so byte-identical datasets need "pbr".
    shading: str = "pbr"
    # blenderproc only: Cycles samples per pixel, denoiser ("none" or "intel":
    # OpenImageDenoise), CPU threads per Blender worker
    samples: int = 16
    denoiser: str = "none"
    threads: int = 1

    def validate(self) -> None:
        if self.backend in ("egl", "osmesa"):
            raise ConfigError(
                "backend",
                self.backend,
                "render.backend is the renderer now (pyrender or blenderproc); "
                f"the GL platform is render.gl_platform={self.backend}",
            )
        if self.backend not in ("pyrender", "blenderproc"):
            raise ConfigError("backend", self.backend, "must be 'pyrender' or 'blenderproc'")
        if self.gl_platform not in ("egl", "osmesa"):
            raise ConfigError("gl_platform", self.gl_platform, "must be 'egl' or 'osmesa'")
        if self.shading not in ("fast", "pbr"):
            raise ConfigError("shading", self.shading, "must be 'fast' or 'pbr'")
        if not 1 <= self.samples <= 4096:
            raise ConfigError("samples", self.samples, "must be in [1, 4096]")
        if self.denoiser not in ("none", "intel"):
            raise ConfigError("denoiser", self.denoiser, "must be 'none' or 'intel'")
        if not 1 <= self.threads <= 256:
            raise ConfigError("threads", self.threads, "must be in [1, 256]")


@dataclass(frozen=True)
class OutputConfig:
    split: str = "test"  # BOP split folder; "test*" splits also get test_targets_bop19.json
    depth_scale: float = 0.1  # depth PNG value * depth_scale = millimetres
    min_visib_fract: float = 0.1  # targets and COCO: instances less visible are ignored

    def validate(self) -> None:
        if not self.split or "/" in self.split or self.split.startswith("."):
            raise ConfigError("split", self.split, "must be a plain folder name")
        if self.depth_scale <= 0:
            raise ConfigError("depth_scale", self.depth_scale, "must be > 0")
        if not 0.0 <= self.min_visib_fract <= 1.0:
            raise ConfigError("min_visib_fract", self.min_visib_fract, "must be in [0, 1]")


@dataclass(frozen=True)
class GenerateConfig:
    name: str = "default"
    scenes: int = 2
    frames: int = 20  # frames per scene (stream length)
    seed: int = 0
    objects: ObjectsConfig = field(default_factory=ObjectsConfig)
    distractors: DistractorsConfig = field(default_factory=DistractorsConfig)
    appearance: AppearanceConfig = field(default_factory=AppearanceConfig)
    table: TableConfig = field(default_factory=TableConfig)
    background: BackgroundConfig = field(default_factory=BackgroundConfig)
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)
    camera: CameraConfig = field(default_factory=CameraConfig)
    lighting: LightingConfig = field(default_factory=LightingConfig)
    render: RenderConfig = field(default_factory=RenderConfig)
    sensor: SensorConfig = field(default_factory=SensorConfig)
    output: OutputConfig = field(default_factory=OutputConfig)

    def validate(self) -> None:
        if self.scenes < 1:
            raise ConfigError("scenes", self.scenes, "must be >= 1")
        if self.frames < 1:
            raise ConfigError("frames", self.frames, "must be >= 1")
        if self.seed < 0:
            raise ConfigError("seed", self.seed, "must be >= 0")
        max_mm = 65535 * self.output.depth_scale
        if self.camera.zfar_m * 1000 > max_mm:
            raise ConfigError(
                "output.depth_scale",
                self.output.depth_scale,
                f"16-bit depth PNGs then end at {max_mm / 1000:.2f} m, nearer than "
                f"camera.zfar_m = {self.camera.zfar_m}",
            )


#: settings added after datasets were made with this format, with the value that means "as
#: before": left out of a dataset's identity and folder key at that value, so the datasets
#: made before them keep resuming and experiments keep finding them
LATER_SETTINGS: dict[tuple[str, ...], object] = {
    ("lighting", "temperature_k"): None,
    ("table", "clutter"): 0.0,
    ("background", "clutter"): 0.0,
}


def identity_dict(cfg: GenerateConfig) -> dict:
    """``to_dict(cfg)`` less the :data:`LATER_SETTINGS` at their "as before" values."""
    d = to_dict(cfg)
    for path, value in LATER_SETTINGS.items():
        section = d
        for key in path[:-1]:
            section = section.get(key, {})
        if path[-1] in section and section[path[-1]] == value:
            del section[path[-1]]
    return d
