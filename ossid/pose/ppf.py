"""Point pair feature voting (Drost et al. 2010), vectorised with numpy.

Model: every ordered pair (m_i, m_j) of the downsampled, oriented model cloud gives a feature
F = (|d|, angle(n_i, d), angle(n_j, d), angle(n_i, n_j)), quantised (distance step =
``dist_step``, angles in ``n_angle`` bins over 2 pi) into a hash key, stored with the angle
theta_m of m_j about the x axis once m_i is moved to the origin with n_i along +x.

Scene: for every ``ref_stride``-th scene point s_r, its pairs with scene points within one
diameter look up the model pairs of the same key; each match votes for (model point i,
alpha = theta_s - theta_m) in s_r's accumulator. The peak gives the pose
T_cam_obj = T_s^-1 R_x(alpha) T_m. Poses are then clustered (votes summed over poses within
a translation and rotation tolerance of a higher-voted one) and ranked.

All lengths in the caller's unit (metres here). Normals: unit, outward for the model,
towards the camera for the scene.

Two implementations of the voting: ``numba`` (compiled, parallel over reference points, the
default: float32 arithmetic, no ``arccos``, a neighbour grid, :func:`ossid.pose.kernels.
vote_kernel`) and ``numpy`` (vectorised, float64 features, the independent reference the
tests compare against). They agree up to a bin flipped where a feature lies within float32
rounding of a bin edge (on crops about 1 pair key in 10^6 and 1 vote's angle bin in 3 x 10^6,
no reference point's peak in 12711: ``docs/results/ppf_kernel``; the tests state the
tolerance). ``numba-v1`` is the first compiled kernel (float64 features, the
reference's arithmetic), kept as the baseline of ``bench/ppf_vote.py``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numba
import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from ossid.pose.kernels import cluster_assign_kernel, vote_kernel, vote_kernel_v1

VOTE_BACKENDS = ("numba", "numpy", "numba-v1")


def _align_to_x(points: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """(N, 4, 4) transforms moving each point to the origin with its normal along +x."""
    x = np.array([1.0, 0.0, 0.0])
    n = normals / np.linalg.norm(normals, axis=1, keepdims=True).clip(1e-12)
    axis = np.cross(n, x)
    s = np.linalg.norm(axis, axis=1)
    c = n @ x
    k = np.where(s[:, None] > 1e-9, axis / s.clip(1e-12)[:, None], np.array([0.0, 0.0, 1.0]))
    # Rodrigues with sin = s, cos = c
    Kx = np.zeros((len(n), 3, 3))
    Kx[:, 0, 1], Kx[:, 0, 2] = -k[:, 2], k[:, 1]
    Kx[:, 1, 0], Kx[:, 1, 2] = k[:, 2], -k[:, 0]
    Kx[:, 2, 0], Kx[:, 2, 1] = -k[:, 1], k[:, 0]
    R = np.eye(3) + s[:, None, None] * Kx + (1 - c)[:, None, None] * (Kx @ Kx)
    T = np.tile(np.eye(4), (len(n), 1, 1))
    T[:, :3, :3] = R
    T[:, :3, 3] = -np.einsum("nij,nj->ni", R, points)
    return T


def _features(p1, n1, p2, n2):
    """(M, 4) PPF of pairs: |d| and three angles in [0, pi]."""
    d = p2 - p1
    dist = np.linalg.norm(d, axis=1)
    du = d / dist.clip(1e-12)[:, None]

    def ang(a, b):
        return np.arccos(np.clip((a * b).sum(1), -1.0, 1.0))

    return np.stack([dist, ang(n1, du), ang(n2, du), ang(n1, n2)], axis=1)


def _theta(T_align: np.ndarray, p2: np.ndarray) -> np.ndarray:
    """Angle about x of each second point after its pair's alignment transform."""
    q = np.einsum("mij,mj->mi", T_align[:, :3, :3], p2) + T_align[:, :3, 3]
    return np.arctan2(q[:, 2], q[:, 1])


