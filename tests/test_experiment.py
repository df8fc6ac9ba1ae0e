"""``ossid experiment``: validation before anything runs, the tiny label-noise experiment end
to end (killed and resumed), the Ray backend giving the local results, the intervals."""

from __future__ import annotations

import json
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np
import pytest

from ossid.cli import main
from ossid.configs import load_named
from ossid.evaluation import box_iou, gt_boxes_masks
from ossid.experiment import load_experiment, mean_interval
from ossid.online import MOVED, VARIANTS, AdaptConfig, GroundTruthStore, flatten_settings
from ossid.run import RunConfig
from ossid.run.runner import variant_adapt_settings
from sim.configlib import ConfigError, from_dict, load_yaml, set_dotted

REPO = Path(__file__).resolve().parents[1]
CONFIGS = REPO / "scenes"  # the shipped configs: recipes/ and experiments/ in it
LABEL_NOISE = CONFIGS / "experiments" / "label_noise.yaml"
FIGURES = (
    "det_map50",
    "seg_miou",
    "pose_ar",
    "label_precision",
    "labels",
    "ms_per_frame",
    "difference_det_map50",
)


def write(tmp_path, text: str) -> Path:
    p = tmp_path / "exp.yaml"
    p.write_text(text)
    return p


BASE = (
    "scene: ycbv_novel\nadapt: ossid\n"
    "variants: [baseline, oracle]\ndifferences: [oracle-baseline]\n"
)


@pytest.mark.parametrize(
    "body, named",
    [
        ("factors:\n  - {key: adapt.adapt.oracle.label_noise, levels: [0.1, 1.5]}\n", "1.5"),
        ("factors:\n  - {key: scene.camera.no_such_key, levels: [1]}\n", "no_such_key"),
        ("factors:\n  - {key: adapt.adapt.lr, levels: [0.001, 0.001]}\n", "repeats"),
        ("factors:\n  - {key: lr, levels: [1]}\n", "must be scene or adapt"),
        ("factors: []\n", "one or two factors"),
        ("stream: 3\nfactors:\n  - {key: adapt.adapt.lr, levels: [0.001]}\n", "stream"),
        (
            "factors:\n  - {key: adapt.adapt.lr, levels: [0.001]}\n"
            "scene_overrides: [objects.count=-1]\n",
            "objects.count",
        ),
    ],
)
def test_a_bad_experiment_file_is_refused_naming_key_and_value(tmp_path, body, named):
    path = write(tmp_path, BASE + body)
    with pytest.raises(ConfigError) as err:
        load_experiment(path)
    assert str(path) in str(err.value) and named in str(err.value)


def test_a_difference_of_a_variant_not_run_is_refused(tmp_path):
    path = write(
        tmp_path,
        BASE + "differences: [ossid-baseline]\nfactors:\n  - {key: adapt.adapt.lr, levels: [1]}\n",
    )
    with pytest.raises(ConfigError, match="differences"):
        load_experiment(path)


def test_the_cli_refuses_a_bad_file_before_writing_anything(tmp_path, capsys):
    path = write(tmp_path, BASE + "factors:\n  - {key: adapt.adapt.oracle.noise, levels: [x]}\n")
    out = tmp_path / "out"
    assert main(["experiment", str(path), "--out", str(out)]) == 2
    assert "oracle.noise" in capsys.readouterr().err and not out.exists()


def test_cells_are_the_product_of_two_factors_with_shared_seeds():
    exp = load_experiment(
        LABEL_NOISE,
        [
            "factors=[{key: adapt.adapt.oracle.label_noise, levels: [0.0, 0.2]},"
            " {key: scene.lighting.ambient, levels: [0.1, 0.3]}]",
            "streams=3",
        ],
    )
    assert [c.levels for c in exp.cells] == [
        {"adapt.adapt.oracle.label_noise": a, "scene.lighting.ambient": b}
        for a in (0.0, 0.2)
        for b in (0.1, 0.3)
    ]
    assert exp.cells[3].scene.lighting.ambient == (0.3, 0.3)
    assert exp.cells[3].run.adapt.oracle.label_noise == 0.2
    assert exp.seeds() == [9100, 9101, 9102]
    assert all(c.run.variants == ("baseline", "oracle") for c in exp.cells)


