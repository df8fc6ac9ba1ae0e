"""Zero-shot pose estimation: hypotheses, scoring, optional ICP (``estimate``).

The estimator sees what a robot sees: an RGB-D frame, its intrinsics, the object's model
(surface sample, templates) and optionally a region to search. Poses ``T_cam_obj`` are 4x4 in
metres, OpenCV camera.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from ossid.common.numerics import flush_tiny_weights
from ossid.pose.confidence import ConfidenceConfig, DepthAgreement, depth_agreement
from ossid.pose.features import FrameContext, depth_mm_to_m
from ossid.pose.hypotheses import HypothesisConfig, generate_hypotheses, model_ppf, template_sift
from ossid.pose.objects import PoseObject
from ossid.pose.region import Region, region_box
from ossid.pose.scorer import PointScorer, point_features
from sim.configlib import ConfigError
from sim.transforms import backproject

#: full-frame sampling modes: ``equal`` samples the scene as in a crop (voxel 0.05 x the
#: object's diameter), ``coarse`` resamples scenes above this many points coarser
FULL_FRAME_SAMPLING = {"equal": None, "coarse": 5000}


@dataclass(frozen=True)
class PoseConfig:
    hypotheses: HypothesisConfig = field(default_factory=HypothesisConfig)
    n_points: int = 256  # model points per hypothesis fed to the scorer
    icp: bool = False
    icp_max_corr_m: float = 0.01  # ZePHyR: point-to-point, 1 cm
    icp_box_enlarge: float = 1.5  # ICP uses the depth inside the region's box x this
    icp_model_points: int = 2000  # of the object's surface sample (every k-th point)
    icp_iterations: int = 30
    geometric: bool = True
    appearance: bool = True
    confidence: ConfidenceConfig = field(default_factory=ConfidenceConfig)


def pose_config(icp: bool = False, full_frame_sampling: str = "equal") -> PoseConfig:
    """The estimator's settings from the two a user chooses: ICP on the best pose, and the
    full-frame sampling (:data:`FULL_FRAME_SAMPLING`)."""
    if full_frame_sampling not in FULL_FRAME_SAMPLING:
        raise ConfigError(
            "full_frame_sampling",
            full_frame_sampling,
            f"not one of {', '.join(FULL_FRAME_SAMPLING)}",
        )
    cap = FULL_FRAME_SAMPLING[full_frame_sampling]
    return PoseConfig(hypotheses=HypothesisConfig(max_scene_points=cap), icp=icp)


@dataclass
class EstimateResult:
    """The best hypothesis: ``T_cam_obj`` (4, 4) metres (None when there was no hypothesis),
    its ``score`` (scorer logit; -inf without a hypothesis), ``n_hypotheses`` scored,
    ``times`` in seconds per stage (features, ppf, sift, pnp, prune, scoring, icp, total), and
    the best pose's ``confidence`` in [0, 1] (depth agreement, comparable across targets:
    ``ossid.pose.confidence``; 0 without a pose) with its ``agreement`` counts (and from them
    the colour agreement, :attr:`appearance`)."""

    T_cam_obj: np.ndarray | None
    score: float
    n_hypotheses: int
    times: dict
    all_T: np.ndarray | None = None  # (N, 4, 4) every scored hypothesis
    all_scores: np.ndarray | None = None  # (N,)
    confidence: float = 0.0
    agreement: DepthAgreement | None = None

    @property
    def appearance(self) -> float:
        """The best pose's colour agreement in [0, 1] (``DepthAgreement.appearance``); 0
        without a pose."""
        return self.agreement.appearance() if self.agreement is not None else 0.0


@dataclass
class LoadedScorer:
    model: PointScorer
    meta: dict  # pretrain settings, metrics, and "threshold" once calibrated


def load_scorer(path: str | Path) -> LoadedScorer:
    """Scorer weights written by ``ossid pretrain-scorer``; clear errors for anything else."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such scorer weights file")
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:
        raise ValueError(f"{path}: not a torch weights file ({err})") from None
    if not isinstance(state, dict) or state.get("kind") != "pose_scorer":
        raise ValueError(f"{path}: not pose scorer weights written by `ossid pretrain-scorer`")
    model = PointScorer(**state["scorer_config"])
    try:
        model.load_state_dict(state["model"])
    except RuntimeError as err:
        raise ValueError(f"{path}: weights of another architecture ({str(err)[:200]})") from None
    flush_tiny_weights(model)  # denormal arithmetic made scoring ~10x slower; same scores
    model.eval()
    return LoadedScorer(model, {k: v for k, v in state.items() if k != "model"})


