"""Dataset generation: config -> scenes (plain data) -> physics -> renderer -> BOP writer.

Each scene is independent and seeded by ``(seed, scene_id)``, so scenes can be made in any
order and in parallel processes with byte-identical results. A scene is written to a hidden
temporary folder and renamed when complete; re-running skips complete scenes.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from sim.assets import ASSET_VERSION, AssetError, ObjectAsset, load_object
from sim.bop_writer import (
    ModelRecord,
    SceneWriter,
    write_camera_json,
    write_json,
    write_models,
    write_split_index,
)
from sim.cameras import camera_poses, intrinsics_from_config
from sim.config import GenerateConfig
from sim.configlib import ConfigError, to_dict
from sim.physics import SettleError, drop_poses, settle
from sim.sensor import apply_sensor
from sim.splits import resolve_split
from sim.transforms import invert_T
from sim.types import Environment, Frame, InstanceGT, Light, Scene, SceneObject

log = logging.getLogger(__name__)

DATASET_FILE = "ossid_dataset.json"
FORMAT_VERSION = 1


class DatasetMismatchError(ValueError):
    """The output folder already holds a different dataset."""


@dataclass
class SceneStats:
    """Timings of one scene: physics once, then per frame (milliseconds)."""

    scene_id: int
    frames: int = 0
    physics_s: float = 0.0
    render_ms: list[float] = field(default_factory=list)
    sensor_ms: list[float] = field(default_factory=list)
    write_ms: list[float] = field(default_factory=list)
    removed: int = 0
    skipped: bool = False
    ray: dict | None = None  # Ray backend: seconds in the task, packing, writing; bytes moved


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


def _sample_environment(cfg: GenerateConfig, rng: np.random.Generator) -> Environment:
    lc = cfg.lighting
    lights = []
    for _ in range(int(rng.integers(lc.count[0], lc.count[1] + 1))):
        d = rng.uniform(*lc.distance_m)
        el, az = np.deg2rad(rng.uniform(*lc.elevation_deg)), rng.uniform(0, 2 * np.pi)
        pos = d * np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
        color = tuple(float(c) for c in 1.0 - lc.color_jitter * rng.random(3))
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
    rng_objects, rng_env, rng_camera, _rng_sensor = (np.random.default_rng(s) for s in seq.spawn(4))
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
    env = _sample_environment(cfg, rng_env)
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


def render_frames(
    scene: Scene,
    assets: list[ObjectAsset],
    renderer,
    cfg: GenerateConfig,
    timings: dict | None = None,
):
    """Yields the :class:`Frame` of each camera pose (sensor model applied)."""
    seq = np.random.SeedSequence([cfg.seed, scene.scene_id])
    rng_sensor = np.random.default_rng(seq.spawn(4)[3])
    renderer.set_scene(scene.objects, assets, scene.environment)
    K = scene.intrinsics.K
    for im_id, T_world_cam in enumerate(scene.T_world_cams):
        t0 = time.perf_counter()
        out = renderer.render(T_world_cam)
        t1 = time.perf_counter()
        rgb, depth_m = apply_sensor(out.rgb, out.depth_m, K, cfg.sensor, rng_sensor)
        t2 = time.perf_counter()
        if timings is not None:
            timings.setdefault("render_ms", []).append((t1 - t0) * 1e3)
            timings.setdefault("sensor_ms", []).append((t2 - t1) * 1e3)
        T_cam_world = invert_T(T_world_cam)
        instances = [
            InstanceGT(
                o.name,
                o.obj_id,
                T_cam_world @ o.T_world_obj,
                m,
                mv,
                o.is_distractor,
                px_count_all=n,
                bbox_obj=box,
            )
            for o, m, mv, n, box in zip(
                scene.objects, out.masks, out.masks_visib, out.silhouette_px, out.silhouette_bbox
            )
        ]
        yield Frame(
            im_id=im_id,
            rgb=rgb,
            depth_m=depth_m,
            K=K.copy(),
            T_world_cam=T_world_cam,
            instances=instances,
        )


def scene_dir(root: Path, cfg: GenerateConfig, scene_id: int) -> Path:
    return Path(root) / cfg.output.split / f"{scene_id:06d}"


_RENDERERS: dict = {}


def _renderer_for(cfg: GenerateConfig):
    from sim.render import Renderer

    intr = intrinsics_from_config(cfg.camera)
    key = (
        intr.width,
        intr.height,
        tuple(intr.K.reshape(-1)),
        cfg.render.backend,
        cfg.render.shading,
        cfg.camera.znear_m,
        cfg.camera.zfar_m,
    )
    if key not in _RENDERERS:
        for r in _RENDERERS.values():
            r.close()
        _RENDERERS.clear()
        _RENDERERS[key] = Renderer(
            intr,
            cfg.render.backend,
            cfg.camera.znear_m,
            cfg.camera.zfar_m,
            shading=cfg.render.shading,
        )
    return _RENDERERS[key]


def publish_scene(tmp: Path, final: Path) -> None:
    """Renames a complete scene folder ``tmp`` to ``final``. If another process made the same
    scene meanwhile (same config and seed, so the same bytes), its copy is kept."""
    try:
        os.replace(tmp, final)
    except OSError:
        if not final.is_dir():
            raise
        log.info("%s was completed by another process", final)


def generate_scene(cfg: GenerateConfig, root: Path, scene_id: int) -> SceneStats:
    """Makes and writes one complete scene (skipped if already complete)."""
    final = scene_dir(root, cfg, scene_id)
    if final.is_dir():
        return SceneStats(scene_id, skipped=True)
    targets, distractors = object_table(cfg)
    t0 = time.perf_counter()
    scene, assets = build_scene(cfg, scene_id, targets, distractors)
    physics_s = time.perf_counter() - t0
    tmp = final.parent / f".tmp_{scene_id:06d}_{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    writer = SceneWriter(tmp, depth_scale=cfg.output.depth_scale)
    timings: dict = {}
    write_ms = []
    try:
        for frame in render_frames(scene, assets, _renderer_for(cfg), cfg, timings):
            tw = time.perf_counter()
            writer.add_frame(frame)
            write_ms.append((time.perf_counter() - tw) * 1e3)
        writer.finish({"scene_sim.json": scene_record(scene)})
        publish_scene(tmp, final)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return SceneStats(
        scene_id,
        len(scene.T_world_cams),
        physics_s,
        timings.get("render_ms", []),
        timings.get("sensor_ms", []),
        write_ms,
        len(scene.removed),
    )


def _dataset_identity(cfg: GenerateConfig) -> dict:
    """What must match for a folder to be resumed or extended: the config (but the scene
    count), the resolved objects, and the versions of the format and of asset processing."""
    d = to_dict(cfg)
    d.pop("scenes")  # a dataset may be extended with more scenes
    targets, distractors = object_table(cfg)
    d["resolved_objects"] = {"targets": targets, "distractors": distractors}
    d["versions"] = {"format": FORMAT_VERSION, "assets": ASSET_VERSION}
    return d


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _remove_stale_tmp(folder: Path) -> None:
    """Removes partial scenes of killed runs (``.tmp_<scene>_<pid>`` whose process is gone),
    leaving those of a run that is still writing into the same folder."""
    for leftover in folder.glob(".tmp_*"):
        pid = leftover.name.rsplit("_", 1)[-1]
        if pid.isdigit() and int(pid) != os.getpid() and _pid_alive(int(pid)):
            continue
        shutil.rmtree(leftover, ignore_errors=True)


def prepare_root(cfg: GenerateConfig, root: Path) -> None:
    """Checks or writes the dataset-level files: identity, camera.json, models/."""
    root = Path(root)
    ident_file = root / DATASET_FILE
    if ident_file.exists():
        try:
            existing = json.loads(ident_file.read_text())
        except (OSError, json.JSONDecodeError) as err:
            raise DatasetMismatchError(
                f"{ident_file}: unreadable ({err}); not overwriting"
            ) from None
        if existing.get("config_identity") != _dataset_identity(cfg):
            old, new = existing.get("config_identity", {}), _dataset_identity(cfg)
            diff = sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))
            raise DatasetMismatchError(
                f"{root} holds a different dataset (differs in: {', '.join(diff)}); "
                "choose another --out or delete it"
            )
    elif root.exists() and any(not p.name.startswith(".") for p in root.iterdir()):
        # (hidden entries are our own temporary files from a run killed before this point)
        raise DatasetMismatchError(
            f"{root} is not empty and holds no {DATASET_FILE}: not an "
            "ossid-sim dataset; choose another --out"
        )
    targets, distractors = object_table(cfg)
    # Load (and so validate) every object before anything is written: a missing or unreadable
    # mesh must fail here, leaving no half-made dataset behind.
    assets = [
        load_object(name, cfg.objects.face_budget, cfg.physics.density_kg_m3) for name in targets
    ]
    for name in distractors:
        load_object(name, cfg.objects.face_budget, cfg.physics.density_kg_m3)
    root.mkdir(parents=True, exist_ok=True)
    if not ident_file.exists():  # first, so a killed run is still recognised as this dataset
        payload = {
            "format_version": FORMAT_VERSION,
            "seed": cfg.seed,
            "config": to_dict(cfg),
            "config_identity": _dataset_identity(cfg),
            "objects": {str(i + 1): n for i, n in enumerate(targets)},
        }
        write_json(ident_file, payload)
    if not (root / "models" / "models_info.json").exists():
        tmp = root / f".tmp_models_{os.getpid()}"
        _remove_stale_tmp(root)
        records = [
            ModelRecord(
                obj_id=i + 1,
                name=a.name,
                vertices_m=a.vertices,
                faces=a.faces,
                vertex_colors=a.vertex_colors(),
                symmetries_continuous=a.symmetries_continuous,
            )
            for i, a in enumerate(assets)
        ]
        write_models(tmp, records)
        shutil.rmtree(root / "models", ignore_errors=True)
        os.replace(tmp / "models", root / "models")
        shutil.rmtree(tmp, ignore_errors=True)
    intr = intrinsics_from_config(cfg.camera)
    write_camera_json(root, intr.K, intr.width, intr.height, cfg.output.depth_scale)
    split_dir = root / cfg.output.split
    split_dir.mkdir(exist_ok=True)
    _remove_stale_tmp(split_dir)


def _worker_init(rasteriser_threads: int) -> None:
    logging.basicConfig(level=logging.WARNING)
    # llvmpipe starts one rasteriser thread per core in every process; with several workers
    # that oversubscribes the CPU. Split the cores instead (unless the user chose).
    os.environ.setdefault("LP_NUM_THREADS", str(rasteriser_threads))


def _worker(args) -> SceneStats:
    cfg, root, scene_id = args
    return generate_scene(cfg, Path(root), scene_id)


def generate(
    cfg: GenerateConfig,
    root: str | Path,
    workers: int = 1,
    on_scene_done: Callable[[SceneStats], None] | None = None,
    ray_options=None,
) -> list[SceneStats]:
    """Generates ``cfg.scenes`` scenes into BOP dataset ``root`` (resuming), then the split index.

    ``workers`` local processes, or, given ``ray_options`` (:class:`sim.generate_ray.RayOptions`),
    one Ray task per scene; every backend writes the same bytes."""
    root = Path(root)
    prepare_root(cfg, root)
    write_json(root / "ossid_config_resolved.json", {"seed": cfg.seed, "config": to_dict(cfg)})
    ids = list(range(cfg.scenes))
    stats: list[SceneStats] = []
    if ray_options is not None:
        from sim.generate_ray import generate_scenes_ray

        stats = generate_scenes_ray(cfg, root, ids, ray_options, on_scene_done)
    elif workers <= 1:
        for sid in ids:
            s = generate_scene(cfg, root, sid)
            stats.append(s)
            if on_scene_done:
                on_scene_done(s)
    else:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor, as_completed

        # spawn, not fork: each worker must create its own GL context from scratch.
        threads = max(1, (os.cpu_count() or 1) // workers)
        with ProcessPoolExecutor(
            max_workers=workers,
            mp_context=mp.get_context("spawn"),
            initializer=_worker_init,
            initargs=(threads,),
        ) as pool:
            futures = [pool.submit(_worker, (cfg, str(root), sid)) for sid in ids]
            try:
                for fut in as_completed(futures):
                    s = fut.result()
                    stats.append(s)
                    if on_scene_done:
                        on_scene_done(s)
            except BaseException:
                pool.shutdown(wait=True, cancel_futures=True)  # stop queued scenes at once
                raise
    write_split_index(root, cfg.output.split, cfg.output.min_visib_fract)
    return sorted(stats, key=lambda s: s.scene_id)
