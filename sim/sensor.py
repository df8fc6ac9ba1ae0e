"""Sensor model applied to rendered (noise-free) RGB-D frames.

Depth follows a structured-light / Kinect-like model; RGB gets exposure, blur and pixel noise.
Conventions (see :mod:`sim.transforms`): depth is camera z in metres, ``0`` = no depth,
OpenCV camera intrinsics ``K`` (3, 3) in pixels.

All randomness comes from the ``np.random.Generator`` passed in; a disabled stage draws
nothing. Draw order, so that sequences are reproducible:

* :func:`apply_sensor` draws depth noise first, then RGB noise. Disabling RGB noise therefore
  never changes the depth noise of the same generator state.
* :func:`apply_depth_noise`: edge-jitter offsets (``2 * n_edge_pixels`` normals, only when
  ``edge_noise_px > 0`` and there are discontinuities), then axial noise (``H * W``
  normals), then one dropout uniform per pixel (``H * W``, only when some dropout can
  happen: random or discontinuity dropout > 0, or grazing dropout > 0 with an angle < 90).
* :func:`apply_rgb_noise`: exposure gain (1 uniform), blur sigma (1 uniform), then pixel
  noise (``H * W * 3`` normals, only when ``gaussian_sigma > 0``).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from sim.configlib import ConfigError

logger = logging.getLogger(__name__)

QUANTIZATIONS = ("disparity", "mm", "none")


def _check_number(key: str, value, *, lo=None, hi=None, lo_open=False, hi_open=False) -> None:
    """Raises ConfigError(key, ...) unless ``value`` is a finite real number within bounds."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(key, value, "expected a finite number")
    if lo is not None and (value <= lo if lo_open else value < lo):
        raise ConfigError(key, value, f"must be {'>' if lo_open else '>='} {lo}")
    if hi is not None and (value >= hi if hi_open else value > hi):
        raise ConfigError(key, value, f"must be {'<' if hi_open else '<='} {hi}")


def _check_range(key: str, value, *, lo: float, lo_open: bool = False) -> None:
    """A ``(min, max)`` pair of finite numbers with ``lo <= min <= max`` (``lo < min`` if open)."""
    if not isinstance(value, (tuple, list)) or len(value) != 2:
        raise ConfigError(key, value, "expected a (min, max) pair")
    for v in value:
        _check_number(key, v, lo=lo, lo_open=lo_open)
    if value[0] > value[1]:
        raise ConfigError(key, value, "min must not exceed max")


@dataclass(frozen=True)
class DepthNoiseConfig:
    """Depth sensor model. Distances in metres, image offsets in pixels, angles in degrees.

    Axial noise (Nguyen et al. 2012, Kinect):
    ``sigma_z(z) = axial_sigma_base_m + axial_sigma_quadratic * (z - axial_offset_m) ** 2``.
    Discontinuity pixels are those whose 4-neighbour (both with depth) differs by more than
    ``discontinuity_threshold_m``; both sides of a jump are marked. Pixels within
    ``ceil(3 * edge_noise_px)`` of a discontinuity take the depth of a neighbour displaced by
    a rounded ``N(0, edge_noise_px)`` offset per axis. Grazing-angle dropout uses normals
    estimated from the input depth (back-projection + one-sided finite differences, the side
    with the smaller depth change, so a normal is not smeared across a depth step).
    Quantization: ``"disparity"`` rounds ``fx * baseline_m / z`` to multiples of
    ``disparity_step_px``; ``"mm"`` rounds z to whole millimetres; ``"none"`` leaves it.
    """

    enabled: bool = False
    axial_sigma_base_m: float = 0.0012
    axial_sigma_quadratic: float = 0.0019  # metres per metre^2
    axial_offset_m: float = 0.4
    edge_noise_px: float = 1.0
    discontinuity_threshold_m: float = 0.03
    discontinuity_dropout: float = 0.3
    grazing_angle_deg: float = 75.0
    grazing_dropout: float = 0.8
    random_dropout: float = 0.0
    quantization: str = "disparity"
    baseline_m: float = 0.075
    disparity_step_px: float = 0.125

    def validate(self) -> None:
        """Raises ConfigError naming the offending field."""
        if not isinstance(self.enabled, bool):
            raise ConfigError("enabled", self.enabled, "expected true or false")
        _check_number("axial_sigma_base_m", self.axial_sigma_base_m, lo=0.0)
        _check_number("axial_sigma_quadratic", self.axial_sigma_quadratic, lo=0.0)
        _check_number("axial_offset_m", self.axial_offset_m, lo=0.0)
        _check_number("edge_noise_px", self.edge_noise_px, lo=0.0)
        _check_number(
            "discontinuity_threshold_m", self.discontinuity_threshold_m, lo=0.0, lo_open=True
        )
        for name in ("discontinuity_dropout", "grazing_dropout", "random_dropout"):
            _check_number(name, getattr(self, name), lo=0.0, hi=1.0)
        _check_number("grazing_angle_deg", self.grazing_angle_deg, lo=0.0, hi=90.0, lo_open=True)
        if self.quantization not in QUANTIZATIONS:
            raise ConfigError(
                "quantization", self.quantization, f"must be one of {', '.join(QUANTIZATIONS)}"
            )
        _check_number("baseline_m", self.baseline_m, lo=0.0, lo_open=True)
        _check_number("disparity_step_px", self.disparity_step_px, lo=0.0, lo_open=True)


