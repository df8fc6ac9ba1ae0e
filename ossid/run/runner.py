"""The experiment harness behind ``ossid adapt CONFIG --out RUN_DIR [key=value ...]``.

:func:`run_experiment` runs the variants a config names on one dataset and writes, under RUN_DIR:
``config_resolved.json``; per variant ``VARIANT/results.csv`` (BOP), ``VARIANT/detections.json``
(COCO-style), ``VARIANT/records.json``, a checkpoint ``VARIANT/state.pt`` (a killed run
resumes from it), ``VARIANT/snapshots/`` (detector weights after each round); then
``metrics.json``, ``table.md`` (the paper's Table I layout) and the figures.
"""

from __future__ import annotations

import json
import logging
import shutil
import time
from collections.abc import Callable
from contextlib import AbstractContextManager, nullcontext
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np

from ossid.common import dataset_digest, file_digest, model_digest, settings_key
from ossid.detection import ObjectDetector, load_detector
from ossid.evaluation import ResultRow, write_results_csv
from ossid.online import (
    ACCEPTING,
    LEARNING,
    AcceptConfig,
    FinetuneConfig,
    Finetuner,
    GroundTruthStore,
    Labeler,
    LoopDetector,
    LoopPose,
    Stream,
    run_online,
    run_transductive,
    settings_read,
)
from ossid.online.labels import TemplateBank
from ossid.pose import ObjectCache, PoseCache, PoseEstimator, load_scorer, pose_config
from ossid.run.config import RunConfig, VariantRun
from ossid.run.scoring import (
    GT_VARIANTS,
    evaluate_variant,
    has_ground_truth,
    run_summary,
    variant_line,
    write_report,
)
from ossid.run.snapshots import snapshot_curve
from ossid.templates import TemplateConfig
from sim.atomic import atomic_torch_save, atomic_write_text
from sim.bop import BopFormatError, missing_ground_truth
from sim.configlib import ConfigError

log = logging.getLogger(__name__)


def adapt_variant(
    exp: RunConfig, variant: str, out: Path, progress=None, resume_key: str | None = None
) -> VariantRun:
    """Runs one variant's online loop on ``exp``'s dataset into ``out`` (resuming from its
    checkpoint) and returns what it gave. With a ``resume_key`` (:func:`variant_key`), a
    checkpoint written under other settings is discarded (the variant starts over) instead of
    being resumed. (:func:`ossid.testbed.run_variant` is this, written and scored, for
    users' tests.)"""
    out.mkdir(parents=True, exist_ok=True)
    if resume_key is not None:
        _discard_stale_checkpoint(out, resume_key)
    stream = variant_stream(exp, variant)
    scorer = load_scorer(exp.scorer)
    cfg = replace(exp.adapt, variant=variant, accept=calibrated_thresholds(exp.adapt, scorer.meta))
    od = ObjectDetector(exp.detector, cfg.n_templates, TemplateConfig(n_inplane=cfg.n_inplane))
    detector = LoopDetector(od, stream.names)
    pose = loop_pose(exp, scorer, out)
    # finetune templates: the nearest of the ones the detector matches at inference
    bank = TemplateBank(stream.names, od.template_cfg, cfg.n_templates)
    labeler = Labeler(stream, bank, cfg.visib_delta_mm, cfg.accept.min_px)
    finetuner = loop_finetuner(od, stream, bank, cfg)
    on_round = snapshot_writer(od, out / "snapshots")
    gt = GroundTruthStore(exp.data, exp.split) if variant == "oracle" else None
    obj_ids = sorted({t.obj_id for t in stream.targets()})
    detector.warm_up(obj_ids)
    pose.warm_up(obj_ids)
    for o in obj_ids:
        bank.set(o)
    t0 = time.perf_counter()
    try:
        if variant == "transductive":
            state = run_transductive(
                stream, cfg, detector, pose, labeler, finetuner, progress, out / "state.pt"
            )
        else:
            state = run_online(
                stream,
                cfg,
                detector,
                pose,
                labeler,
                finetuner,
                gt,
                out / "state.pt",
                progress,
                on_round,
                pretrained_detector(exp, cfg, stream),
            )
    finally:
        labeler.close()
    wall = time.perf_counter() - t0
    if variant == "transductive":
        on_round(state)
    atomic_torch_save({"model": od.model.state_dict()}, out / "detector_final.pt")
    return VariantRun(state, cfg, wall, stream)