def test_the_bootstrap_interval_of_two_streams_is_the_analytic_one():
    # resampled means of [0, 10]: 0 (1/4), 5 (1/2), 10 (1/4): percentiles 2.5 and 97.5 are 0, 10
    s = mean_interval([0.0, 10.0])
    assert s["mean"] == 5.0 and s["ci95"] == [0.0, 10.0] and s["n"] == 2
    assert mean_interval([1.0, 2.0, 9.0])["median"] == 2.0
    assert mean_interval([3.0, 3.0, 3.0])["ci95"] == [3.0, 3.0]
    nan = mean_interval([float("nan"), 4.0])
    assert nan["mean"] == 4.0 and nan["n"] == 1
    assert mean_interval([float("nan")])["mean"] is None


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """The tiny label-noise experiment, killed after its third variant task, then resumed."""
    import ossid.experiment.run as experiment_run

    out = tmp_path_factory.mktemp("experiment") / "local"
    real = experiment_run.run_variant_task
    calls = []

    def dying(task, threads, progress=None):
        if len(calls) == 3:
            raise KeyboardInterrupt("killed")
        calls.append(task.out)
        return real(task, threads, progress)

    experiment_run.run_variant_task = dying
    try:
        assert main(["experiment", str(LABEL_NOISE), "--tiny", "--out", str(out)]) == 130
    finally:
        experiment_run.run_variant_task = real
    finished = {p: (p / "metrics.json").stat().st_mtime_ns for p in calls}
    assert main(["experiment", str(LABEL_NOISE), "--tiny", "--out", str(out)]) == 0
    return out, finished


def test_the_tiny_experiment_runs_end_to_end_and_resumes(tiny_run):
    out, finished = tiny_run
    # tasks finished before the kill were not run again
    assert len(finished) == 3
    assert all((p / "metrics.json").stat().st_mtime_ns == t for p, t in finished.items())
    res = json.loads((out / "results.json").read_text())
    assert [c["levels"] for c in res["cells"]] == [
        {"adapt.adapt.oracle.label_noise": 0.0},
        {"adapt.adapt.oracle.label_noise": 0.5},
    ]
    # the baseline does not read the oracle's noise: one run per stream serves both cells
    assert res["tasks"] == 2 * (1 + 2)
    base = [c["variants"]["baseline"]["det_map50"]["values"] for c in res["cells"]]
    assert base[0] == base[1] and len(base[0]) == 2
    for f in FIGURES:
        assert (out / f"{f}.png").stat().st_size > 1000, f
    assert "Paired differences" in (out / "results.md").read_text()
    resolved = json.loads((out / "experiment_resolved.json").read_text())
    assert resolved["seeds"] == [9100, 9101] and len(resolved["cells"]) == 2


def test_label_precision_follows_the_noise_checked_against_the_ground_truth(tiny_run):
    out, _ = tiny_run
    res = json.loads((out / "results.json").read_text())
    for cell in res["cells"]:
        noise = cell["levels"]["adapt.adapt.oracle.label_noise"]
        got = cell["variants"]["oracle"]["label_precision"]["values"]
        # recomputed here from the labels each run wrote, against its stream's ground truth
        want = []
        for run in cell["variants"]["oracle"]["runs"]:
            labels = json.loads((out / run / "labels.json").read_text())
            gt = GroundTruthStore(out / "data" / Path(run).parent.name)
            ok = []
            for lb in labels:
                boxes = gt_boxes_masks(gt, lb["scene_id"], lb["im_id"], lb["obj_id"])[1]
                ok.append(max([box_iou(lb["box"], b) for b in boxes] or [0.0]) >= 0.5)
            want.append(100.0 * np.mean(ok))
        assert got == pytest.approx(want)
        if noise == 0.0:
            assert got == [100.0, 100.0]
        else:
            assert all(g < 100.0 for g in got)


def test_the_ray_backend_gives_the_local_results(tiny_run, tmp_path):
    pytest.importorskip("ray")
    out, _ = tiny_run
    ray_out = tmp_path / "ray"
    args = ["experiment", str(LABEL_NOISE), "--tiny", "--out", str(ray_out), "--backend", "ray"]
    assert main([*args, "--workers", "2"]) == 0
    local = json.loads((out / "results.json").read_text())
    remote = json.loads((ray_out / "results.json").read_text())
    timed = (
        "ms_per_frame",
        "pose_ms_per_frame",
        "detector_ms_per_frame",
        "inference_ms_per_frame",
        "training_ms_per_frame",
        "runs",
    )  # times, and folders named by keys that hold paths
    for a, b in zip(local["cells"], remote["cells"]):
        for v in a["variants"]:
            for k, s in a["variants"][v].items():
                if k not in timed:
                    assert s == b["variants"][v][k], (v, k)
        assert a["differences"] == b["differences"]


