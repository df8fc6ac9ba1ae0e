"""Scorer pretraining on pretrain-split data (`ossid pretrain-scorer`).

For every annotated instance (visible fraction >= ``min_visib_fract``) of a BOP dataset of
*pretrain* objects, hypotheses are generated inside the instance's visible box enlarged 1.2x
(as the OSSID loop's crops), plus ``n_perturbed`` small perturbations of the ground truth
(so every set holds near-correct poses to rank); each hypothesis gets its ADD error against
the ground truth and its point features. The scorer is trained with ZePHyR's loss, one
target's hypotheses per term. Ground truth is used here only as the training signal on
objects disjoint from the novel ones.
"""

from __future__ import annotations

import io
import logging
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from ossid.pose.estimator import PoseConfig
from ossid.pose.features import FrameContext
from ossid.pose.hypotheses import generate_hypotheses
from ossid.pose.objects import make_pose_object
from ossid.pose.region import Region
from ossid.pose.scorer import PointScorer, add_error, point_features, zephyr_loss
from sim.assets import load_object
from sim.atomic import atomic_write_bytes
from sim.bop import model_names, open_bop

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class ScorerTrainConfig:
    epochs: int = 30
    lr: float = 1e-3
    weight_decay: float = 1e-5
    targets_per_step: int = 8
    seed: int = 0
    min_visib_fract: float = 0.3
    n_perturbed: int = 4
    crop_enlarge: float = 1.2
    max_targets: int | None = None
    pose: PoseConfig = field(default_factory=PoseConfig)


def _perturb(T: np.ndarray, rng: np.random.Generator, n: int, diameter: float) -> np.ndarray:
    """n poses near T: rotation 1-15 deg about a random axis, translation 1-10% of diameter."""
    from scipy.spatial.transform import Rotation

    out = np.tile(T, (n, 1, 1))
    for k in range(n):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        dR = Rotation.from_rotvec(axis * np.radians(rng.uniform(1, 15))).as_matrix()
        out[k, :3, :3] = dR @ T[:3, :3]
        d = rng.normal(size=3)
        out[k, :3, 3] = T[:3, 3] + d / np.linalg.norm(d) * rng.uniform(0.01, 0.1) * diameter
    return out


def collect_targets(
    root: str | Path, split: str, cfg: ScorerTrainConfig, progress=None
) -> list[dict]:
    """Hypothesis sets of every instance: dicts with ``feats`` (N, P, 7) float16, ``valid``
    (N, P), ``errors`` (N,) ADD in metres, ``diameter``, ``obj_id``, ``scene_id``, ``im_id``,
    ``scores_input`` (N,) 1 for the estimator's own hypotheses, 0 for the perturbations."""
    obs, gt = open_bop(root, split)
    names = model_names(root)
    rng = np.random.default_rng(cfg.seed)
    jobs = [
        (s, i, g)
        for s in obs.scene_ids()
        for i in obs.image_ids(s)
        for g in gt.instances(s, i)
        if (g.visib_fract or 0) >= cfg.min_visib_fract and g.obj_id in names
    ]
    if cfg.max_targets is not None:
        jobs = jobs[: cfg.max_targets]
    objects, out, ctx_key, ctx = {}, [], None, None
    for n, (s, i, g) in enumerate(jobs):
        if g.obj_id not in objects:
            objects[g.obj_id] = make_pose_object(load_object(names[g.obj_id]))
        obj = objects[g.obj_id]
        o = obs.observation(s, i)
        depth_m = o.depth_mm.astype(np.float32) / 1000
        if ctx_key != (s, i):
            ctx, ctx_key = FrameContext.from_frame(o.rgb, depth_m, o.K), (s, i)
        x, y, w, h = g.bbox_visib
        e = (cfg.crop_enlarge - 1) / 2
        region = Region(box=(x - e * w, y - e * h, x + w + e * w, y + h + e * h))
        hyp = generate_hypotheses(o.rgb, depth_m, o.K, obj, cfg.pose.hypotheses, region)
        T_gt = g.T_cam_obj_m
        T = np.concatenate([hyp.T_cam_obj, _perturb(T_gt, rng, cfg.n_perturbed, obj.diameter_m)])
        feats, valid = point_features(T, obj, ctx, cfg.pose.n_points, rng)
        out.append(
            {
                "feats": feats.astype(np.float16),
                "valid": valid,
                "errors": add_error(T, T_gt, obj.points_m).astype(np.float32),
                "own": np.r_[np.ones(len(hyp)), np.zeros(cfg.n_perturbed)].astype(bool),
                "diameter": obj.diameter_m,
                "obj_id": g.obj_id,
                "scene_id": s,
                "im_id": i,
            }
        )
        if progress:
            progress(n + 1, len(jobs))
    return out


