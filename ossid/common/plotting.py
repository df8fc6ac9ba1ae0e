"""The project's one way to draw and save a figure: matplotlib's pyplot on the Agg backend
(:func:`pyplot`, no display needed) and an atomic save (:func:`save_figure`). Every figure of
the package (the run's and the experiment's figures in :mod:`ossid.figures`, the scorer's
calibration plot) goes through these two."""

from __future__ import annotations

from pathlib import Path

from sim.atomic import atomic_path

__all__ = ["pyplot", "save_figure"]


def pyplot():
    """matplotlib's pyplot on the Agg backend (no display); matplotlib is imported here,
    lazily, so that importing a module that plots costs nothing until it does."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: str | Path, close: bool = True, **savefig) -> Path:
    """Writes ``fig`` to ``path`` atomically (the format from its suffix unless ``savefig``
    names one; ``savefig``: matplotlib's ``savefig`` keywords, e.g. ``dpi``,
    ``bbox_inches``) and, with ``close``, closes it. Returns ``path``."""
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, **{"format": path.suffix.lstrip(".") or "png", **savefig})
    if close:
        pyplot().close(fig)
    return path