@pytest.mark.parametrize("path", sorted((CONFIGS / "experiments").glob("*.yaml")))
def test_every_shipped_experiment_file_and_its_tiny_version_validate(path):
    """Each shipped experiment resolves every cell's scene and adapt config (full and tiny):
    a typo in a level or key fails here, not an hour into a run."""
    for tiny in (False, True):
        exp = load_experiment(path, tiny=tiny)
        n_levels = 1
        for f in exp.cfg.factors:
            n_levels *= len(f.levels)
        assert len(exp.cells) == n_levels >= 1, (path.name, tiny)
    assert load_experiment(path.stem).cells == load_experiment(path).cells  # by name too


@pytest.mark.parametrize("path", sorted((CONFIGS / "recipes").glob("*.yaml")))
def test_every_shipped_recipe_validates(path):
    exp = load_named(RunConfig, path.stem, "recipes")
    assert exp.variants and exp.adapt.n_templates >= 1 and exp.name == path.stem


# AdaptConfig's defaults before they became the ossid recipe's (commit 862743f): the old
# recipe files left these unset
OLD_DEFAULTS = {
    "crop_score": 0.5,
    "accept_on": "confidence",
    "threshold": None,
    "score_threshold": None,
    "appearance_threshold": None,
    "support_threshold": None,
    "propagate_frames": 0,
    "propagate_bars": True,
    "propagate_overlap": None,
    "propagate_icp_m": None,
    "round_samples": None,
    "lr": 1e-4,
    "min_object_labels": 0,
}
NOTEBOOK_RECIPES = REPO / "docs" / "notebook" / "configs" / "recipes"
# settings added since, off as the code then ran: the top-box cascade (issue 37), the
# own-label rule (issue 38)
NEWER_OFF = {"crop.cascade": False, "resolve.own": None, "rounds.freeze_at": 0}


def nested(flat: dict) -> dict:
    """Settings by their names before the sections -> the sections (MOVED: the migration
    table the loader's messages come from)."""
    out: dict = {}
    for key, value in flat.items():
        set_dotted(out, MOVED.get(key, key), value)
    return out


def legacy_recipe(name: str) -> RunConfig:
    """A recipe file of the notebook as it ran: its own settings over the old defaults (and
    no top-box cascade, no own-label rule: the code then had neither)."""
    data = load_yaml(NOTEBOOK_RECIPES / f"{name}.yaml")
    data["adapt"] = nested({**OLD_DEFAULTS, **NEWER_OFF, **data.get("adapt", {})})
    data.setdefault("full_frame_sampling", "equal")
    data.setdefault("snapshot_eval_stride", 3)
    return from_dict(RunConfig, data)


def same_runs(a: RunConfig, b: RunConfig) -> None:
    """``a`` and ``b`` give every variant the same settings (and so the same run keys)."""
    skip = {"name", "data", "variants", "adapt"}
    assert {k: v for k, v in asdict(a).items() if k not in skip} == {
        k: v for k, v in asdict(b).items() if k not in skip
    }
    for v in VARIANTS:
        assert variant_adapt_settings(a.adapt, v) == variant_adapt_settings(b.adapt, v), v


def test_the_dataclass_defaults_are_the_ossid_recipe_and_the_recipe_that_won():
    """RunConfig() is scenes/recipes/ossid.yaml (so the dataclass documents
    what ships), which runs as scenes/adapt_carried_icp.yaml did (the held-out winner) with
    the change of issue 37, the top box's region searched first (crop.cascade), and that of
    issue 38, a frame's own labels judged against each other (resolve.own 0.5), and that of
    issue 48, the stem and the stride-4 block frozen in rounds (rounds.freeze_at 2)."""
    ossid = load_named(RunConfig, "ossid", "recipes")
    assert ossid == RunConfig()
    assert ossid.adapt.crop.cascade and ossid.adapt.resolve.own == 0.5
    assert ossid.adapt.rounds.freeze_at == 2
    winner = legacy_recipe("adapt_carried_icp")
    newer = replace(
        winner.adapt,
        crop=replace(winner.adapt.crop, cascade=True),
        resolve=replace(winner.adapt.resolve, own=0.5),
        rounds=replace(winner.adapt.rounds, freeze_at=2),
    )
    same_runs(ossid, replace(winner, adapt=newer))
    now = flatten_settings(asdict(AdaptConfig()))
    differ = [k for k in OLD_DEFAULTS if now[MOVED[k]] != OLD_DEFAULTS[k]]
    assert len(differ) == 13  # the count of fields the defaults and the winner differ in


