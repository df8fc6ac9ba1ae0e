"""``ossid generate``, ``ossid preview`` and ``ossid index``."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from ossid.cli.common import config_error


def _load_generate_config(config: str, overrides: list[str], args) -> object:
    from ossid.configs import load_named
    from sim.config import GenerateConfig

    extra = list(overrides)
    for flag in ("scenes", "frames", "seed"):
        value = getattr(args, flag, None)
        if value is not None:
            extra.append(f"{flag}={value}")
    return load_named(GenerateConfig, config, "scenes", extra)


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
                raise config_error(flag, value, "needs --backend ray")
        return None
    from sim.generate import RayOptions

    if args.address and args.workers_explicit is not None:
        raise config_error(
            "--workers",
            args.workers_explicit,
            "sizes a local Ray instance; with --address "
            "the cluster's CPUs decide (see --ray-cpus-per-task)",
        )
    if args.ray_retries is not None and args.ray_retries < 0:
        raise config_error("--ray-retries", args.ray_retries, "must be >= 0")
    if args.ray_cpus_per_task is not None and not args.ray_cpus_per_task > 0:
        raise config_error("--ray-cpus-per-task", args.ray_cpus_per_task, "must be > 0")
    return RayOptions(
        address=args.address,
        num_cpus=args.workers_explicit,
        shared_fs=args.shared_fs,
        max_retries=2 if args.ray_retries is None else args.ray_retries,
        cpus_per_task=1.0 if args.ray_cpus_per_task is None else args.ray_cpus_per_task,
    )


def cmd_generate(args) -> int:
    if args.workers_explicit is not None and args.workers_explicit < 1:
        raise config_error("--workers", args.workers_explicit, "must be >= 1")
    from sim.generate import SceneTaskError, import_ray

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


def cmd_preview(args) -> int:
    from sim.preview import write_contact_sheet

    if args.frames < 1:
        raise config_error("--frames", args.frames, "must be >= 1")
    out = Path(args.out) if args.out else Path(args.data) / f"contact_sheet_{args.split}.png"
    write_contact_sheet(args.data, out, split=args.split, max_frames=args.frames)
    print(f"wrote {out}")
    return 0


def cmd_index(args) -> int:
    from ossid.run import has_ground_truth
    from sim.bop import (
        BopObservations,
        complete_ground_truth,
        write_image_targets,
        write_inventory,
        write_targets_from_gt,
    )

    if not 0.0 <= args.min_visib <= 1.0:
        raise config_error("--min-visib", args.min_visib, "must be in [0, 1]")
    if args.delta_mm <= 0:
        raise config_error("--delta-mm", args.delta_mm, "must be positive")
    data = Path(args.data)
    inventory = None
    if args.inventory is not None:
        try:
            inventory = sorted({int(x) for x in args.inventory.split(",") if x.strip()})
        except ValueError:
            raise config_error("--inventory", args.inventory, "must be object ids: 1,5,7") from None
        if not inventory:
            raise config_error("--inventory", args.inventory, "names no object")
    # what needs no ground truth: the test images (BOP 2024) and the inventory
    print(f"wrote {write_image_targets(data, args.split)}")
    if inventory is not None:
        scenes = BopObservations(data, args.split).scene_ids()
        out = write_inventory(data, {s: inventory for s in scenes})
        print(f"wrote {out}: objects {inventory} in each of {len(scenes)} scene(s)")
    if not has_ground_truth(data, args.split):
        print(
            f"{data / args.split}: no ground truth (scene_gt.json), so no "
            "test_targets_bop19.json; the inventory and library settings need none "
            "(targets=inventory reads it)"
        )
        return 0
    done = complete_ground_truth(data, args.split, args.delta_mm)
    for scene_id, missing in done.items():
        print(f"scene {scene_id}: computed {', '.join(missing)} from its poses (BOP toolkit)")
    try:
        out = write_targets_from_gt(data, args.split, args.min_visib)
    except FileExistsError as e:
        if done or inventory is not None:  # the masks were the work; the file is kept
            print(f"kept {data / 'test_targets_bop19.json'}")
            return 0
        raise config_error("data", args.data, str(e)) from None
    print(f"wrote {out}")
    return 0


def add_generate_commands(sub) -> None:
    g = sub.add_parser("generate", help="generate a BOP dataset of simulated RGB-D streams")
    g.add_argument(
        "config",
        help="scene config: a shipped name (ycbv_novel, lmo_like, pretrain) or a YAML file",
    )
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

    x = sub.add_parser(
        "index",
        help="index a dataset: test_targets_bop24.json (its images) and, with --inventory, "
        "inventory.json, neither from ground truth; where it has poses, the missing masks and "
        "scene_gt_info.json and test_targets_bop19.json",
    )
    x.add_argument("data", help="BOP dataset folder (e.g. BlenderProc's write_bop output)")
    x.add_argument("--split", default="test")
    x.add_argument("--min-visib", type=float, default=0.1, help="visible fraction of a target")
    x.add_argument(
        "--delta-mm", type=float, default=15.0, help="visibility tolerance (the toolkit's 15)"
    )
    x.add_argument(
        "--inventory",
        help="the objects on the table, e.g. 1,5,7: written to inventory.json for every scene "
        "(what targets=inventory queries in each frame)",
    )
    x.set_defaults(func=cmd_index)
