"""Adapters the online loop calls: the detector and the pose estimator on a stream's objects."""

from __future__ import annotations

import time

import numpy as np

from ossid.pose import (
    FrameContext,
    SupportConfig,
    below_support,
    depth_agreement,
    depth_mm_to_m,
    enlarge,
    fit_support_plane,
    icp_refine,
)
from sim.transforms import backproject, project


class LoopDetector:
    def __init__(self, object_detector, names):
        self.od, self.names = object_detector, names

    def detect(self, rgb, obj_id):
        # the loop reads the top detection's mask only (its record); the crop reads boxes
        return self.od.detect(rgb, obj_id, self.names[obj_id], mask_top=1)

    def refresh(self):
        self.od.refresh()

    def warm_up(self, obj_ids) -> None:
        """Templates rendered or read once before the stream (not charged to frames)."""
        for o in obj_ids:
            self.od.template_set(o, self.names[o])


class LoopPose:
    """The pose estimator on the stream's objects, sharing each frame's feature context;
    with a ``cache`` (:class:`ossid.pose.cache.PoseCache`), identical searches are computed
    once per run directory."""

    def __init__(self, estimator, objects, cache=None):
        self.estimator, self.objects, self._ctx = estimator, objects, (None, None)
        self.cache = cache
        self._plane = (None, None)  # (frame key, its support plane)

    def estimate(self, o, obj_id, region):
        """The estimate for ``obj_id`` in ``region`` of observation ``o``. A cache hit is
        charged what a miss pays: its stored search time plus, for the frame's first search,
        the frame's feature context, built here as a miss builds it."""
        entry = None
        if self.cache is not None:
            entry = self.cache.entry(o.scene_id, o.im_id, obj_id, region, o.depth_mm.shape)
            hit = self.cache.get(entry)
            if hit is not None:
                spent = self._frame_context(o)
                if spent:
                    hit.times = dict(hit.times, total=hit.times["total"] + spent)
                    hit.times["frame_context"] = spent
                return hit
        self._frame_context(o)
        est = self.estimator.estimate(o, self.objects.get(obj_id), region, self._ctx[1])
        if entry is not None:
            self.cache.put(entry, est)
        return est

    def support_below(self, o, obj_id, T_cam_obj, margin_m: float = 0.01) -> float:
        """The share of ``obj_id``'s surface sample that the pose ``T_cam_obj`` (4, 4,
        metres) puts behind the support plane of observation ``o`` (fitted once per frame;
        ``ossid.pose.support``) by more than ``margin_m``."""
        key = (o.scene_id, o.im_id)
        if self._plane[0] != key:
            self._plane = (key, fit_support_plane(self._depth_m(o), o.K, SupportConfig()))
        return below_support(self.objects.get(obj_id).points_m, T_cam_obj, self.plane, margin_m)

    def check(self, o, obj_id, T_cam_obj) -> tuple[float, float, float]:
        """The scorer's score, the confidence and the colour agreement of a given pose
        ``T_cam_obj`` (4, 4, metres) of ``obj_id`` in observation ``o``: what
        :meth:`estimate` reports for its best hypothesis, for a pose found elsewhere (a
        carried pose, ``ossid.online.sources``)."""
        self._frame_context(o)
        obj, ctx, est = self.objects.get(obj_id), self._ctx[1], self.estimator
        score = float(est.score(np.asarray(T_cam_obj, float)[None], obj, ctx)[0])
        agreement = depth_agreement(T_cam_obj, obj, ctx, est.cfg.confidence)
        confidence = agreement.confidence(est.cfg.confidence.occluded_weight)
        return score, float(confidence), float(agreement.appearance())

    def refine(self, o, obj_id, T_cam_obj, max_corr_m: float, box_enlarge: float = 1.5):
        """``T_cam_obj`` (4, 4, metres) of ``obj_id`` refined by point-to-point ICP
        (:func:`ossid.pose.icp_refine`, the estimator's model sample and iterations) onto the
        observed depth of ``o`` inside the box of the model's projection enlarged
        ``box_enlarge`` times, correspondences up to ``max_corr_m``; unchanged where the
        model lies behind the camera or fewer than 10 depth points fall in the box."""
        obj = self.objects.get(obj_id)
        T = np.asarray(T_cam_obj, float)
        if np.any((obj.points_m @ T[:3, :3].T + T[:3, 3])[:, 2] <= 0):
            return T
        h, w = np.shape(o.depth_mm)
        uv = project(np.asarray(o.K, np.float64), T, obj.points_m)
        x0, y0, x1, y1 = enlarge([*uv.min(0), *(uv.max(0) + 1)], box_enlarge, (h, w))
        if x1 <= x0 or y1 <= y0:
            return T
        depth_m = self._depth_m(o)
        m = np.zeros((h, w), bool)
        m[int(y0) : int(np.ceil(y1)), int(x0) : int(np.ceil(x1))] = True
        cfg = self.estimator.cfg
        pts = backproject(depth_m, np.asarray(o.K, np.float64), m)
        return icp_refine(T, obj, pts, max_corr_m, cfg.icp_model_points, cfg.icp_iterations)

    @property
    def plane(self):
        """The support plane of the last frame :meth:`support_below` read (None: none)."""
        return self._plane[1]

    def _depth_m(self, o):
        """Observation ``o``'s depth in metres: the current frame context's, else converted."""
        key = (o.scene_id, o.im_id)
        return self._ctx[1].depth_m if self._ctx[0] == key else depth_mm_to_m(o.depth_mm)

    def _frame_context(self, o) -> float:
        """Builds the frame's feature context unless it is the current one; seconds spent."""
        key = (o.scene_id, o.im_id)
        if self._ctx[0] == key:
            return 0.0
        t0 = time.perf_counter()
        self._ctx = (key, FrameContext.from_frame(o.rgb, o.depth_mm / 1000.0, o.K))
        return time.perf_counter() - t0

    def warm_up(self, obj_ids) -> None:
        """Per-object model data (surface sample, PPF table, template SIFT) built once."""
        for o in obj_ids:
            self.estimator.prepare(self.objects.get(o))
