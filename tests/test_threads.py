"""Thread pools pinned together (ossid/common/threads.py): in this process and in the worker
processes an experiment starts."""

import os

import pytest

from ossid.common import children_at, restore_threads, set_threads, thread_counts


def _worker_view():
    return thread_counts(), {
        k: os.environ.get(k) for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS")
    }


def test_set_threads_pins_every_pool_and_restore_undoes_it(monkeypatch):
    monkeypatch.setenv("LP_NUM_THREADS", "7")
    before = thread_counts()
    try:
        set_threads(1)
        now = thread_counts()
        assert now["torch"] == now["numba"] == 1
        assert now["open3d"] in (None, 1)  # None only without Open3D
        assert now["LP_NUM_THREADS"] == "1"
    finally:
        restore_threads(before)
    assert thread_counts() == before
    assert os.environ["LP_NUM_THREADS"] == "7"


def test_set_threads_refuses_zero():
    with pytest.raises(ValueError, match="threads: 0"):
        set_threads(0)


def test_children_at_sets_the_environment_only_within(monkeypatch):
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    monkeypatch.setenv("NUMBA_NUM_THREADS", "2")
    with children_at(1):
        assert os.environ["OMP_NUM_THREADS"] == os.environ["NUMBA_NUM_THREADS"] == "1"
    assert "OMP_NUM_THREADS" not in os.environ
    assert os.environ["NUMBA_NUM_THREADS"] == "2"


def test_an_experiments_workers_run_at_the_tasks_thread_count():
    """The local backend's pool (ossid/experiment/run.py): its spawned workers start with the
    libraries' variables at threads_per_task and have every pool pinned there."""
    from ossid.experiment import worker_pool

    with worker_pool(1, 1) as pool:
        counts, env = pool.submit(_worker_view).result(timeout=300)
    assert counts["torch"] == counts["numba"] == 1
    assert counts["open3d"] in (None, 1)
    assert counts["LP_NUM_THREADS"] == "1"
    assert env == {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}


def test_a_ray_tasks_environment_lets_numba_compile_after_its_pool_started(monkeypatch):
    """A Ray task sets its variables in a worker where numba's pool may have started; numba
    recompiles only if NUMBA_NUM_THREADS still agrees with that pool (else RuntimeError)."""
    import numba

    from ossid.experiment import ray_task_env

    numba.set_num_threads(1)  # starts the pool, at numba.config.NUMBA_NUM_THREADS threads
    threads = numba.config.NUMBA_NUM_THREADS + 1  # a count the pool was not started at
    env = ray_task_env(threads)
    assert env["OMP_NUM_THREADS"] == str(threads)
    for k, v in env.items():
        monkeypatch.setenv(k, v)

    @numba.njit
    def plus_one(x):
        return x + 1

    assert plus_one(41) == 42
