"""A template-conditioned instance detector in the spirit of DTOID, sized for a CPU.

Scene backbone to stride 16; a *global* template embedding (from a low-resolution template)
becomes a depthwise 3x3 kernel that modulates the stride-8 scene features; a *local* template
(RGB + mask, 128 px) gives stride-16 features correlated with the scene three ways (product
with the pooled template, absolute difference, depthwise convolution with its central 3x3),
fused into the scene features. Heads at stride 16: objectness logit, centre heatmap and box
(distances to the left, top, right and bottom sides, FCOS-style: anchor-free, where DTOID
used RetinaNet anchors); a segmentation head at stride 4 with a skip connection.

Shapes: scenes (B, 3, H, W) float in [0, 1] (H, W multiples of 16); templates (B, 4, S, S)
RGB + mask in [0, 1]. Boxes are ``[x0, y0, x1, y1]`` in input pixels.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import nn

STRIDE = 16
_MEAN = torch.tensor([0.485, 0.456, 0.406]).view(1, 3, 1, 1)
_STD = torch.tensor([0.229, 0.224, 0.225]).view(1, 3, 1, 1)


def _block(c_in: int, c_out: int, stride: int) -> nn.Sequential:
    groups = 8 if c_out % 8 == 0 else 1
    return nn.Sequential(
        nn.Conv2d(c_in, c_out, 3, stride, 1, bias=False),
        nn.GroupNorm(groups, c_out),
        nn.ReLU(inplace=True),
        nn.Conv2d(c_out, c_out, 3, 1, 1, bias=False),
        nn.GroupNorm(groups, c_out),
        nn.ReLU(inplace=True),
    )


@dataclass(frozen=True)
class DetectorConfig:
    widths: tuple[int, int, int, int] = (24, 32, 64, 96)  # channels at stride 2, 4, 8, 16
    fused: int = 96
    global_template_size: int = 64


class TemplateEncoder(nn.Module):
    """RGB + mask template -> stride-16 features."""

    def __init__(self, widths: tuple[int, ...]):
        super().__init__()
        chans = (4,) + tuple(widths)
        self.stages = nn.Sequential(*[_block(a, b, 2) for a, b in zip(chans[:-1], chans[1:])])

    def forward(self, t: torch.Tensor) -> torch.Tensor:
        rgb = (t[:, :3] - _MEAN.to(t)) / _STD.to(t)
        return self.stages(torch.cat([rgb * t[:, 3:4], t[:, 3:4]], dim=1))


def _depthwise_per_sample(x: torch.Tensor, kernels: torch.Tensor) -> torch.Tensor:
    """Convolves each sample of x (B, C, H, W) with its own depthwise kernels (B, C, k, k)."""
    b, c, h, w = x.shape
    k = kernels.shape[-1]
    out = F.conv2d(
        x.reshape(1, b * c, h, w), kernels.reshape(b * c, 1, k, k), padding=k // 2, groups=b * c
    )
    return out.reshape(b, c, h, w)


class TemplateDetector(nn.Module):
    def __init__(self, cfg: DetectorConfig = DetectorConfig()):
        super().__init__()
        self.cfg = cfg
        w2, w4, w8, w16 = cfg.widths
        self.stem = _block(3, w2, 2)
        self.s4 = _block(w2, w4, 2)
        self.s8 = _block(w4, w8, 2)
        self.s16 = _block(w8, w16, 2)
        self.local_encoder = TemplateEncoder(cfg.widths)
        self.global_encoder = TemplateEncoder(cfg.widths[:3])
        self.global_kernel = nn.Linear(w8, w8 * 9)
        self.fuse = nn.Sequential(
            nn.Conv2d(4 * w16, cfg.fused, 1, bias=False),
            nn.GroupNorm(8, cfg.fused),
            nn.ReLU(True),
            nn.Conv2d(cfg.fused, cfg.fused, 3, 1, 1, bias=False),
            nn.GroupNorm(8, cfg.fused),
            nn.ReLU(True),
        )
        self.objectness = nn.Conv2d(cfg.fused, 1, 3, 1, 1)
        self.heatmap = nn.Conv2d(cfg.fused, 1, 3, 1, 1)
        self.box = nn.Conv2d(cfg.fused, 4, 3, 1, 1)
        self.mask_up = nn.Sequential(
            nn.Conv2d(cfg.fused + w4, 48, 3, 1, 1), nn.ReLU(True), nn.Conv2d(48, 1, 1)
        )
        nn.init.constant_(
            self.objectness.bias, -2.2
        )  # prior 0.1 (RetinaNet: 0.01; one target here)
        nn.init.constant_(self.heatmap.bias, -2.2)
        nn.init.zeros_(self.global_kernel.weight)
        with torch.no_grad():  # start as the identity filter: modulation is learnt from there
            ident = torch.zeros(w8, 3, 3)
            ident[:, 1, 1] = 1.0
            self.global_kernel.bias.copy_(ident.reshape(-1))

    def layout(self) -> torch.memory_format:
        """The memory layout of the weights (``torch.channels_last`` after
        ``model.to(memory_format=torch.channels_last)``, as :class:`ObjectDetector` runs it):
        inputs are converted to it, so that every convolution runs in one layout."""
        w = self.stem[0].weight
        nhwc = w.is_contiguous(memory_format=torch.channels_last) and not w.is_contiguous()
        return torch.channels_last if nhwc else torch.contiguous_format

    def scene_features(self, scene: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Template-independent part: (stride-4, stride-8) features, computed once per image."""
        x = ((scene - _MEAN.to(scene)) / _STD.to(scene)).contiguous(memory_format=self.layout())
        f4 = self.s4(self.stem(x))
        return f4, self.s8(f4)

    def encode_templates(
        self, local_t: torch.Tensor, global_t: torch.Tensor | None = None
    ) -> TemplateCode:
        """Scene-independent template features: compute once per object, reuse every frame."""
        if global_t is None:
            s = self.cfg.global_template_size
            global_t = F.interpolate(local_t, size=(s, s), mode="bilinear", align_corners=False)
        b, fmt = local_t.shape[0], self.layout()
        local_t, global_t = (
            local_t.contiguous(memory_format=fmt),
            global_t.contiguous(memory_format=fmt),
        )
        g = self.global_encoder(global_t).mean(dim=(2, 3))
        t16 = self.local_encoder(local_t)
        return TemplateCode(
            kernels=self.global_kernel(g).view(b, -1, 3, 3),
            pooled=t16.mean(dim=(2, 3), keepdim=True),
            local3=F.adaptive_avg_pool2d(t16, 3),
        )

    def heads(
        self,
        f4: torch.Tensor,
        f8: torch.Tensor,
        code: TemplateCode,
        with_mask: bool = True,
        with_fused: bool = False,
    ) -> dict[str, torch.Tensor]:
        """Predictions for scene features (1 or B samples) and B encoded templates (and the
        ``fused`` stride-16 features with ``with_fused``, for :meth:`mask_logits` later)."""
        b = code.kernels.shape[0]
        if f8.shape[0] != b:  # one scene, several templates
            f4, f8 = f4.expand(b, -1, -1, -1), f8.expand(b, -1, -1, -1)
        f16 = self.s16(f8 + _depthwise_per_sample(f8, code.kernels))
        corr = torch.cat(
            [
                f16,
                f16 * code.pooled,
                (f16 - code.pooled).abs(),
                _depthwise_per_sample(f16, code.local3),
            ],
            1,
        )
        fused = self.fuse(corr)
        out = {
            "objectness": self.objectness(fused)[:, 0],  # (B, H/16, W/16) logits
            "heatmap": torch.sigmoid(self.heatmap(fused)[:, 0]),  # (B, H/16, W/16)
            "box_ltrb": F.softplus(self.box(fused)) * STRIDE * 4,  # (B, 4, H/16, W/16) pixels
        }
        if with_mask:  # the costly head (stride 4): inference runs it for the winners only
            out["mask"] = self.mask_logits(fused, f4)
        if with_fused:
            out["fused"] = fused
        return out

    def mask_logits(self, fused: torch.Tensor, f4: torch.Tensor) -> torch.Tensor:
        """(B, H/4, W/4) mask logits from B fused stride-16 features and the scene's stride-4
        features (1 or B samples)."""
        if f4.shape[0] != fused.shape[0]:
            f4 = f4.expand(fused.shape[0], -1, -1, -1)
        up = F.interpolate(fused, size=f4.shape[-2:], mode="bilinear", align_corners=False)
        return self.mask_up(torch.cat([up, f4], 1))[:, 0]

    def forward(
        self, scene: torch.Tensor, local_t: torch.Tensor, global_t: torch.Tensor | None = None
    ) -> dict[str, torch.Tensor]:
        """Training forward: scenes (B, 3, H, W) with one template each (B, 4, S, S)."""
        f4, f8 = self.scene_features(scene)
        return self.heads(f4, f8, self.encode_templates(local_t, global_t))


