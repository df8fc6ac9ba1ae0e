"""The ``ossid`` command line: generate, preview, demo."""

from __future__ import annotations

import argparse
import logging
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
DEFAULT_DEMO_CONFIG = REPO / "scenes" / "ycbv_novel.yaml"


def _user_errors() -> tuple[type[BaseException], ...]:
    from sim.assets import AssetError
    from sim.bop_reader import BopFormatError
    from sim.configlib import ConfigError
    from sim.generate import DatasetMismatchError

    return (ConfigError, DatasetMismatchError, AssetError, BopFormatError)


def _load_generate_config(config: str, overrides: list[str], args) -> object:
    from sim.config import GenerateConfig
    from sim.configlib import load_config

    extra = list(overrides)
    for flag in ("scenes", "frames", "seed"):
        value = getattr(args, flag, None)
        if value is not None:
            extra.append(f"{flag}={value}")
    return load_config(GenerateConfig, config, extra)


def _run_generate(cfg, out: Path, workers: int, ray_options=None) -> None:
    from tqdm import tqdm

    from sim.assets import load_object
    from sim.generate import generate, object_table, prepare_root

    t0 = time.perf_counter()
    targets, distractors = object_table(cfg)
    # Process every object up front (meshes, collision shapes: cached, slow only the first time).
    for name in tqdm(targets + distractors, desc="objects", unit="obj", leave=False):
        load_object(name, cfg.objects.face_budget, cfg.physics.density_kg_m3)
    prepare_root(cfg, out)
    backend = "" if ray_options is None else " on Ray"
    with tqdm(total=cfg.scenes, desc=f"generate {cfg.name}{backend}", unit="scene") as bar:

        def done(stats) -> None:
            bar.set_postfix_str(
                "skipped (complete)"
                if stats.skipped
                else f"scene {stats.scene_id}: {stats.frames} frames, {stats.removed} removed"
            )
            bar.update(1)

        stats = generate(cfg, out, workers=workers, on_scene_done=done, ray_options=ray_options)
    made = [s for s in stats if not s.skipped]
    frames = sum(s.frames for s in made)
    wall = time.perf_counter() - t0
    print(
        f"{out}: {len(stats)} scenes ({len(stats) - len(made)} already complete), "
        f"{frames} new frames in {wall:.1f} s"
    )


def _check_objects(cfg, source: str) -> None:
    """Resolves the object splits before any output exists, naming the config file on error."""
    from sim.configlib import ConfigError
    from sim.generate import object_table

    try:
        object_table(cfg)
    except ConfigError as err:
        raise err.located(source=source) from None


def _ray_options(args):
    """RayOptions from the generate flags (None for the local backend)."""
    ray_flags = {
        "--address": args.address,
        "--shared-fs": args.shared_fs or None,
        "--ray-cpus-per-task": args.ray_cpus_per_task,
        "--ray-retries": args.ray_retries,
    }
    if args.backend == "local":
        for flag, value in ray_flags.items():
            if value is not None:
                raise _config_error(flag, value, "needs --backend ray")
        return None
    from sim.generate_ray import RayOptions

    if args.address and args.workers_explicit is not None:
        raise _config_error(
            "--workers",
            args.workers_explicit,
            "sizes a local Ray instance; with --address "
            "the cluster's CPUs decide (see --ray-cpus-per-task)",
        )
    if args.ray_retries is not None and args.ray_retries < 0:
        raise _config_error("--ray-retries", args.ray_retries, "must be >= 0")
    if args.ray_cpus_per_task is not None and not args.ray_cpus_per_task > 0:
        raise _config_error("--ray-cpus-per-task", args.ray_cpus_per_task, "must be > 0")
    return RayOptions(
        address=args.address,
        num_cpus=args.workers_explicit,
        shared_fs=args.shared_fs,
        max_retries=2 if args.ray_retries is None else args.ray_retries,
        cpus_per_task=1.0 if args.ray_cpus_per_task is None else args.ray_cpus_per_task,
    )


