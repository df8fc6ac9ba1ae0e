"""Running an experiment (:mod:`ossid.experiment.config`): its stream datasets, then one
task per (stream, variant, settings), locally or as Ray tasks, resumed after a kill.

Layout under the experiment's folder::

    experiment_resolved.json    the experiment, every cell's resolved configs, the seeds
    data/DATA_ID/               one dataset per distinct (scene config, seed) (ossid generate)
    runs/DATA_ID/VARIANT-KEY/   one variant under one settings key (ossid adapt's outputs)
    runs/DATA_ID/pose_cache/    pose searches shared by the variants of the stream
    results.json, results.md, PLOTS

A task's key is :func:`ossid.experiment.variant_key`: cells whose settings a variant does not
read share its run (the baseline runs once per stream in an experiment on the oracle's label
noise). A finished task (its ``metrics.json`` holds its key) is not run again; a killed one
resumes from its checkpoint; a killed generation resumes as ``ossid generate`` does.

Both backends run every task with ``threads_per_task`` threads in each of torch, numba, Open3D
and llvmpipe (:mod:`ossid.common.threads`; local workers start with OpenMP, MKL, OpenBLAS and
numba's pools at that count too), so they compute the same numbers (a reduction over another
thread count differs in its last bits, which can reorder two detections) and two workers do
not run more threads than they were given.
"""

from __future__ import annotations

import json
import logging
import multiprocessing as mp
import os
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from dataclasses import asdict, dataclass, replace
from pathlib import Path

from ossid.common.threads import CHILD_ENV, children_at, restore_threads, set_threads, thread_counts
from ossid.experiment.config import Experiment, data_id
from ossid.run import (
    RunConfig,
    adapt_variant,
    check_inputs,
    evaluate_variant,
    snapshot_curve,
    variant_key,
    variant_stream,
    write_variant_outputs,
)
from sim.atomic import atomic_write_text
from sim.config import GenerateConfig
from sim.configlib import to_dict
from sim.generate import RaySession, generate

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class StreamTask:
    """Generate one stream dataset into ``data``."""

    data: str
    scene: GenerateConfig


@dataclass(frozen=True)
class VariantTask:
    """Run one variant of ``run`` (its ``data`` one stream) into ``run_dir/VARIANT-KEY``."""

    run: RunConfig
    variant: str
    run_dir: str
    key: str

    @property
    def out(self) -> Path:
        return Path(self.run_dir) / f"{self.variant}-{self.key}"


@contextmanager
def threads_restored():
    """Leaves this process's thread settings as it found them (tasks run in the caller's
    process with one local worker)."""
    counts = thread_counts()
    try:
        yield
    finally:
        restore_threads(counts)


def run_stream_task(task: StreamTask, threads: int) -> str:
    """Generates (or completes) one stream dataset; returns its folder."""
    set_threads(threads)
    generate(task.scene, task.data)
    return task.data


def summary_of(m: dict) -> dict:
    """The figures an experiment aggregates, from a variant's ``metrics.json``."""
    rounds = m.get("label_rounds") or []
    n = sum(r["labels"] for r in rounds)
    ok = sum(r["labels"] * r["precision"] / 100.0 for r in rounds if r["labels"])
    return {
        "det_map50": m["det_map50"],
        "seg_miou": m["seg_miou"],
        "pose_ar": m["pose_ar"],
        "pose_det_ap": m.get("pose_det_ap", float("nan")),
        "ms_per_frame": m["ms_per_frame"],
        # the parts of the time per frame: pose search (the crop's saving), detector, and the
        # paper's split of them: inference (detector + pose) against training (the rounds)
        "pose_ms_per_frame": m["ms_breakdown"]["pose"],
        "detector_ms_per_frame": m["ms_breakdown"]["detector"],
        "inference_ms_per_frame": m["ms_breakdown"]["detector"] + m["ms_breakdown"]["pose"],
        "training_ms_per_frame": m["ms_breakdown"]["finetune"],
        "labels": m["labels"],
        "label_precision": 100.0 * ok / n if n else float("nan"),
        "rounds": m["rounds"],
        # the presence stage: queries judged absent and skipped, and of those the ones of an
        # object the frame shows (wrong skips; ground truth, in evaluation only)
        "skipped": sum((m.get("presence") or {}).get("absent", {}).values()),
        "skipped_shown": (m.get("presence") or {}).get("absent", {}).get("shown", 0),
        "targets": m["targets"],
        "frames": m["frames"],
        "wall_s": m["wall_s"],
        # what the streams-pooled figures recompute from (ossid.experiment.pooled); not
        # written to results.json
        "_det_units": m.get("det_units"),
        "_pose_det_units": m.get("pose_det_units"),
    }