@dataclass
class TemplateCode:
    """Encoded templates: ``kernels`` (N, C8, 3, 3) global modulation, ``pooled`` (N, C16, 1, 1)
    and ``local3`` (N, C16, 3, 3) local features."""

    kernels: torch.Tensor
    pooled: torch.Tensor
    local3: torch.Tensor

    def __len__(self) -> int:
        return self.kernels.shape[0]

    def __getitem__(self, idx) -> TemplateCode:
        return TemplateCode(self.kernels[idx], self.pooled[idx], self.local3[idx])


def cell_centres(h16: int, w16: int, device=None) -> torch.Tensor:
    """(h16, w16, 2) pixel coordinates (x, y) of the stride-16 cell centres."""
    ys = (torch.arange(h16, device=device, dtype=torch.float32) + 0.5) * STRIDE
    xs = (torch.arange(w16, device=device, dtype=torch.float32) + 0.5) * STRIDE
    return torch.stack(torch.meshgrid(xs, ys, indexing="xy"), dim=-1)


def decode_boxes(box_ltrb: torch.Tensor) -> torch.Tensor:
    """(B, 4, h, w) side distances -> (B, h, w, 4) boxes [x0, y0, x1, y1] in pixels."""
    c = cell_centres(box_ltrb.shape[2], box_ltrb.shape[3], box_ltrb.device)
    left, top, right, bottom = box_ltrb.unbind(1)
    return torch.stack(
        [c[..., 0] - left, c[..., 1] - top, c[..., 0] + right, c[..., 1] + bottom], dim=-1
    )


