"""An end-to-end test as a user of ossid-sim would write it, with the public API only:
the ``ossid_stream`` fixture (the package's pytest plugin), ``ossid.testbed`` and the
scoring of ``ossid.evaluation``. Run by ``make test``; copy it into your own project.

The "method under test" here is a toy detector that boxes the nearest-to-camera blob of the
depth image; a real user would put their own detector or pose estimator in its place.
"""

from __future__ import annotations

import numpy as np

from ossid.evaluation import box_iou
from ossid.testbed import make_stream, run_variant


def toy_detector(frame) -> list[float] | None:
    """[x0, y0, x1, y1] around the pixels within 3 cm of the nearest depth reading."""
    d = frame.depth_mm
    valid = d > 0
    if not valid.any():
        return None
    near = valid & (d < d[valid].min() + 30.0)
    ys, xs = np.nonzero(near)
    return [float(xs.min()), float(ys.min()), float(xs.max() + 1), float(ys.max() + 1)]


def test_frames_and_truth_come_apart(ossid_stream):
    assert len(ossid_stream) == 3
    for frame in ossid_stream.frames:
        h, w = frame.depth_mm.shape
        assert frame.rgb.shape == (h, w, 3) and frame.rgb.dtype == np.uint8
        assert frame.K.shape == (3, 3) and frame.targets
        truth = ossid_stream.truth.of(frame.scene_id, frame.im_id)
        assert {g.obj_id for g in truth} >= set(frame.targets)
        for g in truth:
            assert g.mask_visib.shape == (h, w) and g.T_cam_obj.shape == (4, 4)
            # the truth agrees with the frame: the object's visible pixels have depth there,
            # at the distance its pose puts it (metres -> mm), within its size
            if g.mask_visib.sum() > 20:
                z = np.median(frame.depth_mm[g.mask_visib])
                assert abs(z - 1000.0 * g.T_cam_obj[2, 3]) < 150.0


def test_a_users_detector_scored_against_the_truth(ossid_stream):
    hits = 0
    for frame in ossid_stream.frames:
        box = toy_detector(frame)
        boxes = [
            [x, y, x + w, y + h]
            for g in ossid_stream.truth.of(frame.scene_id, frame.im_id)
            if g.bbox_visib is not None
            for x, y, w, h in [g.bbox_visib]
        ]
        hits += box is not None and max(box_iou(box, b) for b in boxes) > 0.0
    assert hits >= 1  # the toy detector overlaps some object in some frame


def test_the_same_seed_gives_the_same_stream(tmp_path):
    a = make_stream(seed=3, frames=1, root=tmp_path / "a")
    b = make_stream(seed=3, frames=1, root=tmp_path / "b")
    assert np.array_equal(a.frames[0].rgb, b.frames[0].rgb)
    assert np.array_equal(a.frames[0].depth_mm, b.frames[0].depth_mm)


def test_a_variant_of_the_online_loop_on_the_stream(ossid_stream, tmp_path):
    result = run_variant(ossid_stream, "oracle", out=tmp_path / "oracle")
    assert 0.0 <= result.map50 <= 100.0
    assert result.metrics["labels"] > 0  # the oracle labels every visible target
    assert len(result.records) == sum(len(f.targets) for f in ossid_stream.frames)