@dataclass
class PPFModel:
    points: np.ndarray  # (N, 3)
    normals: np.ndarray  # (N, 3)
    T_align: np.ndarray  # (N, 4, 4)
    keys: np.ndarray  # (P,) sorted
    first: np.ndarray  # (P,) model point index i of each pair
    theta: np.ndarray  # (P,)
    dist_step: float
    n_angle: int
    diameter: float
    table_start: np.ndarray | None = None  # (n_keys + 1,) offsets into keys, per key
    # the compiled kernel's tables (:func:`_kernel_tables`), built on first use
    kernel: dict | None = field(default=None, repr=False)

    def key(self, f: np.ndarray) -> np.ndarray:
        q = np.floor(f[:, 0] / self.dist_step).astype(np.int64)
        a = np.floor(f[:, 1:] / (2 * np.pi / self.n_angle)).astype(np.int64)
        b = self.n_angle
        return ((q * b + a[:, 0]) * b + a[:, 1]) * b + a[:, 2]


def build_model(
    points: np.ndarray,
    normals: np.ndarray,
    diameter: float,
    dist_step: float,
    n_angle: int = 30,
    max_bucket: int = 64,
    seed: int = 0,
) -> PPFModel:
    """Hash table of the ordered point pairs of a (downsampled) oriented model cloud.

    Each key keeps at most ``max_bucket`` pairs (a seeded random subset): on boxes and
    cylinders most pairs fall into a few keys (two points of one planar face always give
    (d, 90, 90, 0)), which made a lookup return thousands of pairs and voting take ~40 s on
    a sugar box; capping the buckets keeps every key's votes but weights the uninformative,
    frequent ones down, which made voting ~100x faster at no loss on our synthetic check."""
    n = len(points)
    i, j = np.nonzero(~np.eye(n, dtype=bool))
    T_align = _align_to_x(points, normals)
    f = _features(points[i], normals[i], points[j], normals[j])
    m = PPFModel(points, normals, T_align, None, i, None, dist_step, n_angle, diameter)
    keys = m.key(f)
    theta = _theta(T_align[i], points[j])
    rng = np.random.default_rng(seed)
    order = np.lexsort((rng.random(len(keys)), keys))  # by key, random within a key
    keys, i, theta = keys[order], i[order], theta[order]
    first_of_key = np.r_[0, np.nonzero(np.diff(keys))[0] + 1]
    rank = np.arange(len(keys)) - np.repeat(first_of_key, np.diff(np.r_[first_of_key, len(keys)]))
    keep = rank < max_bucket
    m.keys, m.first, m.theta = keys[keep], i[keep].astype(np.int32), theta[keep].astype(np.float32)
    # dense offsets: the pairs of key k are keys[table_start[k]:table_start[k + 1]] (a lookup
    # by index instead of a binary search: searchsorted was a third of the voting time)
    n_keys = m.key(np.array([[diameter * 1.5, np.pi, np.pi, np.pi]]))[0] + 1
    m.table_start = np.searchsorted(m.keys, np.arange(n_keys + 1)).astype(np.int64)
    return m


def rot_x(a: np.ndarray) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    R = np.tile(np.eye(4), (len(a), 1, 1))
    R[:, 1, 1], R[:, 1, 2], R[:, 2, 1], R[:, 2, 2] = c, -s, s, c
    return R


def peak_poses(model: PPFModel, T_s: np.ndarray, cell: np.ndarray) -> np.ndarray:
    """(R, 4, 4) poses of the accumulator peaks ``cell`` (model point x angle bin) of R
    reference points aligned by ``T_s``: T_cam_obj = T_s^-1 R_x(alpha) T_m."""
    na = model.n_angle
    m_best, a_best = cell // na, cell % na
    a_val = (a_best + 0.5) / na * 2 * np.pi - np.pi
    return np.linalg.inv(T_s) @ rot_x(a_val) @ model.T_align[m_best]


