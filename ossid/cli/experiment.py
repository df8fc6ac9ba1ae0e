"""``ossid experiment``: a controlled adaptation experiment, from its file to results with
intervals and figures (:mod:`ossid.experiment.config`)."""

from __future__ import annotations

import sys
from pathlib import Path

from ossid.cli.common import config_error


def run_with_bars(exp, out: Path, backend: str = "local", workers: int = 1, ray_options=None):
    """Runs an experiment (resumed where its folder holds finished tasks) with tqdm bars per
    stage and per task; writes ``results.json``, ``results.md`` and the figures into ``out``;
    returns ``(results, figure paths)``."""
    from tqdm import tqdm

    from ossid.experiment import aggregate, execute, write_results

    bars: dict = {}

    def progress(stage: str, done: int, total: int) -> None:
        bar = bars.get(stage)
        if bar is None:
            bar = bars[stage] = tqdm(total=total, desc=f"{exp.cfg.name} {stage}", unit="task")
        bar.update(done - bar.n)
        if done == total:
            bar.close()

    def task_progress(task):  # a bar over one run's targets (one local worker)
        bars = []

        def update(done: int, total: int) -> None:
            if not bars:  # made on the first target: a finished run shows none
                desc = f"  {task.variant} {Path(task.run_dir).name}"
                bars.append(tqdm(desc=desc, total=total, unit="target", leave=False))
            bars[0].update(done - bars[0].n)
            if done == total:
                bars[0].close()

        return update

    executed = execute(exp, out, backend, workers, ray_options, progress, task_progress)
    results = aggregate(exp, executed)
    figures = write_results(results, out)
    return results, figures


def cmd_experiment(args) -> int:
    from ossid.experiment import load_experiment

    if args.workers < 1:
        raise config_error("--workers", args.workers, "must be >= 1")
    if args.backend == "local" and args.address:
        raise config_error("--address", args.address, "needs --backend ray")
    ray_options = None
    if args.backend == "ray":
        from sim.generate import RayOptions, import_ray

        try:
            import_ray()  # before anything is written
        except ImportError as err:
            print(f"error: {err}", file=sys.stderr)
            return 2
        ray_options = RayOptions(
            address=args.address, num_cpus=None if args.address else args.workers
        )
    exp = load_experiment(args.experiment, args.overrides, args.tiny)  # every cell validated
    out = Path(args.out)
    n_cells = len(exp.cells)
    print(
        f"experiment {exp.cfg.name}: {n_cells} cell(s) x {exp.cfg.streams} stream(s) x "
        f"{len(exp.cfg.variants)} variant(s) ({', '.join(exp.cfg.variants)}), "
        f"backend {args.backend} -> {out}"
    )
    _, figures = run_with_bars(exp, out, args.backend, args.workers, ray_options)
    print((out / "results.md").read_text(), end="")
    print(f"wrote {out / 'results.json'}, {out / 'results.md'} and {len(figures)} figures")
    return 0


def add_experiment_command(sub) -> None:
    x = sub.add_parser(
        "experiment",
        help="a controlled adaptation experiment: factors x streams x variants, with intervals",
    )
    x.add_argument(
        "experiment",
        help="experiment: a shipped name (demo, heldout, dev, label_noise, ...) or a YAML file",
    )
    x.add_argument("--out", required=True, help="experiment folder (resumed when re-run)")
    x.add_argument(
        "--backend",
        choices=["local", "ray"],
        default="local",
        help="local processes, or one Ray task per stream and per (stream, variant) "
        "(the folder must be on a file system every node shares)",
    )
    x.add_argument("--address", help="Ray cluster to join (auto, HOST:PORT); default: a local one")
    x.add_argument(
        "--workers",
        type=int,
        default=1,
        help="tasks at once (local processes, or the CPUs of a local Ray instance)",
    )
    x.add_argument("--tiny", action="store_true", help="the file's tiny version (its `tiny:`)")
    x.add_argument("overrides", nargs="*", metavar="key=value", help="experiment-file overrides")
    x.set_defaults(func=cmd_experiment)
