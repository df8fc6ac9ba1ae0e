"""``ossid pretrain-detector`` and ``ossid eval-detector``."""

from __future__ import annotations

import time
from pathlib import Path

from ossid.cli.common import config_error


def _pretrain_process(ctx, data_root: str, split: str, cfg, out: str, data=None) -> None:
    """One process of `ossid pretrain-detector` (all of it when not distributed)."""
    from tqdm import tqdm

    from ossid.detection import PretrainData, pretrain

    if data is None:  # a spawned or torchrun process: templates come from the disk cache
        data = PretrainData(data_root, split, cfg)
    bar = None
    if ctx.is_main:
        bar = tqdm(total=cfg.epochs * -(-len(data) // cfg.batch), desc="pretrain", unit="step")

    def step(epoch, i, n, losses):
        bar.total = cfg.epochs * n
        bar.update(1)
        bar.set_postfix_str(f"epoch {epoch} loss {losses['total']:.3f}")

    t0 = time.perf_counter()
    history = pretrain(data, out, cfg, on_step=step if bar else None, ctx=ctx)
    if bar is None:
        return
    bar.close()
    for h in history:
        print(f"epoch {h['epoch']}: loss {h['total']:.4f} ({h['seconds']:.0f} s)")
    where = f" on {ctx.world} processes" if ctx.distributed else ""
    print(f"wrote {out} in {time.perf_counter() - t0:.0f} s{where}")


def check_pretrain_start(args, cfg) -> None:
    """Fails before any data is loaded or written: CUDA asked for where there is none, or an
    existing checkpoint of ``--out`` made with other settings (it would not be resumed)."""
    from dataclasses import asdict

    import torch

    from ossid.detection import checkpoint_path

    if args.device == "cuda" and not torch.cuda.is_available():
        raise config_error(
            "--device", "cuda", "CUDA is not available here (use --device cpu, or auto)"
        )
    ckpt = checkpoint_path(Path(args.out))
    if ckpt.is_file():
        try:
            made_with = torch.load(ckpt, map_location="cpu", weights_only=True).get("config")
        except Exception as e:  # a truncated or foreign file
            raise config_error("--out", args.out, f"{ckpt} cannot be read ({e}); delete it") from e
        if made_with != asdict(cfg):
            diff = sorted(
                k
                for k in asdict(cfg)
                if not isinstance(made_with, dict) or made_with.get(k) != asdict(cfg)[k]
            )
            raise config_error(
                "--out",
                args.out,
                f"{ckpt} was made with other settings ({', '.join(diff)}); delete it to start "
                "again, or pass the settings it was made with to resume it",
            )


def cmd_pretrain_detector(args) -> int:
    import os

    from ossid.detection import PretrainConfig, PretrainData, check_world, launch
    from ossid.templates import TemplateConfig

    if args.nproc < 1:
        raise config_error("--nproc", args.nproc, "must be >= 1")
    torchrun = int(os.environ.get("WORLD_SIZE", 1)) > 1
    main_process = int(os.environ.get("RANK", 0)) == 0
    world = int(os.environ["WORLD_SIZE"]) if torchrun else args.nproc
    if args.batch < world:
        where = "torchrun's WORLD_SIZE" if torchrun else "--nproc"
        raise config_error(
            "--batch",
            args.batch,
            f"the global batch must be >= {where} ({world}): each process takes a share of it",
        )
    cfg = PretrainConfig(
        epochs=args.epochs,
        batch=args.batch,
        lr=args.lr,
        seed=args.seed,
        width=args.width,
        height=args.height,
        templates=TemplateConfig(n_views=args.views, n_inplane=args.inplane),
    )
    check_pretrain_start(args, cfg)
    if main_process:
        print(f"pretrain-detector: loading {args.data} ({args.split}) and rendering templates")
    # Loaded here first, also when it then runs in spawned processes: bad data fails
    # before any process starts, and the templates are rendered once, then cached.
    data = PretrainData(args.data, args.split, cfg)
    check_world(cfg.batch, len(data), world)
    if main_process:
        print(f"pretrain-detector: {len(data)} samples of {len(data.templates)} objects")
    if args.nproc > 1 and not torchrun:
        print(f"pretrain-detector: {args.nproc} processes, global batch {cfg.batch}")
        launch(
            args.nproc, _pretrain_process, args.data, args.split, cfg, args.out, device=args.device
        )
    else:
        launch(1, _pretrain_process, args.data, args.split, cfg, args.out, data, device=args.device)
    return 0


def cmd_eval_detector(args) -> int:
    import json

    from ossid.cli.common import progress_bar
    from ossid.detection import evaluate_detector
    from sim.atomic import atomic_write_text

    with progress_bar("eval-detector") as progress:
        result = evaluate_detector(
            args.data,
            args.weights,
            args.templates,
            args.split,
            max_images=args.max_images,
            progress=progress,
        )
    out = Path(args.out)
    atomic_write_text(out, json.dumps(result, indent=1))
    print(
        f"mAP@0.5 {result['map50']:.1f}  mIoU {result['miou']:.1f}  COCO AP50 "
        f"{result['coco_ap50']:.1f}  ({result['targets']} targets, {args.templates} templates)"
        f" -> {out}"
    )
    return 0


def add_detector_commands(sub) -> None:
    t = sub.add_parser("pretrain-detector", help="pretrain the detector on a BOP dataset")
    t.add_argument("--data", required=True, help="BOP dataset of pretrain objects")
    t.add_argument("--out", required=True, help="weights file (FILE.ckpt holds the checkpoint)")
    t.add_argument("--split", default="train_pbr")
    t.add_argument("--epochs", type=int, default=10)
    t.add_argument("--batch", type=int, default=8)
    t.add_argument("--lr", type=float, default=1e-3)
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--width", type=int, default=320)
    t.add_argument("--height", type=int, default=240)
    t.add_argument("--views", type=int, default=42, help="template view directions per object")
    t.add_argument(
        "--inplane",
        type=int,
        default=1,
        help="in-plane rotations per view (6: the set the online loop matches at inference)",
    )
    t.add_argument(
        "--nproc",
        type=int,
        default=1,
        help="data-parallel processes on this machine (DDP; the global batch is split among "
        "them). Several machines: run under torchrun (README)",
    )
    t.add_argument(
        "--device",
        choices=["cpu", "cuda", "auto"],
        default="cpu",
        help="cpu (gloo) or cuda (nccl; one GPU per process)",
    )
    t.set_defaults(func=cmd_pretrain_detector)

    e = sub.add_parser("eval-detector", help="detection mAP@0.5 and mask mIoU on a BOP dataset")
    e.add_argument("--data", required=True)
    e.add_argument("--weights", required=True)
    e.add_argument("--templates", type=int, default=10, help="templates per object")
    e.add_argument("--split", default="test")
    e.add_argument("--max-images", type=int, help="evaluate only the first N images")
    e.add_argument("--out", required=True, help="JSON with map50, miou (percent), detections")
    e.set_defaults(func=cmd_eval_detector)
