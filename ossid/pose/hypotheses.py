"""Pose hypotheses for one object in one RGB-D frame, optionally inside a region.

* Geometric: point pair feature voting (Drost 2010, :mod:`ossid.pose.ppf`) on voxel-downsampled
  model and scene clouds, then pose clustering; the top ``n_geometric`` clusters. (Open3D
  FPFH correspondences were tried first: on the novel stream's noisy depth under 1% of a
  can's scene points matched the right model point, too few for RANSAC.)
* Appearance: SIFT keypoints of the scene matched against SIFT keypoints of the object's
  templates (whose depth gives each template keypoint a 3D model point); per template with
  enough matches, PnP + RANSAC gives one pose.
* Free-space pruning: a hypothesis is dropped when too many of its camera-facing model
  points lie more than ``prune_mm`` in front of the observed depth (the camera would have
  seen them).

The region (box or mask) restricts both feature computation and hypothesis generation:
only scene pixels inside it are back-projected and searched for keypoints, which is where
cropping saves its time. Poses ``T_cam_obj`` are 4x4 in metres, OpenCV camera.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

import ossid.pose.ppf as ppf
from ossid.pose.kernels import free_space_kernel
from ossid.pose.objects import PoseObject
from ossid.pose.region import Region
from ossid.pose.support import SupportConfig, SupportPlane, fit_support_plane
from sim.transforms import backproject, invert_T

# pixels of image kept around a region's box for SIFT: its keypoints there are those of the
# whole frame (the Gaussian pyramid sees the same neighbourhood), within the detector's noise
SIFT_MARGIN_PX = 16


@dataclass(frozen=True)
class HypothesisConfig:
    # downsampling voxel of model and scene, x object diameter. On 64 novel-stream targets
    # (GT box crops): 0.04 put a pose within 0.1 d ADD among the hypotheses for 89% in 1.8 s,
    # 0.05 for 88% in 0.64 s (2-core machine, loaded): 0.05, as Drost.
    voxel_frac: float = 0.05
    ppf_dist_frac: float = 0.05  # PPF distance step, x diameter (Drost: 0.05)
    ppf_angle_bins: int = 30  # PPF angle bins over 2 pi (Drost: 30, i.e. 12 degrees)
    ppf_ref_stride: int = 5  # every 5th scene point is a reference point (Drost: 1/5)
    cluster_dist_frac: float = 0.1  # pose clustering tolerance, x diameter
    cluster_deg: float = 12.0
    n_geometric: int = 100
    # Above this many downsampled scene points the scene is resampled coarser; None: never
    # (the same sampling as in a crop, ZePHyR's full-frame comparison). Full frames hold ~15k
    # on a 1.2 m table for a 17 cm object (17-35 s of numpy voting per object, ~0.5 s
    # compiled); 5000 is the named ``coarse`` full-frame mode. Crops (1-2k) are never affected.
    max_scene_points: int | None = None
    # scene points within this of the frame's support plane (or behind it) are no PPF
    # reference points; they still pair with the others. None: every point may be one. On
    # 58 novel-stream GT-box targets: AR 56.1 -> 60.3, voting 37.5 -> 23.4 ms a target
    # (0.005: 59.2, 0.02: 58.5; dropping the points from voting altogether: AR 54.4;
    # docs/results/ppf_kernel)
    table_ref_margin_m: float | None = 0.01
    n_appearance: int = 100
    sift_ratio: float = 0.8
    min_pnp_matches: int = 6
    pnp_reproj_px: float = 6.0
    prune_mm: float = 20.0
    prune_max_fraction: float = 0.15


@dataclass
class Hypotheses:
    """``T_cam_obj`` (N, 4, 4) metres; ``source`` (N,) 0 geometric, 1 appearance;
    ``times`` seconds per stage; ``n_scene_points`` depth points inside the region."""

    T_cam_obj: np.ndarray
    source: np.ndarray
    times: dict
    n_scene_points: int = 0

    def __len__(self) -> int:
        return len(self.T_cam_obj)


def _o3d():
    try:
        import open3d as o3d
    except ImportError as err:  # pragma: no cover
        # the cause matters: open3d-cpu installed without its system libraries (libusb-1.0,
        # libgl1; `make setup` installs them) fails here as a missing module would
        raise ImportError(
            f"pose hypotheses need open3d: pip install 'ossid-sim[open3d]' (or open3d-cpu);"
            f" on Debian it also needs libusb-1.0-0 and libgl1 ({err})"
        ) from err
    return o3d


def _downsample(points: np.ndarray, voxel: float, normals: np.ndarray | None = None):
    """Voxel-downsampled (points, unit normals); normals estimated and turned towards the
    camera at the origin when not given (scene clouds)."""
    o3d = _o3d()
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    if normals is not None:
        pcd.normals = o3d.utility.Vector3dVector(normals)
    pcd = pcd.voxel_down_sample(voxel)
    if normals is None:
        pcd.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=2.5 * voxel, max_nn=30))
        pcd.orient_normals_towards_camera_location(np.zeros(3))
    n = np.asarray(pcd.normals)
    norm = np.linalg.norm(n, axis=1)
    ok = norm > 1e-6  # Open3D leaves a zero normal where a point has too few neighbours
    return np.asarray(pcd.points)[ok], n[ok] / norm[ok, None]


def model_ppf(obj: PoseObject, cfg: HypothesisConfig) -> ppf.PPFModel:
    """The object's point-pair-feature table (cached on the object per settings)."""
    key = ("ppf", cfg.voxel_frac, cfg.ppf_dist_frac, cfg.ppf_angle_bins)
    if key not in obj.cache:
        d = obj.diameter_m
        pts, nrm = _downsample(obj.points_m, cfg.voxel_frac * d, obj.normals)
        obj.cache[key] = ppf.build_model(pts, nrm, d, cfg.ppf_dist_frac * d, cfg.ppf_angle_bins)
    return obj.cache[key]