def cmd_generate(args) -> int:
    if args.workers_explicit is not None and args.workers_explicit < 1:
        raise _config_error("--workers", args.workers_explicit, "must be >= 1")
    from sim.generate_ray import SceneTaskError, import_ray

    ray_options = _ray_options(args)
    if ray_options is not None:
        try:
            import_ray()  # before any output exists
        except ImportError as err:
            print(f"error: {err}", file=sys.stderr)
            return 2
    cfg = _load_generate_config(args.config, args.overrides, args)
    _check_objects(cfg, args.config)
    try:
        _run_generate(cfg, Path(args.out), args.workers_explicit or 1, ray_options)
    except SceneTaskError as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    return 0


def _config_error(key, value, reason):
    from sim.configlib import ConfigError

    return ConfigError(key, value, reason)


def cmd_preview(args) -> int:
    from sim.preview import write_contact_sheet

    out = Path(args.out) if args.out else Path(args.data) / f"contact_sheet_{args.split}.png"
    write_contact_sheet(args.data, out, split=args.split, max_frames=args.frames)
    print(f"wrote {out}")
    return 0


def cmd_demo(args) -> int:
    """The main job: a small cached stream of the novel objects, then OSSID and its baselines
    on it with the shipped weights (``scenes/adapt_demo.yaml``): table and figures."""
    out = Path(args.out)
    data = out / "data"
    overrides = [f"scenes={args.scenes}", f"frames={args.frames}"]
    cfg = _load_generate_config(str(DEFAULT_DEMO_CONFIG), overrides, argparse.Namespace())
    print(
        f"demo: {cfg.scenes} stream(s) x {cfg.frames} frames of the 21 novel YCB-Video objects "
        f"({DEFAULT_DEMO_CONFIG.relative_to(REPO)}) -> {data}"
    )
    _run_generate(cfg, data, workers=args.workers)
    from sim.preview import write_contact_sheet

    sheet = write_contact_sheet(data, out / "contact_sheet.png", split=cfg.output.split)
    print(f"demo: contact sheet -> {sheet}")
    missing = [
        w
        for w in (REPO / "weights/detector_pretrain.pt", REPO / "weights/scorer_pretrain.pt")
        if not w.exists()
    ]
    if missing:
        print(f"demo: no adaptation run: missing shipped weights {', '.join(map(str, missing))}")
        return 0
    from ossid.cli_adapt import cmd_adapt

    print("demo: OSSID and its baselines on the stream (scenes/adapt_demo.yaml)")
    ns = argparse.Namespace(
        config=str(REPO / "scenes" / "adapt_demo.yaml"),
        out=str(out / "adapt"),
        data=str(data),
        overrides=[
            f"detector={REPO / 'weights/detector_pretrain.pt'}",
            f"scorer={REPO / 'weights/scorer_pretrain.pt'}",
        ],
    )
    return cmd_adapt(ns)


def _pretrain_process(ctx, data_root: str, split: str, cfg, out: str, data=None) -> None:
    """One process of `ossid pretrain-detector` (all of it when not distributed)."""
    from tqdm import tqdm

    from ossid.pretrain import PretrainData, pretrain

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


