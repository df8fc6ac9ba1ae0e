"""The Ray backend on a real local Ray head (loopback): same bytes as the local backend,
failed tasks retried, a scene failing every retry reported by id with nothing partial left."""

from __future__ import annotations

import contextlib
import functools
import os
import shutil
import sys
import tempfile
from pathlib import Path

import pytest
import yaml

from sim.generate import RayOptions, SceneTaskError, generate, generate_scene, import_ray
from tests.test_generate import mini_config, tree_hashes

ray = pytest.importorskip("ray", reason="the Ray backend's tests need `pip install ray`")
# The failing scene functions below live in this test module, which Ray workers cannot import
# by name: ship them by value.
ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])


@pytest.fixture(scope="module")
def local_dataset(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("ray_local")
    cfg = mini_config(tmp, scenes=3, frames=2)
    generate(cfg, tmp / "local")
    return cfg, tmp / "local"


def _attempt(marker_dir: str, scene_id: int) -> int:
    """Counts this call in ``marker_dir`` (shared by every worker process) and returns it."""
    n = len(list(Path(marker_dir).glob(f"scene{scene_id}_*"))) + 1
    (Path(marker_dir) / f"scene{scene_id}_{n}_{os.getpid()}").touch()
    return n


def flaky_scene(cfg, root, scene_id, marker_dir, raise_on=(), crash_on=(), always_fail=()):
    """generate_scene, but scenes in ``raise_on`` raise on their first attempt after writing
    half a scene, those in ``crash_on`` kill their worker process on the first attempt, and
    those in ``always_fail`` raise every time."""
    n = _attempt(marker_dir, scene_id)
    if scene_id in always_fail or (n == 1 and scene_id in raise_on):
        partial = Path(root) / cfg.output.split / f".tmp_{scene_id:06d}_{os.getpid()}"
        partial.mkdir(parents=True, exist_ok=True)
        (partial / "half_written.png").write_bytes(b"\x89PNG")
        raise RuntimeError(f"injected failure of scene {scene_id}, attempt {n}")
    if n == 1 and scene_id in crash_on:
        os._exit(3)  # the worker dies: Ray retries the task on a new worker
    return generate_scene(cfg, root, scene_id)


def _attempts(marker_dir: Path, scene_id: int) -> int:
    return len(list(marker_dir.glob(f"scene{scene_id}_*")))


def _no_partial_scenes(root: Path) -> None:
    leftovers = [p for p in root.rglob(".tmp_*")]
    assert not leftovers, f"partial scenes left behind: {leftovers}"


@pytest.mark.parametrize("shared_fs", [False, True], ids=["files_via_driver", "shared_fs"])
def test_ray_backend_writes_the_same_bytes_as_the_local_backend(local_dataset, tmp_path, shared_fs):
    cfg, local_root = local_dataset
    done = []
    generate(
        cfg,
        tmp_path / "ray",
        on_scene_done=done.append,
        ray_options=RayOptions(num_cpus=2, shared_fs=shared_fs),
    )
    assert not ray.is_initialized(), "the local Ray instance started for the call is stopped"
    assert sorted(s.scene_id for s in done) == [0, 1, 2]
    assert all(s.ray["scene_s"] > 0 for s in done)
    assert tree_hashes(tmp_path / "ray") == tree_hashes(local_root)
    # the same resume rule: complete scenes are skipped (and Ray is not even started)
    again = []
    generate(cfg, tmp_path / "ray", on_scene_done=again.append, ray_options=RayOptions())
    assert [s.skipped for s in again] == [True, True, True]


@pytest.mark.parametrize("shared_fs", [False, True], ids=["files_via_driver", "shared_fs"])
def test_a_failed_or_crashed_task_is_retried(local_dataset, tmp_path, shared_fs):
    from sim.generate import RaySession, generate_scenes_ray, prepare_root

    cfg, local_root = local_dataset
    markers = tmp_path / "markers"
    markers.mkdir()
    scene_fn = functools.partial(flaky_scene, marker_dir=str(markers), raise_on=(1,), crash_on=(2,))
    root = tmp_path / "ray"
    prepare_root(cfg, root)
    with RaySession(RayOptions(num_cpus=2)) as session:
        assert session.owned
        assert len(ray.nodes()) == 1, "a private single-node instance on this machine"
        stats = generate_scenes_ray(
            cfg,
            root,
            [0, 1, 2],
            RayOptions(max_retries=2, shared_fs=shared_fs),
            scene_fn=scene_fn,
        )
        assert ray.is_initialized(), "a caller's Ray instance is left running"
    assert not ray.is_initialized()
    assert [_attempts(markers, s) for s in (0, 1, 2)] == [1, 2, 2]
    crashed_pid = int(sorted(markers.glob("scene2_1_*"))[0].name.rsplit("_", 1)[1])
    assert not list(Path(tempfile.gettempdir()).glob(f"ossid-ray-scene-{crashed_pid}-*")), (
        "the crashed worker's temp folder is removed by a later task on the node"
    )
    assert sorted(s.scene_id for s in stats) == [0, 1, 2]
    from sim.bop import write_split_index

    write_split_index(root, cfg.output.split, cfg.output.min_visib_fract)
    _no_partial_scenes(root)  # with --shared-fs the first attempt's half scene was in --out
    expected = tree_hashes(local_root)
    expected.pop("ossid_config_resolved.json")  # written by generate(), not called here
    assert tree_hashes(root) == expected


@pytest.mark.parametrize("shared_fs", [False, True], ids=["files_via_driver", "shared_fs"])
def test_a_scene_failing_every_retry_is_reported_by_id_and_nothing_partial_stays(
    local_dataset, tmp_path, shared_fs
):
    cfg, local_root = local_dataset
    markers = tmp_path / "markers"
    markers.mkdir()
    root = tmp_path / "ray"
    scene_fn = functools.partial(flaky_scene, marker_dir=str(markers), always_fail=(1,))
    import sim.generate.ray as gr

    # generate() has no scene_fn seam: run the same steps it runs, with the failing function
    from sim.generate import prepare_root

    prepare_root(cfg, root)
    with pytest.raises(SceneTaskError) as err:
        gr.generate_scenes_ray(
            cfg,
            root,
            [0, 1, 2],
            RayOptions(num_cpus=2, max_retries=1, shared_fs=shared_fs),
            scene_fn=scene_fn,
        )
    assert list(err.value.failures) == [1]
    assert "scene 1" in str(err.value) and "injected failure" in str(err.value)
    assert _attempts(markers, 1) == 2, "one try and one retry"
    split = root / cfg.output.split
    assert sorted(p.name for p in split.iterdir() if not p.name.startswith(".")) == [
        "000000",
        "000002",
    ]
    _no_partial_scenes(root)  # written in the worker's temp folder, or removed by the driver
    # re-running resumes: only scene 1 is made, and the dataset is the local one
    done = []
    generate(cfg, root, on_scene_done=done.append, ray_options=RayOptions(num_cpus=2))
    assert sorted((s.scene_id, s.skipped) for s in done) == [(0, True), (1, False), (2, True)]
    assert tree_hashes(root) == tree_hashes(local_root)


def test_cli_joins_an_existing_ray_head(local_dataset, tmp_path):
    """`ray start --head` as a cluster would run it, then `ossid generate --address` joins it,
    leaves it running, and writes the local backend's bytes."""
    import subprocess

    cfg, local_root = local_dataset
    ray_cli = Path(sys.executable).with_name("ray")
    from ossid.detection import free_port

    port = free_port()
    env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0"}
    # its own short temp dir (Ray's socket paths must stay short), by which its processes
    # are found and stopped afterwards: `ray stop` would stop every Ray of this user
    temp_dir = tempfile.mkdtemp(prefix="ossid-ray-", dir="/tmp")
    start = [str(ray_cli), "start", "--head", f"--port={port}", "--num-cpus=2"]
    subprocess.run(
        start + ["--include-dashboard=false", f"--temp-dir={temp_dir}"],
        check=True,
        env=env,
        capture_output=True,
    )
    try:
        from ossid.cli import main
        from sim.configlib import to_dict

        config = tmp_path / "mini.yaml"
        config.write_text(yaml.safe_dump(to_dict(cfg)))
        rc = main(
            ["generate", str(config), "--out", str(tmp_path / "d")]
            + ["--backend", "ray", "--address", f"127.0.0.1:{port}"]
        )
        assert rc == 0
        status = subprocess.run(
            [str(ray_cli), "status", f"--address=127.0.0.1:{port}"], env=env, capture_output=True
        )
        assert status.returncode == 0, "the cluster is still up after the command"
    finally:
        left = _stop_processes_using(temp_dir)
        shutil.rmtree(temp_dir, ignore_errors=True)
    assert left == [], f"Ray processes of the test head still running: {left}"
    assert tree_hashes(tmp_path / "d") == tree_hashes(local_root)


def _stop_processes_using(path: str, timeout_s: float = 10.0) -> list[int]:
    """Terminates (then kills) the processes whose command line names ``path``; returns
    those still alive after that."""
    import psutil

    procs = []
    for p in psutil.process_iter(["cmdline"]):
        try:
            if p.pid != os.getpid() and path in " ".join(p.info["cmdline"] or ()):
                procs.append(p)
        except psutil.Error:
            continue
    for p in procs:
        with contextlib.suppress(psutil.Error):
            p.terminate()
    _, alive = psutil.wait_procs(procs, timeout=timeout_s)
    for p in alive:
        with contextlib.suppress(psutil.Error):
            p.kill()
    _, alive = psutil.wait_procs(alive, timeout=timeout_s)
    return [p.pid for p in alive]


def test_missing_ray_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # as if not installed
    with pytest.raises(ImportError, match=r"ossid-sim\[ray\]"):
        import_ray()


def elsewhere_scene(cfg, root, scene_id, other_disk):
    """A task on a node whose --out is not the driver's: writes the scene somewhere else."""
    return generate_scene(cfg, Path(other_disk), scene_id)


def test_shared_fs_scenes_the_driver_cannot_see_are_failures(local_dataset, tmp_path):
    from sim.generate import generate_scenes_ray, prepare_root

    cfg, _ = local_dataset
    root = tmp_path / "ray"
    prepare_root(cfg, root)
    scene_fn = functools.partial(elsewhere_scene, other_disk=str(tmp_path / "node_disk"))
    with pytest.raises(SceneTaskError, match="not visible here") as err:
        generate_scenes_ray(
            cfg, root, [0], RayOptions(num_cpus=1, shared_fs=True), scene_fn=scene_fn
        )
    assert list(err.value.failures) == [0]


def test_tasks_no_node_can_run_are_refused(local_dataset, tmp_path):
    from sim.configlib import ConfigError

    cfg, _ = local_dataset
    with pytest.raises(ConfigError, match="--ray-cpus-per-task"):
        generate(cfg, tmp_path / "ray", ray_options=RayOptions(num_cpus=1, cpus_per_task=2))
    assert not ray.is_initialized()


@pytest.mark.parametrize(
    "flags, key",
    [
        (["--address", "auto"], "--address"),
        (["--ray-retries", "0"], "--ray-retries"),
        (["--shared-fs"], "--shared-fs"),
        (["--backend", "ray", "--ray-retries", "-1"], "--ray-retries"),
        (["--backend", "ray", "--ray-cpus-per-task", "0"], "--ray-cpus-per-task"),
        (["--backend", "ray", "--address", "auto", "--workers", "2"], "--workers"),
    ],
)
def test_bad_ray_flags_are_refused_by_name(tmp_path, capsys, flags, key):
    from ossid.cli import main

    rc = main(["generate", "ycbv_novel", "--out", str(tmp_path / "d"), *flags])
    assert rc == 2
    assert f"'{key}'" in capsys.readouterr().err
    assert not (tmp_path / "d").exists()
