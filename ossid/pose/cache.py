"""A disk cache of pose estimates shared by the variants of one experiment run.

The estimator is deterministic: the same frame, object, region and settings give the same
pose. Variants often ask for exactly that: ``baseline``, ``transductive``'s first pass and
``ossid`` until its first finetune all search the pretrained detector's crops, and
``ossid_conf_filter``'s full-frame fallbacks are ``zephyr``'s searches. A cache entry is keyed
by (scene, image, object, the region's pixels) inside a directory keyed by the estimator's
settings and scorer weights, so a hit is the identical computation.

Timing stays honest: a hit returns the *measured* per-stage times of the run that computed it,
so a variant's ms per frame is what it would cost without the cache. (The machine was the
same; its load may not have been.) Entries hold no hypothesis sets (``all_T``), only what the
loop reads. Writes are atomic, so two processes may share a directory.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict
from pathlib import Path

import numpy as np

from ossid.pose.confidence import DepthAgreement
from ossid.pose.estimator import EstimateResult
from ossid.pose.region import Region
from sim.atomic import atomic_write_text


def region_key(region: Region | None, shape: tuple[int, int]) -> str:
    if region is None:
        return "full"
    pix = region.pixel_mask(shape)
    return hashlib.sha1(np.packbits(pix).tobytes() + str(pix.shape).encode()).hexdigest()[:20]


class PoseCache:
    """``entry(scene, im, obj, region, shape)`` names a search's file (hashing the region once);
    ``get(entry)`` -> EstimateResult | None and ``put(entry, estimate)``."""

    def __init__(self, root: str | Path):
        self.root = Path(root)
        self.root.mkdir(parents=True, exist_ok=True)
        self.hits = self.misses = 0

    def entry(self, scene_id, im_id, obj_id, region, shape) -> Path:
        return (
            self.root / f"{scene_id:06d}_{im_id:06d}_{obj_id:06d}_{region_key(region, shape)}.json"
        )

    def get(self, path: Path) -> EstimateResult | None:
        if not path.is_file():
            self.misses += 1
            return None
        d = json.loads(path.read_text())
        self.hits += 1
        T = None if d["T_cam_obj"] is None else np.asarray(d["T_cam_obj"], float)
        agreement = DepthAgreement(**d["agreement"]) if d["agreement"] else None
        times = dict(d["times"], cached=True)
        return EstimateResult(
            T, d["score"], d["n_hypotheses"], times, confidence=d["confidence"], agreement=agreement
        )

    def put(self, path: Path, est: EstimateResult) -> None:
        d = {
            "T_cam_obj": None if est.T_cam_obj is None else np.asarray(est.T_cam_obj).tolist(),
            "score": est.score,
            "n_hypotheses": est.n_hypotheses,
            "times": {k: v for k, v in est.times.items() if k != "cached"},
            "confidence": est.confidence,
            "agreement": asdict(est.agreement) if est.agreement else None,
        }
        atomic_write_text(path, json.dumps(d), durable=False)  # inside the timed search
