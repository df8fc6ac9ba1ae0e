"""Compiled (numba) kernels of the pose search: PPF voting (parallel over reference points),
the scorer's point features and free-space pruning (parallel over hypotheses, one pass over
the model's points each). The tests compare each with its numpy reference (``ossid.pose.ppf``
numpy backend, :func:`ossid.pose.scorer.point_features_loop`,
:func:`ossid.pose.hypotheses.free_space_violation_loop`). Features and pruning keep the
reference's arithmetic and agree to float rounding (a value exactly on a bin or pixel
boundary may round the other way); the voting computes in float32 (a feature within float32
rounding of a bin edge may bin the other way: the tests state the tolerance; the first
kernel, with the reference's float64 arithmetic, is :func:`vote_kernel_v1`, kept for
``bench/ppf_vote.py``).
"""

from __future__ import annotations

import numba
import numpy as np

import ossid.common.threads  # noqa: F401  (numba's threading layer: OpenMP first, not TBB)


@numba.njit(cache=True, inline="always")
def _rotate(R, x, y, z):
    return (
        R[0, 0] * x + R[0, 1] * y + R[0, 2] * z,
        R[1, 0] * x + R[1, 1] * y + R[1, 2] * z,
        R[2, 0] * x + R[2, 1] * y + R[2, 2] * z,
    )


@numba.njit(cache=True, inline="always")
def _transform(R, t, x, y, z):
    rx, ry, rz = _rotate(R, x, y, z)
    return rx + t[0], ry + t[1], rz + t[2]


@numba.njit(parallel=True, cache=True)
def free_space_kernel(T, pts, nrm, depth, K, prune_m):
    """(N,) free-space violation of N poses ``T`` (N, 4, 4) (see ``free_space_violation``)."""
    n_hyp, n_pts = T.shape[0], pts.shape[0]
    h, w = depth.shape
    out = np.zeros(n_hyp)
    for k in numba.prange(n_hyp):
        R, t = T[k, :3, :3], T[k, :3, 3]
        n_facing = 0
        n_valid = 0
        n_front = 0
        for i in range(n_pts):
            px, py, pz = _transform(R, t, pts[i, 0], pts[i, 1], pts[i, 2])
            nx, ny, nz = _rotate(R, nrm[i, 0], nrm[i, 1], nrm[i, 2])
            if not (nx * px + ny * py + nz * pz < 0 and pz > 1e-3):
                continue
            n_facing += 1
            u = np.round(px / pz * K[0, 0] + K[0, 2])
            v = np.round(py / pz * K[1, 1] + K[1, 2])
            if u < 0 or u >= w or v < 0 or v >= h:
                continue
            z_obs = depth[int(v), int(u)]
            if z_obs > 0:
                n_valid += 1
                if pz < z_obs - prune_m:
                    n_front += 1
        if n_facing == 0:
            out[k] = 1.0
        elif n_valid > 0:
            out[k] = n_front / n_valid
    return out


