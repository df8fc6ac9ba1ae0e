"""The ``ossid`` command line, in-process: user errors, refusing foreign folders, resume, preview."""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import cv2
import numpy as np
import pytest
import trimesh

from ossid.cli import main
from tests.test_generate import MINI

REPO = Path(__file__).resolve().parents[1]
CONFIG = str(REPO / "scenes" / "ycbv_novel.yaml")


def tree_hashes(root: Path) -> dict[str, str]:
    return {
        str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(root.rglob("*"))
        if p.is_file()
    }


def _run_bad(capsys, args: list[str]) -> str:
    """Runs ``main(args)``, expects exit code 2 and returns the stderr text."""
    rc = main(args)
    err = capsys.readouterr().err
    assert rc == 2, f"exit code {rc}, stderr: {err}"
    assert "error: " in err
    assert "Traceback" not in err
    return err


# --- bad inputs: exit 2, a message naming what is wrong, nothing written -------------------------


@pytest.mark.parametrize(
    "args, expected",
    [
        (["objects.cout=3"], ["objects.cout", "unknown key", "ycbv_novel.yaml"]),
        (["objects.count=-1"], ["objects.count", "-1", "ycbv_novel.yaml"]),
        (["--frames", "0"], ["'frames'", "= 0", "ycbv_novel.yaml"]),
        (["camera.elevation_deg=[-10,5]"], ["camera.elevation_deg", "-10", "table"]),
        (["objects.split=nope"], ["objects.split", "nope", "ycbv_novel.yaml"]),
        (["objects.split=meshes:/nonexistent"], ["objects.split", "/nonexistent"]),
        (["--workers", "0"], ["--workers", "0", ">= 1"]),
        (["--seed", "-3"], ["'seed'", "-3"]),
        (["objects.count=[2, 1]"], ["objects.count", "minimum exceeds"]),
    ],
    ids=[
        "unknown-key",
        "bad-count",
        "zero-frames",
        "camera-below-table",
        "unknown-split",
        "missing-mesh-folder",
        "zero-workers",
        "negative-seed",
        "inverted-range",
    ],
)
def test_bad_input_exits_2_names_it_and_writes_nothing(capsys, tmp_path, args, expected):
    out = tmp_path / "out"
    err = _run_bad(capsys, ["generate", CONFIG, "--out", str(out), *args])
    for text in expected:
        assert text in err, f"{text!r} not in {err!r}"
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


def test_missing_config_file_exits_2_naming_it(capsys, tmp_path):
    missing = tmp_path / "no_such_config.yaml"
    out = tmp_path / "out"
    err = _run_bad(capsys, ["generate", str(missing), "--out", str(out)])
    assert str(missing) in err and "no such file" in err and "ycbv_novel" in err
    assert not out.exists()