def box_iou(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """IoU of boxes (..., 4) with boxes (..., 4), broadcast."""
    lt = torch.maximum(a[..., :2], b[..., :2])
    rb = torch.minimum(a[..., 2:], b[..., 2:])
    inter = (rb - lt).clamp(min=0).prod(-1)
    area = lambda x: (x[..., 2:] - x[..., :2]).clamp(min=0).prod(-1)  # noqa: E731
    return inter / (area(a) + area(b) - inter).clamp(min=1e-9)


def giou_loss(pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """1 - generalised IoU of (N, 4) boxes, (N,)."""
    lt = torch.maximum(pred[:, :2], target[:, :2])
    rb = torch.minimum(pred[:, 2:], target[:, 2:])
    inter = (rb - lt).clamp(min=0).prod(-1)
    area_p = (pred[:, 2:] - pred[:, :2]).clamp(min=0).prod(-1)
    area_t = (target[:, 2:] - target[:, :2]).clamp(min=0).prod(-1)
    union = (area_p + area_t - inter).clamp(min=1e-9)
    hull_wh = torch.maximum(pred[:, 2:], target[:, 2:]) - torch.minimum(pred[:, :2], target[:, :2])
    hull = hull_wh.clamp(min=0).prod(-1).clamp(min=1e-9)
    return 1 - (inter / union - (hull - union) / hull)


def nms(boxes: torch.Tensor, scores: torch.Tensor, iou_threshold: float = 0.5) -> torch.Tensor:
    """Indices kept by greedy non-maximum suppression, highest score first."""
    order = scores.argsort(descending=True)
    keep = []
    while order.numel() > 0:
        i = order[0]
        keep.append(int(i))
        if order.numel() == 1:
            break
        rest = order[1:]
        order = rest[box_iou(boxes[i][None], boxes[rest]) <= iou_threshold]
    return torch.tensor(keep, dtype=torch.long)