# the frame's support plane for ``table_ref_margin_m``: coarser than support.py's default
# (every 8th pixel, 64 RANSAC draws: ~5 ms a 640x480 frame; the table holds > 20% of it)
TABLE_PLANE = SupportConfig(stride_px=8, iterations=64)
_plane_cache: list = [None, None]  # (key, plane) of the last frame: one fit per frame


def _frame_support_plane(depth_m: np.ndarray, K: np.ndarray) -> SupportPlane | None:
    """:func:`ossid.pose.support.fit_support_plane` of the frame with :data:`TABLE_PLANE`,
    fitted once per frame: the last frame's plane is kept, keyed by the sampled depth and
    ``K`` (exactly the fit's inputs)."""
    s = TABLE_PLANE.stride_px
    key = (depth_m.shape, np.asarray(K, np.float64).tobytes(), depth_m[::s, ::s].tobytes())
    if _plane_cache[0] != key:
        _plane_cache[:] = [key, fit_support_plane(depth_m, K, TABLE_PLANE)]
    return _plane_cache[1]


def geometric_hypotheses(
    scene_pts: np.ndarray,
    obj: PoseObject,
    cfg: HypothesisConfig,
    plane: SupportPlane | None = None,
) -> tuple[np.ndarray, dict]:
    """PPF voting on the scene cloud ``scene_pts`` (N, 3) camera-frame metres, then pose
    clustering; with a support ``plane`` and ``cfg.table_ref_margin_m``, its points are no
    reference points. Returns (T (n, 4, 4), times)."""
    t0 = time.perf_counter()
    model = model_ppf(obj, cfg)
    if len(scene_pts) < 3:
        return np.zeros((0, 4, 4)), {"features": time.perf_counter() - t0}
    voxel = cfg.voxel_frac * obj.diameter_m
    s_pts, s_nrm = _downsample(scene_pts, voxel)
    for _ in range(3):  # full frames: coarser sampling so voting stays O(cap^2)
        if cfg.max_scene_points is None or len(s_pts) <= cfg.max_scene_points:
            break
        voxel *= 1.05 * np.sqrt(len(s_pts) / cfg.max_scene_points)
        s_pts, s_nrm = _downsample(scene_pts, voxel)
    times = {"features": time.perf_counter() - t0}
    t0 = time.perf_counter()
    keep = None
    if plane is not None and cfg.table_ref_margin_m is not None:
        keep = plane.signed_distance_m(s_pts) > cfg.table_ref_margin_m
        if keep.sum() < 10:  # (nearly) all of the crop on the plane: every point, as before
            keep = None
    poses, votes = ppf.vote(model, s_pts, s_nrm, ref_stride=cfg.ppf_ref_stride, ref_keep=keep)
    if len(poses):
        poses, _ = ppf.cluster_poses(
            poses, votes, cfg.cluster_dist_frac * obj.diameter_m, cfg.cluster_deg, cfg.n_geometric
        )
    times["ppf"] = time.perf_counter() - t0
    return poses, times