@numba.njit(parallel=True, cache=True)
def point_features_kernel(T, pts, nrm, m_hsv, depth, hsv, normals, K, n_points, feats, valid):
    """Fills ``feats`` (N, n_points, 7) and ``valid`` (N, n_points) of N poses ``T`` from the
    first ``n_points`` camera-facing model points of each (see ``point_features``)."""
    n_hyp, n_pts = T.shape[0], pts.shape[0]
    h, w = depth.shape
    for k in numba.prange(n_hyp):
        R, t = T[k, :3, :3], T[k, :3, 3]
        sel = np.empty(n_points, np.int64)
        us = np.empty(n_points)
        vs = np.empty(n_points)
        n_sel = 0
        for i in range(n_pts):
            if n_sel == n_points:
                break
            px, py, pz = _transform(R, t, pts[i, 0], pts[i, 1], pts[i, 2])
            nx, ny, nz = _rotate(R, nrm[i, 0], nrm[i, 1], nrm[i, 2])
            if nx * px + ny * py + nz * pz < 0 and pz > 1e-3:
                sel[n_sel] = i
                us[n_sel] = px / pz * K[0, 0] + K[0, 2]
                vs[n_sel] = py / pz * K[1, 1] + K[1, 2]
                n_sel += 1
        if n_sel == 0:
            continue
        u_min, u_max, v_min, v_max = us[0], us[0], vs[0], vs[0]
        for s in range(1, n_sel):
            u_min, u_max = min(u_min, us[s]), max(u_max, us[s])
            v_min, v_max = min(v_min, vs[s]), max(v_max, vs[s])
        span_u = max(u_max - u_min, 1.0)
        span_v = max(v_max - v_min, 1.0)
        slot = 0
        for s in range(n_sel):
            iu, iv = np.round(us[s]), np.round(vs[s])
            if iu < 0 or iu >= w or iv < 0 or iv >= h:
                continue
            iu, iv = int(iu), int(iv)
            z_obs = depth[iv, iu]
            if not z_obs > 0:
                continue
            i = sel[s]
            px, py, pz = _transform(R, t, pts[i, 0], pts[i, 1], pts[i, 2])
            nx, ny, nz = _rotate(R, nrm[i, 0], nrm[i, 1], nrm[i, 2])
            feats[k, slot, 0] = (us[s] - u_min) / span_u
            feats[k, slot, 1] = (vs[s] - v_min) / span_v
            dh = hsv[iv, iu, 0] - m_hsv[i, 0]
            feats[k, slot, 2] = (dh + np.float32(0.5)) % np.float32(1.0) - np.float32(0.5)
            feats[k, slot, 3] = hsv[iv, iu, 1] - m_hsv[i, 1]
            feats[k, slot, 4] = hsv[iv, iu, 2] - m_hsv[i, 2]
            feats[k, slot, 5] = min(max(pz - z_obs, -0.1), 0.1)
            feats[k, slot, 6] = (
                normals[iv, iu, 0] * nx + normals[iv, iu, 1] * ny + normals[iv, iu, 2] * nz
            )
            valid[k, slot] = True
            slot += 1


@numba.njit(cache=True, inline="always")
def _angle_bin(c, edges):
    """``floor(arccos(c) / step)`` without ``arccos``. With ``edges[k] = cos(k * step)``
    (k = 1 .. floor(pi / step), decreasing) and arccos decreasing on [-1, 1],
    ``k * step <= arccos(c)`` iff ``c <= cos(k * step)``: the bin is the number of edges
    ``>= c``; a tie (``c`` exactly on an edge: arccos(c) = k step, which floors to k) counts.
    ``edges`` is padded with -2 (never counted) to a fixed length, and counted in one
    branch-free pass (vectorised; a binary search's branches cost more). A ``c`` outside
    [-1, 1] by rounding bins as if clamped."""
    n = 0
    for k in range(1, len(edges)):
        n += np.int64(edges[k] >= c)
    return n


