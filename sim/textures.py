"""Procedural textures: table tops, room walls and per-object appearances.

Every texture is a pure function of ``(pattern, seed)`` (or an object's name), so a scene
record that stores those two values can be rebuilt exactly, and an object looks the same in
every scene and in its templates.
"""

from __future__ import annotations

import colorsys
import hashlib

import cv2
import numpy as np

TABLE_PATTERNS = ("wood", "checker", "marble", "tiles", "noise", "fabric", "plain")


def stable_seed(*parts: object) -> int:
    """A 63-bit seed from the text of ``parts`` (stable across processes and machines,
    unlike ``hash``)."""
    text = "\x1f".join(str(p) for p in parts).encode()
    return int.from_bytes(hashlib.sha256(text).digest()[:8], "little") >> 1


def smooth_noise(
    rng: np.random.Generator, size: tuple[int, int], cells: int, octaves: int = 3
) -> np.ndarray:
    """Fractal value noise in [0, 1], (H, W) float32: ``cells`` grid cells on the first octave."""
    h, w = size
    out = np.zeros((h, w), np.float32)
    amp, total = 1.0, 0.0
    for o in range(octaves):
        n = max(2, cells * 2**o)
        grid = rng.random((n, n)).astype(np.float32)
        out += amp * cv2.resize(grid, (w, h), interpolation=cv2.INTER_CUBIC)
        total += amp
        amp *= 0.5
    out /= total
    lo, hi = float(out.min()), float(out.max())
    return (out - lo) / max(hi - lo, 1e-6)


def _hsv_color(h: float, s: float, v: float) -> np.ndarray:
    return np.array(colorsys.hsv_to_rgb(h % 1.0, s, v), np.float32)


def _mix(a: np.ndarray, b: np.ndarray, t: np.ndarray) -> np.ndarray:
    return a[None, None] * (1 - t[..., None]) + b[None, None] * t[..., None]


def table_texture(pattern: str, seed: int, size: int = 512, clutter: float = 0.0) -> np.ndarray:
    """A tileable-enough (H, W, 3) uint8 table or wall texture; with ``clutter`` in (0, 1],
    printed-sheet-like patches over it (:func:`add_clutter`)."""
    img = _pattern_texture(pattern, seed, size)
    return add_clutter(img, seed, clutter) if clutter > 0 else img


