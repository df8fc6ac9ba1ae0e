"""The thread pools of one process, pinned together.

A task of an experiment computes with four pools: torch's intra-op threads (OpenMP),
numba's (the PPF voting, the scorer's point features and pruning, parallel over reference
points or hypotheses), Open3D's (TBB: the ICP refiner and the normal estimation), and
llvmpipe's rasteriser (the evaluator's and the generator's renders). Each defaults to every
core; two workers, each with every pool at two threads, run eight threads on two cores.
:func:`set_threads` sets all four to one count; :func:`thread_counts` reads them back (a
caller restores them with it). A reduction over another thread count differs in its last
bits, so a task computes the same numbers whichever process runs it only when its counts are
the same there.
"""

from __future__ import annotations

import os
from contextlib import contextmanager

import numba

# OpenMP (shipped with torch) or numba's own pool; not TBB, whose older builds numba refuses
# with a warning when its pool starts (the first parallel call, or set_num_threads)
numba.config.THREADING_LAYER_PRIORITY = ["omp", "workqueue", "tbb"]

#: the variables a child process reads at start-up (OpenMP, MKL, OpenBLAS, numba): set in
#: the parent before a worker pool starts, a worker's libraries start at the task's count
CHILD_ENV = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "NUMBA_NUM_THREADS")


def _open3d():
    try:
        import open3d
    except (ImportError, OSError):  # not installed, or its system libraries missing
        return None
    return open3d


def set_threads(n: int) -> None:
    """Pins torch, numba, Open3D and llvmpipe (``LP_NUM_THREADS``, read when a GL context is
    made) of this process to ``n`` threads; numba to at most its pool's size (fixed when it
    starts: ``NUMBA_NUM_THREADS``)."""
    import torch

    if n < 1:
        raise ValueError(f"threads: {n} (must be >= 1)")
    torch.set_num_threads(n)
    os.environ["LP_NUM_THREADS"] = str(n)
    numba.set_num_threads(min(n, numba.config.NUMBA_NUM_THREADS))
    o3d = _open3d()
    if o3d is not None:
        o3d.utility.set_max_threads(n)


def thread_counts() -> dict:
    """``{"torch", "numba", "open3d", "LP_NUM_THREADS"}``: this process's counts (Open3D's
    None without Open3D, the variable's None when unset)."""
    import torch

    o3d = _open3d()
    return {
        "torch": torch.get_num_threads(),
        "numba": numba.get_num_threads(),
        "open3d": None if o3d is None else o3d.utility.get_max_threads(),
        "LP_NUM_THREADS": os.environ.get("LP_NUM_THREADS"),
    }


def restore_threads(counts: dict) -> None:
    """Sets the counts :func:`thread_counts` returned."""
    import torch

    torch.set_num_threads(counts["torch"])
    numba.set_num_threads(counts["numba"])
    o3d = _open3d()
    if o3d is not None and counts["open3d"] is not None:
        o3d.utility.set_max_threads(counts["open3d"])
    if counts["LP_NUM_THREADS"] is None:
        os.environ.pop("LP_NUM_THREADS", None)
    else:
        os.environ["LP_NUM_THREADS"] = counts["LP_NUM_THREADS"]


@contextmanager
def children_at(n: int):
    """Within: this process's environment has :data:`CHILD_ENV` and ``LP_NUM_THREADS`` at
    ``n``, so that the worker processes started here start their libraries at ``n`` threads
    (OpenBLAS and MKL read theirs once, when numpy loads, before any task can set them);
    restored after."""
    keys = CHILD_ENV + ("LP_NUM_THREADS",)
    old = {k: os.environ.get(k) for k in keys}
    os.environ.update({k: str(n) for k in keys})
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