def template_sift(obj: PoseObject):
    """SIFT keypoints of every template: (descriptors (M, 128) float32, model points (M, 3) m,
    template index (M,)); cached on the object."""
    import cv2

    if "sift" in obj.cache:
        return obj.cache["sift"]
    ts = obj.templates
    if ts is None:
        raise ValueError(f"{obj.name}: appearance hypotheses need the object's templates")
    sift = cv2.SIFT_create()
    descs, pts, tid = [], [], []
    for k in range(len(ts)):
        gray = cv2.cvtColor(ts.rgb[k], cv2.COLOR_RGB2GRAY)
        kps, d = sift.detectAndCompute(gray, ts.mask[k].astype(np.uint8) * 255)
        if d is None:
            continue
        uv = np.array([kp.pt for kp in kps])
        iu = np.clip(np.round(uv[:, 0]).astype(int), 0, gray.shape[1] - 1)
        iv = np.clip(np.round(uv[:, 1]).astype(int), 0, gray.shape[0] - 1)
        z = ts.depth_m[k][iv, iu]
        good = z > 0
        if not good.any():
            continue
        Kinv = np.linalg.inv(ts.K[k])
        cam = (np.c_[uv[good], np.ones(good.sum())] @ Kinv.T) * z[good, None]
        T_obj_cam = invert_T(ts.T_cam_obj[k])
        pts.append(cam @ T_obj_cam[:3, :3].T + T_obj_cam[:3, 3])
        descs.append(d[good])
        tid.append(np.full(good.sum(), k))
    if descs:
        out = (np.concatenate(descs).astype(np.float32), np.concatenate(pts), np.concatenate(tid))
    else:
        out = (np.zeros((0, 128), np.float32), np.zeros((0, 3)), np.zeros(0, int))
    obj.cache["sift"] = out
    return out


def scene_sift(rgb: np.ndarray, pix_mask: np.ndarray, margin: int = SIFT_MARGIN_PX):
    """SIFT keypoints and descriptors of the frame inside ``pix_mask`` (H, W) bool, computed
    on the mask's bounding box plus ``margin`` pixels only (the crop is what cropping saves).
    Returns (keypoints in crop pixels, descriptors or None, (x0, y0) offset of the crop)."""
    import cv2

    rows, cols = np.nonzero(pix_mask.any(1))[0], np.nonzero(pix_mask.any(0))[0]
    if len(rows) == 0:
        return (), None, np.zeros(2)
    h, w = pix_mask.shape
    y0, y1 = max(0, rows[0] - margin), min(h, rows[-1] + 1 + margin)
    x0, x1 = max(0, cols[0] - margin), min(w, cols[-1] + 1 + margin)
    gray = cv2.cvtColor(np.ascontiguousarray(rgb[y0:y1, x0:x1]), cv2.COLOR_RGB2GRAY)
    mask = pix_mask[y0:y1, x0:x1].astype(np.uint8) * 255
    kps, d = cv2.SIFT_create().detectAndCompute(gray, mask)
    return kps, d, np.array([x0, y0], float)


def appearance_hypotheses(
    rgb: np.ndarray, K: np.ndarray, pix_mask: np.ndarray, obj: PoseObject, cfg: HypothesisConfig
) -> tuple[np.ndarray, dict]:
    """SIFT matches against the templates, PnP + RANSAC per template. (T (n, 4, 4), times)."""
    import cv2

    t0 = time.perf_counter()
    t_desc, t_pts, t_id = template_sift(obj)
    kps, d, offset = scene_sift(rgb, pix_mask)
    times = {"sift": time.perf_counter() - t0}
    t0 = time.perf_counter()
    if d is None or len(t_desc) < 2 or len(kps) < cfg.min_pnp_matches:
        times["pnp"] = time.perf_counter() - t0
        return np.zeros((0, 4, 4)), times
    matches = cv2.BFMatcher(cv2.NORM_L2).knnMatch(d.astype(np.float32), t_desc, k=2)
    q, tr = [], []
    for m in matches:
        if len(m) == 2 and m[0].distance < cfg.sift_ratio * m[1].distance:
            q.append(m[0].queryIdx)
            tr.append(m[0].trainIdx)
    q, tr = np.array(q, int), np.array(tr, int)
    uv = np.array([kp.pt for kp in kps]) + offset  # frame pixels
    poses = []
    if len(q):
        tids, counts = np.unique(t_id[tr], return_counts=True)
        for k in tids[np.argsort(-counts, kind="stable")]:
            sel = t_id[tr] == k
            if sel.sum() < cfg.min_pnp_matches or len(poses) >= cfg.n_appearance:
                continue
            ok, rvec, tvec, inl = cv2.solvePnPRansac(
                t_pts[tr[sel]].astype(np.float64),
                uv[q[sel]].astype(np.float64),
                np.asarray(K, np.float64),
                None,
                reprojectionError=cfg.pnp_reproj_px,
                iterationsCount=200,
                flags=cv2.SOLVEPNP_EPNP,
            )
            if not ok or inl is None or len(inl) < 4 or tvec[2, 0] <= 0:
                continue
            T = np.eye(4)
            T[:3, :3] = cv2.Rodrigues(rvec)[0]
            T[:3, 3] = tvec[:, 0]
            poses.append(T)
    times["pnp"] = time.perf_counter() - t0
    return (np.array(poses) if poses else np.zeros((0, 4, 4))), times