@dataclass(frozen=True)
class RgbNoiseConfig:
    """RGB sensor model, in uint8 intensity units and pixels.

    Per frame: blur with sigma ~ U(blur_sigma_px) (0 = no blur), multiply by a gain
    ~ U(exposure_gain), add per-pixel-per-channel ``N(0, gaussian_sigma)``, round and clip.
    """

    enabled: bool = False
    gaussian_sigma: float = 2.0
    blur_sigma_px: tuple[float, float] = (0.0, 0.8)
    exposure_gain: tuple[float, float] = (0.85, 1.15)

    def validate(self) -> None:
        """Raises ConfigError naming the offending field."""
        if not isinstance(self.enabled, bool):
            raise ConfigError("enabled", self.enabled, "expected true or false")
        _check_number("gaussian_sigma", self.gaussian_sigma, lo=0.0)
        _check_range("blur_sigma_px", self.blur_sigma_px, lo=0.0)
        _check_range("exposure_gain", self.exposure_gain, lo=0.0, lo_open=True)


@dataclass(frozen=True)
class SensorConfig:
    """Depth and RGB sensor models; each is off unless its ``enabled`` is true."""

    depth: DepthNoiseConfig = field(default_factory=DepthNoiseConfig)
    rgb: RgbNoiseConfig = field(default_factory=RgbNoiseConfig)


# --- depth --------------------------------------------------------------------------------


def _discontinuities(z: np.ndarray, valid: np.ndarray, threshold: float) -> np.ndarray:
    """(H, W) bool: pixels with a 4-neighbour (both valid) whose depth differs > threshold."""
    H, W = z.shape
    disc = np.zeros((H, W), dtype=bool)
    work = np.empty(H * W, dtype=np.float32)  # one scratch buffer for both directions
    for lo, hi in (
        ((slice(None), slice(None, -1)), (slice(None), slice(1, None))),
        ((slice(None, -1),), (slice(1, None),)),
    ):
        shape = z[lo].shape
        diff = work[: shape[0] * shape[1]].reshape(shape)
        np.subtract(z[hi], z[lo], out=diff)
        np.abs(diff, out=diff)
        jump = diff > np.float32(threshold)
        jump &= valid[hi]
        jump &= valid[lo]
        disc[hi] |= jump
        disc[lo] |= jump
    return disc


def _along(axis: int, s: slice) -> tuple[slice, ...]:
    """Index that slices a 2-D array by ``s`` along ``axis`` (0 = rows/v, 1 = columns/u)."""
    return (s,) if axis == 0 else (slice(None), s)


_NO_DEPTH = np.float32(-1e6)  # stand-in depth of invalid pixels in _slopes: a jump never chosen


