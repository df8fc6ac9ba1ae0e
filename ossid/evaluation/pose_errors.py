"""BOP 2019 pose errors (MSSD, MSPD, VSD) and the symmetry transforms they minimise over (the
depth renderer VSD uses: :mod:`sim.render_depth`).

The definitions follow the BOP toolkit (thodan/bop_toolkit: ``pose_error.py``,
``visibility.py``, ``misc.get_symmetry_transformations``); :mod:`ossid.evaluation.pose` builds the
BOP 2019 recalls and average recalls on top of them.

Conventions: a pose ``(R, t)`` maps model points to the OpenCV camera frame (x right, y down,
z forward), ``p_cam = R @ p_model + t``; ``R`` (3, 3), ``t`` (3,) in millimetres, model points
(N, 3) in millimetres, ``K`` (3, 3) in pixels with pixel centres at integer coordinates.
Depth images are camera z in millimetres, (H, W), 0 where there is no measurement.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping, Sequence
from typing import NamedTuple, Protocol

import numpy as np

logger = logging.getLogger(__name__)

_MAX_POINTS_PER_CHUNK = 2_000_000  # symmetric copies of the model held at once (MSSD/MSPD)


class Symmetries(NamedTuple):
    """Symmetry transforms of a model, identity included: ``R`` (S, 3, 3), ``t`` (S, 3) mm.

    A transform maps the model onto itself: ``p -> R[s] @ p + t[s]`` (model frame).
    """

    R: np.ndarray
    t: np.ndarray


def rotation_about_axis(axis, angle_rad: float) -> np.ndarray:
    """(3, 3) rotation by ``angle_rad`` (right-handed) about the direction ``axis`` (3,)."""
    a = np.asarray(axis, dtype=np.float64).reshape(3)
    a = a / np.linalg.norm(a)
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    cross = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return c * np.eye(3) + s * cross + (1.0 - c) * np.outer(a, a)


def symmetry_transforms(model_info: Mapping, max_sym_disc_step: float = 0.01) -> Symmetries:
    """The BOP symmetry set of one ``models_info.json`` entry.

    Identity plus each ``symmetries_discrete`` entry (16 numbers, a row-major 4x4 transform,
    translation in mm) form the discrete set. Each ``symmetries_continuous`` entry (``axis``,
    ``offset`` in mm: a point on the axis) is discretised into ``n = ceil(pi /
    max_sym_disc_step)`` rotations by ``2 pi i / n``, ``i = 0..n-1``: a vertex at distance
    ``r <= diameter / 2`` from the axis then moves ``2 pi r / n <= max_sym_disc_step *
    diameter`` between steps. With continuous symmetries the result is every composition
    ``continuous o discrete`` (as bop_toolkit does; several continuous entries are
    concatenated, not composed with each other).
    """
    if not max_sym_disc_step > 0:
        raise ValueError(f"max_sym_disc_step must be > 0, got {max_sym_disc_step}")
    disc_R, disc_t = [np.eye(3)], [np.zeros(3)]
    for k, sym in enumerate(model_info.get("symmetries_discrete", [])):
        m = np.asarray(sym, dtype=np.float64)
        if m.size != 16 or not np.isfinite(m).all():
            raise ValueError(f"symmetries_discrete[{k}]: expected 16 finite numbers, got {sym!r}")
        m = m.reshape(4, 4)
        disc_R.append(m[:3, :3])
        disc_t.append(m[:3, 3])
    cont_R, cont_t = [], []
    for k, sym in enumerate(model_info.get("symmetries_continuous", [])):
        try:
            axis = np.asarray(sym["axis"], dtype=np.float64).reshape(3)
            offset = np.asarray(sym.get("offset", (0.0, 0.0, 0.0)), dtype=np.float64).reshape(3)
        except (KeyError, TypeError, ValueError, AttributeError) as e:
            raise ValueError(
                f"symmetries_continuous[{k}]: expected axis and offset (3 numbers each), "
                f"got {sym!r}"
            ) from e
        if not np.linalg.norm(axis) > 0 or not np.isfinite(offset).all():
            raise ValueError(f"symmetries_continuous[{k}]: bad axis or offset in {sym!r}")
        n = int(math.ceil(math.pi / max_sym_disc_step))
        for i in range(n):
            R = rotation_about_axis(axis, 2.0 * math.pi * i / n)
            cont_R.append(R)
            cont_t.append(offset - R @ offset)  # rotation about the axis through `offset`
    if not cont_R:
        return Symmetries(np.stack(disc_R), np.stack(disc_t))
    Rs, ts = [], []
    for Rd, td in zip(disc_R, disc_t):
        for Rc, tc in zip(cont_R, cont_t):
            Rs.append(Rc @ Rd)
            ts.append(Rc @ td + tc)
    return Symmetries(np.stack(Rs), np.stack(ts))


def identity_symmetries() -> Symmetries:
    """The symmetry set of an object without symmetries (identity only)."""
    return Symmetries(np.eye(3)[None], np.zeros((1, 3)))


def _gt_under_symmetries(R_g, t_g, pts, syms: Symmetries):
    """Yields chunks of the model in the GT pose composed with each symmetry, (S', N, 3)."""
    R_g = np.asarray(R_g, dtype=np.float64).reshape(3, 3)
    t_g = np.asarray(t_g, dtype=np.float64).reshape(3)
    RS = R_g @ syms.R  # (S, 3, 3): p -> R_g (R_s p + t_s) + t_g
    tS = syms.t @ R_g.T + t_g  # (S, 3)
    step = max(1, _MAX_POINTS_PER_CHUNK // max(1, len(pts)))
    for i in range(0, len(RS), step):
        yield np.matmul(pts[None], RS[i : i + step].transpose(0, 2, 1)) + tS[i : i + step, None]


def _points(pts) -> np.ndarray:
    p = np.asarray(pts, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) == 0:
        raise ValueError(f"model points must be a non-empty (N, 3) array, got shape {p.shape}")
    return p


def mssd(R_e, t_e, R_g, t_g, pts, syms: Symmetries | None = None) -> float:
    """Maximum Symmetry-aware Surface Distance (mm): the largest distance between a model
    point in the estimated pose and the same point in the GT pose, minimised over the
    symmetries ``syms`` (None: identity only)."""
    pts = _points(pts)
    syms = identity_symmetries() if syms is None else syms
    pts_e = pts @ np.asarray(R_e, dtype=np.float64).reshape(3, 3).T + np.reshape(t_e, 3)
    best = math.inf
    for pts_g in _gt_under_symmetries(R_g, t_g, pts, syms):
        best = min(best, float(np.linalg.norm(pts_g - pts_e, axis=-1).max(axis=1).min()))
    return best


def _project(K: np.ndarray, p: np.ndarray) -> np.ndarray:
    uvw = p @ K.T
    return uvw[..., :2] / uvw[..., 2:3]


def mspd(R_e, t_e, R_g, t_g, K, pts, syms: Symmetries | None = None) -> float:
    """Maximum Symmetry-aware Projection Distance (pixels, not scaled): the largest 2D
    distance between the projections of a model point in the two poses, minimised over the
    symmetries. BOP 2019 thresholds it after multiplying by ``640 / image width``."""
    pts = _points(pts)
    syms = identity_symmetries() if syms is None else syms
    K = np.asarray(K, dtype=np.float64).reshape(3, 3)
    pts_e = pts @ np.asarray(R_e, dtype=np.float64).reshape(3, 3).T + np.reshape(t_e, 3)
    proj_e = _project(K, pts_e)
    best = math.inf
    for pts_g in _gt_under_symmetries(R_g, t_g, pts, syms):
        d = np.linalg.norm(_project(K, pts_g) - proj_e, axis=-1)
        best = min(best, float(d.max(axis=1).min()))
    return best


# --- VSD --------------------------------------------------------------------------------


class DepthRenderer(Protocol):
    """Renders the depth of one object model alone at a pose."""

    def render(self, obj_id: int, R, t_mm, K, shape: tuple[int, int]) -> np.ndarray:
        """Depth (H, W) = ``shape``, float32 camera z in mm, 0 where the model is absent."""
        ...


def depth_to_distance(depth_mm: np.ndarray, K, origin: tuple[int, int] = (0, 0)) -> np.ndarray:
    """Distance from the camera centre (mm, float64) of each pixel's 3D point, from its depth
    (camera z); 0 stays 0. Pixel (u, v) = (column, row) looks along ``K^-1 [u, v, 1]``;
    ``depth_mm`` may be a window of the image whose first pixel is ``origin`` = (u0, v0)."""
    d = np.asarray(depth_mm, dtype=np.float64)
    K = np.asarray(K, dtype=np.float64).reshape(3, 3)
    h, w = d.shape
    u0, v0 = origin
    x = (np.arange(u0, u0 + w, dtype=np.float64) - K[0, 2]) / K[0, 0]
    y = (np.arange(v0, v0 + h, dtype=np.float64) - K[1, 2]) / K[1, 1]
    return np.sqrt((x[None, :] * d) ** 2 + (y[:, None] * d) ** 2 + d**2)


def _visible(dist_test: np.ndarray, dist_model: np.ndarray, delta_mm: float) -> np.ndarray:
    """BOP 2019 visibility: the model is visible where it is rendered and not behind the test
    surface by more than ``delta_mm``, or where the test depth is missing."""
    diff = dist_model.astype(np.float32) - dist_test.astype(np.float32)
    return ((diff <= delta_mm) | (dist_test == 0)) & (dist_model > 0)


def vsd_from_depths(
    depth_est_mm,
    depth_gt_mm,
    depth_test_mm,
    K,
    delta_mm: float,
    taus: Sequence[float],
    diameter_mm: float | None = None,
) -> list[float]:
    """Visible Surface Discrepancy (step cost) from rendered depths, one error per tau.

    Visibility masks of the GT render (against the test depth, tolerance ``delta_mm``) and of
    the estimate's (its own test, or-ed with the GT mask where the estimate is rendered);
    error = (pixels of the union where the distance images differ by >= tau, plus union
    pixels outside the intersection) / union size; 1 when the union is empty.
    ``taus`` are in mm, or fractions of ``diameter_mm`` when it is given (BOP 2019 divides the
    pixel distances by the diameter, so the comparison is exactly the toolkit's).
    """
    depth_test, depth_est, depth_gt = (
        np.asarray(d) for d in (depth_test_mm, depth_est_mm, depth_gt_mm)
    )
    shapes = {depth_est.shape, depth_gt.shape, depth_test.shape}
    if len(shapes) != 1 or depth_test.ndim != 2:
        raise ValueError(f"depth images must share one (H, W) shape, got {sorted(shapes)}")
    # every mask below needs a rendered depth: the window around both renders is exact
    rendered = (depth_est > 0) | (depth_gt > 0)
    rows, cols = np.flatnonzero(rendered.any(1)), np.flatnonzero(rendered.any(0))
    if len(rows) == 0:
        return [1.0] * len(taus)
    win = np.s_[rows[0] : rows[-1] + 1, cols[0] : cols[-1] + 1]
    origin = (int(cols[0]), int(rows[0]))
    dist_test = depth_to_distance(depth_test[win], K, origin)
    dist_gt = depth_to_distance(depth_gt[win], K, origin)
    dist_est = depth_to_distance(depth_est[win], K, origin)
    visib_gt = _visible(dist_test, dist_gt, delta_mm)
    visib_est = _visible(dist_test, dist_est, delta_mm) | (visib_gt & (dist_est > 0))
    inter = visib_gt & visib_est
    union_count = int(np.count_nonzero(visib_gt | visib_est))
    if union_count == 0:
        return [1.0] * len(taus)
    outside = union_count - int(np.count_nonzero(inter))
    dists = np.abs(dist_gt[inter] - dist_est[inter])
    if diameter_mm is not None:
        dists = dists / float(diameter_mm)
    return [float((np.count_nonzero(dists >= tau) + outside) / union_count) for tau in taus]


def vsd(
    R_e,
    t_e,
    R_g,
    t_g,
    depth_test_mm,
    K,
    delta_mm: float,
    taus: Sequence[float],
    renderer: DepthRenderer,
    obj_id: int,
    diameter_mm: float | None = None,
) -> list[float]:
    """VSD of the estimate ``(R_e, t_e)`` against the GT ``(R_g, t_g)`` in the image whose
    depth is ``depth_test_mm`` (H, W); renders object ``obj_id`` in both poses with
    ``renderer``. See :func:`vsd_from_depths` for ``taus`` and ``diameter_mm``."""
    shape = np.shape(depth_test_mm)
    depth_est = renderer.render(obj_id, R_e, t_e, K, shape)
    depth_gt = renderer.render(obj_id, R_g, t_g, K, shape)
    return vsd_from_depths(depth_est, depth_gt, depth_test_mm, K, delta_mm, taus, diameter_mm)