@numba.njit(parallel=True, cache=True)
def vote_kernel(
    pts,
    nrm,
    cell_of,
    cell_start,
    dims,
    refs,
    R_s,
    radius,
    dist_step,
    n_angle,
    edges,
    table_start,
    cell_base,
    theta,
    n_cells,
    n_chunks,
):
    """PPF voting (:func:`ossid.pose.ppf.vote`): per reference point, the accumulator cell
    with the most votes (the first of equals, as ``argmax``) and its votes.

    float32 arithmetic; the angle features binned against the cosines of the bin edges
    (:func:`_angle_bin`, no ``arccos``); scene points sorted into a grid of cubes of side
    >= ``radius`` (``cell_of`` (N,) each sorted point's cube, ``cell_start`` offsets of each
    cube's points, ``dims`` the grid's shape), so a reference point visits only its 27
    neighbour cubes; compact keys (an angle in [0, pi] takes ``n_angle // 2 + 1`` values, so
    ``table_start`` lacks the full key's empty half and stays in cache); each model pair as
    its accumulator row ``cell_base`` (model point x n_angle) and ``theta``; the alpha bin
    with the reference's float32 arithmetic. ``R_s`` (R, 2, 3): rows 1 and 2 of each
    reference point's alignment rotation (theta_s from the pair's difference vector).

    Each of ``n_chunks`` parallel chunks (reference points ``c, c + n_chunks, ...``) owns one
    accumulator, reset per reference point by one memset, its peak found by two vectorised
    passes (the maximum, then its first cell). (Keeping a list of touched cells, resetting
    and scanning only those, was measured ~25% slower: a crop's reference point touches a
    third of the cells, and the bookkeeping sits in the innermost loop.)"""
    n_refs = len(refs)
    best_cell = np.zeros(n_refs, np.int64)
    best_votes = np.zeros(n_refs, np.int64)
    na_c = n_angle // 2 + 1
    max_key = len(table_start) - 2
    pi32 = np.float32(np.pi)
    bins32 = np.float32(n_angle / (2 * np.pi))
    step32 = np.float32(dist_step)
    r2 = np.float32(radius) * np.float32(radius)
    tiny = np.float32(1e-12)
    one = np.float32(1.0)
    ny, nz = dims[1], dims[2]
    for c in numba.prange(n_chunks):
        acc = np.empty(n_cells, np.int32)
        for r in range(c, n_refs, n_chunks):
            acc[:] = 0
            i = refs[r]
            p1x, p1y, p1z = pts[i, 0], pts[i, 1], pts[i, 2]
            n1x, n1y, n1z = nrm[i, 0], nrm[i, 1], nrm[i, 2]
            r10, r11, r12 = R_s[r, 0, 0], R_s[r, 0, 1], R_s[r, 0, 2]
            r20, r21, r22 = R_s[r, 1, 0], R_s[r, 1, 1], R_s[r, 1, 2]
            ci = cell_of[i]
            cx, cy, cz = ci // (ny * nz), (ci // nz) % ny, ci % nz
            z0, z1 = max(cz - 1, 0), min(cz + 1, nz - 1)
            for gx in range(max(cx - 1, 0), min(cx + 1, dims[0] - 1) + 1):
                for gy in range(max(cy - 1, 0), min(cy + 1, ny - 1) + 1):
                    row = (gx * ny + gy) * nz
                    for j in range(cell_start[row + z0], cell_start[row + z1 + 1]):
                        dx, dy, dz = pts[j, 0] - p1x, pts[j, 1] - p1y, pts[j, 2] - p1z
                        d2 = dx * dx + dy * dy + dz * dz
                        if d2 > r2 or j == i:
                            continue
                        dist = np.sqrt(d2)
                        inv = one / max(dist, tiny)
                        ux, uy, uz = dx * inv, dy * inv, dz * inv
                        n2x, n2y, n2z = nrm[j, 0], nrm[j, 1], nrm[j, 2]
                        a1 = _angle_bin(n1x * ux + n1y * uy + n1z * uz, edges)
                        a2 = _angle_bin(n2x * ux + n2y * uy + n2z * uz, edges)
                        a3 = _angle_bin(n1x * n2x + n1y * n2y + n1z * n2z, edges)
                        q = np.int64(np.floor(dist / step32))
                        key = ((q * na_c + a1) * na_c + a2) * na_c + a3
                        key = min(max(key, 0), max_key)
                        lo, hi = table_start[key], table_start[key + 1]
                        if lo == hi:
                            continue
                        qy = r10 * dx + r11 * dy + r12 * dz
                        qz = r20 * dx + r21 * dy + r22 * dz
                        theta_s = np.arctan2(qz, qy)
                        for mi in range(lo, hi):
                            a = np.int32((theta_s - theta[mi] + pi32) * bins32)
                            # Python's a % n_angle for a in [-n_angle, 2 n_angle)
                            a += n_angle * np.int32(a < 0) - n_angle * np.int32(a >= n_angle)
                            acc[cell_base[mi] + a] += 1
            bv = 0
            for k in range(n_cells):
                bv = max(bv, acc[k])
            b = 0
            for k in range(n_cells):
                if acc[k] == bv:
                    b = k
                    break
            best_cell[r], best_votes[r] = b, bv
    return best_cell, best_votes


