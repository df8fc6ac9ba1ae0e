"""Local generation of scenes: a scene (plain data, :mod:`sim.generate.sampling`) -> renderer
-> sensor -> BOP writer, in this process or a pool of spawned processes.

Each scene is independent and seeded by ``(seed, scene_id)``, so scenes can be made in any
order and in parallel processes with byte-identical results. A scene is written to a hidden
temporary folder and renamed when complete; re-running skips complete scenes.
"""

from __future__ import annotations

import logging
import multiprocessing as mp
import multiprocessing.util as mp_util
import os
import shutil
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sim.assets import ObjectAsset
from sim.bop import SceneWriter
from sim.cameras import intrinsics_from_config
from sim.config import GenerateConfig
from sim.generate.identity import publish_scene, scene_dir
from sim.generate.sampling import build_scene, object_table, scene_record
from sim.photoreal import BlenderRenderer, BlenderSettings
from sim.render import Renderer
from sim.sensor import apply_sensor
from sim.transforms import invert_T
from sim.types import Frame, InstanceGT, Scene

log = logging.getLogger(__name__)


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


_RENDERERS: dict = {}


def close_renderers() -> None:
    """Closes this process's kept renderers (at exit: before multiprocessing terminates the
    Blender workers, so they end cleanly)."""
    for r in _RENDERERS.values():
        r.close()
    _RENDERERS.clear()


# runs at exit before multiprocessing stops daemonic child processes (exit priority >= 0)
mp_util.Finalize(None, close_renderers, exitpriority=10)


def _renderer_for(cfg: GenerateConfig):
    """This process's renderer for ``cfg`` (kept across scenes; a new one when the camera or
    the render settings change)."""
    intr = intrinsics_from_config(cfg.camera)
    key = (
        intr.width,
        intr.height,
        tuple(intr.K.reshape(-1)),
        cfg.render,
        cfg.camera.znear_m,
        cfg.camera.zfar_m,
    )
    if key not in _RENDERERS:
        close_renderers()
        if cfg.render.backend == "blenderproc":
            settings = BlenderSettings(cfg.render.samples, cfg.render.denoiser, cfg.render.threads)
            _RENDERERS[key] = BlenderRenderer(
                intr, settings, cfg.camera.znear_m, cfg.camera.zfar_m, cfg.render.gl_platform
            )
        else:
            _RENDERERS[key] = Renderer(
                intr,
                cfg.render.gl_platform,
                cfg.camera.znear_m,
                cfg.camera.zfar_m,
                shading=cfg.render.shading,
            )
    return _RENDERERS[key]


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


def _worker_init(rasteriser_threads: int) -> None:
    logging.basicConfig(level=logging.WARNING)
    # llvmpipe starts one rasteriser thread per core in every process; with several workers
    # that oversubscribes the CPU. Split the cores instead (unless the user chose).
    os.environ.setdefault("LP_NUM_THREADS", str(rasteriser_threads))


def _worker(args) -> SceneStats:
    cfg, root, scene_id = args
    return generate_scene(cfg, Path(root), scene_id)


def generate_scenes_local(
    cfg: GenerateConfig,
    root: Path,
    ids: list[int],
    workers: int = 1,
    on_scene_done: Callable[[SceneStats], None] | None = None,
) -> list[SceneStats]:
    """Makes scenes ``ids`` into ``root`` in this process (``workers`` <= 1) or a pool of
    ``workers`` spawned processes; returns their stats in completion order."""
    stats: list[SceneStats] = []
    if workers <= 1:
        for sid in ids:
            s = generate_scene(cfg, root, sid)
            stats.append(s)
            if on_scene_done:
                on_scene_done(s)
        return stats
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
    return stats
