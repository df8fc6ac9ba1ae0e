"""Atomic file writes: the one helper every writer of the project goes through.

A file is written to a temporary sibling ``.NAME.PID-RANDOM.tmpSUFFIX`` (same folder, so the
rename stays on one file system; unique per process and call, so concurrent writers never
share one; the same suffix, so writers that choose the format by the extension still work),
flushed to disk (``durable``), then renamed over ``NAME`` with ``os.replace``. A reader, or a
resumed run, sees the old file or the whole new one, never half of it; a failed write leaves
no temporary file behind.
"""

from __future__ import annotations

import io
import os
import secrets
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


def temp_sibling(path: Path) -> Path:
    """A fresh temporary name beside ``path`` (hidden, unique per process and call)."""
    path = Path(path)
    return path.with_name(f".{path.name}.{os.getpid()}-{secrets.token_hex(4)}.tmp{path.suffix}")


@contextmanager
def atomic_path(path: str | Path, durable: bool = True) -> Iterator[Path]:
    """Yields a temporary path to write ``path``'s content to (by any writer: ``np.savez``,
    ``fig.savefig``, ``cv2.imwrite``, ``torch.save``, ...); on leaving without an error the
    file is synced to disk (unless not ``durable``: caches whose loss costs only a
    recomputation) and renamed to ``path``, otherwise removed. Makes ``path``'s folder."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temp_sibling(path)
    try:
        yield tmp
        if durable:
            with open(tmp, "rb+") as f:
                os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def atomic_write_bytes(path: str | Path, data: bytes, durable: bool = True) -> None:
    """Writes ``data`` to ``path`` atomically."""
    with atomic_path(path, durable) as tmp, open(tmp, "wb") as f:
        f.write(data)


def atomic_write_text(path: str | Path, text: str, durable: bool = True) -> None:
    """Writes UTF-8 ``text`` to ``path`` atomically (newlines as given)."""
    atomic_write_bytes(path, text.encode("utf-8"), durable)


def atomic_torch_save(obj, path: str | Path) -> None:
    """``torch.save(obj)`` to ``path`` atomically (serialised in memory first)."""
    import torch  # the caller holds tensors, so torch is loaded already

    buf = io.BytesIO()
    torch.save(obj, buf)
    atomic_write_bytes(path, buf.getvalue())
