"""When and how the loop's detector trains: :class:`Rounds`, the round policy of the online
loop (``adapt.rounds``).

A round starts at a frame end once ``rounds.every`` new labels came
(:func:`ossid.online.policies.trains_now`): every target of a frame is recorded before any
training on a label from that frame. A round is one pass over its labels
(:func:`ossid.online.finetune.round_labels`: the new ones and a seeded sample of the older
ones). In the foreground (the default) the loop waits for it; with ``rounds.background`` it
trains beside inference on a copy of the weights (a thread, or the run's
:class:`~ossid.online.round_worker.RoundWorker` process with ``rounds.backend`` process)
and the loop adopts its weights at the first frame boundary ``rounds.lag`` frames later
(waiting for it there if it still runs). After each round the snapshot callback runs, then
the checkpoint is saved (a state that names a round has its snapshot).
"""

from __future__ import annotations

import threading
import time
from pathlib import Path

from ossid.online.config import AdaptConfig
from ossid.online.finetune import Finetuner, round_labels
from ossid.online.labels import Label
from ossid.online.policies import trains_now
from ossid.online.round_worker import RoundWorker
from ossid.online.state import LoopState, save_state

__all__ = ["Rounds", "train_round"]


def train_round(finetuner, labels: list[Label], round_index: int) -> None:
    """One finetune round: a pass over the round's ``labels`` in its seeded order."""
    finetuner.epoch(labels, round_index)


class Rounds:
    """The loop's rounds on ``state``: ``frame_no[k]`` is target k's frame ordinal (for the
    background rounds' lag), ``detector.refresh()`` after new weights, ``on_round(state)``
    after each round (snapshots) and ``checkpoint`` (a file) saved after it. :attr:`trained`
    is what the current weights trained on (object id -> labels), for the object guard."""

    def __init__(
        self,
        cfg: AdaptConfig,
        finetuner: Finetuner | None,
        detector,
        state: LoopState,
        frame_no: list[int],
        checkpoint: Path | None = None,
        on_round=None,
    ):
        self.cfg, self.finetuner, self.detector, self.state = cfg, finetuner, detector, state
        self.frame_no, self.checkpoint, self.on_round = frame_no, checkpoint, on_round
        self.trained = state.trained_counts()
        self.bg: dict = {}

    def adopt_due(self, k: int) -> float:
        """At the first target ``k`` of a frame: adopts a background round whose lag has
        passed (waiting for it if it still trains); returns the seconds waited (0.0 when none
        was due)."""
        if self.bg.get("running") and self.frame_no[k] >= self.bg["adopt_at"]:
            return self._adopt()
        return 0.0

    def after_frame(self, k: int, rec) -> None:
        """At a frame end (after target ``k``, whose record ``rec`` is charged a foreground
        round's time): starts a round when one is due."""
        state, cfg = self.state, self.cfg
        if not trains_now(cfg, state.new_labels, True, self.finetuner is not None):
            return
        n_new, state.new_labels = state.new_labels, 0
        round_set = round_labels(state.labels, n_new, cfg.rounds.samples, cfg.seed, state.rounds)
        if cfg.rounds.background:
            if not self.bg.get("running"):
                self._start_background(round_set)
                self.bg["adopt_at"] = self.frame_no[k] + cfg.rounds.lag
            return
        t0 = time.perf_counter()
        train_round(self.finetuner, round_set, state.rounds)
        self.detector.refresh()
        state.trained_labels = len(state.labels)
        self.trained = state.trained_counts()
        rec.timing.finetune = time.perf_counter() - t0
        self._finished(
            {
                "round": state.rounds + 1,
                "labels": len(state.labels),
                "after_target": k,
                "seconds": rec.timing.finetune,
            },
            k + 1,
        )

    def finish(self) -> None:
        """At the stream's end: adopts a background round still running."""
        if self.bg.get("running"):
            self._adopt()

    def close(self) -> None:
        """Ends the round worker process, if one was made."""
        if self.bg.get("worker") is not None:
            self.bg["worker"].close()

    def _finished(self, entry: dict, next_target: int) -> None:
        state = self.state
        state.rounds += 1
        state.round_log.append(entry)
        state.next_target = next_target
        if self.on_round:  # the round's snapshot first: a state that names a round has it
            self.on_round(state)
        if self.checkpoint:
            save_state(self.checkpoint, state, self.finetuner)

    def _start_background(self, labels) -> None:
        """Starts a round on the current weights; inference keeps them meanwhile. With
        ``rounds.backend`` thread: a copy of the model trains in a thread, which shares the
        process's torch threads (``torch.set_num_threads`` is not per thread) and its
        interpreter lock; process: the run's worker process trains it (made at the first
        round, closed by :meth:`close`)."""
        bg, finetuner = self.bg, self.finetuner
        labels = list(labels)
        rnd = self.state.rounds
        bg.update({"running": True, "n_labels": len(self.state.labels)})
        if self.cfg.rounds.backend == "process":
            if bg.get("worker") is None:
                bg["worker"] = RoundWorker(finetuner, self.cfg.rounds.threads)
            bg["worker"].submit(finetuner, labels, rnd)
            return
        shadow = finetuner.clone()

        def work():
            t0 = time.perf_counter()
            try:
                train_round(shadow, labels, rnd)
            except BaseException as e:  # re-raised by _background_result in the loop's thread
                bg["error"] = e
            bg["seconds"] = time.perf_counter() - t0

        bg.update({"shadow": shadow, "thread": threading.Thread(target=work)})
        bg["thread"].start()

    def _background_result(self) -> float:
        """Waits for the running round and gives the finetuner its weights and optimizer
        state; returns the seconds the round trained."""
        bg = self.bg
        if bg.get("thread") is None:  # the worker process's round
            weights, seconds = bg["worker"].result()
            self.finetuner.load_state_dict(weights)
            return seconds
        bg["thread"].join()
        if bg.get("error") is not None:
            err = bg.pop("error")
            raise RuntimeError("the background finetune round failed") from err
        self.finetuner.adopt(bg["shadow"])
        return bg["seconds"]

    def _adopt(self) -> float:
        """Adopts the background round's weights at a frame boundary (waiting for it to
        end); returns the seconds waited."""
        t0 = time.perf_counter()
        try:
            seconds = self._background_result()
        finally:
            for key in ("running", "thread", "shadow", "error"):
                self.bg.pop(key, None)
        waited = time.perf_counter() - t0
        self.detector.refresh()
        state = self.state
        state.trained_labels = self.bg["n_labels"]
        self.trained = state.trained_counts()
        self._finished(
            {
                "round": state.rounds + 1,
                "labels": self.bg["n_labels"],
                "seconds": seconds,
                "background": True,
                "after_target": len(state.records) - 1,
            },
            len(state.records),
        )
        return waited
