"""Detector pretraining on a BOP dataset of pretrain objects (`ossid pretrain-detector`).

Supervised with the dataset's ground truth (pretraining objects are disjoint from the novel
ones, so nothing here touches the test objects). One sample = one visible instance: the
scene image, the object's template nearest to its ground-truth viewpoint (with a random
pick among the few nearest, as DTOID), and its visible box and mask. Colour, blur, noise
and crop augmentation; AMSGrad; a checkpoint after every epoch, resumed after a kill with the
same result as an uninterrupted run (every random draw depends on the seed, the epoch, the
step and the item's place in the batch only). Data-parallel over several processes or
machines with :mod:`ossid.detection.distributed` (``--nproc`` or torchrun): the same global batches,
so the same result up to float summation order.
"""

from __future__ import annotations

import json
import logging
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

from ossid.detection.augment import photometric, random_crop_resize
from ossid.detection.distributed import DistContext, shard_of_global_batch, steps_per_epoch
from ossid.detection.losses import detection_loss
from ossid.detection.model import DetectorConfig, TemplateDetector
from ossid.templates import TemplateConfig, TemplateSet, load_templates
from sim.assets import load_object
from sim.atomic import atomic_torch_save, atomic_write_text
from sim.bop import model_names, open_bop
from sim.configlib import ConfigError

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class PretrainConfig:
    epochs: int = 10
    batch: int = 8
    lr: float = 1e-3
    weight_decay: float = 1e-6
    width: int = 320  # scenes are resized to width x height (multiples of 16)
    height: int = 240
    seed: int = 0
    min_visib_fract: float = 0.3
    nearest_templates: int = 3  # the template is drawn among the k nearest to the GT view
    templates: TemplateConfig = field(default_factory=lambda: TemplateConfig(n_inplane=1))
    # augmentation
    brightness: float = 0.3
    contrast: float = 0.3
    blur_prob: float = 0.3
    noise_sigma: float = 0.02
    # side of the source window, as a fraction of the frame, resized to width x height; the
    # window always holds the target's centre. (0.5, 1.0) on 640x480 frames at 320x240 shows
    # objects at 1x to 0.5x their pixel size: the detector runs on frames halved to 320x240,
    # and the novel stream's camera (YCB-V, f ~1067 px) sees objects ~1.9x larger than the
    # pretraining camera (LM-O, f ~573 px) at the same distance.
    crop_scale: tuple[float, float] = (0.5, 1.0)
    infer_scale: float = 0.5  # inference resizes frames by this (recorded with the weights)

    def __post_init__(self) -> None:
        for key in ("width", "height"):
            if getattr(self, key) % 16 or getattr(self, key) < 16:
                raise ConfigError(key, getattr(self, key), "must be a positive multiple of 16")
        for key in ("epochs", "batch", "lr"):
            if not getattr(self, key) > 0:
                raise ConfigError(key, getattr(self, key), "must be positive")


@dataclass(frozen=True)
class Sample:
    scene_id: int
    im_id: int
    gt_index: int
    obj_id: int
    R: np.ndarray  # (3, 3) ground-truth rotation (model to camera)
    t_mm: np.ndarray  # (3,) ground-truth translation