def test_malformed_yaml_exits_2_naming_the_file(capsys, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nobjects: [unclosed\n  count: : 3\n")
    out = tmp_path / "out"
    err = _run_bad(capsys, ["generate", str(bad), "--out", str(out)])
    assert str(bad) in err and "malformed YAML" in err
    assert not out.exists()


def test_config_whose_top_level_is_not_a_mapping_exits_2(capsys, tmp_path):
    bad = tmp_path / "list.yaml"
    bad.write_text("- 1\n- 2\n")
    out = tmp_path / "out"
    err = _run_bad(capsys, ["generate", str(bad), "--out", str(out)])
    assert str(bad) in err and "mapping" in err
    assert not out.exists()


def test_mesh_folder_holding_a_corrupt_mesh_exits_2_naming_the_file(capsys, tmp_path):
    meshes = tmp_path / "meshes"
    meshes.mkdir()
    garbage = meshes / "garbage.obj"
    garbage.write_bytes(np.random.default_rng(1).bytes(5000))
    out = tmp_path / "out"
    args = ["generate", CONFIG, "--out", str(out), f"objects.split=meshes:{meshes}"]
    err = _run_bad(capsys, args + ["objects.count=1"])
    assert str(garbage) in err
    assert not out.exists()


def test_mesh_folder_holding_a_degenerate_mesh_exits_2(capsys, tmp_path):
    meshes = tmp_path / "meshes"
    meshes.mkdir()
    tri = meshes / "tri.ply"
    trimesh.Trimesh([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0]], [[0, 1, 2]]).export(tri)
    out = tmp_path / "out"
    args = ["generate", CONFIG, "--out", str(out), f"objects.split=meshes:{meshes}"]
    err = _run_bad(capsys, args + ["objects.count=1"])
    assert str(tri) in err
    assert not out.exists()


def test_stray_positional_argument_is_a_usage_error(capsys, tmp_path):
    with pytest.raises(SystemExit) as info:
        main(["generate", CONFIG, "--out", str(tmp_path / "out"), "oops"])
    assert info.value.code == 2
    assert "oops" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


# --- an existing output folder ------------------------------------------------------------------


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("cli")
    meshes = tmp / "distractor_meshes"
    meshes.mkdir()
    trimesh.creation.capsule(radius=0.02, height=0.06).export(meshes / "capsule.ply")
    trimesh.creation.box(extents=(0.03, 0.05, 0.02)).export(meshes / "slab.obj")
    data = tmp / "data"
    args = [
        "generate",
        CONFIG,
        "--out",
        str(data),
        "--scenes",
        "1",
        "--frames",
        "2",
        *MINI,
        f"distractors.split=meshes:{meshes}",
    ]
    assert main(args) == 0
    assert (data / "ossid_dataset.json").is_file()
    assert len(list((data / "test" / "000000" / "rgb").glob("*.png"))) == 2
    return args, data


def test_folder_holding_a_different_dataset_is_refused_untouched(dataset, capsys):
    args, data = dataset
    before = tree_hashes(data)
    capsys.readouterr()
    err = _run_bad(capsys, args + ["--seed", "5"])
    assert "holds a different dataset" in err and "seed" in err and str(data) in err
    assert tree_hashes(data) == before


def test_folder_holding_a_dataset_of_other_objects_is_refused_untouched(dataset, capsys):
    args, data = dataset
    before = tree_hashes(data)
    capsys.readouterr()
    err = _run_bad(capsys, args + ["objects.count=[2, 3]"])
    assert "holds a different dataset" in err and "objects" in err
    assert tree_hashes(data) == before


def test_non_empty_folder_that_is_not_a_dataset_is_refused(dataset, capsys, tmp_path):
    args, _ = dataset
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("precious")
    i = args.index("--out")
    err = _run_bad(capsys, args[: i + 1] + [str(out)] + args[i + 2 :])
    assert str(out) in err and "not an ossid-sim dataset" in err
    assert [p.name for p in out.iterdir()] == ["thesis.tex"]
    assert (out / "thesis.tex").read_text() == "precious"


def test_rerunning_the_same_command_rewrites_no_complete_scene(dataset, capsys):
    args, data = dataset
    scene = data / "test" / "000000"
    scene_files = sorted(p for p in scene.rglob("*") if p.is_file())
    assert any(p.parent.name == "rgb" for p in scene_files)
    assert any(p.parent.name == "depth" for p in scene_files)
    old = 1_000_000_000  # 2001: any rewrite would move these
    for p in scene_files:
        os.utime(p, ns=(old * 10**9, old * 10**9))
    before = tree_hashes(data)
    capsys.readouterr()
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "1 already complete" in out and "0 new frames" in out
    assert sorted(p for p in scene.rglob("*") if p.is_file()) == scene_files
    changed = [str(p) for p in scene_files if p.stat().st_mtime_ns != old * 10**9]
    assert not changed, f"rewritten: {changed}"
    assert tree_hashes(data) == before, "re-running changed the dataset's bytes"


# --- preview ----------------------------------------------------------------------------------


def test_preview_writes_a_contact_sheet_png(dataset, capsys, tmp_path):
    _, data = dataset
    png = tmp_path / "sheets" / "sheet.png"
    assert main(["preview", str(data), "--out", str(png)]) == 0
    assert str(png) in capsys.readouterr().out
    img = cv2.imread(str(png), cv2.IMREAD_UNCHANGED)
    assert img is not None and img.dtype == np.uint8
    h, w, c = img.shape
    assert (w, c) == (960, 3)
    # 2 frames of 128x96, each row RGB | depth | masks (384 x 96) scaled to 960 wide
    assert h == round(2 * 96 * 960 / (3 * 128))
    assert img.std() > 5, "the sheet is not blank"
    assert not list(png.parent.glob(".*.tmp*"))


def test_preview_of_a_missing_folder_exits_2(capsys, tmp_path):
    missing = tmp_path / "no_data"
    png = tmp_path / "sheet.png"
    err = _run_bad(capsys, ["preview", str(missing), "--out", str(png)])
    assert str(missing) in err
    assert not png.exists() and not missing.exists()


# --- the one error path: every command's bad input ends in main's "error: ...", exit 2 -----------


@pytest.mark.parametrize(
    "args, expected",
    [
        (["pretrain-detector", "--data", "{tmp}/none", "--out", "{tmp}/w.pt"], ["none"]),
        (
            ["pretrain-detector", "--data", "{tmp}/none", "--out", "{tmp}/w.pt", "--width", "100"],
            ["'width'", "100", "multiple of 16"],
        ),
        (
            [
                "eval-detector",
                "--data",
                "{tmp}",
                "--weights",
                "{tmp}/none.pt",
                "--out",
                "{tmp}/e.json",
            ],
            ["none.pt"],
        ),
        (
            ["estimate-poses", "--data", "{tmp}", "--region", "diagonal", "--out", "{tmp}/r.csv"],
            ["--region", "diagonal"],
        ),
        (["preview", "{tmp}", "--frames", "0", "--out", "{tmp}/s.png"], ["--frames", "0"]),
        *[
            (["adapt", "ossid", "--out", "{tmp}/run", kv], [kv.split("=")[0]])
            for kv in (
                "snapshot_eval_stride=0",
                "adapt.min_label_px=0",
                "max_frames=0",
                "max_frames=-2",
                "adapt.n_templates=0",
                "adapt.n_inplane=0",
            )
        ],
    ],
    ids=[
        "missing-data",
        "bad-width",
        "missing-weights",
        "bad-region",
        "preview-zero-frames",
        "adapt-stride-0",
        "adapt-min-label-px-0",
        "adapt-max-frames-0",
        "adapt-max-frames-negative",
        "adapt-templates-0",
        "adapt-inplane-0",
    ],
)
def test_other_commands_share_the_error_path(capsys, tmp_path, args, expected):
    err = _run_bad(capsys, [a.format(tmp=tmp_path) for a in args])
    for part in expected:
        assert part in err
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_pretrain_on_cuda_without_cuda_exits_2_before_loading(capsys, tmp_path):
    import torch

    if torch.cuda.is_available():
        pytest.skip("this machine has CUDA")
    args = ["pretrain-detector", "--data", str(tmp_path / "none"), "--out", str(tmp_path / "w.pt")]
    err = _run_bad(capsys, [*args, "--device", "cuda"])
    assert "--device" in err and "CUDA" in err
    assert list(tmp_path.iterdir()) == []


def test_pretrain_checkpoint_of_other_settings_exits_2_naming_them(capsys, tmp_path):
    import torch

    ckpt = tmp_path / "w.pt.ckpt"
    torch.save({"config": {"epochs": 3}}, ckpt)
    before = tree_hashes(tmp_path)
    args = ["pretrain-detector", "--data", str(tmp_path / "none"), "--out", str(tmp_path / "w.pt")]
    err = _run_bad(capsys, args)
    assert str(ckpt) in err and "other settings" in err and "epochs" in err
    assert tree_hashes(tmp_path) == before


def test_preview_of_a_dataset_without_masks_or_ground_truth(dataset, capsys, tmp_path):
    """A BlenderProc-written dataset may have no masks; a recording has no ground truth at
    all: the sheet shows RGB and depth."""
    import shutil

    _, data = dataset
    for drop in ("mask_visib", "all"):
        copy = tmp_path / drop
        shutil.copytree(data, copy)
        for scene in (copy / "test").iterdir():
            shutil.rmtree(scene / "mask_visib")
            if drop == "all":
                shutil.rmtree(scene / "mask")
                for name in ("scene_gt.json", "scene_gt_info.json"):
                    (scene / name).unlink()
        png = tmp_path / f"{drop}.png"
        assert main(["preview", str(copy), "--out", str(png)]) == 0, capsys.readouterr().err
        assert cv2.imread(str(png)) is not None


def test_index_derives_the_targets_of_a_blenderproc_style_dataset(dataset, capsys, tmp_path):
    """BlenderProc's write_bop: JPEG rgb, no masks, no scene_gt_info, no targets file, no
    models_names.json: `ossid index` computes the masks and scene_gt_info from the poses and
    writes the targets, the same as our own index lists, and never replaces a file."""
    import json
    import shutil

    _, data = dataset
    bp = tmp_path / "bp"
    shutil.copytree(data, bp)
    ours = json.loads((bp / "test_targets_bop19.json").read_text())
    (bp / "test_targets_bop19.json").unlink()
    (bp / "models" / "models_names.json").unlink()
    for scene in (bp / "test").iterdir():
        for folder in ("mask", "mask_visib"):
            shutil.rmtree(scene / folder)
        (scene / "scene_gt_info.json").unlink()
        for png in (scene / "rgb").glob("*.png"):
            cv2.imwrite(str(png.with_suffix(".jpg")), cv2.imread(str(png)))
            png.unlink()
    assert main(["index", str(bp)]) == 0
    derived = json.loads((bp / "test_targets_bop19.json").read_text())
    assert derived == ours
    assert all((scene / "mask_visib").is_dir() for scene in (bp / "test").iterdir())
    from ossid.online import Stream

    s = Stream(bp)
    t = s.targets()[0]
    assert s.observation(t.scene_id, t.im_id).rgb.ndim == 3
    assert main(["index", str(bp)]) == 2  # exists: not replaced
    assert "not replacing" in capsys.readouterr().err


def test_the_analyze_commands_default_draws_are_the_librarys():
    """ossid.cli.analyze keeps its own copy so that `ossid` starts without torch."""
    from ossid.cli.analyze import N_BOOT_ANALYSIS as cli
    from ossid.common import N_BOOT_ANALYSIS as library

    assert cli == library