def variant_stream(exp: RunConfig, variant: str) -> Stream:
    """The stream ``variant`` runs on and is scored on: every frame, but for the full-frame
    variant with ``zephyr_every`` > 1 (every N-th frame)."""
    every = exp.zephyr_every if variant == "zephyr" else 1
    return Stream(exp.data, exp.split, exp.max_frames, exp.targets, every)


def loop_pose(exp: RunConfig, scorer, out: Path) -> LoopPose:
    """The loop's pose source: the estimator on the scorer's model with the run's pose
    settings and, with ``pose_cache``, the searches the run's variants share
    (``RUN_DIR/pose_cache/KEY``, keyed by the settings, the scorer's weights and the dataset's
    contents)."""
    pose_cfg = pose_config(exp.icp, exp.full_frame_sampling)
    cache = None
    if exp.pose_cache:
        key = settings_key(
            asdict(pose_cfg), model_digest(scorer.model), dataset_digest(exp.data, exp.split)
        )
        cache = PoseCache(out.parent / "pose_cache" / key)
    return LoopPose(PoseEstimator(scorer.model, pose_cfg), ObjectCache.for_dataset(exp.data), cache)


def loop_finetuner(od: ObjectDetector, stream: Stream, bank: TemplateBank, cfg) -> Finetuner:
    """The finetuner of detector ``od``'s model on the stream's frames with the ``rounds``
    settings of ``cfg`` (an :class:`ossid.online.AdaptConfig`)."""
    r = cfg.rounds
    ft = FinetuneConfig(
        r.batch,
        r.lr,
        r.weight_decay,
        od.scale,
        cfg.seed,
        mask_crop=r.mask_crop,
        window=r.window,
        full_frames=r.full_frames,
        freeze_at=r.freeze_at,
        bf16=r.bf16,
        negatives=r.negatives,
    )
    return Finetuner(od.model, stream.rgb, bank, ft)


def snapshot_writer(od: ObjectDetector, snaps: Path):
    """The loop's ``on_round(state)``: the detector's weights after each round, with the
    round and the frames seen, into ``snaps/round_NNN.pt`` (the progress curve's input)."""
    snaps.mkdir(exist_ok=True)

    def on_round(state):
        seen = len({(r.scene_id, r.im_id) for r in state.records})
        atomic_torch_save(
            {"model": od.model.state_dict(), "round": state.rounds, "frames_seen": seen},
            snaps / f"round_{state.rounds:03d}.pt",
        )

    return on_round


def pretrained_detector(exp: RunConfig, cfg, stream: Stream):
    """A second detector on the pretrained weights (never finetuned) for the objects the
    finetuned weights have not trained on ``cfg.policy.min_object_labels`` labels of; None
    when the setting is off or the variant does not finetune."""
    if cfg.policy.min_object_labels == 0 or cfg.variant not in LEARNING:
        return None
    od = ObjectDetector(exp.detector, cfg.n_templates, TemplateConfig(n_inplane=cfg.n_inplane))
    detector = LoopDetector(od, stream.names)
    detector.warm_up(sorted({t.obj_id for t in stream.targets()}))
    return detector


def calibrated_thresholds(adapt, meta: dict) -> AcceptConfig:
    """``adapt.accept`` with its ``threshold``, ``score_threshold`` and
    ``full_frame_threshold`` completed: the config's, or else the scorer's calibrated ones for
    the ``accept.quantity`` quantity (``joint``: its joint_threshold pair; full frame: its
    ``--region full`` calibration, when made)."""
    acc = adapt.accept
    if acc.quantity == "joint":
        joint = meta.get("joint_threshold") or {}
        cal_c, cal_s = joint.get("confidence"), joint.get("score")
    else:
        key = "confidence_threshold" if acc.quantity == "confidence" else "threshold"
        cal_c, cal_s = meta.get(key), None
    full = acc.full_frame_threshold
    return replace(
        acc,
        threshold=acc.threshold if acc.threshold is not None else cal_c,
        score_threshold=acc.score_threshold if acc.score_threshold is not None else cal_s,
        full_frame_threshold=(
            full if full is not None else (meta.get("full_frame_threshold") or {}).get(acc.quantity)
        ),
    )