def _slopes(zz: np.ndarray, inv_z: np.ndarray, axis: int) -> tuple[np.ndarray, np.ndarray]:
    """One-sided relative depth slope ``s = dz / z_neighbour`` along image ``axis``.

    With back-projected points ``P = z * r`` (``r = ((u - cx) / fx, (v - cy) / fy, 1)``), the
    finite difference to a neighbour along u is ``dP = dz * r + (z_neighbour / fx) * e_x``,
    so ``g = fx * s`` fully describes the tangent (likewise along v with ``fy``). Per pixel the
    forward or backward difference with the smaller |dz| is used; ``zz`` (H, W) float32 holds
    depth with invalid pixels set to ``_NO_DEPTH``, so a difference involving one is never
    chosen over a valid one. ``inv_z`` is ``1 / z`` (0 where invalid). Returns
    ``(s, defined)``, both (H, W) (float32, bool); ``s`` is meaningless where not defined.
    """
    lo, hi = _along(axis, slice(None, -1)), _along(axis, slice(1, None))
    first, last = _along(axis, slice(0, 1)), _along(axis, slice(-1, None))
    mid = _along(axis, slice(1, -1))
    dz = zz[hi] - zz[lo]  # pair j: pixel j+1 minus pixel j
    s_f = dz * inv_z[hi]  # at pixel j, towards j + 1
    s_b = dz * inv_z[lo]  # at pixel j + 1, towards j
    adz = np.abs(dz)
    s = np.empty_like(zz)
    best = np.empty_like(zz)
    # interior pixel j: forward is pair j (adz[hi]), backward is pair j - 1 (adz[lo])
    s[mid] = np.where(adz[hi] <= adz[lo], s_f[hi], s_b[lo])
    np.minimum(adz[hi], adz[lo], out=best[mid])
    s[first], best[first] = s_f[first], adz[first]
    s[last], best[last] = s_b[last], adz[last]
    return s, best < np.float32(1e5)


# _grazing works on bands of rows so that its temporaries stay small (in cache, no page faults).
_BAND_ROWS = 32


def _grazing(z: np.ndarray, valid: np.ndarray, K: np.ndarray, angle_deg: float) -> np.ndarray:
    """(H, W) bool: valid pixels whose estimated surface normal is more than ``angle_deg``
    from the viewing ray. ``z`` (H, W) float32 metres (0 where not ``valid``), ``K`` (3, 3).

    The normal is the cross product of the back-projected finite differences along u and v;
    in terms of the slopes ``gu = fx * su``, ``gv = fy * sv`` of :func:`_slopes` it is (up to
    scale) ``n = (-gu, -gv, gu * x + gv * y + 1)`` with ``n . r = 1``, so
    ``cos^2(angle) = 1 / (|n|^2 |r|^2)``. Pixels without a valid neighbour along u or v have
    no normal and are never grazing. Computed in bands of rows (with a one-row halo), which
    gives the same result as a whole-image computation.
    """
    H, W = z.shape
    out = np.zeros((H, W), dtype=bool)
    if H < 2 or W < 2:
        return out
    fx, fy, cx, cy = float(K[0, 0]), float(K[1, 1]), float(K[0, 2]), float(K[1, 2])
    x = ((np.arange(W, dtype=np.float32) - np.float32(cx)) / np.float32(fx))[None, :]
    y = ((np.arange(H, dtype=np.float32) - np.float32(cy)) / np.float32(fy))[:, None]
    cos2 = np.float32(math.cos(math.radians(angle_deg)) ** 2)
    for r0 in range(0, H, _BAND_ROWS):
        r1 = min(H, r0 + _BAND_ROWS)
        a, b = max(0, r0 - 1), min(H, r1 + 1)  # band plus halo rows
        band = _grazing_band(z[a:b], valid[a:b], x, y[a:b], np.float32(fx), np.float32(fy), cos2)
        out[r0:r1] = band[r0 - a : r1 - a]
    return out