def run_variant_task(task: VariantTask, threads: int, progress=None) -> dict:
    """Runs (or resumes, or finds finished) one variant task; returns :func:`summary_of` its
    metrics. ``progress(done, total)`` after each target (in this process only)."""
    done = task.out / "metrics.json"
    if done.is_file():
        m = json.loads(done.read_text())
        if m.get("settings_key") == task.key:
            return summary_of(m)
    set_threads(threads)
    res = adapt_variant(task.run, task.variant, task.out, progress, task.key)
    write_variant_outputs(task.out, res)
    m = evaluate_variant(task.run, task.out, res)
    m.pop("score_vs_error")
    if task.variant != "zephyr" and task.run.snapshot_curve:
        m["map_curve"] = snapshot_curve(task.run, task.out)
    m["settings_key"] = task.key
    atomic_write_text(done, json.dumps(m, indent=1, default=float))
    return summary_of(m)


def stream_tasks(exp: Experiment, out: Path) -> dict[str, StreamTask]:
    """Every distinct stream dataset of the experiment, by folder."""
    tasks = {}
    for cell in exp.cells:
        for seed in exp.seeds():
            scene = cell.scene_for(seed)
            folder = str(out / "data" / data_id(scene))
            tasks.setdefault(folder, StreamTask(folder, scene))
    return tasks


def variant_tasks(exp: Experiment, out: Path) -> tuple[dict[tuple, VariantTask], dict]:
    """Every distinct variant task (the streams generated) and, per cell, stream and
    variant, the task that answers it: ``(tasks, plan)`` with ``plan[cell][k][variant]``."""
    tasks: dict[tuple, VariantTask] = {}
    plan: dict = {}
    metas: dict = {}
    for cell in exp.cells:
        for k, seed in enumerate(exp.seeds()):
            scene = cell.scene_for(seed)
            run = replace(cell.run, data=str(out / "data" / data_id(scene)))
            if run.scorer not in metas:
                metas[run.scorer] = check_inputs(run)
            run_dir = str(out / "runs" / data_id(scene))
            for v in exp.cfg.variants:
                key = variant_key(run, v, metas[run.scorer])
                ident = (run_dir, v, key)
                tasks.setdefault(ident, VariantTask(run, v, run_dir, key))
                plan.setdefault(cell.index, {}).setdefault(k, {})[v] = ident
    return tasks, plan


#: the order variant tasks start in: the longest first (the full frame, transductive's 50
#: epochs), so that the workers finish together; the baseline last, so that it finds OSSID's
#: searches of the frames before OSSID's first round (the same detector, the same crop) in
#: the stream's pose cache. Outputs do not depend on the order, only the wall time does.
SCHEDULE = ("zephyr", "transductive", "ossid", "ossid_conf_filter", "oracle", "baseline")


def scheduled(tasks: dict[tuple, VariantTask], size: Callable | None = None) -> list[tuple]:
    """The task idents in their start order: by :data:`SCHEDULE`, and within a variant the
    streams with the most targets first (``size(task)``: a stream's target count; None:
    streams in order), so that no long task starts last and leaves one worker idle at the
    end (longest processing time first)."""
    rank = {v: i for i, v in enumerate(SCHEDULE)}

    def key(ident):
        t = tasks[ident]
        return (rank.get(t.variant, len(SCHEDULE)), -size(t) if size else 0)

    return sorted(tasks, key=key)


def stream_size(task: VariantTask) -> int:
    """How many targets the task's stream has (what its run time grows with)."""
    return len(variant_stream(task.run, task.variant).targets())


def _ordered_tasks(exp: Experiment, out: Path) -> tuple[list[tuple], list[VariantTask], dict]:
    """``(idents, tasks, plan)``: every variant task in its start order (the streams must
    exist: the inputs are checked)."""
    tasks, plan = variant_tasks(exp, out)
    sizes: dict = {}

    def size(task: VariantTask) -> int:
        if task.run_dir not in sizes:
            sizes[task.run_dir] = stream_size(task)
        return sizes[task.run_dir]

    idents = scheduled(tasks, size)
    return idents, [tasks[i] for i in idents], plan


def write_resolved(exp: Experiment, out: Path) -> None:
    atomic_write_text(
        out / "experiment_resolved.json",
        json.dumps(
            {
                "source": exp.source,
                "experiment": to_dict(exp.cfg),
                "seeds": exp.seeds(),
                "cells": [
                    {
                        "id": c.id,
                        "levels": c.levels,
                        "scene": to_dict(c.scene),
                        "run": asdict(c.run),
                    }
                    for c in exp.cells
                ],
            },
            indent=1,
            default=str,
        ),
    )


def _init_worker(threads: int) -> None:
    logging.basicConfig(level=logging.WARNING)
    os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
    set_threads(threads)