class PretrainData:
    """Samples of a BOP dataset and each object's templates (rendered or from the cache)."""

    def __init__(self, root: str | Path, split: str, cfg: PretrainConfig):
        self.obs, self.gt = open_bop(root, split)
        self.cfg = cfg
        names = model_names(root)
        self.samples = [
            Sample(s, i, g.gt_index, g.obj_id, np.asarray(g.R), np.asarray(g.t_mm))
            for s in self.obs.scene_ids()
            for i in self.obs.image_ids(s)
            for g in self.gt.instances(s, i)
            if g.visib_fract is not None and g.visib_fract >= cfg.min_visib_fract
        ]
        if not self.samples:
            raise ValueError(
                f"{root}/{split}: no instance with visib_fract >= {cfg.min_visib_fract}"
            )
        self.templates: dict[int, TemplateSet] = {}
        self.template_tensors: dict[int, torch.Tensor] = {}
        for obj_id in sorted({s.obj_id for s in self.samples}):
            ts = load_templates(load_object(names[obj_id]), cfg.templates)
            self.templates[obj_id] = ts
            self.template_tensors[obj_id] = ts.as_tensor()

    def __len__(self) -> int:
        return len(self.samples)

    def template_for(self, sample: Sample, gen: torch.Generator) -> torch.Tensor:
        ts = self.templates[sample.obj_id]
        closeness = ts.closeness(sample.R, sample.t_mm)
        order = np.argsort(-closeness, kind="stable")[: self.cfg.nearest_templates]
        pick = order[int(torch.randint(len(order), (1,), generator=gen))]
        return self.template_tensors[sample.obj_id][pick]

    def item(self, index: int, gen: torch.Generator):
        """(scene (3, H, W), template (4, S, S), box (4,), mask (H, W)) after augmentation."""
        s = self.samples[index]
        o = self.obs.observation(s.scene_id, s.im_id)
        mask = self.gt.mask_visib(s.scene_id, s.im_id, s.gt_index)
        img = torch.from_numpy(np.ascontiguousarray(o.rgb)).permute(2, 0, 1).float() / 255
        m = torch.from_numpy(mask)[None].float()
        img, m = random_crop_resize(img, m, self.cfg, gen)
        img = photometric(img, self.cfg, gen)
        ys, xs = torch.nonzero(m[0] > 0.5, as_tuple=True)
        if len(ys) == 0:  # cropped away: fall back to the full frame
            img = F.interpolate(
                torch.from_numpy(np.ascontiguousarray(o.rgb)).permute(2, 0, 1)[None].float() / 255,
                size=(self.cfg.height, self.cfg.width),
                mode="bilinear",
                align_corners=False,
                antialias=True,
            )[0]
            m = F.interpolate(
                torch.from_numpy(mask)[None, None].float(),
                size=(self.cfg.height, self.cfg.width),
                mode="nearest",
            )[0]
            ys, xs = torch.nonzero(m[0] > 0.5, as_tuple=True)
        box = torch.stack([xs.min(), ys.min(), xs.max() + 1, ys.max() + 1]).float()
        return img, self.template_for(s, gen), box, m[0] > 0.5


def checkpoint_path(out: Path) -> Path:
    return out.with_name(out.name + ".ckpt")


def loss_log_path(out: Path) -> Path:
    """``FILE.losses.jsonl``: one line of mean losses and seconds per finished epoch."""
    return out.with_name(out.name + ".losses.jsonl")


def _write_loss_log(history: list[dict], path: Path) -> None:
    atomic_write_text(path, "".join(json.dumps(h) + "\n" for h in history))


LOSS_TERMS = ("objectness", "box", "heatmap", "mask", "total")


def item_generator(cfg: PretrainConfig, epoch: int, step: int, position: int) -> torch.Generator:
    """The augmentation draws of one item: fixed by the seed, epoch, step and the item's
    position in the global batch, so they do not depend on which process takes the item."""
    return torch.Generator().manual_seed(
        ((cfg.seed * 1000 + epoch) * 100_003 + step) * 1009 + position
    )


def epoch_order(cfg: PretrainConfig, n: int, epoch: int) -> torch.Tensor:
    return torch.randperm(n, generator=torch.Generator().manual_seed(cfg.seed * 1000 + epoch))


def shard_losses(
    net, data: PretrainData, cfg: PretrainConfig, epoch: int, step: int, order, ctx: DistContext
) -> dict[str, torch.Tensor]:
    """This process's share of the losses of global batch ``step`` of ``epoch``: its items of
    the batch (:func:`~ossid.detection.distributed.shard_of_global_batch`), normalised by the counts of
    the whole batch; the shares of all processes add up to the global-batch losses."""
    batch = order[step * cfg.batch : (step + 1) * cfg.batch].tolist()
    shard = shard_of_global_batch(batch, ctx.world, ctx.rank)
    items = [data.item(i, item_generator(cfg, epoch, step, pos)) for pos, i in shard]
    scenes, templates, boxes, masks = (torch.stack(x).to(ctx.device) for x in zip(*items))
    return detection_loss(net(scenes, templates), boxes, masks, reduce_sum=ctx.all_reduce_sum)


def check_world(batch: int, n: int, world: int) -> None:
    """Every process needs a sample of every global batch: raises ValueError (on every
    process alike, before any collective) when the batch or the data is too small."""
    if batch < world:
        raise ValueError(f"global batch {batch} is smaller than the {world} processes")
    if steps_per_epoch(n, batch, world) == 0:
        raise ValueError(f"{n} samples cannot give each of {world} processes one")


def initial_model(cfg: PretrainConfig) -> TemplateDetector:
    """The untrained detector of ``cfg.seed`` (the same in every process)."""
    with torch.random.fork_rng():  # weight init from our seed, without touching global state
        torch.manual_seed(cfg.seed)
        return TemplateDetector(DetectorConfig())