def vote(
    model: PPFModel,
    scene_pts: np.ndarray,
    scene_normals: np.ndarray,
    ref_stride: int = 5,
    refs_per_chunk: int = 128,
    backend: str = "numba",
    ref_keep: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Voting over reference points: (poses (R, 4, 4), votes (R,)) one peak per reference.

    ``backend``: ``numba`` (compiled), ``numpy`` (the reference) or ``numba-v1`` (the first
    compiled kernel, the bench's baseline); the same result up to float32 bin flips.
    ``ref_keep`` (N,) bool: only these scene points may be reference points (every
    ``ref_stride``-th point as before, those outside ``ref_keep`` skipped); all still pair."""
    if backend not in VOTE_BACKENDS:
        raise ValueError(f"backend {backend!r}: not one of {', '.join(VOTE_BACKENDS)}")
    unit = np.abs(np.linalg.norm(scene_normals, axis=1) - 1) < 1e-3  # PPF needs unit normals
    scene_pts, scene_normals = scene_pts[unit], scene_normals[unit]
    n_s = len(scene_pts)
    if n_s < 2:
        return np.zeros((0, 4, 4)), np.zeros(0)
    refs = np.arange(0, n_s, ref_stride)
    if ref_keep is not None:
        refs = refs[np.asarray(ref_keep, bool)[unit][refs]]
        if len(refs) == 0:
            return np.zeros((0, 4, 4)), np.zeros(0)
    if backend == "numba":
        return _vote_compiled(model, scene_pts, scene_normals, refs)
    if backend == "numba-v1":
        return _vote_compiled_v1(model, scene_pts, scene_normals, refs)
    tree = cKDTree(scene_pts)
    poses, votes = [], []
    for c in range(0, len(refs), refs_per_chunk):  # bounds the accumulator's memory
        p, v = _vote_chunk(model, scene_pts, scene_normals, refs[c : c + refs_per_chunk], tree)
        poses.append(p)
        votes.append(v)
    return np.concatenate(poses), np.concatenate(votes)


def _vote_chunk(model, scene_pts, scene_normals, refs, tree):
    nbrs = tree.query_ball_point(scene_pts[refs], r=model.diameter)
    r_idx = np.repeat(np.arange(len(refs)), [len(x) for x in nbrs])
    j_idx = np.concatenate([np.asarray(x, dtype=np.int64) for x in nbrs])
    keep = j_idx != refs[r_idx]
    r_idx, j_idx = r_idx[keep], j_idx[keep]
    s_ref = refs[r_idx]
    T_s = _align_to_x(scene_pts[refs], scene_normals[refs])
    f = _features(scene_pts[s_ref], scene_normals[s_ref], scene_pts[j_idx], scene_normals[j_idx])
    keys = np.clip(model.key(f), 0, len(model.table_start) - 2)
    theta_s = _theta(T_s[r_idx], scene_pts[j_idx]).astype(np.float32)
    lo = model.table_start[keys]
    cnt = model.table_start[keys + 1] - lo
    total = int(cnt.sum())
    if total == 0:
        return np.zeros((0, 4, 4)), np.zeros(0)
    pair = np.repeat(np.arange(len(keys), dtype=np.int32), cnt)
    # index of each vote's model pair: lo of its scene pair + its rank within the bucket
    mi = np.arange(total, dtype=np.int64) + np.repeat(lo - (np.cumsum(cnt) - cnt), cnt)
    na = model.n_angle
    alpha = theta_s[pair] - model.theta[mi]
    a_bin = ((alpha + np.float32(np.pi)) * np.float32(na / (2 * np.pi))).astype(np.int32) % na
    n_m = len(model.points)
    cell = (r_idx.astype(np.int32)[pair] * n_m + model.first[mi]) * na + a_bin
    acc = np.bincount(cell, minlength=len(refs) * n_m * na).reshape(len(refs), n_m * na)
    best = acc.argmax(1)
    votes = acc[np.arange(len(refs)), best].astype(float)
    poses = peak_poses(model, T_s, best)
    return poses, votes


def _angle_edges(n_angle: int) -> np.ndarray:
    """float32 cosines of the angle bins' edges, ``edges[k] = cos(k * 2 pi / n_angle)`` for
    k = 1 .. floor(n_angle / 2) (the largest bin of an angle in [0, pi]), padded with -2
    (never counted) to a power of two; ``edges[0]`` is unused."""
    n_edges = n_angle // 2
    edges = np.full(1 << n_edges.bit_length(), -2.0, np.float32)
    edges[0] = 2.0
    edges[1 : n_edges + 1] = np.cos(np.arange(1, n_edges + 1) * (2 * np.pi / n_angle))
    return edges


def _kernel_tables(model: PPFModel) -> dict:
    """The compiled kernel's view of the model table (cached on the model): offsets per
    compact key (each angle takes only ``n_angle // 2 + 1`` values, features lie in
    [0, pi]; a 16x smaller table than ``table_start``, which stays in cache), each pair's
    accumulator row ``cell_base`` (model point x n_angle) and ``theta``, and the cosines of
    the angle bin edges (:func:`_angle_edges`)."""
    if model.kernel is not None:
        return model.kernel
    na = model.n_angle
    na_c = na // 2 + 1

    def compact(k):
        q, a1, a2, a3 = k // na**3, (k // na**2) % na, (k // na) % na, k % na
        return ((q * na_c + a1) * na_c + a2) * na_c + a3

    n_keys = compact(np.int64(len(model.table_start) - 2)) + 1
    # the same pair order: the compact key preserves the full key's order
    start = np.searchsorted(compact(model.keys), np.arange(n_keys + 1)).astype(np.int32)
    # within a key, pairs by model point: a lookup's votes walk the accumulator's rows in
    # order (~10% faster voting; the counts do not depend on the order)
    order = np.lexsort((model.first, model.keys))
    model.kernel = {
        "table_start": start,
        "cell_base": (model.first[order].astype(np.int32) * np.int32(na)).astype(np.int32),
        "theta": np.ascontiguousarray(model.theta[order], np.float32),
        "edges": _angle_edges(na),
    }
    return model.kernel


def _neighbour_grid(points: np.ndarray, cell: float, max_cells: int = 1 << 22):
    """Points sorted into a dense grid of cubes of side >= ``cell``: (order (N,) the sort,
    cell of each sorted point (N,), offsets ``start`` (n_cells + 1,) of each cell's points,
    dims (3,)). A cube grows (x2) until the grid has at most ``max_cells`` cells."""
    lo = points.min(0)
    extent = points.max(0) - lo
    cell = max(cell * (1 + 1e-6), 1e-9)  # rounding cannot put a neighbour two cells away
    while True:
        dims = (extent // cell).astype(np.int64) + 1
        if np.prod(dims) <= max_cells:
            break
        cell *= 2
    c = np.minimum(((points - lo) // cell).astype(np.int64), dims - 1)
    lin = (c[:, 0] * dims[1] + c[:, 1]) * dims[2] + c[:, 2]
    order = np.argsort(lin, kind="stable")
    lin = lin[order]
    start = np.searchsorted(lin, np.arange(np.prod(dims) + 1)).astype(np.int32)
    return order, lin.astype(np.int32), start, dims


def _vote_compiled(model: PPFModel, scene_pts, scene_normals, refs):
    T_s = _align_to_x(scene_pts[refs], scene_normals[refs])
    tab = _kernel_tables(model)
    order, cell_of, start, dims = _neighbour_grid(scene_pts, model.diameter)
    pos = np.empty(len(order), np.int64)
    pos[order] = np.arange(len(order))
    centre = scene_pts.mean(0)  # float32 differences of points near the origin
    pts = np.ascontiguousarray(scene_pts[order] - centre, np.float32)
    nrm = np.ascontiguousarray(scene_normals[order], np.float32)
    cell, votes = vote_kernel(
        pts,
        nrm,
        cell_of,
        start,
        dims,
        pos[refs],
        np.ascontiguousarray(T_s[:, 1:3, :3], np.float32),
        float(model.diameter),
        float(model.dist_step),
        int(model.n_angle),
        tab["edges"],
        tab["table_start"],
        tab["cell_base"],
        tab["theta"],
        len(model.points) * int(model.n_angle),
        max(1, min(len(refs), numba.get_num_threads())),
    )
    return peak_poses(model, T_s, cell), votes.astype(float)


def _vote_compiled_v1(model: PPFModel, scene_pts, scene_normals, refs):
    T_s = _align_to_x(scene_pts[refs], scene_normals[refs])
    cell, votes = vote_kernel_v1(
        np.ascontiguousarray(scene_pts, np.float64),
        np.ascontiguousarray(scene_normals, np.float64),
        refs.astype(np.int64),
        np.ascontiguousarray(T_s),
        float(model.diameter),
        float(model.dist_step),
        int(model.n_angle),
        model.table_start,
        model.first,
        model.theta,
        len(model.points),
    )
    return peak_poses(model, T_s, cell), votes.astype(float)


def cluster_poses(
    poses: np.ndarray, votes: np.ndarray, dist: float, angle_deg: float, n: int
) -> tuple[np.ndarray, np.ndarray]:
    """Drost's pose clustering: in decreasing vote order, each pose joins the first cluster
    whose seed pose is within ``dist`` and ``angle_deg``, else seeds a new one. Clusters are
    ranked by summed votes; each returns the vote-weighted mean of its poses (translation,
    and rotation as the normalised sum of sign-aligned quaternions), which is finer than
    any single pose (12-degree angle bins). Returns the top ``n`` poses and summed votes.
    (The assignment is compiled; :func:`cluster_poses_reference` is the numpy original.)"""
    live = votes > 0  # a reference point whose pairs matched nothing has no pose
    poses, votes = poses[live], votes[live]
    if len(poses) == 0:
        return np.zeros((0, 4, 4)), np.zeros(0)
    order = np.argsort(-votes, kind="stable")
    label, seeds = cluster_assign_kernel(
        np.ascontiguousarray(poses[:, :3, :3]),
        np.ascontiguousarray(poses[:, :3, 3]),
        order,
        float(dist),
        float(np.cos(np.radians(angle_deg))),
    )
    sums = np.bincount(label, weights=votes, minlength=len(seeds))
    rank = np.argsort(-sums, kind="stable")[:n]
    q = Rotation.from_matrix(poses[:, :3, :3]).as_quat()
    q[(q * q[seeds[label]]).sum(1) < 0] *= -1  # the seed's hemisphere: sums cannot cancel
    w = votes / np.maximum(sums[label], 1e-12)
    q_sum = np.zeros((len(seeds), 4))
    t_sum = np.zeros((len(seeds), 3))
    np.add.at(q_sum, label[order], w[order, None] * q[order])  # members in vote order
    np.add.at(t_sum, label[order], w[order, None] * poses[order, :3, 3])
    out = np.tile(np.eye(4), (len(rank), 1, 1))
    out[:, :3, :3] = Rotation.from_quat(q_sum[rank]).as_matrix()
    out[:, :3, 3] = t_sum[rank]
    return out, sums[rank]


def cluster_poses_reference(
    poses: np.ndarray, votes: np.ndarray, dist: float, angle_deg: float, n: int
) -> tuple[np.ndarray, np.ndarray]:
    """The numpy original of :func:`cluster_poses` (same contract), kept as its reference."""
    live = votes > 0  # a reference point whose pairs matched nothing has no pose
    poses, votes = poses[live], votes[live]
    order = np.argsort(-votes, kind="stable")
    seeds: list[int] = []
    members: list[list[int]] = []
    cos_min = np.cos(np.radians(angle_deg))
    for k in order:
        if seeds:
            C = poses[seeds]
            dt = np.linalg.norm(C[:, :3, 3] - poses[k, :3, 3], axis=1)
            cos = (np.einsum("bij,ij->b", C[:, :3, :3], poses[k, :3, :3]) - 1) / 2
            hit = np.nonzero((dt < dist) & (cos > cos_min))[0]
            if len(hit):
                members[hit[0]].append(int(k))
                continue
        seeds.append(int(k))
        members.append([int(k)])
    sums = np.array([votes[m].sum() for m in members])
    rank = np.argsort(-sums, kind="stable")[:n]
    out = np.tile(np.eye(4), (len(rank), 1, 1))
    for j, c in enumerate(rank):
        m = members[c]
        w = votes[m] / max(votes[m].sum(), 1e-12)
        q = Rotation.from_matrix(poses[m, :3, :3]).as_quat()
        q[(q @ q[0]) < 0] *= -1  # one hemisphere: the weighted sum cannot cancel out
        out[j, :3, :3] = Rotation.from_quat((w[:, None] * q).sum(0)).as_matrix()
        out[j, :3, 3] = (w[:, None] * poses[m, :3, 3]).sum(0)
    return out, sums[rank]
