"""Scene generation on a Ray cluster (``ossid generate ... --backend ray``).

Each scene is one Ray task that calls the per-scene function of the local backend
(:func:`sim.generate.generate_scene`), so a scene's bytes do not depend on the backend, the
node or the order. Two ways for a scene to reach the dataset folder:

- ``shared_fs=False`` (default): the task writes the scene into a temporary folder on its own
  node and returns the files; the driver writes them into ``.tmp_<scene>_<pid>`` under the
  output and renames it. Works on any cluster; the driver writes every byte.
- ``shared_fs=True``: the task writes into the output folder itself, with the local backend's
  temp-then-rename rule; the folder must be the same path on every node (NFS, a mounted bucket).

Either way a scene folder appears only when complete. A task that raises or whose worker dies
is retried (``max_retries``); a scene still failing then is reported by its id after the other
scenes are finished, and the split index is not written (re-running resumes).

Ray is an optional dependency (``pip install 'ossid-sim[ray]'``), imported only here.
"""

from __future__ import annotations

import logging
import os
import shutil
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from sim.config import GenerateConfig
from sim.configlib import ConfigError
from sim.generate.identity import pid_alive, publish_scene, scene_dir
from sim.generate.local import SceneStats, generate_scene

log = logging.getLogger(__name__)

RAY_EXTRA_HINT = "the Ray backend needs Ray: pip install 'ossid-sim[ray]' (or pip install ray)"


class SceneTaskError(RuntimeError):
    """Scenes whose Ray tasks failed after every retry: ``failures`` maps scene id to cause."""

    def __init__(self, failures: dict[int, str]):
        self.failures = dict(sorted(failures.items()))
        lines = "; ".join(f"scene {sid}: {why}" for sid, why in self.failures.items())
        super().__init__(
            f"{len(self.failures)} scene(s) failed after all retries ({lines}); the other scenes "
            "are complete: re-run the same command to retry the failed ones"
        )


@dataclass(frozen=True)
class RayOptions:
    """How to reach Ray and run the scene tasks.

    ``address``: an existing cluster (``auto``, ``HOST:PORT`` or ``ray://HOST:10001``); ``None``
    starts a local instance for this call and stops it after. ``num_cpus``: CPUs of that local
    instance (how many scenes run at once), ``None`` for all. ``cpus_per_task``: CPUs reserved
    by each scene task; its renderer gets that many rasteriser threads.
    """

    address: str | None = None
    num_cpus: int | None = None
    shared_fs: bool = False
    max_retries: int = 2
    cpus_per_task: float = 1.0

    def __post_init__(self) -> None:
        if self.num_cpus is not None and self.num_cpus < 1:
            raise ValueError(f"num_cpus must be >= 1, got {self.num_cpus}")
        if self.max_retries < 0:
            raise ValueError(f"max_retries must be >= 0, got {self.max_retries}")
        if not self.cpus_per_task > 0:
            raise ValueError(f"cpus_per_task must be > 0, got {self.cpus_per_task}")
        local_cpus = self.num_cpus or os.cpu_count() or 1
        if self.address is None and self.cpus_per_task > local_cpus:
            # refused here, before any output exists; a cluster's nodes are checked on joining
            _refuse_cpus_per_task(self.cpus_per_task, local_cpus)


def import_ray():
    """The ``ray`` module, or an ImportError saying how to install it."""
    try:
        import ray
    except ImportError as err:
        raise ImportError(f"{RAY_EXTRA_HINT} ({err})") from None
    return ray


@dataclass
class SceneTaskResult:
    """What a scene task sends back: the scene's stats, its files (relative path -> bytes)
    unless it wrote them itself, and the seconds it spent (generation, packing)."""

    stats: object
    files: dict[str, bytes] | None
    scene_s: float
    pack_s: float


def pack_folder(folder: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()
    }


def unpack_scene(files: dict[str, bytes], final: Path) -> None:
    """Writes a scene's files into ``.tmp_<name>_<pid>`` beside ``final``, then renames it."""
    tmp = final.parent / f".tmp_{final.name}_{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    try:
        for rel, data in files.items():
            path = tmp / rel
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(data)
        publish_scene(tmp, final)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def remove_scene_leftovers(final: Path) -> None:
    """Removes ``.tmp_<scene>_*`` beside ``final``: half-written attempts of a scene whose task
    has ended (a worker killed mid-scene leaves one on a shared file system)."""
    for leftover in final.parent.glob(f".tmp_{final.name}_*"):
        shutil.rmtree(leftover, ignore_errors=True)


_TASK_DIR_PREFIX = "ossid-ray-scene-"


def _remove_dead_task_folders() -> None:
    """Removes this node's temp folders of scene tasks whose worker died mid-scene (named
    ``ossid-ray-scene-<pid>-*``; a killed process cannot clean up after itself)."""

    for folder in Path(tempfile.gettempdir()).glob(f"{_TASK_DIR_PREFIX}*-*"):
        pid = folder.name[len(_TASK_DIR_PREFIX) :].split("-", 1)[0]
        if pid.isdigit() and not pid_alive(int(pid)):
            shutil.rmtree(folder, ignore_errors=True)


def run_scene_task(
    cfg: GenerateConfig,
    root: str,
    scene_id: int,
    shared_fs: bool,
    env: dict[str, str],
    scene_fn: Callable,
) -> SceneTaskResult:
    """The body of one scene task, on a Ray worker."""
    for key, value in env.items():  # before the worker's first GL context is made
        os.environ.setdefault(key, value)

    t0 = time.perf_counter()
    if shared_fs:
        stats = scene_fn(cfg, Path(root), scene_id)
        return SceneTaskResult(stats, None, time.perf_counter() - t0, 0.0)
    _remove_dead_task_folders()
    with tempfile.TemporaryDirectory(prefix=f"{_TASK_DIR_PREFIX}{os.getpid()}-") as local:
        stats = scene_fn(cfg, Path(local), scene_id)
        t1 = time.perf_counter()
        files = pack_folder(scene_dir(Path(local), cfg, scene_id))
        return SceneTaskResult(stats, files, t1 - t0, time.perf_counter() - t1)