def cmd_pretrain_detector(args) -> int:
    import os

    from ossid.distributed import launch
    from ossid.pretrain import PretrainConfig, PretrainData, check_world
    from ossid.templates import TemplateConfig

    if args.nproc < 1:
        raise _config_error("--nproc", args.nproc, "must be >= 1")
    torchrun = int(os.environ.get("WORLD_SIZE", 1)) > 1
    main_process = int(os.environ.get("RANK", 0)) == 0
    world = int(os.environ["WORLD_SIZE"]) if torchrun else args.nproc
    if args.batch < world:
        where = "torchrun's WORLD_SIZE" if torchrun else "--nproc"
        raise _config_error(
            "--batch",
            args.batch,
            f"the global batch must be >= {where} ({world}): each process takes a share of it",
        )
    try:
        cfg = PretrainConfig(
            epochs=args.epochs,
            batch=args.batch,
            lr=args.lr,
            seed=args.seed,
            width=args.width,
            height=args.height,
            templates=TemplateConfig(n_views=args.views, n_inplane=1),
        )
        if main_process:
            print(f"pretrain-detector: loading {args.data} ({args.split}) and rendering templates")
        # Loaded here first, also when it then runs in spawned processes: bad data fails
        # before any process starts, and the templates are rendered once, then cached.
        data = PretrainData(args.data, args.split, cfg)
        check_world(cfg.batch, len(data), world)
    except (ValueError, FileNotFoundError) as err:  # bad settings or dataset
        print(f"error: {err}", file=sys.stderr)
        return 2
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

    from tqdm import tqdm

    from ossid.cli_common import bar_progress
    from ossid.eval_detection import evaluate_detector
    from sim.bop_writer import atomic_write_text

    bar = tqdm(desc="eval-detector", unit="target")

    progress = bar_progress(bar)
    try:
        result = evaluate_detector(
            args.data,
            args.weights,
            args.templates,
            args.split,
            max_images=args.max_images,
            progress=progress,
        )
    except (ValueError, FileNotFoundError) as err:  # bad weights, data or templates
        bar.close()
        print(f"error: {err}", file=sys.stderr)
        return 2
    bar.close()
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out, json.dumps(result, indent=1))
    print(
        f"mAP@0.5 {result['map50']:.1f}  mIoU {result['miou']:.1f}  COCO AP50 "
        f"{result['coco_ap50']:.1f}  ({result['targets']} targets, {args.templates} templates)"
        f" -> {out}"
    )
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="ossid", description=__doc__)
    p.add_argument("-v", "--verbose", action="store_true", help="log progress details")
    sub = p.add_subparsers(dest="command", required=True)

    g = sub.add_parser("generate", help="generate a BOP dataset of simulated RGB-D streams")
    g.add_argument("config", help="scene config YAML (e.g. scenes/ycbv_novel.yaml)")
    g.add_argument("--out", required=True, help="dataset folder (resumed if it holds this dataset)")
    g.add_argument("--scenes", type=int, help="number of scenes (streams)")
    g.add_argument("--frames", type=int, help="frames per scene")
    g.add_argument("--seed", type=int, help="dataset seed")
    g.add_argument(
        "--workers",
        type=int,
        dest="workers_explicit",
        help="parallel processes, or the CPUs of the local Ray instance (default 1 / all)",
    )
    g.add_argument(
        "--backend",
        choices=["local", "ray"],
        default="local",
        help="local processes, or one Ray task per scene (same bytes)",
    )
    g.add_argument(
        "--address",
        help="Ray cluster to join (auto, HOST:PORT, ray://HOST:10001); default: start a local one",
    )
    g.add_argument(
        "--shared-fs",
        action="store_true",
        help="Ray tasks write into --out themselves (same path on every node); "
        "default: they send the scene files to this command, which writes them",
    )
    g.add_argument("--ray-cpus-per-task", type=float, help="CPUs each scene task reserves (1)")
    g.add_argument("--ray-retries", type=int, help="retries of a failed scene task (2)")
    g.add_argument("overrides", nargs="*", metavar="key=value", help="config overrides")
    g.set_defaults(func=cmd_generate)

    v = sub.add_parser("preview", help="write a contact sheet PNG of a BOP dataset")
    v.add_argument("data", help="BOP dataset folder")
    v.add_argument("--split", default="test")
    v.add_argument("--out", help="PNG path (default: DATA/contact_sheet_SPLIT.png)")
    v.add_argument("--frames", type=int, default=6, help="frames on the sheet")
    v.set_defaults(func=cmd_preview)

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

    from ossid.cli_adapt import add_adapt_commands
    from ossid.cli_pose import add_pose_commands

    add_pose_commands(sub)
    add_adapt_commands(sub)

    d = sub.add_parser("demo", help="the main job on the built-in default")
    d.add_argument("--out", default="runs/demo", help="output folder (its data is cached)")
    d.add_argument("--scenes", type=int, default=1)
    d.add_argument("--frames", type=int, default=16)
    d.add_argument("--workers", type=int, default=1)
    d.set_defaults(func=cmd_demo)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    # key=value overrides may come before or after options: collect the stray ones.
    args, unknown = parser.parse_known_args(argv)
    stray = [u for u in unknown if u.startswith("-") or "=" not in u]
    if stray:
        parser.error(f"unrecognized arguments: {' '.join(stray)}")
    if unknown:
        if not hasattr(args, "overrides"):
            parser.error(f"'{args.command}' takes no key=value overrides: {' '.join(unknown)}")
        args.overrides = list(args.overrides) + unknown
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    try:
        return args.func(args)
    except _user_errors() as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted: re-run the same command to resume", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
