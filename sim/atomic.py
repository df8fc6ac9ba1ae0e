"""Atomic file writes: the one helper every writer of the project goes through.

A file is written to a temporary sibling ``.NAME.tmpPID.SUFFIX`` (same folder, so the rename
stays on one file system; same suffix, so writers that choose the format by the extension
still work), flushed to disk, then renamed over ``NAME`` with ``os.replace``. A reader, or a
resumed run, sees the old file or the whole new one, never half of it; a failed write leaves
no temporary file behind.
"""

from __future__ import annotations

import io
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


def temp_sibling(path: Path) -> Path:
    """The temporary name :func:`atomic_path` writes ``path`` under (hidden, per process)."""
    path = Path(path)
    return path.with_name(f".{path.name}.tmp{os.getpid()}{path.suffix}")


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yields a temporary path to write ``path``'s content to (by any writer: ``np.savez``,
    ``fig.savefig``, ``cv2.imwrite``, ``torch.save``, ...); on leaving without an error the
    file is synced and renamed to ``path``, otherwise removed. Makes ``path``'s folder."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temp_sibling(path)
    try:
        yield tmp
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Writes ``data`` to ``path`` atomically."""
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        f.write(data)


def atomic_write_text(path: str | Path, text: str) -> None:
    """Writes UTF-8 ``text`` to ``path`` atomically (newlines as given)."""
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_torch_save(obj, path: str | Path) -> None:
    """``torch.save(obj)`` to ``path`` atomically (serialised in memory first)."""
    import torch  # the caller holds tensors, so torch is loaded already

    buf = io.BytesIO()
    torch.save(obj, buf)
    atomic_write_bytes(path, buf.getvalue())