def _worker_env(opts: RayOptions) -> dict[str, str]:
    env = {"PYOPENGL_PLATFORM": os.environ.get("PYOPENGL_PLATFORM", "egl")}
    # llvmpipe starts a rasteriser thread per core in every worker: give it the task's CPUs.
    env["LP_NUM_THREADS"] = str(max(1, int(opts.cpus_per_task)))
    return env


def _describe(err: BaseException) -> str:
    cause = getattr(err, "cause", None)  # RayTaskError wraps the task's own exception
    err = cause if isinstance(cause, BaseException) else err
    text = str(err).strip().splitlines()
    return f"{type(err).__name__}: {text[-1] if text else ''}"[:300]


def _refuse_cpus_per_task(cpus_per_task: float, largest: float):
    raise ConfigError(
        "--ray-cpus-per-task",
        cpus_per_task,
        f"no Ray node has that many CPUs (the largest has {largest:g})",
    )


def _check_feasible(ray, opts: RayOptions) -> None:
    """A task asking for more CPUs than any node has would wait forever: refuse it."""
    largest = max(
        (n["Resources"].get("CPU", 0.0) for n in ray.nodes() if n.get("Alive")), default=0.0
    )
    if opts.cpus_per_task > largest:
        _refuse_cpus_per_task(opts.cpus_per_task, largest)


class RaySession:
    """Connects to (or starts) Ray for a ``with`` block; leaves a caller's Ray as it found it."""

    def __init__(self, opts: RayOptions):
        self.opts = opts
        self.ray = import_ray()
        self.owned = False
        self.init_s = 0.0

    def __enter__(self):
        ray = self.ray
        if not ray.is_initialized():
            t0 = time.perf_counter()
            if self.opts.address:
                ray.init(address=self.opts.address, logging_level=logging.WARNING)
            else:
                ray.init(
                    address="local",  # a new private instance, even if a cluster runs here
                    num_cpus=self.opts.num_cpus,
                    include_dashboard=False,
                    logging_level=logging.WARNING,
                )
            self.owned = True
            self.init_s = time.perf_counter() - t0
        return self

    def __exit__(self, *exc) -> None:
        if self.owned:
            self.ray.shutdown()


def generate_scenes_ray(
    cfg: GenerateConfig,
    root: Path,
    scene_ids: list[int],
    opts: RayOptions,
    on_scene_done: Callable | None = None,
    scene_fn: Callable | None = None,
) -> list:
    """Generates ``scene_ids`` of ``cfg`` into ``root`` (already prepared) as Ray tasks.

    ``on_scene_done(stats)`` is called in the driver as each task finishes (in completion
    order). ``scene_fn(cfg, root, scene_id) -> SceneStats`` defaults to the local backend's
    :func:`~sim.generate.generate_scene` (tests pass a failing one). Raises
    :class:`SceneTaskError` naming the scenes that failed after every retry.
    """

    scene_fn = scene_fn or generate_scene
    stats: list = []
    todo = []
    for sid in scene_ids:  # the resume rule, applied before anything is scheduled
        if scene_dir(root, cfg, sid).is_dir():
            stats.append(SceneStats(sid, skipped=True))
            if on_scene_done:
                on_scene_done(stats[-1])
        else:
            todo.append(sid)
    if not todo:
        return stats
    with RaySession(opts) as session:
        ray = session.ray
        _check_feasible(ray, opts)
        task = ray.remote(
            num_cpus=opts.cpus_per_task, max_retries=opts.max_retries, retry_exceptions=True
        )(run_scene_task)
        cfg_ref = ray.put(cfg)
        env = _worker_env(opts)
        pending = {
            task.remote(cfg_ref, str(root.resolve()), sid, opts.shared_fs, env, scene_fn): sid
            for sid in todo
        }
        failures: dict[int, str] = {}
        try:
            while pending:
                ready, _ = ray.wait(list(pending), num_returns=1)
                sid = pending.pop(ready[0])
                try:
                    result: SceneTaskResult = ray.get(ready[0])
                except Exception as err:  # after every retry
                    failures[sid] = _describe(err)
                    log.error("scene %d failed after %d retries: %s", sid, opts.max_retries, err)
                    continue
                finally:
                    if opts.shared_fs:
                        remove_scene_leftovers(scene_dir(root, cfg, sid))
                t0 = time.perf_counter()
                if result.files is not None:
                    unpack_scene(result.files, scene_dir(root, cfg, sid))
                elif not scene_dir(root, cfg, sid).is_dir():
                    failures[sid] = (
                        f"written by its task but not visible here under {root}: "
                        "is --out on a file system shared by every node (--shared-fs)?"
                    )
                    continue
                s = result.stats
                s.ray = {  # where the scene's time went, for benchmarks
                    "scene_s": result.scene_s,
                    "pack_s": result.pack_s,
                    "unpack_s": time.perf_counter() - t0,
                    "bytes": sum(len(b) for b in (result.files or {}).values()),
                }
                stats.append(s)
                if on_scene_done:
                    on_scene_done(s)
        except BaseException:
            for ref in pending:
                ray.cancel(ref, force=True)
            raise
    if failures:
        raise SceneTaskError(failures)
    return stats
