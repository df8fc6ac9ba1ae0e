"""Replay of pretraining samples during online finetuning (a guard against forgetting).

A finetune round on a few pseudo-labels of a few objects can teach the detector those
objects' appearance instead of template matching: measured on the development stream, one
round on 33 correct pseudo-labels at lr 1e-3 took the detector's whole-stream mAP from 40.5
to 21.4. Each round therefore also trains on ``n_per_round`` ground-truth samples of the
*pretraining* data (pretrain objects only, disjoint from the test objects, so nothing of the
test stream's ground truth is used), drawn afresh each round (seeded by seed and round) and
augmented as in pretraining.
"""

from __future__ import annotations

from pathlib import Path

import torch

from ossid.detection import PretrainConfig, PretrainData


class ReplaySource:
    """Samples of a pretraining dataset (``root``/``split``, as ``ossid pretrain-detector``
    reads it): :meth:`draw` gives one round's ``n_per_round`` indices, :meth:`item` one
    (scene (3, H, W), template (4, S, S), box (4,) pixels, mask (H, W) bool) sample."""

    def __init__(
        self, root: str | Path, split: str, n_per_round: int, cfg: PretrainConfig | None = None
    ):
        self.data = PretrainData(root, split, cfg or PretrainConfig())
        self.n_per_round = n_per_round

    def draw(self, seed: int, round_index: int) -> list[int]:
        gen = torch.Generator().manual_seed(seed * 7_919 + round_index + 1)
        n = min(self.n_per_round, len(self.data))
        return torch.randperm(len(self.data), generator=gen)[:n].tolist()

    def item(self, index: int, gen: torch.Generator):
        return self.data.item(index, gen)