def _grazing_band(z, valid, x, y, fx, fy, cos2) -> np.ndarray:
    """:func:`_grazing` on rows ``z`` (h, W), with ``x`` (1, W) and ``y`` (h, 1) ray slopes."""
    zz = np.where(valid, z, _NO_DEPTH)
    inv_z = np.divide(np.float32(1.0), z, out=np.zeros_like(z), where=valid)
    gu, ok = _slopes(zz, inv_z, axis=1)
    gv, ok_v = _slopes(zz, inv_z, axis=0)
    ok &= ok_v
    ok &= valid
    gu *= fx
    gv *= fy
    nz = gu * x
    nz += gv * y
    nz += np.float32(1.0)
    nz *= nz
    gu *= gu
    gv *= gv
    nz += gu
    nz += gv  # |n|^2
    nz *= (x * x + y * y + np.float32(1.0)) * cos2  # |n|^2 |r|^2 cos_max^2
    ok &= nz > np.float32(1.0)
    return ok


def apply_depth_noise(
    depth_m: np.ndarray, K: np.ndarray, cfg: DepthNoiseConfig, rng: np.random.Generator
) -> np.ndarray:
    """Applies the depth sensor model to a noise-free depth image.

    ``depth_m``: (H, W) float32 camera z in metres, 0 = no depth (never modified).
    ``K``: (3, 3) intrinsics in pixels. Returns a new (H, W) float32 array in metres; pixels
    with no depth in the input (0 or non-finite) are 0 in the output, and every dropped pixel
    is exactly 0. With ``cfg.enabled`` false returns an unmodified copy and draws nothing.
    Effects in order: edge jitter -> axial noise -> quantisation -> dropouts; discontinuity
    and grazing masks are computed from the input depth.
    """
    depth_m = np.asarray(depth_m)
    if depth_m.ndim != 2 or not np.issubdtype(depth_m.dtype, np.floating):
        raise ValueError(f"depth_m must be (H, W) float, got {depth_m.shape} {depth_m.dtype}")
    if not cfg.enabled:
        return depth_m.copy()
    cfg.validate()
    K = np.asarray(K, dtype=np.float64)
    if K.shape != (3, 3):
        raise ValueError(f"K must be (3, 3), got {K.shape}")
    H, W = depth_m.shape

    clean = depth_m.astype(np.float32, copy=True)
    valid = clean > 0
    valid &= np.isfinite(clean)
    clean[~valid] = 0.0
    disc = _discontinuities(clean, valid, cfg.discontinuity_threshold_m)

    # Edge jitter: pixels near a discontinuity take a randomly displaced neighbour's depth.
    z = clean.copy()
    n_jitter = 0
    if cfg.edge_noise_px > 0 and disc.any():
        r = max(1, math.ceil(3.0 * cfg.edge_noise_px))
        kernel = np.ones((2 * r + 1, 2 * r + 1), dtype=np.uint8)
        near = cv2.dilate(disc.view(np.uint8), kernel).view(bool) & valid
        vs, us = np.nonzero(near)
        n_jitter = vs.size
        off = np.rint(rng.normal(0.0, cfg.edge_noise_px, size=(2, n_jitter))).astype(np.intp)
        sv = np.clip(vs + off[0], 0, H - 1)
        su = np.clip(us + off[1], 0, W - 1)
        z[vs, us] = clean[sv, su]
    missing = z <= 0  # no depth in the input, or jittered onto a pixel without depth

    # Axial noise: z += sigma_z(z) * N(0, 1).
    noise = rng.standard_normal((H, W), dtype=np.float32)
    sigma = z - np.float32(cfg.axial_offset_m)
    np.square(sigma, out=sigma)
    sigma *= np.float32(cfg.axial_sigma_quadratic)
    sigma += np.float32(cfg.axial_sigma_base_m)
    sigma *= noise
    z += sigma
    del sigma

    # Quantisation, in place. Non-positive or unrepresentable depths become NaN (missing below).
    with np.errstate(divide="ignore", invalid="ignore"):
        if cfg.quantization == "disparity":
            c = np.float32(float(K[0, 0]) * cfg.baseline_m / cfg.disparity_step_px)
            np.divide(c, z, out=z)  # disparity in steps
            np.rint(z, out=z)
            z[z < 1] = np.nan
            np.divide(c, z, out=z)
        elif cfg.quantization == "mm":
            z *= np.float32(1000.0)
            np.rint(z, out=z)
            z /= np.float32(1000.0)
    missing |= ~(z > 0)  # also catches NaN

    # Dropouts: one uniform u per pixel; a pixel is dropped when u >= the product of the keep
    # probabilities of the causes that apply to it (independent causes, one draw).
    grazing = None
    if cfg.grazing_dropout > 0 and cfg.grazing_angle_deg < 90.0:
        grazing = _grazing(clean, valid, K, cfg.grazing_angle_deg)
    if cfg.random_dropout > 0 or cfg.discontinuity_dropout > 0 or grazing is not None:
        u = rng.random((H, W), dtype=np.float32, out=noise)
        keep_r = 1.0 - cfg.random_dropout
        keep_d = keep_r * (1.0 - cfg.discontinuity_dropout)
        if cfg.random_dropout > 0:
            missing |= u >= np.float32(keep_r)
        if cfg.discontinuity_dropout > 0:
            missing |= disc & (u >= np.float32(keep_d))
        if grazing is not None:
            keep_g = 1.0 - cfg.grazing_dropout
            missing |= grazing & (u >= np.float32(keep_r * keep_g))
            if cfg.discontinuity_dropout > 0:
                missing |= grazing & disc & (u >= np.float32(keep_d * keep_g))
    z[missing] = 0.0

    if logger.isEnabledFor(logging.DEBUG):
        logger.debug(
            "depth noise: %d valid in, %d valid out, %d discontinuity, %d grazing, %d jittered",
            int(valid.sum()),
            int((z > 0).sum()),
            int(disc.sum()),
            int(grazing.sum()) if grazing is not None else 0,
            n_jitter,
        )
    return z