def _load_checkpoint(ckpt: Path, cfg: PretrainConfig, ctx: DistContext):
    """Rank 0 reads the checkpoint (if any) and every process gets it."""
    state = None
    if ctx.is_main and ckpt.exists():
        state = torch.load(ckpt, map_location="cpu", weights_only=True)
        if state["config"] != asdict(cfg):
            state = {"error": f"{ckpt} was made with other settings; delete it to start again"}
    state = ctx.broadcast_object(state)
    if state is not None and "error" in state:
        raise ValueError(state["error"])
    return state


def pretrain(
    data: PretrainData,
    out: str | Path,
    cfg: PretrainConfig,
    stop_after_epoch: int | None = None,
    on_step=None,
    ctx: DistContext | None = None,
) -> list[dict]:
    """Trains and writes ``out`` (weights + config + history); resumes from ``out``.ckpt.

    ``stop_after_epoch`` ends the run early (as a kill would, after that epoch's checkpoint);
    ``on_step(epoch, step, n_steps, losses)`` is called after every step (progress bars).
    ``ctx``: this process's place in a data-parallel job (:func:`ossid.detection.distributed.launch`);
    every process calls this with the same arguments, each takes its share of every global
    batch of ``cfg.batch``, and only rank 0 writes files and calls ``on_step``.
    Returns the per-epoch history (mean losses over the global batches, seconds).
    """
    ctx = ctx or DistContext()
    out = Path(out)
    ckpt = checkpoint_path(out)
    if ctx.is_main:
        out.parent.mkdir(parents=True, exist_ok=True)
    model = initial_model(cfg).to(ctx.device)
    opt = torch.optim.Adam(
        model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay, amsgrad=True
    )
    history: list[dict] = []
    start = 0
    state = _load_checkpoint(ckpt, cfg, ctx)
    if state is not None:
        model.load_state_dict(state["model"])
        opt.load_state_dict(state["optim"])
        history, start = state["history"], state["epoch"] + 1
        if ctx.is_main:
            log.info("resuming %s after epoch %d", out, state["epoch"])
    net = model
    if ctx.distributed:
        from torch.nn.parallel import DistributedDataParallel

        cuda = ctx.device.startswith("cuda")
        net = DistributedDataParallel(model, device_ids=[ctx.local_rank] if cuda else None)
    n = len(data)
    steps = steps_per_epoch(n, cfg.batch, ctx.world)
    check_world(cfg.batch, n, ctx.world)
    for epoch in range(start, cfg.epochs):
        t0 = time.perf_counter()
        for group in opt.param_groups:  # step decay: lr / 10 for the last fifth of the epochs
            group["lr"] = cfg.lr * (0.1 if epoch >= math.ceil(0.8 * cfg.epochs) else 1.0)
        order = epoch_order(cfg, n, epoch)
        sums = torch.zeros(len(LOSS_TERMS))
        net.train()
        for step in range(steps):
            losses = shard_losses(net, data, cfg, epoch, step, order, ctx)
            opt.zero_grad()
            # DDP averages the gradients over the processes; each loss is a share of the sum
            (losses["total"] * ctx.world).backward()
            opt.step()
            # on the device: nccl reduces CUDA tensors only
            step_losses = ctx.all_reduce_sum(
                torch.stack([losses[k].detach() for k in LOSS_TERMS])
            ).cpu()
            sums += step_losses
            if on_step and ctx.is_main:
                on_step(epoch, step, steps, dict(zip(LOSS_TERMS, step_losses.tolist())))
        history.append(
            {
                "epoch": epoch,
                **dict(zip(LOSS_TERMS, (sums / steps).tolist())),
                "seconds": time.perf_counter() - t0,
                "processes": ctx.world,
            }
        )
        if ctx.is_main:
            log.info("epoch %d: %s", epoch, history[-1])
            _write_loss_log(history, loss_log_path(out))
            atomic_torch_save(
                {
                    "model": model.state_dict(),
                    "optim": opt.state_dict(),
                    "epoch": epoch,
                    "history": history,
                    "config": asdict(cfg),
                },
                ckpt,
            )
        if stop_after_epoch is not None and epoch >= stop_after_epoch:
            return history
    if ctx.is_main:
        atomic_torch_save(
            {
                "model": model.state_dict(),
                "detector_config": asdict(DetectorConfig()),
                "pretrain_config": asdict(cfg),
                "history": history,
            },
            out,
        )
    ctx.barrier()  # the weights exist when any process returns
    return history
