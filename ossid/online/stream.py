"""What the online loop may see of a dataset, and the one door to its ground truth.

:class:`Stream` exposes images, depth, intrinsics, the test targets (object id and instance
count per image, as BOP gives methods) and the object models and names; it never opens the
ground-truth files. :class:`GroundTruthStore` wraps them for the evaluator and the oracle
variant only.
"""

from __future__ import annotations

import threading
from pathlib import Path

from sim.bop import BopGroundTruth, BopObservations, Target, model_names


class Stream:
    """Targets in stream order: scene by scene, image by image, object id within an image."""

    def __init__(self, root: str | Path, split: str = "test", max_frames: int | None = None):
        self.root, self.split, self.max_frames = Path(root), split, max_frames
        self.obs = BopObservations(self.root, split)
        self.names = model_names(self.root)
        targets = sorted(self.obs.targets(), key=lambda t: (t.scene_id, t.im_id, t.obj_id))
        frames = sorted({(t.scene_id, t.im_id) for t in targets})
        if max_frames is not None:
            keep = set(frames[:max_frames])
            targets = [t for t in targets if (t.scene_id, t.im_id) in keep]
            frames = frames[:max_frames]
        self._targets, self._frames = targets, frames
        self._last = None
        self._lock = threading.Lock()  # the background finetune reads frames too

    def __reduce__(self):
        # pickles as its arguments (a worker process opens the dataset again): the last
        # observation and the lock stay behind
        return (Stream, (self.root, self.split, self.max_frames))

    def targets(self) -> list[Target]:
        return list(self._targets)

    def frames(self) -> list[tuple[int, int]]:
        return list(self._frames)

    def observation(self, scene_id: int, im_id: int):
        """rgb, depth_mm and K of one image (the last one is kept: targets share frames).
        Thread-safe: the loop and a background finetune thread may read at once."""
        with self._lock:
            if self._last is None or self._last[0] != (scene_id, im_id):
                self._last = ((scene_id, im_id), self.obs.observation(scene_id, im_id))
            return self._last[1]

    def rgb(self, scene_id: int, im_id: int):
        return self.observation(scene_id, im_id).rgb

    def models(self):
        return self.obs.models()


class GroundTruthStore:
    """The dataset's annotations: for the evaluator and the oracle variant only."""

    def __init__(self, root: str | Path, split: str = "test"):
        self.gt = BopGroundTruth(Path(root), split)

    def instances(self, scene_id: int, im_id: int):
        return self.gt.instances(scene_id, im_id)

    def mask_visib(self, scene_id: int, im_id: int, gt_index: int):
        return self.gt.mask_visib(scene_id, im_id, gt_index)