def save_targets(targets: list[dict], path: Path) -> None:
    """One npz of all sets (atomic)."""
    arrays = {}
    for k, t in enumerate(targets):
        for key, v in t.items():
            arrays[f"{k}/{key}"] = np.asarray(v)
    buf = io.BytesIO()
    np.savez(buf, n=len(targets), **arrays)
    atomic_write_bytes(path, buf.getvalue())


def load_targets(path: Path) -> list[dict]:
    z = np.load(path)
    keys = ("feats", "valid", "errors", "own", "diameter", "obj_id", "scene_id", "im_id")
    return [{key: z[f"{k}/{key}"] for key in keys} for k in range(int(z["n"]))]


def top1_metrics(scores: list[np.ndarray], targets: list[dict], own_only: bool = True) -> dict:
    """Rate of targets whose top-scored hypothesis has ADD < 0.1 diameter, next to the best
    achievable (any hypothesis under the bar); over the estimator's own hypotheses."""
    hit = best = 0
    for s, t in zip(scores, targets):
        m = t["own"] if own_only else np.ones(len(s), bool)
        if not m.any():
            continue
        ok = t["errors"][m] < 0.1 * float(t["diameter"])
        hit += bool(ok[int(np.argmax(s[m]))])
        best += bool(ok.any())
    n = len(targets)
    return {"top1_add10": 100.0 * hit / max(n, 1), "oracle_add10": 100.0 * best / max(n, 1)}


@torch.no_grad()
def score_sets(model: PointScorer, targets: list[dict]) -> list[np.ndarray]:
    model.eval()
    return [
        model(torch.from_numpy(t["feats"].astype(np.float32)), torch.from_numpy(t["valid"]))
        .numpy()
        .astype(float)
        for t in targets
    ]


def train_scorer(
    train: list[dict], val: list[dict], cfg: ScorerTrainConfig, on_epoch=None
) -> tuple[PointScorer, list[dict]]:
    """Trains a scorer; returns it and the per-epoch history (loss, val metrics)."""
    gen = torch.Generator().manual_seed(cfg.seed)
    with torch.random.fork_rng():
        torch.manual_seed(cfg.seed)
        model = PointScorer()
    opt = torch.optim.Adam(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    usable = [t for t in train if len(t["errors"]) > 1]
    history = []
    for epoch in range(cfg.epochs):
        model.train()
        order = torch.randperm(len(usable), generator=gen).tolist()
        total = 0.0
        for c in range(0, len(order), cfg.targets_per_step):
            loss = 0.0
            for k in order[c : c + cfg.targets_per_step]:
                t = usable[k]
                s = model(
                    torch.from_numpy(t["feats"].astype(np.float32)), torch.from_numpy(t["valid"])
                )
                loss = loss + zephyr_loss(s, torch.from_numpy(t["errors"]))
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += float(loss)
        rec = {"epoch": epoch, "loss": total / max(len(usable), 1)}
        if val:
            rec.update(
                {f"val_{k}": v for k, v in top1_metrics(score_sets(model, val), val).items()}
            )
        history.append(rec)
        if on_epoch:
            on_epoch(rec)
    return model, history


def save_scorer(model: PointScorer, path: Path, meta: dict) -> None:
    buf = io.BytesIO()
    torch.save(
        {
            "kind": "pose_scorer",
            "model": model.state_dict(),
            "scorer_config": dict(model.config),
            **meta,
        },
        buf,
    )
    atomic_write_bytes(path, buf.getvalue())
