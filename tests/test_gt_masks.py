"""Masks and scene_gt_info computed from poses (``sim.bop.gt_masks``, the BOP toolkit's
calc_gt_masks / calc_gt_info): known answers on hand-made images, and the simulator's own
masks recovered from a dataset stripped of them."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from sim.bop import box_xywh, distance_image, instance_masks, visible_mask_bop19


def test_distance_image_is_the_norm_of_each_pixels_3d_point():
    K = np.array([[100.0, 0, 2.0], [0, 50.0, 1.0], [0, 0, 1]])
    depth = np.zeros((3, 5), np.float32)
    depth[1, 2] = 1000.0  # the principal point: distance = depth
    depth[2, 4] = 500.0  # x = (4 - 2) * 500 / 100 = 10, y = (2 - 1) * 500 / 50 = 10
    d = distance_image(depth, K)
    assert d[1, 2] == 1000.0 and d[2, 4] == pytest.approx(np.sqrt(500**2 + 10**2 + 10**2))
    assert np.count_nonzero(d) == 2  # no depth, no distance


def test_the_bop19_visibility_test():
    dist_im = np.array([[1000.0, 1000.0, 0.0, 1000.0]])
    dist_gt = np.array([[1010.0, 1020.0, 1500.0, 0.0]])
    # 10 mm behind: visible; 20 mm behind: occluded; no measurement: visible; not rendered: no
    assert visible_mask_bop19(dist_im, dist_gt, 15.0).tolist() == [[True, False, True, False]]


def test_boxes_contain_their_last_pixel_and_shift_back_from_the_canvas():
    m = np.zeros((6, 8), bool)
    m[2:4, 3:7] = True
    assert box_xywh(m) == [3, 2, 4, 2]
    assert box_xywh(m, dx=5, dy=1) == [-2, 1, 4, 2]
    assert box_xywh(np.zeros((2, 2), bool)) == [-1, -1, -1, -1]


class Plate:
    """A renderer stand-in: a fronto-parallel plate at depth ``z`` over pixels
    [x0, x1) x [y0, y1) of the *image* (the canvas is three times larger, image centred)."""

    def __init__(self, box, z):
        self.box, self.z = box, z

    def render(self, obj_id, R, t_mm, K, shape):
        h, w = shape[0] // 3, shape[1] // 3
        out = np.zeros(shape, np.float32)
        x0, y0, x1, y1 = self.box
        out[h + y0 : h + y1, w + x0 : w + x1] = self.z
        return out


def test_instance_masks_count_the_silhouette_beyond_the_image_and_what_is_visible():
    K = np.array([[500.0, 0, 4.0], [0, 500.0, 3.0], [0, 0, 1]])
    depth = np.full((6, 8), 1000.0, np.float32)
    depth[:, :2] = 900.0  # something 10 cm in front of the plate on the left two columns
    depth[5, 7] = 0.0  # one pixel without a measurement
    # the plate covers x in [-2, 8), y in [1, 6): 10 x 5 = 50 px, 8 x 5 = 40 inside the image
    m = instance_masks(Plate((-2, 1, 8, 6), 1000.0), 1, np.eye(3), [0, 0, 1000], depth, K)
    assert m.mask.sum() == 40 and m.info["px_count_all"] == 50
    assert m.mask_visib.sum() == 30  # the 2 x 5 pixels behind the occluder are not visible
    assert m.info["px_count_visib"] == 30 and m.info["px_count_valid"] == 39
    assert m.info["visib_fract"] == pytest.approx(30 / 50)
    assert m.info["bbox_obj"] == [-2, 1, 10, 5] and m.info["bbox_visib"] == [2, 1, 6, 5]
    hidden = instance_masks(Plate((0, 1, 2, 3), 1000.0), 1, np.eye(3), [0, 0, 1000], depth, K)
    assert hidden.info["px_count_visib"] == 0 and hidden.info["bbox_obj"] == [-1, -1, -1, -1]


def test_index_recovers_a_stripped_datasets_masks_and_info(tmp_path):
    """A simulated dataset stripped of mask/, mask_visib/ and scene_gt_info.json: ``ossid
    index`` computes them from the poses, models and depth, and they equal what the
    simulator wrote from its own render of the whole scene (no sensor noise here); a second
    call has nothing to do."""
    import cv2

    from ossid.cli import main
    from sim.bop import missing_ground_truth
    from sim.generate import generate
    from tests.test_generate import mini_config

    cfg = mini_config(tmp_path, scenes=1, frames=2, extra=["objects.count=[3, 3]"])
    data = tmp_path / "data"
    generate(cfg, data)
    strip = tmp_path / "strip"
    shutil.copytree(data, strip)
    scene = next((strip / "test").iterdir())
    for folder in ("mask", "mask_visib"):
        shutil.rmtree(scene / folder)
    (scene / "scene_gt_info.json").unlink()
    assert missing_ground_truth(scene) == ["scene_gt_info.json", "mask", "mask_visib"]
    assert main(["index", str(strip)]) == 0  # the targets file exists: kept
    assert missing_ground_truth(scene) == []
    orig = data / "test" / scene.name
    ours = json.loads((orig / "scene_gt_info.json").read_text())
    computed = json.loads((scene / "scene_gt_info.json").read_text())
    assert computed.keys() == ours.keys()
    n = 0
    for im, insts in ours.items():
        assert len(computed[im]) == len(insts)
        for k, info in enumerate(insts):
            got = computed[im][k]
            assert got["visib_fract"] == pytest.approx(info["visib_fract"], abs=1e-9)
            assert {key: v for key, v in got.items() if key != "visib_fract"} == {
                key: v for key, v in info.items() if key != "visib_fract"
            }
            for folder in ("mask", "mask_visib"):
                name = f"{int(im):06d}_{k:06d}.png"
                a, b = (
                    cv2.imread(str(orig / folder / name), 0),
                    cv2.imread(str(scene / folder / name), 0),
                )
                assert np.array_equal(a, b), (folder, name)
            n += 1
    assert n >= 6 and any(i["visib_fract"] < 1.0 for insts in ours.values() for i in insts)
    assert main(["index", str(strip)]) == 2  # nothing missing and the targets exist
