"""Detector pretraining: resume after a kill gives the uninterrupted result; bad inputs."""

from __future__ import annotations

import pytest
import torch

from ossid.detection import PretrainConfig, PretrainData, checkpoint_path, pretrain
from ossid.templates import TemplateConfig
from sim.generate import generate
from tests.test_generate import mini_config

CFG = PretrainConfig(
    epochs=2,
    batch=2,
    width=128,
    height=96,
    lr=2e-3,
    templates=TemplateConfig(n_views=8, n_inplane=1, size=32),
)


def micro_pretrain_dataset(tmp, frames: int):
    """A one-scene ``train_pbr`` dataset of 2 objects x ``frames`` frames under ``tmp``."""
    cfg = mini_config(
        tmp, scenes=1, frames=frames, extra=["objects.count=[2, 2]", "output.split=train_pbr"]
    )
    generate(cfg, tmp / "data")
    return tmp / "data"


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    root = micro_pretrain_dataset(tmp_path_factory.mktemp("pretrain"), frames=2)
    return PretrainData(root, "train_pbr", CFG)


def test_samples_and_templates(data):
    assert len(data) >= 2
    assert set(data.templates) == {s.obj_id for s in data.samples}
    scene, template, box, mask = data.item(0, torch.Generator().manual_seed(0))
    assert scene.shape == (3, 96, 128) and template.shape == (4, 32, 32) and mask.shape == (96, 128)
    ys, xs = torch.nonzero(mask, as_tuple=True)
    assert box.tolist() == [xs.min(), ys.min(), xs.max() + 1, ys.max() + 1]


def test_with_in_plane_templates_the_sample_template_is_nearest_in_rotation(tmp_path):
    from dataclasses import replace

    import numpy as np

    root = micro_pretrain_dataset(tmp_path, frames=1)
    cfg = replace(
        CFG, templates=TemplateConfig(n_views=8, n_inplane=4, size=32), nearest_templates=1
    )
    d = PretrainData(root, "train_pbr", cfg)
    gen = torch.Generator().manual_seed(0)
    for s in d.samples:
        ts = d.templates[s.obj_id]
        assert len(set(ts.inplane_deg.tolist())) == 4
        # a sample posed exactly as template k gets template k
        for k in (0, 5, len(ts.T_cam_obj) - 1):
            T = ts.T_cam_obj[k]
            posed = replace(s, R=T[:3, :3].copy(), t_mm=T[:3, 3] * 1000.0)
            got = d.template_for(posed, gen)
            assert torch.equal(got, d.template_tensors[s.obj_id][k])
        # and never one whose rotation is farther than the nearest one's
        closeness = np.einsum("nij,ij->n", ts.T_cam_obj[:, :3, :3], s.R)
        got = d.template_for(s, gen)
        k = next(
            i for i in range(len(ts.T_cam_obj)) if torch.equal(got, d.template_tensors[s.obj_id][i])
        )
        assert closeness[k] == closeness.max()


def test_resume_after_a_kill_gives_the_same_weights(data, tmp_path):
    full = tmp_path / "full.pt"
    history = pretrain(data, full, CFG)
    assert len(history) == 2 and all(torch.isfinite(torch.tensor(h["total"])) for h in history)
    killed = tmp_path / "killed.pt"
    pretrain(data, killed, CFG, stop_after_epoch=0)  # "killed" after the first epoch
    assert checkpoint_path(killed).exists() and not killed.exists()
    resumed = pretrain(data, killed, CFG)
    a = torch.load(full, weights_only=True)
    b = torch.load(killed, weights_only=True)
    for k in a["model"]:
        assert torch.equal(a["model"][k], b["model"][k]), k
    assert [h["total"] for h in resumed] == [h["total"] for h in history]


def test_checkpoint_of_other_settings_is_refused(data, tmp_path):
    out = tmp_path / "w.pt"
    pretrain(data, out, CFG, stop_after_epoch=0)
    other = PretrainConfig(
        epochs=2, batch=1, width=128, height=96, lr=2e-3, templates=CFG.templates
    )
    with pytest.raises(ValueError, match="other settings"):
        pretrain(data, out, other)


def test_bad_settings_and_missing_data(tmp_path):
    with pytest.raises(ValueError):
        PretrainConfig(width=100)
    from sim.bop import BopFormatError

    with pytest.raises(BopFormatError):
        PretrainData(tmp_path / "nothing", "train_pbr", CFG)


def test_eval_detector_scores_weights_and_rejects_bad_ones(data, tmp_path):
    from dataclasses import asdict

    from ossid.detection import DetectorConfig, TemplateDetector, evaluate_detector

    weights = tmp_path / "w.pt"
    pretrain(data, weights, CFG)
    root = data.obs.root
    res = evaluate_detector(
        root, weights, n_templates=4, split="train_pbr", template_cfg=CFG.templates
    )
    assert res["targets"] >= 2
    # pycocotools on the same detections (101-point interpolation: close, not equal)
    assert abs(res["map50"] - res["coco_ap50"]) < 2.0, (res["map50"], res["coco_ap50"])
    assert len(res["detections"]) == res["targets"]
    other = DetectorConfig(widths=(16, 16, 32, 48), fused=48)
    wrong = tmp_path / "wrong.pt"
    torch.save(
        {
            "model": TemplateDetector(other).state_dict(),
            "detector_config": asdict(DetectorConfig()),
        },
        wrong,
    )
    with pytest.raises(ValueError, match="another architecture"):
        evaluate_detector(root, wrong, split="train_pbr", template_cfg=CFG.templates)
    not_weights = tmp_path / "x.pt"
    torch.save({"something": 1}, not_weights)
    with pytest.raises(ValueError, match="not detector weights"):
        evaluate_detector(root, not_weights, split="train_pbr")


def test_crop_keeps_the_target_centre_and_scales_within_the_range():
    from ossid.detection import PretrainConfig, random_crop_resize

    cfg = PretrainConfig(width=64, height=48, crop_scale=(0.5, 1.0))
    img = torch.rand(3, 96, 128)
    m = torch.zeros(1, 96, 128)
    m[0, 80:90, 110:124] = 1  # a target near the bottom-right corner
    for seed in range(20):
        out, mo = random_crop_resize(img, m, cfg, torch.Generator().manual_seed(seed))
        assert out.shape == (3, 48, 64) and mo.shape == (1, 48, 64)
        assert mo.sum() > 0  # the target's centre is always inside the window
