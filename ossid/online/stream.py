"""What the online loop may see of a dataset, and the one door to its ground truth.

:class:`Stream` exposes images, depth, intrinsics, the test targets (object id and instance
count per image, as BOP gives methods) and the object models and names; it never opens the
ground-truth files (in the ``inventory`` and ``library`` settings not even the target list,
which is made from them). :class:`GroundTruthStore` wraps them for the evaluator and the oracle
variant only.
"""

from __future__ import annotations

import threading
from pathlib import Path

from sim.bop import BopGroundTruth, BopObservations, Target, model_names

#: the target settings: what the loop is told to look for in each frame, named for what
#: they give a method: ``listed`` a hint made from ground truth (BOP 2019), ``inventory`` a
#: hint from the simulator's own state (what it put on the table), ``library`` nothing
#: (BOP 2024's 6D detection)
TARGET_SETTINGS = ("listed", "inventory", "library")

#: earlier names of the target settings: refused, naming the new one
RENAMED_SETTINGS = {"scene": "inventory"}


def check_setting(setting: str) -> None:
    """Raises ValueError unless ``setting`` is one of :data:`TARGET_SETTINGS` (an earlier
    name: the message names its new one)."""
    if setting in RENAMED_SETTINGS:
        new = RENAMED_SETTINGS[setting]
        raise ValueError(
            f"target setting {setting!r} is now called {new!r} (the objects put on the table: "
            f"a hint; BOP 2024's setting, every model queried, is 'library')"
        )
    if setting not in TARGET_SETTINGS:
        raise ValueError(f"target setting {setting!r} not in {', '.join(TARGET_SETTINGS)}")


def setting_targets(obs: BopObservations, setting: str) -> list[Target]:
    """The queries of a target setting (one :class:`Target` per image and object):

    - ``listed``: ``test_targets_bop19.json``, BOP 2019's 6D localization (the objects at
      least 10% visible in each image and their instance counts: a hint made from ground
      truth);
    - ``inventory``: every object of the scene's inventory (``inventory.json``: a simulated
      dataset writes the objects it placed, a hint a bin-picking cell may have) in every test
      image (``test_targets_bop24.json``, images only), visible in it or not;
    - ``library``: every object of the dataset's models in every test image: BOP 2024's 6D
      detection, images only.

    In ``inventory`` and ``library`` nothing says which objects an image shows: each query
    asks for one instance, and the loop decides presence itself."""
    check_setting(setting)
    if setting == "listed":
        return obs.targets()
    images = obs.test_images()
    if setting == "inventory":
        inventory = obs.inventory()
        return [Target(s, i, o, 1) for s, i in images for o in inventory[s]]
    library = obs.model_ids()
    return [Target(s, i, o, 1) for s, i in images for o in library]


class Stream:
    """Targets in stream order: scene by scene, image by image, object id within an image.
    ``targets``: the target setting (:data:`TARGET_SETTINGS`, :func:`setting_targets`);
    ``max_frames``: the first N frames only; ``every``: of those, every N-th (frames 0, N,
    2N, ... in stream order: a uniform subsample, for a variant that learns nothing)."""

    def __init__(
        self,
        root: str | Path,
        split: str = "test",
        max_frames: int | None = None,
        targets: str = "listed",
        every: int = 1,
    ):
        check_setting(targets)  # before any file is opened
        if every < 1:
            raise ValueError(f"every must be >= 1, not {every}")
        self.root, self.split, self.max_frames = Path(root), split, max_frames
        self.setting, self.every = targets, every
        self.obs = BopObservations(self.root, split)
        self.names = model_names(self.root)
        targets = sorted(
            setting_targets(self.obs, targets), key=lambda t: (t.scene_id, t.im_id, t.obj_id)
        )
        frames = sorted({(t.scene_id, t.im_id) for t in targets})
        kept = frames[:max_frames][::every]  # (None: every frame)
        if len(kept) < len(frames):
            keep = set(kept)
            targets = [t for t in targets if (t.scene_id, t.im_id) in keep]
        frames = kept
        self._targets, self._frames = targets, frames
        self._last = None
        self._lock = threading.Lock()  # the background finetune reads frames too

    def __reduce__(self):
        # pickles as its arguments (a worker process opens the dataset again): the last
        # observation and the lock stay behind
        return (Stream, (self.root, self.split, self.max_frames, self.setting, self.every))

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
