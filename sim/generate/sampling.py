"""Scene sampling: a config and a scene id -> a scene as plain data (objects, environment,
camera path), settled by the physics adapter."""

from __future__ import annotations

import logging
from dataclasses import asdict

import numpy as np

from sim.assets import AssetError, ObjectAsset, load_object
from sim.cameras import camera_poses, intrinsics_from_config
from sim.config import GenerateConfig
from sim.configlib import ConfigError
from sim.physics import SettleError, drop_poses, settle
from sim.splits import resolve_split
from sim.types import Environment, Light, Scene, SceneObject

log = logging.getLogger(__name__)


def _split_names(spec: str, key: str) -> list[str]:
    try:
        return resolve_split(spec)
    except (KeyError, FileNotFoundError, AssetError) as err:
        raise ConfigError(key, spec, str(err).strip("'\"")) from None


def object_table(cfg: GenerateConfig) -> tuple[list[str], list[str]]:
    """(target names in obj_id order, distractor names). obj_id = index + 1."""
    targets = _split_names(cfg.objects.split, "objects.split")
    distractors = (
        _split_names(cfg.distractors.split, "distractors.split") if cfg.distractors.split else []
    )
    overlap = set(targets) & set(distractors)
    if overlap:
        raise ConfigError(
            "distractors.split",
            cfg.distractors.split,
            f"shares objects with objects.split: {sorted(overlap)[:3]}",
        )
    if cfg.objects.count[0] > len(targets):
        raise ConfigError(
            "objects.count",
            list(cfg.objects.count),
            f"split '{cfg.objects.split}' has only {len(targets)} objects",
        )
    return targets, distractors


def blackbody_rgb(temperature_k: float) -> np.ndarray:
    """(3,) float RGB in [0, 1] of a black body at ``temperature_k`` kelvin (1000-40000), its
    brightest channel 1: Tanner Helland's fit to the CIE 1964 10-degree colour matching
    functions (about 1% off; 6600 K is white, lower is warmer, higher bluer)."""
    t = float(temperature_k) / 100.0
    if t <= 66.0:
        r = 255.0
        g = 99.4708025861 * np.log(t) - 161.1195681661
        b = 0.0 if t <= 19.0 else 138.5177312231 * np.log(t - 10.0) - 305.0447927307
    else:
        r = 329.698727446 * (t - 60.0) ** -0.1332047592
        g = 288.1221695283 * (t - 60.0) ** -0.0755148492
        b = 255.0
    rgb = np.clip(np.array([r, g, b], float), 0.0, 255.0) / 255.0
    return rgb / rgb.max()


def _sample_environment(
    cfg: GenerateConfig, rng: np.random.Generator, rng_tint: np.random.Generator | None = None
) -> Environment:
    """The lights, textures and ambient of a scene from ``rng``; the lights' colour
    temperatures (``lighting.temperature_k``) from ``rng_tint``, so they change no other draw."""
    lc = cfg.lighting
    lights = []
    for _ in range(int(rng.integers(lc.count[0], lc.count[1] + 1))):
        d = rng.uniform(*lc.distance_m)
        el, az = np.deg2rad(rng.uniform(*lc.elevation_deg)), rng.uniform(0, 2 * np.pi)
        pos = d * np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
        rgb = 1.0 - lc.color_jitter * rng.random(3)
        if lc.temperature_k is not None:
            if rng_tint is None:
                raise ValueError("lighting.temperature_k needs the tint generator (rng_tint)")
            rgb = rgb * blackbody_rgb(rng_tint.uniform(*lc.temperature_k))
        color = tuple(float(c) for c in rgb)
        # Intensities are given as seen at ~1 m: scale by the squared distance.
        lights.append(
            Light(
                "point",
                tuple(float(v) for v in pos),
                color,
                float(rng.uniform(*lc.intensity) * d * d),
            )
        )
    bg = cfg.background
    return Environment(
        table_size_m=cfg.table.size_m,
        table_texture=(str(rng.choice(cfg.table.textures)), int(rng.integers(2**31))),
        table_kind=cfg.table.kind,
        background=bg.kind,
        background_texture=(str(rng.choice(bg.textures)), int(rng.integers(2**31))),
        background_color=bg.color,
        ambient=float(rng.uniform(*lc.ambient)),
        lights=tuple(lights),
        table_clutter=float(cfg.table.clutter),
        background_clutter=float(bg.clutter),
    )