def _discard_stale_checkpoint(out: Path, key: str) -> None:
    marker = out / "settings_key"
    if (out / "state.pt").exists() and (not marker.exists() or marker.read_text() != key):
        log.warning("%s: checkpoint written under other settings; starting over", out)
        (out / "state.pt").unlink()
        shutil.rmtree(out / "snapshots", ignore_errors=True)
    atomic_write_text(marker, key)


def output_rows(records, carried_output: bool, seconds: dict) -> list[ResultRow]:
    """The BOP rows of ``records``: each target's own pose, or with ``carried_output``
    (``adapt.carry.output``) the carried pose where its label is the carried one, scored as
    its source pose was; ``seconds``: (scene_id, im_id) -> the frame's time."""
    by_frame = {r.frame: r for r in records}
    rows = []
    for r in records:
        R, t_mm, score = r.pose.R, r.pose.t_mm, r.pose.score
        if carried_output and r.carried and r.carry.R is not None:
            R, t_mm = r.carry.R, r.carry.t_mm
            score = by_frame[r.carry.source[2]].pose.score
        if R is None:
            continue
        row = (r.scene_id, r.im_id, r.obj_id, score, np.reshape(R, (3, 3)), np.asarray(t_mm))
        rows.append(ResultRow(*row, seconds[(r.scene_id, r.im_id)]))
    return rows


def write_variant_outputs(out: Path, res: VariantRun) -> None:
    """Writes a variant's outputs into ``out``: ``results.csv`` (BOP), ``detections.json``
    (COCO-style), ``records.json``, ``labels.json`` and ``rounds.json``."""
    state = res.state
    per_image: dict = {}
    for r in state.records:
        per_image[(r.scene_id, r.im_id)] = per_image.get((r.scene_id, r.im_id), 0.0) + (
            r.timing.detector + r.timing.pose + r.timing.finetune
        )
    rows = output_rows(state.records, res.cfg.carry.output, per_image)
    write_results_csv(out / "results.csv", rows)
    dets = [
        {
            "scene_id": r.scene_id,
            "im_id": r.im_id,
            "category_id": r.obj_id,
            "bbox": [d.box[0], d.box[1], d.box[2] - d.box[0], d.box[3] - d.box[1]],
            "score": d.score,
            "segmentation": d.mask_rle,
        }
        for r, d in ((r, r.detection) for r in state.records)
        if d.box is not None
    ]
    atomic_write_text(out / "detections.json", json.dumps(dets))
    atomic_write_text(out / "records.json", json.dumps([r.to_dict() for r in state.records]))
    atomic_write_text(out / "labels.json", json.dumps([lb.to_dict() for lb in state.labels]))
    atomic_write_text(out / "rounds.json", json.dumps(state.round_log, default=float))


def check_inputs(exp: RunConfig) -> dict:
    """Reads the dataset and both weights files before anything is written (ValueError or
    FileNotFoundError naming the file); returns the scorer's metadata."""
    if not Stream(exp.data, exp.split, exp.max_frames, exp.targets).targets():
        # the file the setting reads its queries from (listed) or its images from
        source = {"listed": "test_targets_bop19.json"}.get(exp.targets, "test_targets_bop24.json")
        raise BopFormatError(
            Path(exp.data) / source,
            f"no test targets in the scenes of {Path(exp.data) / exp.split} in the "
            f"{exp.targets} setting: nothing to run",
        )
    if has_ground_truth(exp.data, exp.split):  # scored at the end: say now what it lacks
        split_dir = Path(exp.data) / exp.split
        for scene in sorted(p for p in split_dir.iterdir() if p.is_dir() and p.name.isdigit()):
            missing = missing_ground_truth(scene)
            if missing:
                raise BopFormatError(
                    scene,
                    f"has scene_gt.json but not {', '.join(missing)}, which scoring reads: "
                    f"run `ossid index {exp.data}` first (it computes them from the poses and "
                    "models as the BOP toolkit does), or remove scene_gt.json to run unscored "
                    "and score later with `ossid evaluate`",
                )
    load_detector(exp.detector)
    return load_scorer(exp.scorer).meta


def variant_adapt_settings(adapt, variant: str) -> dict:
    """The ``adapt:`` settings a variant's outputs depend on: the sections (and fields) it
    reads (:func:`ossid.online.policies.settings_read`), dotted key -> value."""
    return settings_read(adapt, variant)


