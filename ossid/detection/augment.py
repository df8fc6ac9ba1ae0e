"""Training-time augmentation of detector inputs (pretraining and the online finetune)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import torch
import torch.nn.functional as F


class CropSettings(Protocol):
    """What :func:`random_crop_resize` reads (a :class:`~ossid.detection.pretrain.PretrainConfig`)."""

    crop_scale: tuple[float, float]
    width: int
    height: int


@dataclass(frozen=True)
class PhotometricConfig:
    """Photometric jitter: brightness and contrast factors in 1 +- the value, a 3x3 binomial
    blur with ``blur_prob``, Gaussian noise of ``noise_sigma`` (images in [0, 1]). The
    defaults are :class:`~ossid.detection.pretrain.PretrainConfig`'s, which has the same fields."""

    brightness: float = 0.3
    contrast: float = 0.3
    blur_prob: float = 0.3
    noise_sigma: float = 0.02


def random_crop_resize(img: torch.Tensor, m: torch.Tensor, cfg: CropSettings, gen: torch.Generator):
    """A window of a random size in ``cfg.crop_scale`` (fraction of the frame side) holding
    the centre of the target's visible box, resized to ``cfg.width`` x ``cfg.height``."""
    _, h, w = img.shape
    scale = cfg.crop_scale[0] + (cfg.crop_scale[1] - cfg.crop_scale[0]) * float(
        torch.rand(1, generator=gen)
    )
    ch, cw = max(1, int(h * scale)), max(1, int(w * scale))
    ys, xs = torch.nonzero(m[0] > 0.5, as_tuple=True)
    u = torch.rand(2, generator=gen)
    if len(ys):
        cy = int((ys.min() + ys.max()) // 2)
        cx = int((xs.min() + xs.max()) // 2)
        # windows [y0, y0 + ch) with cy inside, and inside the frame
        lo_y, hi_y = max(0, cy - ch + 1), min(h - ch, cy)
        lo_x, hi_x = max(0, cx - cw + 1), min(w - cw, cx)
    else:
        lo_y, hi_y, lo_x, hi_x = 0, h - ch, 0, w - cw
    y0 = lo_y + int(u[0] * (hi_y - lo_y + 1 - 1e-6))
    x0 = lo_x + int(u[1] * (hi_x - lo_x + 1 - 1e-6))
    size = (cfg.height, cfg.width)
    img = F.interpolate(
        img[None, :, y0 : y0 + ch, x0 : x0 + cw],
        size=size,
        mode="bilinear",
        align_corners=False,
        antialias=True,
    )[0]
    m = F.interpolate(m[None, :, y0 : y0 + ch, x0 : x0 + cw], size=size, mode="nearest")[0]
    return img, m


def photometric(img: torch.Tensor, cfg: PhotometricConfig, gen: torch.Generator) -> torch.Tensor:
    """``img`` (3, H, W) float in [0, 1], jittered as ``cfg`` says, drawing from ``gen``."""
    u = torch.rand(4, generator=gen)
    img = img * (1 + cfg.brightness * (2 * u[0] - 1))
    mean = img.mean()
    img = (img - mean) * (1 + cfg.contrast * (2 * u[1] - 1)) + mean
    if u[2] < cfg.blur_prob:
        k = torch.tensor([1.0, 2.0, 1.0]) / 4
        kernel = (k[:, None] * k[None]).expand(3, 1, 3, 3)
        img = F.conv2d(F.pad(img[None], (1, 1, 1, 1), mode="replicate"), kernel, groups=3)[0]
    img = img + cfg.noise_sigma * torch.randn(img.shape, generator=gen)
    return img.clamp(0, 1)