def build_scene(
    cfg: GenerateConfig,
    scene_id: int,
    targets: list[str],
    distractors: list[str],
    n_frames: int | None = None,
) -> tuple[Scene, list[ObjectAsset]]:
    """Samples and settles scene ``scene_id``: objects, environment and camera path."""
    seq = np.random.SeedSequence([cfg.seed, scene_id])
    # (a fifth child leaves the first four as they were: SeedSequence children are indexed)
    rng_objects, rng_env, rng_camera, _rng_sensor, rng_tint = (
        np.random.default_rng(s) for s in seq.spawn(5)
    )
    n_frames = cfg.frames if n_frames is None else n_frames
    for attempt in range(5):  # a drop can lose every object off the table; retry a few times
        n = int(rng_objects.integers(cfg.objects.count[0], cfg.objects.count[1] + 1))
        chosen = sorted(rng_objects.choice(len(targets), size=min(n, len(targets)), replace=False))
        objects = [SceneObject(targets[i], int(i) + 1, np.eye(4)) for i in chosen]
        if distractors:
            nd = int(rng_objects.integers(cfg.distractors.count[0], cfg.distractors.count[1] + 1))
            picks = sorted(
                rng_objects.choice(len(distractors), size=min(nd, len(distractors)), replace=False)
            )
            objects += [
                SceneObject(distractors[i], int(i) + 1, np.eye(4), is_distractor=True)
                for i in picks
            ]
        assets = [
            load_object(o.name, cfg.objects.face_budget, cfg.physics.density_kg_m3) for o in objects
        ]
        ap = cfg.appearance
        for o, T in zip(objects, drop_poses(assets, cfg.physics, rng_objects)):
            o.T_world_obj = T
            o.hsv_shift = tuple(
                float(v)
                for v in rng_objects.uniform(-1, 1, 3)
                * np.array([ap.hue_jitter, ap.saturation_jitter, ap.value_jitter])
            )
        try:
            kept, stats = settle(objects, assets, cfg.physics, cfg.table.size_m)
        except SettleError as err:
            log.warning("scene %d: %s (attempt %d); dropping again", scene_id, err, attempt)
            continue
        if any(not o.is_distractor for o in kept):
            break
        log.warning(
            "scene %d: every target left the table (attempt %d); dropping again", scene_id, attempt
        )
    else:
        raise RuntimeError(f"scene {scene_id}: no drop in 5 settled with a target on the table")
    by_name = {a.name: a for a in assets}
    kept_assets = [by_name[o.name] for o in kept]
    env = _sample_environment(cfg, rng_env, rng_tint)
    centre = np.mean([o.T_world_obj[:3, 3] for o in kept], axis=0)
    scene = Scene(
        scene_id=scene_id,
        seed=cfg.seed,
        intrinsics=intrinsics_from_config(cfg.camera),
        objects=kept,
        environment=env,
        removed=stats.removed,
        physics_steps=stats.steps,
        T_world_cams=camera_poses(cfg.camera, centre, n_frames, rng_camera),
    )
    return scene, kept_assets


def scene_record(scene: Scene) -> dict:
    """What the scene was made of (our extension, ``scene_sim.json``)."""
    return {
        "scene_id": scene.scene_id,
        "seed": scene.seed,
        "objects": [
            {
                "name": o.name,
                "obj_id": o.obj_id,
                "is_distractor": o.is_distractor,
                "hsv_shift": list(o.hsv_shift),
                "T_world_obj": [float(v) for v in o.T_world_obj.reshape(-1)],
            }
            for o in scene.objects
        ],
        "removed": [{"name": n, "reason": r} for n, r in scene.removed],
        "environment": asdict(scene.environment),
        "physics_steps": scene.physics_steps,
    }