def icp_refine(
    T_init: np.ndarray,
    obj: PoseObject,
    scene_pts: np.ndarray,
    max_corr_m: float,
    model_points: int = 2000,
    iterations: int = 30,
) -> np.ndarray:
    """Open3D point-to-point ICP of the model surface sample (every k-th point, at most
    ``model_points``) onto scene points (metres)."""
    try:
        import open3d as o3d
    except ImportError as err:
        raise ImportError(
            f"ICP needs open3d: pip install 'ossid-sim[open3d]' (or open3d-cpu); on Debian"
            f" it also needs libusb-1.0-0 and libgl1 ({err})"
        ) from None

    if len(scene_pts) < 10:
        return T_init
    step = max(1, -(-len(obj.points_m) // model_points))
    src = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(obj.points_m[::step]))
    dst = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(scene_pts))
    res = o3d.pipelines.registration.registration_icp(
        src,
        dst,
        max_corr_m,
        T_init,
        o3d.pipelines.registration.TransformationEstimationPointToPoint(),
        o3d.pipelines.registration.ICPConvergenceCriteria(max_iteration=iterations),
    )
    return np.asarray(res.transformation) if res.fitness > 0 else T_init


class PoseEstimator:
    """``estimate(observation, obj, region)`` with a trained scorer."""

    def __init__(self, scorer: PointScorer, cfg: PoseConfig = PoseConfig()):
        self.scorer = scorer.eval()
        self.cfg = cfg

    def prepare(self, obj: PoseObject) -> None:
        """Builds the object's model data once (PPF table, template SIFT), so that no frame
        is charged for it."""
        model_ppf(obj, self.cfg.hypotheses)
        if self.cfg.appearance and obj.templates is not None:
            template_sift(obj)

    @torch.no_grad()
    def score(self, T: np.ndarray, obj: PoseObject, ctx: FrameContext) -> np.ndarray:
        if len(T) == 0:
            return np.zeros(0)
        f, v = point_features(T, obj, ctx, self.cfg.n_points)
        return self.scorer(torch.from_numpy(f), torch.from_numpy(v)).numpy().astype(float)

    def estimate(
        self,
        observation,
        obj: PoseObject,
        region: Region | None = None,
        ctx: FrameContext | None = None,
    ) -> EstimateResult:
        """Best pose of ``obj`` in ``observation`` (anything with ``rgb`` (H, W, 3) uint8,
        ``depth_mm`` (H, W) and ``K``), searched inside ``region`` (None: the full frame).
        ``ctx``: the frame's feature context, to share between objects of one frame."""
        t_start = time.perf_counter()
        depth_m = depth_mm_to_m(observation.depth_mm)
        K = np.asarray(observation.K, np.float64)
        hyp = generate_hypotheses(
            observation.rgb,
            depth_m,
            K,
            obj,
            self.cfg.hypotheses,
            region,
            geometric=self.cfg.geometric,
            appearance=self.cfg.appearance,
        )
        times = dict(hyp.times)
        t0 = time.perf_counter()
        if ctx is None:
            ctx = FrameContext.from_frame(observation.rgb, depth_m, K)
        scores = self.score(hyp.T_cam_obj, obj, ctx)
        times["scoring"] = time.perf_counter() - t0
        if len(scores) == 0:
            times["total"] = time.perf_counter() - t_start
            return EstimateResult(None, float("-inf"), 0, times, hyp.T_cam_obj, scores)
        best = int(np.argmax(scores))
        T = hyp.T_cam_obj[best]
        if self.cfg.icp:
            t0 = time.perf_counter()
            x0, y0, x1, y1 = region_box(region, depth_m.shape, self.cfg.icp_box_enlarge)
            m = np.zeros(depth_m.shape, bool)
            m[int(y0) : int(np.ceil(y1)), int(x0) : int(np.ceil(x1))] = True
            T = icp_refine(
                T,
                obj,
                backproject(depth_m, K, m),
                self.cfg.icp_max_corr_m,
                self.cfg.icp_model_points,
                self.cfg.icp_iterations,
            )
            times["icp"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        agreement = depth_agreement(T, obj, ctx, self.cfg.confidence)
        times["confidence"] = time.perf_counter() - t0
        times["total"] = time.perf_counter() - t_start
        return EstimateResult(
            T,
            float(scores[best]),
            len(scores),
            times,
            hyp.T_cam_obj,
            scores,
            agreement.confidence(self.cfg.confidence.occluded_weight),
            agreement,
        )
