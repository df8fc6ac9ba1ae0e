"""Running one variant of the online loop on a stream, for users' own tests: the harness of
``ossid adapt`` (same code, same outputs), called from Python."""

from __future__ import annotations

import json
import tempfile
from dataclasses import dataclass, replace
from pathlib import Path

from ossid.configs import DEFAULT_RECIPE, load_named
from ossid.configs import TINY_ADAPT as TINY_ADAPT_OVERRIDES
from ossid.online import VARIANTS
from ossid.run import RunConfig, adapt_variant, evaluate_variant, write_variant_outputs
from ossid.testbed.stream import SimStream
from sim.configlib import ConfigError

#: the recipe :func:`run_variant` runs by default (scenes/recipes/ossid.yaml)
DEFAULT_ADAPT = DEFAULT_RECIPE
#: what :func:`run_variant` applies by default, for tiny streams (seconds): the tiny
#: version's adapt overrides (ossid.configs.TINY_ADAPT), no progress curve
TINY_ADAPT = (*TINY_ADAPT_OVERRIDES, "snapshot_curve=false")


@dataclass(frozen=True)
class VariantResult:
    """What one variant did on a stream: ``metrics`` (``det_map50``, ``seg_miou``,
    ``pose_ar`` in percent, ``ms_per_frame``, ``labels``, ``rounds``, ...: the ``metrics.json``
    of ``ossid adapt``), ``records`` (one dict per target: box, score, pose, label) and
    ``out``, the folder with its files (detections.json, results.csv, labels.json)."""

    variant: str
    metrics: dict
    records: list[dict]
    out: Path

    @property
    def map50(self) -> float:
        return self.metrics["det_map50"]


def variant_config(
    stream: SimStream | str | Path,
    adapt: str | Path | None = None,
    overrides: list[str] | tuple[str, ...] | None = None,
) -> RunConfig:
    """The run's config: ``adapt`` (a recipe's name or file; None: ``ossid``) on the stream's
    folder, with ``overrides`` (None: :data:`TINY_ADAPT`)."""
    root = stream.root if isinstance(stream, SimStream) else Path(stream)
    extra = list(TINY_ADAPT if overrides is None else overrides)
    return load_named(RunConfig, adapt or DEFAULT_ADAPT, "recipes", [f"data={root}", *extra])


def run_variant(
    stream: SimStream | str | Path,
    variant: str = "ossid",
    overrides: list[str] | tuple[str, ...] | None = None,
    adapt: str | Path | None = None,
    out: str | Path | None = None,
) -> VariantResult:
    """Runs ``variant`` (baseline, zephyr, ossid, ossid_conf_filter, oracle, transductive) on
    a stream (a :class:`SimStream` or a BOP folder) with :func:`variant_config`'s config and
    scores it against the stream's ground truth; outputs go to ``out`` (None: a temporary
    folder)."""
    if variant not in VARIANTS:
        raise ConfigError("variant", variant, f"not one of {', '.join(VARIANTS)}")
    exp = variant_config(stream, adapt, overrides)
    exp = replace(exp, variants=(variant,))
    out = Path(out) if out is not None else Path(tempfile.mkdtemp(prefix=f"ossid_{variant}_"))
    res = adapt_variant(exp, variant, out)
    write_variant_outputs(out, res)
    metrics = evaluate_variant(exp, out, res)
    metrics.pop("score_vs_error", None)
    records = json.loads((out / "records.json").read_text())
    return VariantResult(variant, metrics, records, out)
