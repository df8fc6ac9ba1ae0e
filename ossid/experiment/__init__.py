"""Multi-stream experiments (``ossid experiment EXPERIMENT``): the experiment file's
config (:class:`ExperimentConfig`: streams, seeds, factors, variants; loaded with
:func:`load_experiment` into an :class:`Experiment` of cells), its run (the streams generated
and every cell's variants executed on a local pool or Ray, resumable: :func:`execute`) and its
results (:func:`aggregate`: per cell and variant the mean over streams with its interval;
``results.json``, ``results.md`` and the figures: :func:`write_results`)."""

from ossid.experiment.config import (
    KIND,
    TARGETS,
    Cell,
    Experiment,
    ExperimentConfig,
    Factor,
    TinyConfig,
    data_id,
    load_experiment,
    tiny_version,
)
from ossid.experiment.results import (
    DIFF_METRICS,
    METRICS,
    RATIO_METRICS,
    aggregate,
    format_interval,
    mean_interval,
    results_md,
    write_results,
)
from ossid.experiment.run import (
    SCHEDULE,
    StreamTask,
    VariantTask,
    execute,
    ray_task_env,
    run_stream_task,
    run_variant_task,
    scheduled,
    set_threads,
    stream_size,
    stream_tasks,
    summary_of,
    threads_restored,
    variant_tasks,
    worker_pool,
    write_resolved,
)

__all__ = [
    "Cell",
    "DIFF_METRICS",
    "Experiment",
    "ExperimentConfig",
    "Factor",
    "KIND",
    "METRICS",
    "RATIO_METRICS",
    "SCHEDULE",
    "StreamTask",
    "TARGETS",
    "TinyConfig",
    "VariantTask",
    "aggregate",
    "data_id",
    "execute",
    "format_interval",
    "load_experiment",
    "mean_interval",
    "ray_task_env",
    "results_md",
    "run_stream_task",
    "run_variant_task",
    "scheduled",
    "set_threads",
    "stream_size",
    "stream_tasks",
    "summary_of",
    "threads_restored",
    "tiny_version",
    "variant_tasks",
    "worker_pool",
    "write_resolved",
    "write_results",
]