@contextmanager
def worker_pool(workers: int, threads: int):
    """A pool of ``workers`` spawned processes (each makes its own GL context), each started
    with its libraries at ``threads`` threads (:func:`ossid.common.children_at`, in force while
    the pool lives: it starts its processes at the first submits) and pinned there."""
    with (
        children_at(threads),
        ProcessPoolExecutor(
            max_workers=workers,
            mp_context=mp.get_context("spawn"),
            initializer=_init_worker,
            initargs=(threads,),
        ) as pool,
    ):
        yield pool


def _run_local(
    fn, items: list, threads: int, workers: int, done: Callable, task_progress=None
) -> list:
    if workers <= 1:
        results = []
        for it in items:
            if task_progress is not None:  # fn takes a progress callback
                results.append(fn(it, threads, task_progress(it)))
            else:
                results.append(fn(it, threads))
            done(it)
        return results
    with worker_pool(workers, threads) as pool:
        futures = {pool.submit(fn, it, threads): i for i, it in enumerate(items)}
        results = [None] * len(items)
        try:
            for fut in as_completed(futures):
                results[futures[fut]] = fut.result()
                done(items[futures[fut]])
        except BaseException:
            pool.shutdown(wait=True, cancel_futures=True)
            raise
    return results


def ray_task_env(threads: int) -> dict:
    """The variables a Ray task sets in its worker before it runs: the GL platform and the
    thread counts of the libraries that worker starts later (OpenMP, MKL, OpenBLAS). Not
    ``NUMBA_NUM_THREADS``: numba is imported (this module imports it) before a task runs, its
    pool's size is fixed then, and numba's next compilation would refuse a variable that
    disagrees with the started pool (``RuntimeError``); :func:`set_threads` pins its count."""
    env = {"PYOPENGL_PLATFORM": os.environ.get("PYOPENGL_PLATFORM", "egl")}
    env.update({k: str(threads) for k in CHILD_ENV if k != "NUMBA_NUM_THREADS"})
    return env


def _ray_task(fn, item, threads: int, env: dict):
    os.environ.update(env)  # (a Ray worker's libraries started before: set_threads pins them)
    return fn(item, threads)


def _run_ray(ray, fn, items: list, threads: int, done: Callable) -> list:
    task = ray.remote(num_cpus=threads, max_retries=2, retry_exceptions=True)(_ray_task)
    env = ray_task_env(threads)
    refs = {task.remote(fn, it, threads, env): i for i, it in enumerate(items)}
    results = [None] * len(items)
    pending = list(refs)
    while pending:
        ready, pending = ray.wait(pending, num_returns=1)
        i = refs[ready[0]]
        results[i] = ray.get(ready[0])
        done(items[i])
    return results


def execute(
    exp: Experiment,
    out: Path,
    backend: str = "local",
    workers: int = 1,
    ray_options=None,
    progress: Callable[[str, int, int], None] | None = None,
    task_progress: Callable[[VariantTask], Callable[[int, int], None]] | None = None,
) -> dict:
    """Generates the streams, then runs every variant task (``backend`` local with
    ``workers`` processes, or ray with :class:`sim.generate.RayOptions`); returns
    ``{"summaries": {task ident: summary}, "plan": ..., "wall_s": ...}``. ``progress(stage,
    done, total)`` after each task; with one local worker, ``task_progress(task)`` gives the
    ``progress(done, total)`` callback of a task's targets. A relative ``out`` is made
    absolute first: a Ray task runs in its node's working directory (where ``ray start``
    ran), not the driver's."""
    out = Path(out).absolute()
    out.mkdir(parents=True, exist_ok=True)
    write_resolved(exp, out)
    threads = exp.cfg.threads_per_task
    t0 = time.perf_counter()
    gens = list(stream_tasks(exp, out).values())

    def counter(stage: str, total: int):
        n = [0]
        if progress:  # the stage's bar from its start (its clock counts the first task too)
            progress(stage, 0, total)

        def done(_item) -> None:
            n[0] += 1
            if progress:
                progress(stage, n[0], total)

        return done

    if backend == "ray":
        with RaySession(ray_options) as session:
            _run_ray(session.ray, run_stream_task, gens, threads, counter("generate", len(gens)))
            idents, items, plan = _ordered_tasks(exp, out)
            results = _run_ray(
                session.ray, run_variant_task, items, threads, counter("variants", len(items))
            )
    elif backend == "local":
        with threads_restored():
            _run_local(run_stream_task, gens, threads, workers, counter("generate", len(gens)))
            idents, items, plan = _ordered_tasks(exp, out)
            results = _run_local(
                run_variant_task,
                items,
                threads,
                workers,
                counter("variants", len(items)),
                task_progress,
            )
    else:
        raise ValueError(f"backend {backend!r}: not local or ray")
    summaries = {ident: r for ident, r in zip(idents, results)}
    return {"summaries": summaries, "plan": plan, "wall_s": time.perf_counter() - t0}