def variant_key(exp: RunConfig, variant: str, scorer_meta: dict) -> str:
    """The settings a variant's finished outputs depend on, hashed: the run's settings but
    the name, the variant list and the paths, the ``adapt:`` settings of :func:`variant_adapt_settings`,
    the contents of what the paths name (the dataset, the detector file, the scorer's weights:
    a file rewritten at the same path gives a new key), and, for the variants that accept
    poses, the scorer's calibrated thresholds (a recalibrated scorer changes what they do)."""
    # the paths are left out: their contents are keyed below (a moved or copied experiment
    # folder, its datasets inside it, keeps its finished runs)
    paths = ("data", "detector", "scorer")
    skip = ("name", "variants", "adapt", *paths)
    settings = {k: v for k, v in asdict(exp).items() if k not in skip}
    if variant != "zephyr" or exp.zephyr_every == 1:  # read by zephyr only; 1: as before it
        del settings["zephyr_every"]
    settings["adapt"] = variant_adapt_settings(exp.adapt, variant)
    settings["contents"] = {
        "data": dataset_digest(exp.data, exp.split),
        "detector": file_digest(exp.detector),
        "scorer": model_digest(load_scorer(exp.scorer).model),
    }
    if variant in ACCEPTING:
        calibrated = [
            scorer_meta.get(k)
            for k in (
                "threshold",
                "confidence_threshold",
                "joint_threshold",
                *(("full_frame_threshold",) if "full_frame_threshold" in scorer_meta else ()),
            )
        ]
        return settings_key({**settings, "calibrated": calibrated})
    return settings_key(settings)


def run_experiment(
    exp: RunConfig,
    out: Path,
    progress_for: Callable[[str], AbstractContextManager] | None = None,
    echo: Callable[[str], None] = log.info,
) -> dict:
    """Runs every variant of ``exp`` into ``out`` and writes ``config_resolved.json``,
    ``metrics.json``, ``table.md`` and the figures; returns the metrics by variant.

    A variant finished under the same settings (its ``VARIANT/metrics.json`` holds the same
    :func:`variant_key`) is not run again, so variants can run as separate (parallel)
    commands and a last one assembles the table. ``progress_for(variant)`` is a context
    manager giving a ``progress(done, total)`` callback; ``echo`` receives one line per
    variant.

    A stream without ground truth (a robot's own recording) runs the self-supervised
    variants and writes their outputs, timings and labels unscored (variants that need
    ground truth are refused before anything runs); :func:`ossid.experiment.evaluate_run`
    scores the run later against a dataset with it."""
    scorer_meta = check_inputs(exp)
    labelled = has_ground_truth(exp.data, exp.split)
    needs = [v for v in exp.variants if v in GT_VARIANTS]
    if not labelled and needs:
        raise ConfigError(
            "variants",
            needs,
            f"need{'s' if len(needs) == 1 else ''} ground truth, and {Path(exp.data) / exp.split} "
            "has none (no scene_gt.json): run the self-supervised variants only",
        )
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "config_resolved.json", json.dumps(asdict(exp), indent=1))
    metrics, curves, scatter = {}, {}, {}
    t_all = time.perf_counter()
    for v in exp.variants:
        key = variant_key(exp, v, scorer_meta)
        done = out / v / "metrics.json"
        if done.is_file():
            m = json.loads(done.read_text())
            if m.get("settings_key") == key:
                echo(f"{v}: finished before ({done}); not run again")
                if "score_vs_error" in m:
                    scatter[v] = m.pop("score_vs_error")
                if "map_curve" in m:
                    curves[v] = m["map_curve"]
                metrics[v] = m
                continue
        with progress_for(v) if progress_for else nullcontext(None) as progress:
            res = adapt_variant(exp, v, out / v, progress, key)
        write_variant_outputs(out / v, res)
        if labelled:
            m = evaluate_variant(exp, out / v, res)
            scatter[v] = m.pop("score_vs_error")
            if v != "zephyr" and exp.snapshot_curve:
                curves[v] = snapshot_curve(exp, out / v)
                m["map_curve"] = curves[v]
        else:
            m = run_summary(res)
        m["settings_key"] = key
        extra = {"score_vs_error": scatter[v]} if v in scatter else {}
        atomic_write_text(done, json.dumps({**m, **extra}, indent=1, default=float))
        metrics[v] = m
        echo(variant_line(v, m))
    metrics["_total_wall_s"] = time.perf_counter() - t_all
    return write_report(exp, out, metrics, curves, scatter, echo)