def free_space_violation(
    T_cam_obj: np.ndarray, obj: PoseObject, depth_m: np.ndarray, K: np.ndarray, prune_mm: float
) -> np.ndarray:
    """(N,) fraction of each hypothesis's camera-facing model points that project into the
    image onto valid depth and lie more than ``prune_mm`` in front of it (1 for a hypothesis
    showing no facing point, 0 for one whose points all miss the depth). Compiled, parallel
    over hypotheses; :func:`free_space_violation_loop` is the numpy reference."""
    if len(T_cam_obj) == 0:
        return np.zeros(0)
    return free_space_kernel(
        np.ascontiguousarray(T_cam_obj, np.float64),
        np.ascontiguousarray(obj.points_m, np.float64),
        np.ascontiguousarray(obj.normals, np.float64),
        np.ascontiguousarray(depth_m, np.float32),
        np.asarray(K, np.float64),
        prune_mm / 1000,
    )


def free_space_violation_loop(
    T_cam_obj: np.ndarray, obj: PoseObject, depth_m: np.ndarray, K: np.ndarray, prune_mm: float
) -> np.ndarray:
    """:func:`free_space_violation`, one hypothesis at a time."""
    h, w = depth_m.shape
    out = np.zeros(len(T_cam_obj))
    for i, T in enumerate(T_cam_obj):
        p = obj.points_m @ T[:3, :3].T + T[:3, 3]
        n = obj.normals @ T[:3, :3].T
        facing = (n * p).sum(1) < 0
        p = p[facing & (p[:, 2] > 1e-3)]
        if len(p) == 0:
            out[i] = 1.0
            continue
        u = np.round(p[:, 0] / p[:, 2] * K[0, 0] + K[0, 2]).astype(int)
        v = np.round(p[:, 1] / p[:, 2] * K[1, 1] + K[1, 2]).astype(int)
        inside = (u >= 0) & (u < w) & (v >= 0) & (v < h)
        z_obs = np.zeros(len(p))
        z_obs[inside] = depth_m[v[inside], u[inside]]
        valid = z_obs > 0
        if not valid.any():
            out[i] = 0.0
            continue
        out[i] = float((p[valid, 2] < z_obs[valid] - prune_mm / 1000).mean())
    return out


def generate_hypotheses(
    rgb: np.ndarray,
    depth_m: np.ndarray,
    K: np.ndarray,
    obj: PoseObject,
    cfg: HypothesisConfig,
    region: Region | None = None,
    geometric: bool = True,
    appearance: bool = True,
) -> Hypotheses:
    """All hypotheses for ``obj`` in one frame (rgb (H, W, 3) uint8, depth_m (H, W) camera z,
    K (3, 3)), restricted to ``region``, after free-space pruning."""
    times: dict[str, float] = {}
    depth_m = np.where(np.isfinite(depth_m), depth_m, 0.0)  # NaN / inf depth = missing
    pix = (region or Region()).pixel_mask(depth_m.shape)
    n_pts = int(((depth_m > 0) & pix).sum())
    if n_pts == 0:  # empty region, region outside the image, or no depth there
        return Hypotheses(np.zeros((0, 4, 4)), np.zeros(0, int), times, 0)
    poses, source = [], []
    if geometric:
        t0 = time.perf_counter()
        pts = backproject(depth_m, K, pix)
        times["backproject"] = time.perf_counter() - t0
        plane = None
        if cfg.table_ref_margin_m is not None:
            t0 = time.perf_counter()
            plane = _frame_support_plane(depth_m, K)
            times["support_plane"] = time.perf_counter() - t0
        T, t = geometric_hypotheses(pts, obj, cfg, plane)
        times.update(t)
        poses.append(T)
        source.append(np.zeros(len(T), int))
    if appearance and obj.templates is not None:
        T, t = appearance_hypotheses(rgb, K, pix, obj, cfg)
        times.update(t)
        poses.append(T)
        source.append(np.ones(len(T), int))
    T = np.concatenate(poses) if poses else np.zeros((0, 4, 4))
    src = np.concatenate(source) if source else np.zeros(0, int)
    t0 = time.perf_counter()
    if len(T):
        keep = free_space_violation(T, obj, depth_m, K, cfg.prune_mm) <= cfg.prune_max_fraction
        T, src = T[keep], src[keep]
    times["prune"] = time.perf_counter() - t0
    return Hypotheses(T, src, times, n_pts)
