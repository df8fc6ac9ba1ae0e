"""The online loop's real parts on a mini dataset: the stream sees no ground truth,
pseudo-labels of true poses reproduce the visible masks; a slow end-to-end run."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
import torch

from ossid.common import unrle
from ossid.online import (
    FinetuneConfig,
    Finetuner,
    GroundTruthStore,
    Label,
    Labeler,
    Stream,
    TemplateBank,
)
from ossid.templates import TemplateConfig
from sim.generate import generate
from tests.helpers import paper_adapt
from tests.test_generate import mini_config

SMALL_TEMPLATES = TemplateConfig(n_views=8, n_inplane=1, size=32)


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("online")
    cfg = mini_config(
        tmp,
        scenes=1,
        frames=3,
        extra=["sensor.depth.enabled=false", "sensor.rgb.enabled=false", "objects.count=[2, 2]"],
    )
    generate(cfg, tmp / "data")
    return tmp / "data"


def untrained_weights(tmp_path, scorer_meta: dict):
    """(detector, scorer) weight files of untrained models; the scorer carries ``scorer_meta``
    (its calibrated thresholds)."""
    from dataclasses import asdict

    from ossid.detection import DetectorConfig, TemplateDetector
    from ossid.pose import PointScorer, save_scorer

    torch.manual_seed(0)
    det, scorer = tmp_path / "det.pt", tmp_path / "scorer.pt"
    torch.save(
        {
            "model": TemplateDetector().state_dict(),
            "detector_config": asdict(DetectorConfig()),
            "pretrain_config": {"infer_scale": 1.0},
        },
        det,
    )
    save_scorer(PointScorer(), scorer, scorer_meta)
    return det, scorer


def strip_ground_truth(data, dest):
    """A copy of ``data`` with every ground-truth file deleted (poses, infos, masks, COCO, the
    simulation's own record and config) and the camera's world pose stripped: what a robot
    has (:func:`tests.test_guard_recipe.robot_copy`)."""
    from tests.test_guard_recipe import robot_copy

    return robot_copy(data, dest)


def test_stream_works_without_any_ground_truth_file(data, tmp_path):
    s = Stream(strip_ground_truth(data, tmp_path / "blind"))
    assert len(s.targets()) > 0
    t = s.targets()[0]
    o = s.observation(t.scene_id, t.im_id)
    assert o.rgb.ndim == 3 and o.depth_mm.max() > 0
    assert set(s.names) >= {t.obj_id for t in s.targets()}


@pytest.mark.parametrize("variant", ["ossid", "ossid_conf_filter", "transductive"])
def test_the_self_supervised_loop_gives_the_same_outputs_without_ground_truth(
    data, tmp_path, variant
):
    """The guard against a ground-truth leak: the real loop (detector, pose estimator,
    labeler, finetuner; thresholds that accept every pose, so labels and rounds happen) on
    the dataset and on a copy without any ground-truth file. A read of ground truth crashes
    on the copy; a use of it changes the outputs. Every record field but the measured times
    must be equal, and the labels too."""

    from ossid.run import RunConfig, adapt_variant

    blind = strip_ground_truth(data, tmp_path / "blind")
    assert not list(blind.rglob("scene_gt*.json")) and not list(blind.rglob("mask_visib"))
    det, scorer = untrained_weights(tmp_path, {"threshold": -1e9, "confidence_threshold": -1.0})

    def run(root, out):
        exp = RunConfig(
            data=str(root),
            detector=str(det),
            scorer=str(scorer),
            variants=(variant,),
            pose_cache=False,  # a shared cache would hide a difference
            adapt=paper_adapt(
                n_templates=4,
                rounds={"every": 2},
                policy={"warmup_targets": 2, "conf_filter": 0.0},
                transductive={"epochs": 2},
                accept={"quantity": "confidence"},
            ),
        )
        state = adapt_variant(exp, variant, out).state
        times = ("t_detector", "t_pose", "t_finetune")
        records = [{k: v for k, v in r.to_dict().items() if k not in times} for r in state.records]
        return records, [lb.to_dict() for lb in state.labels], state.rounds

    with_gt = run(data, tmp_path / "a" / variant)
    without = run(blind, tmp_path / "b" / variant)
    assert with_gt[1] and with_gt[2] >= 1  # labels were made and trained on
    assert without == with_gt


def test_adapt_on_an_unlabelled_stream_then_evaluate_equals_adapt_with_ground_truth(
    data, tmp_path, capsys
):
    """`ossid adapt` on a recording without ground truth: the self-supervised variants run
    and write their outputs unscored; the oracle is refused by name before anything runs;
    `ossid evaluate` against the stream with ground truth gives the figures a run on it
    gives directly."""
    import json

    from ossid.cli import main

    blind = strip_ground_truth(data, tmp_path / "blind")
    det, scorer = untrained_weights(tmp_path, {"threshold": -1e9, "confidence_threshold": -1.0})
    cfg = tmp_path / "exp.yaml"
    cfg.write_text(
        f"base: paper\ndetector: {det}\nscorer: {scorer}\nvariants: [baseline, ossid]\n"
        "adapt:\n  n_templates: 4\n  rounds: {every: 2}\n  accept: {quantity: confidence}\n"
    )
    refused = tmp_path / "refused"
    args = ["adapt", str(cfg), "--data", str(blind), "--out", str(refused)]
    assert main([*args, "variants=[baseline, oracle]"]) == 2
    err = capsys.readouterr().err
    assert "oracle" in err and "ground truth" in err and not refused.exists()

    run = tmp_path / "run"
    assert main(["adapt", str(cfg), "--data", str(blind), "--out", str(run)]) == 0
    out = capsys.readouterr().out
    assert "no ground truth" in out and "ossid evaluate" in out
    for v in ("baseline", "ossid"):
        for name in ("detections.json", "results.csv", "records.json", "labels.json"):
            assert (run / v / name).is_file(), (v, name)
        m = json.loads((run / v / "metrics.json").read_text())
        assert m["evaluated"] is False and "det_map50" not in m
    assert json.loads((run / "ossid" / "labels.json").read_text())  # labels were made
    assert "No ground truth" in (run / "table.md").read_text()

    direct = tmp_path / "direct"
    assert main(["adapt", str(cfg), "--data", str(data), "--out", str(direct)]) == 0
    assert main(["evaluate", str(run), "--data", str(data)]) == 0
    capsys.readouterr()
    for v in ("baseline", "ossid"):
        a = json.loads((run / v / "metrics.json").read_text())
        b = json.loads((direct / v / "metrics.json").read_text())
        for k in ("det_map50", "seg_miou", "pose_ar", "labels", "rounds", "label_rounds"):
            assert a[k] == b[k], (v, k)
    assert (run / "intervals.json").is_file()
    # a stream with other targets is refused
    assert main(["evaluate", str(run), "--data", str(tmp_path / "none")]) == 2


def test_the_inventory_setting_runs_without_the_target_list_and_counts_false_positives(
    data, tmp_path, capsys
):
    """`ossid adapt ... targets=inventory` on a recording with no ground truth and no BOP 2019
    list: every object of the inventory is queried in every frame; `ossid evaluate` scores it
    as a run on the stream with ground truth would, with false positives counted."""
    import json

    from ossid.cli import main

    blind = strip_ground_truth(data, tmp_path / "blind")
    (blind / "test_targets_bop19.json").unlink()
    inventory = json.loads((blind / "inventory.json").read_text())
    det, scorer = untrained_weights(tmp_path, {"threshold": -1e9, "confidence_threshold": -1.0})
    cfg = tmp_path / "exp.yaml"
    cfg.write_text(
        f"base: paper\ndetector: {det}\nscorer: {scorer}\nvariants: [baseline, ossid]\n"
        "targets: inventory\nadapt:\n  n_templates: 4\n  rounds: {every: 2}\n"
        "  accept: {quantity: confidence}\n"
    )
    run, direct = tmp_path / "run", tmp_path / "direct"
    assert main(["adapt", str(cfg), "--data", str(blind), "--out", str(run)]) == 0
    records = json.loads((run / "ossid" / "records.json").read_text())
    n_frames = len({(r["scene_id"], r["im_id"]) for r in records})
    assert len(records) == n_frames * sum(len(v) for v in inventory.values())
    assert main(["adapt", str(cfg), "--data", str(data), "--out", str(direct)]) == 0
    assert main(["evaluate", str(run), "--data", str(data)]) == 0
    capsys.readouterr()
    for v in ("baseline", "ossid"):
        a = json.loads((run / v / "metrics.json").read_text())
        b = json.loads((direct / v / "metrics.json").read_text())
        assert a["det_ap_kind"] == "coco_fp" and a["targets_setting"] == "inventory"
        for k in ("det_map50", "seg_miou", "pose_ar", "pose_det_ap", "labels", "label_rounds"):
            assert a[k] == b[k], (v, k)


def test_adapt_and_evaluate_a_dataset_laid_out_as_the_bop_site_does(data, tmp_path, capsys):
    """A BOP-site download (LM-O, YCB-V) has no models_names.json and no ossid_dataset.json:
    the objects' meshes and templates come from its own models/obj_XXXXXX.ply."""
    import json

    from ossid.cli import main
    from ossid.online import Stream

    site = tmp_path / "ycbv_like"
    shutil.copytree(data, site)
    for name in ("models/models_names.json", "ossid_dataset.json", "test_gt_coco.json"):
        (site / name).unlink()
    names = Stream(site).names
    own = (site / "models").resolve()
    assert names and all(n == f"bop/{own}/{i}" for i, n in names.items())
    det, scorer = untrained_weights(tmp_path, {"threshold": 0.0, "confidence_threshold": 0.5})
    cfg = tmp_path / "exp.yaml"
    cfg.write_text(
        f"data: {site}\ndetector: {det}\nscorer: {scorer}\nvariants: [baseline]\n"
        "adapt:\n  n_templates: 4\n"
    )
    assert main(["adapt", str(cfg), "--out", str(tmp_path / "run")]) == 0, capsys.readouterr().err
    m = json.loads((tmp_path / "run" / "baseline" / "metrics.json").read_text())
    assert m["evaluated"] and m["targets"] == len(Stream(site).targets())


def test_pseudo_label_of_the_true_pose_is_the_visible_mask(data):
    stream = Stream(data)
    gt = GroundTruthStore(data)
    labeler = Labeler(stream, TemplateBank(stream.names, SMALL_TEMPLATES))
    try:
        for t in stream.targets()[:4]:
            o = stream.observation(t.scene_id, t.im_id)
            g = next(g for g in gt.instances(t.scene_id, t.im_id) if g.obj_id == t.obj_id)
            true = gt.mask_visib(t.scene_id, t.im_id, g.gt_index)
            lab = labeler.label(o, t.obj_id, g.T_cam_obj_m, frame=0)
            if true.sum() < labeler.min_px:
                assert lab is None
                continue
            m = unrle(lab.mask_rle)
            iou = (m & true).sum() / (m | true).sum()
            assert iou > 0.95, iou
            ys, xs = np.nonzero(m)
            assert lab.box == [xs.min(), ys.min(), xs.max() + 1, ys.max() + 1]
            # the template follows the label's pose: nearest view direction to it
            view = -g.R.T @ g.t_mm
            dirs = labeler.bank.set(t.obj_id).view_dirs
            assert lab.template == int(np.argmax(dirs @ (view / np.linalg.norm(view))))
    finally:
        labeler.close()


def test_the_finetune_template_is_the_detectors_own_nearest_in_rotation(data):
    from dataclasses import replace

    from ossid.detection import ObjectDetector, TemplateDetector

    stream = Stream(data)
    cfg = replace(SMALL_TEMPLATES, n_inplane=4)
    t = stream.targets()[0]
    od = ObjectDetector(TemplateDetector().eval(), n_templates=5, template_cfg=cfg)
    bank = TemplateBank(stream.names, cfg, n_select=5)
    mine, theirs = bank.set(t.obj_id), od.template_set(t.obj_id, stream.names[t.obj_id])
    np.testing.assert_array_equal(mine.T_cam_obj, theirs.T_cam_obj)  # the same 5 templates
    assert len(set(mine.inplane_deg.tolist())) > 1
    for k in range(len(mine.T_cam_obj)):
        T = mine.T_cam_obj[k]
        assert bank.nearest(t.obj_id, T[:3, :3], T[:3, 3] * 1000.0) == k


def three_labels(stream):
    """One hand-made label (a 30 x 20 px box) of the stream's first target, three times."""
    from ossid.common import rle

    t = stream.targets()[0]
    m = np.zeros(stream.rgb(t.scene_id, t.im_id).shape[:2], bool)
    m[20:40, 30:60] = True
    return [Label(0, t.scene_id, t.im_id, t.obj_id, [30, 20, 60, 40], rle(m), 0)] * 3


def test_finetune_epoch_changes_weights_and_is_repeatable(data):
    from ossid.detection import TemplateDetector

    stream = Stream(data)
    bank = TemplateBank(stream.names, SMALL_TEMPLATES)
    labels = three_labels(stream)

    def one():
        torch.manual_seed(0)
        model = TemplateDetector()
        ft = Finetuner(model, stream.rgb, bank, FinetuneConfig(batch=2, lr=1e-3, scale=1.0))
        before = [p.detach().clone() for p in model.parameters()]
        losses = ft.epoch(labels, 0)
        return before, [p.detach() for p in model.parameters()], losses

    b1, a1, l1 = one()
    _, a2, l2 = one()
    assert any(not torch.equal(x, y) for x, y in zip(b1, a1))
    assert all(torch.equal(x, y) for x, y in zip(a1, a2)) and l1 == l2


def test_finetune_rounds_read_each_frame_once_and_train_as_without_the_cache(data):
    from ossid.detection import TemplateDetector
    from ossid.online import FrameCache

    stream = Stream(data)
    bank = TemplateBank(stream.names, SMALL_TEMPLATES)
    labels = three_labels(stream)  # three labels of one frame
    reads = []

    def frames(scene_id, im_id):
        reads.append((scene_id, im_id))
        return stream.rgb(scene_id, im_id)

    def train(cache_size: int):
        torch.manual_seed(0)
        model = TemplateDetector()
        ft = Finetuner(model, frames, bank, FinetuneConfig(batch=2, lr=1e-3, scale=0.5))
        ft.frame_cache = FrameCache(cache_size)
        losses = [ft.epoch(labels, r) for r in range(3)]
        return [p.detach() for p in model.parameters()], losses

    cached, l_cached = train(8)
    assert reads == [(labels[0].scene_id, labels[0].im_id)], reads
    reads.clear()
    plain, l_plain = train(0)  # nothing kept: every sample reads its frame
    assert len(reads) == 3 * len(labels)
    assert l_cached == l_plain and all(torch.equal(x, y) for x, y in zip(cached, plain))


def test_rounds_in_a_worker_process_train_as_in_the_loops_process(data):
    """Two rounds in a :class:`RoundWorker` (one torch thread) give the weights, optimizer
    state and step count of the same rounds in this process with one thread; the worker
    opens the stream and templates again from their pickles (arguments, not contents)."""
    import pickle

    from ossid.detection import TemplateDetector
    from ossid.online import RoundWorker

    stream = Stream(data)
    bank = TemplateBank(stream.names, SMALL_TEMPLATES)
    bank.set(stream.targets()[0].obj_id)
    assert len(pickle.dumps(bank)) < 2000 and len(pickle.dumps(stream.rgb)) < 2000
    labels = three_labels(stream)
    cfg = FinetuneConfig(batch=2, lr=1e-3, scale=0.5)

    def fresh():
        torch.manual_seed(0)
        return Finetuner(TemplateDetector(), stream.rgb, bank, cfg)

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        local = fresh()
        for r in range(2):
            local.epoch(labels, r)
    finally:
        torch.set_num_threads(threads)
    remote = fresh()
    before = [p.detach().clone() for p in remote.model.parameters()]
    worker = RoundWorker(remote, threads=1)
    try:
        for r in range(2):
            worker.submit(remote, labels, r)
            state, seconds = worker.result()
            remote.load_state_dict(state)
            assert seconds > 0
    finally:
        worker.close()
    assert not worker.process.is_alive()
    assert remote.steps == local.steps == 4  # 2 rounds of 2 batches
    assert any(not torch.equal(x, y) for x, y in zip(before, remote.model.parameters()))
    for x, y in zip(local.model.parameters(), remote.model.parameters()):
        assert torch.equal(x, y)
    a, b = local.opt.state_dict()["state"], remote.opt.state_dict()["state"]
    assert all(torch.equal(a[i]["exp_avg_sq"], b[i]["exp_avg_sq"]) for i in a)


def test_a_round_that_fails_in_the_worker_process_raises_with_its_traceback(data):
    from ossid.detection import TemplateDetector
    from ossid.online import RoundWorker

    stream = Stream(data)
    ft = Finetuner(TemplateDetector(), stream.rgb, TemplateBank(stream.names, SMALL_TEMPLATES),
                   FinetuneConfig(batch=2, scale=0.5))  # fmt: skip
    bad = [Label(0, 0, 999, 1, [0, 0, 4, 4], three_labels(stream)[0].mask_rle, 0)]
    worker = RoundWorker(ft)
    try:
        worker.submit(ft, bad, 0)  # image 999 does not exist
        with pytest.raises(RuntimeError, match="failed in its worker process") as info:
            worker.result()
        assert "Traceback" in str(info.value)
        worker.submit(ft, three_labels(stream), 0)  # the worker goes on serving
        assert worker.result()[0]["steps"] == 2
    finally:
        worker.close()


def test_frame_cache_keeps_the_most_recently_used():
    from ossid.online import FrameCache

    c = FrameCache(2)
    c.put("a", 1), c.put("b", 2)
    assert c.get("a") == 1  # "a" is now the most recent
    c.put("c", 3)
    assert c.get("b") is None and c.get("a") == 1 and c.get("c") == 3


@pytest.mark.slow
def test_end_to_end_adapt_on_a_mini_stream(data, tmp_path):
    """Real detector, estimator, labeler and finetuner through the harness."""
    from ossid.run import RunConfig, adapt_variant, evaluate_variant, write_variant_outputs

    # thresholds below every value: accept every pose
    det, scorer = untrained_weights(tmp_path, {"threshold": -1e9, "confidence_threshold": -1.0})
    exp = RunConfig(
        data=str(data),
        detector=str(det),
        scorer=str(scorer),
        variants=("ossid",),
        adapt=paper_adapt(n_templates=4, rounds={"every": 2}),
    )
    res = adapt_variant(exp, "ossid", tmp_path / "run" / "ossid")
    write_variant_outputs(tmp_path / "run" / "ossid", res)
    m = evaluate_variant(exp, tmp_path / "run" / "ossid", res)
    assert m["rounds"] >= 1 and m["labels"] >= 2
    assert m["labels"] == sum(r.labelled for r in res.state.records)
    # the reported mAP is the one of the written detections (read back, scored here)
    import json

    from ossid.common import unrle
    from ossid.evaluation import TargetResult, box_iou, gt_boxes_masks, mean_ap

    gt = GroundTruthStore(data)
    dets = {
        (d["scene_id"], d["im_id"], d["category_id"]): d
        for d in json.loads((tmp_path / "run" / "ossid" / "detections.json").read_text())
    }
    results, images = [], {}
    for t in Stream(data).targets():
        _, boxes, _ = gt_boxes_masks(gt, t.scene_id, t.im_id, t.obj_id)
        if not boxes:
            continue
        image = images.setdefault((t.scene_id, t.im_id), len(images))
        d = dets.get((t.scene_id, t.im_id, t.obj_id))
        if d is None:
            results.append(TargetResult(image, t.obj_id, tuple(boxes[0]), None))
            continue
        x, y, w, h = d["bbox"]
        box = (x, y, x + w, y + h)
        k = int(np.argmax([box_iou(box, b) for b in boxes]))
        assert unrle(d["segmentation"]).any()
        results.append(TargetResult(image, t.obj_id, tuple(boxes[k]), box, d["score"]))
    assert mean_ap(results)["map50"] == pytest.approx(m["det_map50"], abs=1e-9)
    assert (tmp_path / "run" / "ossid" / "results.csv").exists()


def test_adapt_cli_skips_a_finished_variant_and_shares_pose_searches(data, tmp_path, capsys):
    """Two commands into one run directory: the second finds the first's finished variant
    (not run again) and a new variant that searches the same regions hits the pose cache."""
    import json

    from ossid.cli import main

    det, scorer = untrained_weights(tmp_path, {"threshold": 0.0, "confidence_threshold": 0.5})
    cfg = tmp_path / "exp.yaml"
    cfg.write_text(
        f"data: {data}\ndetector: {det}\nscorer: {scorer}\nvariants: [baseline]\n"
        "adapt:\n  n_templates: 4\n"
    )
    run = tmp_path / "run"
    assert main(["adapt", str(cfg), "--out", str(run)]) == 0
    first = (run / "baseline" / "metrics.json").read_text()
    # ossid_conf_filter with an impossible crop score searches the full frame, like zephyr;
    # zephyr then finds every one of its searches in the cache
    args = ["variants=[baseline, ossid_conf_filter, zephyr]", "adapt.policy.conf_filter=2.0"]
    assert main(["adapt", str(cfg), "--out", str(run), "adapt.n_templates=4", *args]) == 0
    out = capsys.readouterr().out

    records = json.loads((run / "zephyr" / "records.json").read_text())
    assert records and all(r["pose_cached"] for r in records)
    # the baseline does not read conf_filter (not part of its key): found finished
    assert out.count("not run again") == 1 and "baseline: finished before" in out
    assert (run / "baseline" / "metrics.json").read_text() == first
    assert main(["adapt", str(cfg), "--out", str(run), "adapt.n_templates=4", *args]) == 0
    assert capsys.readouterr().out.count("not run again") == 3


def test_a_checkpoint_from_other_settings_is_not_resumed(data, tmp_path):
    from ossid.run import RunConfig, adapt_variant

    det, scorer = untrained_weights(tmp_path, {"threshold": 0.0, "confidence_threshold": 0.5})

    def exp(every):
        adapt = paper_adapt(n_templates=4, rounds={"every": every})
        return RunConfig(data=str(data), detector=str(det), scorer=str(scorer), adapt=adapt)

    def rounds(records, every):  # rounds start at the first frame end with `every` new labels
        n_rounds, new = 0, 0
        for k, r in enumerate(records):
            new += r.labelled
            last = k + 1 == len(records) or (records[k + 1].scene_id, records[k + 1].im_id) != (
                r.scene_id,
                r.im_id,
            )
            if last and new >= every:
                n_rounds, new = n_rounds + 1, 0
        return n_rounds

    out = tmp_path / "run" / "oracle"
    first = adapt_variant(exp(2), "oracle", out, resume_key="every-2")
    recs = first.state.records
    assert sum(r.labelled for r in recs) > 4  # the oracle labels (almost) every target
    assert first.state.rounds == rounds(recs, 2)
    same = adapt_variant(exp(2), "oracle", out, resume_key="every-2")  # resumes: nothing to do
    assert same.state.rounds == rounds(recs, 2)
    other = adapt_variant(exp(3), "oracle", out, resume_key="every-3")
    assert other.state.rounds == rounds(other.state.records, 3) != rounds(recs, 2)
    assert len(list((out / "snapshots").glob("round_*.pt"))) == other.state.rounds


def test_eval_detector_on_a_target_without_a_ground_truth_instance_names_the_file(data, tmp_path):
    import json

    from ossid.detection import evaluate_detector
    from sim.bop import BopFormatError

    bad = tmp_path / "bad"
    shutil.copytree(data, bad)
    t = Stream(bad).targets()[0]
    gt_file = bad / "test" / f"{t.scene_id:06d}" / "scene_gt.json"
    scene_gt = json.loads(gt_file.read_text())
    scene_gt[str(t.im_id)] = [g for g in scene_gt[str(t.im_id)] if g["obj_id"] != t.obj_id]
    gt_file.write_text(json.dumps(scene_gt))
    (bad / "test" / f"{t.scene_id:06d}" / "scene_gt_info.json").unlink()
    det, _ = untrained_weights(tmp_path, {})
    with pytest.raises(BopFormatError, match="no ground-truth instance") as e:
        evaluate_detector(bad, det, n_templates=4, template_cfg=SMALL_TEMPLATES)
    assert str(gt_file) in str(e.value)


def test_adapt_on_a_stream_with_no_targets_exits_2_and_writes_nothing(data, tmp_path, capsys):
    from ossid.cli import main

    empty = tmp_path / "empty"
    shutil.copytree(data, empty)
    (empty / "test_targets_bop19.json").write_text("[]")
    det, scorer = untrained_weights(tmp_path, {"threshold": 0.0, "confidence_threshold": 0.5})
    cfg = tmp_path / "exp.yaml"
    cfg.write_text(f"data: {empty}\ndetector: {det}\nscorer: {scorer}\nvariants: [baseline]\n")
    assert main(["adapt", str(cfg), "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert "no test targets" in err and "test_targets_bop19.json" in err
    assert not (tmp_path / "run").exists()
    # the inventory setting reads no BOP 2019 list: its error names the image list it reads
    (empty / "test_targets_bop24.json").write_text("[]")
    assert main(["adapt", str(cfg), "--out", str(tmp_path / "run"), "targets=inventory"]) == 2
    err = capsys.readouterr().err
    assert "test_targets_bop24.json" in err and "inventory setting" in err
    assert not (tmp_path / "run").exists()


def test_adapt_on_poses_without_masks_says_so_before_the_run(data, tmp_path, capsys):
    """scene_gt.json without mask_visib/ (a writer that skipped the toolkit's calc_gt_masks):
    refused before any target runs, naming what is missing and `ossid index`; once index
    computed them, the same command runs."""
    from ossid.cli import main

    bare = tmp_path / "bare"
    shutil.copytree(data, bare)
    for scene in (bare / "test").iterdir():
        shutil.rmtree(scene / "mask_visib")
    det, scorer = untrained_weights(tmp_path, {"threshold": 0.0, "confidence_threshold": 0.5})
    cfg = tmp_path / "exp.yaml"
    cfg.write_text(f"data: {bare}\ndetector: {det}\nscorer: {scorer}\nvariants: [baseline]\n")
    assert main(["adapt", str(cfg), "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert "has scene_gt.json but not mask_visib" in err and "ossid index" in err
    assert not (tmp_path / "run").exists()
    assert main(["index", str(bare)]) == 0
    assert main(["adapt", str(cfg), "--out", str(tmp_path / "run"), "max_frames=1"]) == 0


@pytest.mark.parametrize("region_mode", ["full", "gt-box"])
def test_calibration_poses_on_the_region_it_names(data, tmp_path, monkeypatch, region_mode):
    """``--region full`` calibrates the full-frame poses (warm-up, fallbacks): the estimator
    is given no region and the configured sampling; ``gt-box`` the enlarged visible box."""
    from ossid.pose import PoseEstimator, calibration_records, pose_config
    from ossid.pose.region import Region

    _, scorer = untrained_weights(tmp_path, {})
    seen = []
    real = PoseEstimator.estimate

    def spy(self, o, obj, region=None, ctx=None):
        seen.append((region, self.cfg.hypotheses.max_scene_points))
        return real(self, o, obj, region, ctx)

    monkeypatch.setattr(PoseEstimator, "estimate", spy)
    cfg = pose_config(False, "coarse") if region_mode == "full" else None
    recs = calibration_records(
        data, "test", scorer, cfg=cfg, max_targets=2, region_mode=region_mode
    )
    assert len(seen) == 2 and len(recs) <= 2
    for region, cap in seen:
        if region_mode == "full":
            assert region is None and cap == 5000
        else:
            assert isinstance(region, Region) and region.box is not None and cap is None


def test_the_windowed_mask_head_equals_the_full_head_inside_each_window():
    """``windowed_forward``: the heads as the full forward; the mask logits inside each
    sample's window as the full head's (the window cut one cell wider where the image goes
    on), the background constant outside; a window over the whole frame gives the full
    forward's mask."""
    from ossid.detection import TemplateDetector
    from ossid.online.finetune import OUTSIDE_LOGIT, mask_windows, windowed_forward

    torch.manual_seed(0)
    model = TemplateDetector().eval()
    scenes, templates = torch.rand(2, 3, 64, 96), torch.rand(2, 4, 32, 32)
    boxes = torch.tensor([[10.0, 8.0, 30.0, 24.0], [60.0, 30.0, 95.0, 63.0]])  # one at the edge
    with torch.no_grad():
        full = model(scenes, templates)
        part = windowed_forward(model, scenes, templates, boxes, 1.5)
        whole = windowed_forward(model, scenes, templates, boxes, 100.0)
    for k in ("objectness", "heatmap", "box_ltrb"):
        assert torch.equal(full[k], part[k])
    windows = mask_windows(boxes, 1.5, (16, 24))
    assert windows[0] == (1, 7, 1, 9) and windows[1] == (5, 16, 12, 24)  # clipped
    inside = torch.zeros(2, 16, 24, dtype=torch.bool)
    for i, (a, b, c, d) in enumerate(windows):
        inside[i, a:b, c:d] = True
    torch.testing.assert_close(part["mask"][inside], full["mask"][inside], rtol=1e-5, atol=1e-5)
    assert torch.all(part["mask"][~inside] == OUTSIDE_LOGIT)
    torch.testing.assert_close(whole["mask"], full["mask"], rtol=1e-5, atol=1e-5)


def test_a_round_with_the_mask_crop_trains_and_repeats(data):
    from ossid.detection import TemplateDetector

    stream = Stream(data)
    bank = TemplateBank(stream.names, SMALL_TEMPLATES)

    def one(mask_crop):
        torch.manual_seed(0)
        model = TemplateDetector()
        cfg = FinetuneConfig(batch=2, lr=1e-3, scale=0.5, mask_crop=mask_crop)
        ft = Finetuner(model, stream.rgb, bank, cfg)
        losses = ft.epoch(three_labels(stream), 0)
        return [p.detach() for p in model.parameters()], losses

    plain, l_plain = one(None)
    cropped, l_cropped = one(1.5)
    again, l_again = one(1.5)
    assert all(torch.equal(x, y) for x, y in zip(cropped, again)) and l_cropped == l_again
    assert any(not torch.equal(x, y) for x, y in zip(plain, cropped))
    # the terms other than the mask see the same forward at the first step: same objectness
    assert l_cropped["mask"] < l_plain["mask"] and l_cropped["objectness"] > 0


def test_a_cheap_round_trains_repeats_and_keeps_the_frozen_stages(data):
    """Windows (one whole frame a batch) and the stem and stride-4 block frozen: the round
    repeats bit for bit, leaves those two stages as they were and moves the rest."""
    from ossid.detection import TemplateDetector

    stream = Stream(data)
    bank = TemplateBank(stream.names, SMALL_TEMPLATES)

    def one():
        torch.manual_seed(0)
        model = TemplateDetector()
        before = {k: v.clone() for k, v in model.state_dict().items()}
        cfg = FinetuneConfig(batch=2, lr=1e-3, scale=0.5, window=64, full_frames=1, freeze_at=2)
        losses = Finetuner(model, stream.rgb, bank, cfg).epoch(three_labels(stream), 0)
        return before, model.state_dict(), losses

    before, after, losses = one()
    _, again, losses_again = one()
    assert losses == losses_again and all(torch.equal(after[k], again[k]) for k in after)
    assert not torch.equal(before["s8.0.weight"], after["s8.0.weight"])
    assert not torch.equal(before["mask_up.0.weight"], after["mask_up.0.weight"])
    assert all(torch.equal(before[k], after[k]) for k in after if k.startswith(("stem.", "s4.")))
