"""Small pieces the CLI commands share: progress bars and the user errors ``main`` maps to
exit code 2."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

from ossid.evaluation import ResultsFormatError
from sim.assets import AssetError
from sim.bop import BopFormatError
from sim.configlib import ConfigError
from sim.generate import DatasetMismatchError


def bar_progress(bar):
    """A ``progress(done, total)`` callback driving a tqdm bar (total learnt on the way)."""

    def progress(done: int, total: int) -> None:
        bar.total = total
        bar.update(done - bar.n)

    return progress


@contextmanager
def progress_bar(desc: str, unit: str = "target") -> Iterator:
    """A tqdm bar for the duration of a command's long step, as a ``progress(done, total)``
    callback; the bar is closed however the step ends."""
    from tqdm import tqdm

    with tqdm(desc=desc, unit=unit) as bar:
        yield bar_progress(bar)


def config_error(key: str, value, reason: str) -> ConfigError:
    """A bad command-line flag, reported like a bad config key (exit code 2)."""
    return ConfigError(key, value, reason)


#: Errors about bad input that the project raises by name (all ValueErrors).
PROJECT_ERRORS: tuple[type[BaseException], ...] = (
    ConfigError,
    BopFormatError,
    DatasetMismatchError,
    AssetError,
    ResultsFormatError,
)
#: What ``main`` prints as ``error: ...`` with exit code 2 instead of a traceback: the named
#: errors, a missing file, and any other ValueError (bad weights files and settings deeper
#: in a command; those messages also say how to get the traceback, ``-v``).
USER_ERRORS: tuple[type[BaseException], ...] = (ValueError, FileNotFoundError)