# --- rgb ----------------------------------------------------------------------------------


def apply_rgb_noise(rgb: np.ndarray, cfg: RgbNoiseConfig, rng: np.random.Generator) -> np.ndarray:
    """Applies the RGB sensor model.

    ``rgb``: (H, W, 3) uint8 (never modified). Returns a new (H, W, 3) uint8 array: blurred
    with a per-frame sigma (pixels), scaled by a per-frame exposure gain, plus per-pixel
    Gaussian noise (uint8 units), rounded and clipped to [0, 255]. With ``cfg.enabled`` false
    returns an unmodified copy and draws nothing.
    """
    rgb = np.asarray(rgb)
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise ValueError(f"rgb must be (H, W, 3) uint8, got {rgb.shape} {rgb.dtype}")
    if not cfg.enabled:
        return rgb.copy()
    cfg.validate()
    gain = float(rng.uniform(*cfg.exposure_gain))
    blur = float(rng.uniform(*cfg.blur_sigma_px))
    img = rgb.astype(np.float32)
    if blur > 0:
        img = cv2.GaussianBlur(img, (0, 0), sigmaX=blur, sigmaY=blur)
    if gain != 1.0:
        img *= np.float32(gain)
    if cfg.gaussian_sigma > 0:
        img += np.float32(cfg.gaussian_sigma) * rng.standard_normal(img.shape, dtype=np.float32)
    np.rint(img, out=img)
    np.clip(img, 0.0, 255.0, out=img)
    logger.debug("rgb noise: gain %.3f, blur sigma %.3f px", gain, blur)
    return img.astype(np.uint8)


def apply_sensor(
    rgb: np.ndarray,
    depth_m: np.ndarray,
    K: np.ndarray,
    cfg: SensorConfig,
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray]:
    """Applies both sensor models: returns ``(rgb (H, W, 3) uint8, depth (H, W) float32 m)``.

    Depth noise is drawn before RGB noise, so the depth output for a given generator state
    does not depend on whether RGB noise is enabled.
    """
    depth_out = apply_depth_noise(depth_m, K, cfg.depth, rng)
    rgb_out = apply_rgb_noise(rgb, cfg.rgb, rng)
    return rgb_out, depth_out