def add_clutter(image: np.ndarray, seed: int, clutter: float) -> np.ndarray:
    """``image`` (H, W, 3) uint8 with ``round(40 * clutter)`` patches over it, each a
    saturated colour block with rows of dark glyphs (like sheets of printed paper, or the
    labels of the objects: a detector matching object templates is drawn to them), 4-16% of
    the side; a pure function of ``(seed, clutter)``."""
    out = image.astype(np.float32) / 255.0
    h, w = out.shape[:2]
    rng = np.random.default_rng(stable_seed("clutter", seed))
    for _ in range(int(round(40 * clutter))):
        ph, pw = (rng.uniform(0.04, 0.16, 2) * np.array([h, w])).astype(int) + 2
        y0, x0 = int(rng.integers(0, h - ph)), int(rng.integers(0, w - pw))
        out[y0 : y0 + ph, x0 : x0 + pw] = _hsv_color(
            rng.random(), rng.uniform(0.4, 1.0), rng.uniform(0.4, 1.0)
        )
        ink = _hsv_color(rng.random(), rng.uniform(0.0, 0.8), rng.uniform(0.0, 0.3))
        for _ in range(int(rng.integers(1, 5))):
            gh = max(1, ph // 10)
            y = y0 + int(rng.integers(0, max(1, ph - gh)))
            x = x0 + 1
            while x < x0 + pw - 3:
                gw = int(rng.integers(1, 4)) * max(1, pw // 40)
                if rng.random() > 0.25:
                    out[y : y + gh, x : min(x + gw, x0 + pw)] = ink
                x += gw + max(1, pw // 60)
    return (np.clip(out, 0, 1) * 255).astype(np.uint8)


def _pattern_texture(pattern: str, seed: int, size: int) -> np.ndarray:
    if pattern not in TABLE_PATTERNS:
        raise ValueError(f"unknown texture pattern {pattern!r}; known: {', '.join(TABLE_PATTERNS)}")
    rng = np.random.default_rng(seed)
    hue = rng.random()
    c1 = _hsv_color(hue, rng.uniform(0.1, 0.6), rng.uniform(0.35, 0.85))
    c2 = _hsv_color(hue + rng.uniform(-0.1, 0.1), rng.uniform(0.1, 0.7), rng.uniform(0.15, 0.6))
    yy, xx = np.mgrid[0:size, 0:size].astype(np.float32) / size
    n = smooth_noise(rng, (size, size), 4)
    if pattern == "wood":
        c1 = _hsv_color(rng.uniform(0.05, 0.11), rng.uniform(0.4, 0.7), rng.uniform(0.5, 0.8))
        c2 = c1 * rng.uniform(0.5, 0.75)
        rings = 0.5 + 0.5 * np.sin(2 * np.pi * (yy * rng.uniform(8, 20) + 3.0 * n))
        t = rings**3
    elif pattern == "checker":
        k = int(rng.integers(4, 12))
        t = ((np.floor(xx * k) + np.floor(yy * k)) % 2).astype(np.float32) * 0.8 + 0.2 * n
    elif pattern == "marble":
        t = 0.5 + 0.5 * np.sin(2 * np.pi * (xx * rng.uniform(2, 5) + 4.0 * n))
    elif pattern == "tiles":
        k = int(rng.integers(3, 8))
        fx, fy = (xx * k) % 1.0, (yy * k) % 1.0
        grout = np.minimum(np.minimum(fx, 1 - fx), np.minimum(fy, 1 - fy)) < 0.04
        t = np.where(grout, 1.0, 0.3 * n).astype(np.float32)
    elif pattern == "fabric":
        k = rng.uniform(60, 120)
        t = 0.5 + 0.25 * (np.sin(2 * np.pi * xx * k) + np.sin(2 * np.pi * yy * k)) * 0.8 + 0.2 * n
    elif pattern == "noise":
        t = smooth_noise(rng, (size, size), int(rng.integers(8, 32)), octaves=4)
    else:  # plain
        t = 0.15 * n
    img = _mix(c1, c2, np.clip(t, 0, 1).astype(np.float32))
    grain = rng.normal(0, 0.02, (size, size, 1)).astype(np.float32)
    return (np.clip(img + grain, 0, 1) * 255).astype(np.uint8)


def object_texture(name: str, size: int = 256, symmetric: bool = False) -> np.ndarray:
    """The appearance atlas of object ``name``: three (size, size) tiles side by side, one per
    projection axis (x, y, z), (size, 3 * size, 3) uint8.

    A base colour with printed-label-like detail (colour blocks, stripes, glyph rows), so the
    object has texture for feature matching. ``symmetric`` (a continuous symmetry about the
    object z axis) makes the side tiles vary only with height and the top tile only with radius,
    so the appearance keeps the symmetry the geometry has.
    """
    rng = np.random.default_rng(stable_seed("object-appearance", name))
    hue = rng.random()
    base = _hsv_color(hue, rng.uniform(0.3, 0.9), rng.uniform(0.45, 0.95))
    accents = [
        _hsv_color(hue + rng.uniform(0.15, 0.85), rng.uniform(0.3, 1.0), rng.uniform(0.2, 1.0))
        for _ in range(3)
    ]
    tiles = []
    for axis in range(3):
        yy, xx = np.mgrid[0:size, 0:size].astype(np.float32) / size
        if symmetric:
            coord = np.hypot(xx - 0.5, yy - 0.5) * 2 if axis == 2 else yy
            bands = smooth_noise(rng, (1, 64), 8)[0]
            t = np.interp(coord, np.linspace(0, 1.5, 64), bands)
            img = _mix(base, accents[0], (t > 0.6).astype(np.float32) * 0.8 + 0.2 * t)
        else:
            img = _mix(base, base * 0.7, smooth_noise(rng, (size, size), 6))
            for _ in range(int(rng.integers(2, 6))):  # colour blocks, like printed labels
                x0, y0 = rng.integers(0, size, 2)
                w, h = rng.integers(size // 10, size // 2, 2)
                img[y0 : y0 + h, x0 : x0 + w] = accents[int(rng.integers(0, 3))]
            for _ in range(int(rng.integers(0, 4))):  # stripes
                y0, h = int(rng.integers(0, size)), int(rng.integers(2, size // 12))
                img[y0 : y0 + h] = accents[int(rng.integers(0, 3))]
            ink = accents[int(rng.integers(0, 3))] * 0.3
            for _ in range(int(rng.integers(2, 7))):  # glyph rows: small dark marks, like text
                y0 = int(rng.integers(0, size - 8))
                x = int(rng.integers(0, size // 3))
                gh = int(rng.integers(4, 10))
                while x < size - 8 and rng.random() > 0.03:
                    gw = int(rng.integers(2, 8))
                    if rng.random() > 0.2:
                        img[y0 : y0 + gh, x : x + gw] = ink
                    x += gw + int(rng.integers(1, 4))
        tiles.append(img)
    atlas = np.concatenate(tiles, axis=1)
    return (np.clip(atlas, 0, 1) * 255).astype(np.uint8)


def shift_hsv(image: np.ndarray, hsv_shift: tuple[float, float, float]) -> np.ndarray:
    """Applies an appearance jitter: hue + dh (turns), saturation * (1 + ds), value * (1 + dv)."""
    dh, ds, dv = hsv_shift
    if dh == 0 and ds == 0 and dv == 0:
        return image
    hsv = cv2.cvtColor(image, cv2.COLOR_RGB2HSV_FULL).astype(np.float32)
    hsv[..., 0] = (hsv[..., 0] + dh * 256.0) % 256.0
    hsv[..., 1] = np.clip(hsv[..., 1] * (1 + ds), 0, 255)
    hsv[..., 2] = np.clip(hsv[..., 2] * (1 + dv), 0, 255)
    return cv2.cvtColor(hsv.astype(np.uint8), cv2.COLOR_HSV2RGB_FULL)
