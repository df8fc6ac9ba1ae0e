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

Two implementations of the voting give the same votes and poses: ``numba`` (compiled, parallel
over reference points, the default) and ``numpy`` (vectorised, the reference the tests compare
against).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from ossid.pose.kernels import cluster_assign_kernel, vote_kernel

VOTE_BACKENDS = ("numba", "numpy")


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
) -> tuple[np.ndarray, np.ndarray]:
    """Voting over reference points: (poses (R, 4, 4), votes (R,)) one peak per reference.

    ``backend``: ``numba`` (compiled) or ``numpy`` (the reference); the same result."""
    if backend not in VOTE_BACKENDS:
        raise ValueError(f"backend {backend!r}: not one of {', '.join(VOTE_BACKENDS)}")
    unit = np.abs(np.linalg.norm(scene_normals, axis=1) - 1) < 1e-3  # PPF needs unit normals
    scene_pts, scene_normals = scene_pts[unit], scene_normals[unit]
    n_s = len(scene_pts)
    if n_s < 2:
        return np.zeros((0, 4, 4)), np.zeros(0)
    refs = np.arange(0, n_s, ref_stride)
    if backend == "numba":
        return _vote_compiled(model, scene_pts, scene_normals, refs)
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


def _vote_compiled(model: PPFModel, scene_pts, scene_normals, refs):
    T_s = _align_to_x(scene_pts[refs], scene_normals[refs])
    cell, votes = vote_kernel(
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
