"""``ossid experiment --backend ray`` with a relative ``--out``: a task on a cluster runs in
its node's working directory (where ``ray start`` ran), not the driver's, so the paths it is
given must be absolute. Ray is faked here: each task runs in this process after a change of
directory (no Ray, no cluster)."""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
from types import SimpleNamespace

import ossid.experiment.run as experiment_run
from ossid.experiment import load_experiment


class _Ref:
    def __init__(self, value):
        self.value = value


class NodeCwdRay:
    """The part of the ``ray`` module that :func:`experiment_run._run_ray` uses; a task runs
    at once, in ``cwd`` (a node's working directory)."""

    def __init__(self, cwd: Path):
        self.cwd = cwd

    def remote(self, **_options):
        def decorate(fn):
            def run(*args):
                saved = dict(os.environ)  # a task sets its worker's variables
                try:
                    with contextlib.chdir(self.cwd), experiment_run.threads_restored():
                        return _Ref(fn(*args))
                finally:
                    os.environ.clear()
                    os.environ.update(saved)

            return SimpleNamespace(remote=run)

        return decorate

    def wait(self, pending, num_returns=1):
        return pending[:num_returns], pending[num_returns:]

    def get(self, ref):
        return ref.value


def test_ray_tasks_get_absolute_paths_from_a_relative_out(tmp_path, monkeypatch):
    driver, node = tmp_path / "driver", tmp_path / "node"
    driver.mkdir()
    node.mkdir()
    monkeypatch.chdir(driver)
    monkeypatch.setenv("PYOPENGL_PLATFORM", os.environ.get("PYOPENGL_PLATFORM", "egl"))
    fake = NodeCwdRay(node)
    monkeypatch.setattr(experiment_run, "RaySession", lambda _opts: contextlib.nullcontext(fake))
    fake.ray = fake  # execute() reads session.ray
    seen = []

    def variant_task(task, threads, progress=None):
        seen.append((task.out, Path(task.run.data)))
        assert Path(task.run.data, "models").is_dir()  # found from the node's directory
        return {"wall_s": 0.0}

    monkeypatch.setattr(experiment_run, "run_variant_task", variant_task)
    exp = load_experiment(
        "demo", ["variants=[baseline, ossid]", "differences=[]", "ratios=[]"], tiny=True
    )
    experiment_run.execute(exp, Path("exp"), backend="ray")

    assert len(seen) == 2 * 2
    for out, data in seen:
        assert out.is_absolute() and out.is_relative_to(driver / "exp" / "runs")
        assert data.is_absolute() and data.parent == driver / "exp" / "data"
    assert not (node / "exp").exists()  # nothing written under the node's directory
