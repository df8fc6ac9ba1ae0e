"""Finetune rounds in a worker process with its own torch thread budget
(``adapt.rounds.background: true`` with ``adapt.rounds.backend: process``).

A thread cannot have its own budget (``torch.set_num_threads`` is process-wide) and shares
the interpreter lock with the loop; a process has both to itself. The worker builds its own
:class:`~ossid.online.finetune.Finetuner` once (the detector's architecture, the frame reader,
the template bank, the finetune settings; pickled at spawn) and keeps its frame cache between
rounds. Each round it is sent the loop finetuner's whole state (weights, optimizer, step
count, labelled set: ``Finetuner.state_dict``, ~12 MB as ``torch.save`` bytes) and the
round's labels as plain dicts; it trains one epoch exactly as
:meth:`~ossid.online.finetune.Finetuner.epoch` does in the loop's process and sends the new
state back. The loop adopts it at the frame boundary ``rounds.lag`` frames later, as for a
thread, so a run's outputs do not depend on the machine's speed; they differ from a thread
round's only by the worker's thread count (reductions in another order).
"""

from __future__ import annotations

import io
import logging
import multiprocessing as mp
import time
import traceback

import torch

from ossid.detection import TemplateDetector
from ossid.online.finetune import Finetuner
from ossid.online.labels import Label

log = logging.getLogger(__name__)


def state_bytes(state: dict) -> bytes:
    """A finetuner state (:meth:`Finetuner.state_dict`) as ``torch.save`` bytes."""
    buf = io.BytesIO()
    torch.save(state, buf)
    return buf.getvalue()


def bytes_state(blob: bytes) -> dict:
    """The inverse of :func:`state_bytes` (tensors and plain data only)."""
    return torch.load(io.BytesIO(blob), map_location="cpu", weights_only=True)


def _serve(conn, model_cfg, frames, bank, ft_cfg, threads: int) -> None:
    """The worker's loop: ``("round", state bytes, label dicts, round index)`` ->
    ``("done", state bytes, seconds)`` or ``("error", traceback)``; ``("stop",)`` ends it."""
    torch.set_num_threads(threads)
    finetuner = Finetuner(TemplateDetector(model_cfg), frames, bank, ft_cfg)
    while True:
        msg = conn.recv()
        if msg[0] == "stop":
            break
        _, blob, label_dicts, round_index = msg
        try:
            t0 = time.perf_counter()
            finetuner.load_state_dict(bytes_state(blob))
            finetuner.epoch([Label.from_dict(d) for d in label_dicts], round_index)
            conn.send(("done", state_bytes(finetuner.state_dict()), time.perf_counter() - t0))
        except BaseException:  # the loop re-raises it with this text
            conn.send(("error", traceback.format_exc()))
    conn.close()


class RoundWorker:
    """One worker process serving the rounds of one run, one round at a time.

    ``finetuner``: the loop's finetuner, whose frame reader (``finetuner.frames``) and
    template bank must pickle (a :class:`~ossid.online.stream.Stream`'s ``rgb`` and a
    :class:`~ossid.online.labels.TemplateBank` do). ``threads``: the worker's torch threads."""

    def __init__(self, finetuner: Finetuner, threads: int = 1):
        ctx = mp.get_context("spawn")  # a fork would copy the loop's GL context and threads
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(
            target=_serve,
            args=(
                child,
                finetuner.model.cfg,
                finetuner.frames,
                finetuner.bank,
                finetuner.cfg,
                threads,
            ),
            daemon=True,
        )
        self.process.start()
        child.close()
        self.busy = False

    def submit(self, finetuner: Finetuner, labels: list[Label], round_index: int) -> None:
        """Starts one round from ``finetuner``'s current state (returns at once)."""
        if self.busy:
            raise RuntimeError("a round is still running in the worker")
        blob = state_bytes(finetuner.state_dict())
        self.conn.send(("round", blob, [lb.to_dict() for lb in labels], round_index))
        self.busy = True

    def result(self) -> tuple[dict, float]:
        """Waits for the round: ``(finetuner state, seconds the worker trained)``; raises
        ``RuntimeError`` with the worker's traceback if it failed or died."""
        try:
            msg = self.conn.recv()
        except EOFError as e:
            raise RuntimeError(
                f"the finetune worker process died (exit code {self.process.exitcode})"
            ) from e
        finally:
            self.busy = False
        if msg[0] == "error":
            raise RuntimeError(f"the finetune round failed in its worker process:\n{msg[1]}")
        return bytes_state(msg[1]), msg[2]

    def close(self) -> None:
        """Stops the worker (waits for a running round first)."""
        if self.process.is_alive():
            try:
                if self.busy:
                    self.result()
                self.conn.send(("stop",))
            except (OSError, EOFError, RuntimeError):
                pass
            self.process.join(timeout=30)
            if self.process.is_alive():
                self.process.terminate()
        self.conn.close()