def test_the_paper_recipe_is_the_old_defaults_and_the_object_guard_the_old_demo_recipe():
    paper = load_named(RunConfig, "paper", "recipes")
    assert paper.adapt == from_dict(AdaptConfig, nested({**OLD_DEFAULTS, **NEWER_OFF}))
    assert paper.full_frame_sampling == "equal"
    guard = load_named(RunConfig, "object_guard", "recipes")
    same_runs(guard, legacy_recipe("adapt_object_guard"))
    assert guard.adapt.carry.frames == 0 and guard.adapt.accept.colour == 0.6


@pytest.mark.parametrize("name", ["regimes", "depth_noise", "templates"])
def test_every_shipped_experiments_tiny_version_runs_end_to_end(name, tmp_path):
    path = CONFIGS / "experiments" / f"{name}.yaml"
    out = tmp_path / name
    assert main(["experiment", str(path), "--tiny", "--out", str(out)]) == 0
    res = json.loads((out / "results.json").read_text())
    exp = load_experiment(path, tiny=True)
    assert len(res["cells"]) == len(exp.cells) and res["streams"] == exp.cfg.streams
    for cell in res["cells"]:
        for v in exp.cfg.variants:
            s = cell["variants"][v]["det_map50"]
            assert len(s["values"]) == exp.cfg.streams
            assert s["ci95"][0] <= s["mean"] <= s["ci95"][1]
            # the paper's split of a frame's time: inference + training = all of it
            ms = {k: cell["variants"][v][k]["values"] for k in (
                "ms_per_frame", "inference_ms_per_frame", "training_ms_per_frame")}  # fmt: skip
            total = [
                a + b for a, b in zip(ms["inference_ms_per_frame"], ms["training_ms_per_frame"])
            ]
            assert total == pytest.approx(ms["ms_per_frame"])
            if v == "baseline":  # no rounds
                assert ms["training_ms_per_frame"] == [0.0] * exp.cfg.streams
        for d in exp.cfg.differences:
            a, _, b = d.partition("-")
            diff = cell["differences"][f"{d}:det_map50"]["values"]
            va, vb = (cell["variants"][x]["det_map50"]["values"] for x in (a, b))
            assert diff == pytest.approx([x - y for x, y in zip(va, vb)])
        for r in exp.cfg.ratios:
            a, _, b = r.partition("/")
            for key in ("ms_per_frame", "inference_ms_per_frame", "pose_ms_per_frame"):
                ratio = cell["ratios"][f"{r}:{key}"]["values"]
                va, vb = (cell["variants"][x][key]["values"] for x in (a, b))
                assert ratio == pytest.approx([x / y for x, y in zip(va, vb)])
    if exp.cfg.ratios:
        assert (out / "ratio_pose_ms_per_frame.png").is_file()


def test_a_local_experiment_leaves_the_callers_thread_settings(monkeypatch):
    import torch

    from ossid.experiment import set_threads, threads_restored

    before = torch.get_num_threads()
    monkeypatch.setenv("LP_NUM_THREADS", "7")
    with threads_restored():
        set_threads(1)  # what each task does in the caller's process
        assert torch.get_num_threads() == 1
    assert torch.get_num_threads() == before
    assert __import__("os").environ["LP_NUM_THREADS"] == "7"


def test_variant_tasks_start_longest_first_and_the_baseline_last():
    """The full-frame tasks start first, the baseline's last (after OSSID's, whose searches
    before its first round it can reuse); within a variant, streams in order, or the largest
    first when their sizes are given; every task once."""
    from ossid.experiment import VariantTask, scheduled

    variants = ("baseline", "ossid", "oracle", "zephyr", "transductive")
    tasks = {
        (f"s{k}", v, "key"): VariantTask(None, v, f"s{k}", "key")
        for k in range(3)
        for v in variants
    }
    order = scheduled(tasks)
    assert sorted(order) == sorted(tasks)
    assert [(tasks[i].variant, tasks[i].run_dir) for i in order] == [
        (v, f"s{k}")
        for v in ("zephyr", "transductive", "ossid", "oracle", "baseline")
        for k in range(3)
    ]
    # with stream sizes: the largest stream first within each variant
    targets = {"s0": 10, "s1": 30, "s2": 20}
    order = scheduled(tasks, lambda t: targets[t.run_dir])
    assert [(tasks[i].variant, tasks[i].run_dir) for i in order] == [
        (v, s)
        for v in ("zephyr", "transductive", "ossid", "oracle", "baseline")
        for s in ("s1", "s2", "s0")
    ]
