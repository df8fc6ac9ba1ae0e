"""Small pieces the CLI commands share."""

from __future__ import annotations


def bar_progress(bar):
    """A ``progress(done, total)`` callback driving a tqdm bar (total learnt on the way)."""

    def progress(done: int, total: int) -> None:
        bar.total = total
        bar.update(done - bar.n)

    return progress