@numba.njit(cache=True)
def cluster_assign_kernel(R, t, order, dist, cos_min):
    """Drost's clustering pass: poses (``R`` (N, 3, 3), ``t`` (N, 3)) in ``order``, each
    joins the first cluster whose seed is within ``dist`` and whose relative rotation's
    cosine ``(trace - 1) / 2`` exceeds ``cos_min``, else seeds a new one. Returns each pose's
    cluster (in order of creation) and the clusters' seed poses."""
    n = len(order)
    label = np.empty(n, np.int64)
    seeds = np.empty(n, np.int64)
    n_seeds = 0
    for a in range(n):
        k = order[a]
        hit = -1
        for c in range(n_seeds):
            s = seeds[c]
            dx, dy, dz = t[s, 0] - t[k, 0], t[s, 1] - t[k, 1], t[s, 2] - t[k, 2]
            if not np.sqrt(dx * dx + dy * dy + dz * dz) < dist:
                continue
            tr = 0.0
            for i in range(3):
                for j in range(3):
                    tr += R[s, i, j] * R[k, i, j]
            if (tr - 1) / 2 > cos_min:
                hit = c
                break
        if hit < 0:
            seeds[n_seeds] = k
            hit = n_seeds
            n_seeds += 1
        label[k] = hit
    return label, seeds[:n_seeds]


@numba.njit(parallel=True, cache=True)
def vote_kernel_v1(pts, nrm, refs, T_s, radius, dist_step, n_angle, table_start, first, theta, n_m):
    """The first PPF voting kernel (``vote(backend="numba-v1")``), kept as the baseline of
    ``bench/ppf_vote.py``: per reference point, the accumulator cell
    with the most votes (the first of equals, as ``argmax``) and its votes. The arithmetic of
    the numpy reference (float64 features, float32 angle binning), so both give the same
    cells."""
    n_refs, n_pts = len(refs), len(pts)
    best_cell = np.zeros(n_refs, np.int64)
    best_votes = np.zeros(n_refs, np.int64)
    angle_step = 2 * np.pi / n_angle
    max_key = len(table_start) - 2
    pi32 = np.float32(np.pi)
    bins32 = np.float32(n_angle / (2 * np.pi))
    r2 = radius * radius
    for r in numba.prange(n_refs):
        acc = np.zeros(n_m * n_angle, np.int32)
        i = refs[r]
        p1x, p1y, p1z = pts[i, 0], pts[i, 1], pts[i, 2]
        n1x, n1y, n1z = nrm[i, 0], nrm[i, 1], nrm[i, 2]
        for j in range(n_pts):
            if j == i:
                continue
            dx, dy, dz = pts[j, 0] - p1x, pts[j, 1] - p1y, pts[j, 2] - p1z
            if dx * dx + dy * dy + dz * dz > r2:
                continue
            dist = np.sqrt(dx * dx + dy * dy + dz * dz)
            inv = max(dist, 1e-12)
            ux, uy, uz = dx / inv, dy / inv, dz / inv
            n2x, n2y, n2z = nrm[j, 0], nrm[j, 1], nrm[j, 2]
            f1 = np.arccos(min(max(n1x * ux + n1y * uy + n1z * uz, -1.0), 1.0))
            f2 = np.arccos(min(max(n2x * ux + n2y * uy + n2z * uz, -1.0), 1.0))
            f3 = np.arccos(min(max(n1x * n2x + n1y * n2y + n1z * n2z, -1.0), 1.0))
            q = np.int64(np.floor(dist / dist_step))
            a1 = np.int64(np.floor(f1 / angle_step))
            a2 = np.int64(np.floor(f2 / angle_step))
            a3 = np.int64(np.floor(f3 / angle_step))
            key = ((q * n_angle + a1) * n_angle + a2) * n_angle + a3
            key = min(max(key, 0), max_key)
            qy = T_s[r, 1, 0] * pts[j, 0] + T_s[r, 1, 1] * pts[j, 1] + T_s[r, 1, 2] * pts[j, 2]
            qz = T_s[r, 2, 0] * pts[j, 0] + T_s[r, 2, 1] * pts[j, 1] + T_s[r, 2, 2] * pts[j, 2]
            theta_s = np.float32(np.arctan2(qz + T_s[r, 2, 3], qy + T_s[r, 1, 3]))
            for mi in range(table_start[key], table_start[key + 1]):
                alpha = theta_s - theta[mi]
                a_bin = np.int32((alpha + pi32) * bins32) % n_angle
                acc[first[mi] * n_angle + a_bin] += 1
        b, bv = 0, acc[0]
        for c in range(1, len(acc)):
            if acc[c] > bv:
                b, bv = c, acc[c]
        best_cell[r], best_votes[r] = b, bv
    return best_cell, best_votes
