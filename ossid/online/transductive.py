"""The transductive variant (the paper's offline upper reference): pose every frame first,
train on all accepted labels for many epochs, then run the evaluation pass."""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

from ossid.online.config import AdaptConfig
from ossid.online.loop import run_online
from ossid.online.state import load_state, save_state


def run_transductive(
    stream,
    cfg: AdaptConfig,
    detector,
    pose,
    labeler,
    finetuner,
    progress=None,
    checkpoint: Path | None = None,
):
    """Pose on every frame first (full frame as in the paper, or with
    ``transductive.full_frame: false`` in the pretrained detector's crops), then ``transductive.epochs``
    epochs over the accepted labels (lr / 10 at each drop), then the evaluation pass.

    ``checkpoint``: the labelling pass and then every training epoch are saved there (the
    finetuner's model and optimizer with them); a run started again resumes after the last
    saved step (each epoch is seeded by its index, so the result is the uninterrupted one)."""
    done, seconds = 0, 0.0
    if checkpoint is not None and checkpoint.exists():
        first, extra = load_state(checkpoint, finetuner)
        done, seconds = extra["epochs_done"], extra["train_seconds"]
    else:
        first = run_online(stream, cfg, detector, pose, labeler, None, progress=progress)
        if checkpoint is not None:
            save_state(checkpoint, first, finetuner, {"epochs_done": 0, "train_seconds": 0.0})
    for epoch in range(done, cfg.transductive.epochs):
        t0 = time.perf_counter()
        drops = sum(epoch >= e for e in cfg.transductive.lr_drops)
        finetuner.set_lr(cfg.rounds.lr * 0.1**drops)
        finetuner.epoch(first.labels, epoch)
        seconds += time.perf_counter() - t0
        if checkpoint is not None:
            extra = {"epochs_done": epoch + 1, "train_seconds": seconds}
            save_state(checkpoint, first, finetuner, extra)
    detector.refresh()
    final_cfg = replace(cfg, variant="baseline")
    state = run_online(stream, final_cfg, detector, pose, labeler, None, progress=progress)
    state.labels = first.labels
    for a, b in zip(state.records, first.records):
        b_lab = b.labelled
        a.labelled, a.label_box = b_lab, b.label_box
    state.round_log = [
        {
            "round": 1,
            "labels": len(first.labels),
            "seconds": seconds,
            "after_target": len(state.records) - 1,
        }
    ]
    state.rounds = 1
    return state
