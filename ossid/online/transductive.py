"""The transductive variant (the paper's offline upper reference): pose every frame first,
train on all accepted labels for many epochs, then run the evaluation pass."""

from __future__ import annotations

import time
from dataclasses import replace

from ossid.online.loop import AdaptConfig, run_online


def run_transductive(stream, cfg: AdaptConfig, detector, pose, labeler, finetuner, progress=None):
    """Pose on every frame first (full frame as in the paper, or with
    ``transductive_full_frame=False`` in the pretrained detector's crops), then ``transductive_epochs``
    epochs over the accepted labels (lr / 10 at each drop), then the evaluation pass."""
    first = run_online(stream, cfg, detector, pose, labeler, None, progress=progress)
    t0 = time.perf_counter()
    for epoch in range(cfg.transductive_epochs):
        drops = sum(epoch >= e for e in cfg.transductive_lr_drops)
        finetuner.set_lr(cfg.lr * 0.1**drops)
        finetuner.epoch(first.labels, epoch)
    detector.refresh()
    seconds = time.perf_counter() - t0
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
