"""The support-plane test (ossid.pose.support): the plane fitted to a synthetic tabletop depth
image with an analytic answer, the share of a posed model behind it, and its place in the
loop's acceptance."""

from __future__ import annotations

import numpy as np
import pytest

from ossid.pose import (
    SupportConfig,
    SupportPlane,
    below_support,
    depth_points,
    fit_support_plane,
    plane_through,
)
from tests.helpers import assert_close, paper_adapt

K = np.array([[300.0, 0, 79.5], [0, 300.0, 59.5], [0, 0, 1]])
H, W = 120, 160


def plane_depth(normal, offset):
    """(H, W) depth (m) of the plane normal @ x + offset = 0 seen through K: each pixel's ray
    x = z * (u', v', 1) meets it at z = -offset / (normal @ (u', v', 1))."""
    v, u = np.mgrid[0:H, 0:W].astype(float)
    rays = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones_like(u)], -1)
    return -offset / (rays @ normal)


def table():
    """A table 0.8 m in front of the camera, tilted 40 degrees about the camera's x axis,
    its normal towards the camera; a box-shaped block 10 cm nearer covers a quarter of it."""
    a = np.deg2rad(40)
    normal = np.array([0.0, -np.sin(a), -np.cos(a)])
    offset = 0.8
    depth = plane_depth(normal, offset)
    depth[30:90, 40:120] -= 0.1  # an object on the table: off the plane
    return normal, offset, depth


def test_depth_points_back_project_what_the_camera_projects():
    pts = np.array([[0.1, -0.05, 0.7], [-0.2, 0.1, 1.3], [0.0, 0.0, 0.5]])
    uv = pts @ K.T
    u, v = np.rint(uv[:, 0] / uv[:, 2]).astype(int), np.rint(uv[:, 1] / uv[:, 2]).astype(int)
    depth = np.zeros((H, W))
    depth[v, u] = pts[:, 2]
    back = depth_points(depth, K)
    order = np.lexsort((back[:, 0], back[:, 1]))
    expect = np.stack(
        [(u - K[0, 2]) * pts[:, 2] / K[0, 0], (v - K[1, 2]) * pts[:, 2] / K[1, 1], pts[:, 2]], 1
    )
    assert_close(back[order], expect[np.lexsort((expect[:, 0], expect[:, 1]))], 1e-12)
    assert_close(back[order], pts[np.lexsort((expect[:, 0], expect[:, 1]))], 2e-3)


def test_the_fitted_plane_is_the_table_with_its_normal_to_the_camera():
    normal, offset, depth = table()
    rng = np.random.default_rng(3)
    noisy = depth + rng.normal(0, 0.002, depth.shape)  # 2 mm sensor noise
    plane = fit_support_plane(noisy, K)
    assert plane is not None and plane.offset_m > 0
    assert_close(plane.normal, normal, 2e-3)
    assert_close(plane.offset_m, offset, 2e-3)
    assert 0.65 < plane.share < 0.8  # the block's quarter is off the plane
    again = fit_support_plane(noisy, K)
    assert again.offset_m == plane.offset_m and np.array_equal(again.normal, plane.normal)
    # the same plane written with its normal away from the camera is oriented back
    assert plane.signed_distance_m(np.zeros((1, 3)))[0] > 0


def test_no_plane_without_one_or_without_depth():
    rng = np.random.default_rng(0)
    assert fit_support_plane(rng.uniform(0.5, 2.0, (H, W)), K) is None  # scattered depth
    assert fit_support_plane(np.zeros((H, W)), K) is None
    assert plane_through(np.array([[0.0, 0, 1], [1, 1, 1], [2, 2, 1.0]])) is None  # collinear
    with pytest.raises(ValueError):
        SupportConfig(stride_px=0)


def column(heights):
    """Object-frame points stacked along the object's z axis at these heights (m)."""
    return np.array([[0.0, 0.0, h] for h in heights])


def pose_on(plane: SupportPlane, sink_m: float) -> np.ndarray:
    """The object's z axis along the plane's normal, its origin on the plane, sunk sink_m."""
    z = plane.normal
    x = np.cross(z, [1.0, 0, 0])
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.stack([x, np.cross(z, x), z], 1)
    T[:3, 3] = -plane.offset_m * z - sink_m * z  # the plane's point nearest the camera
    return T


def test_the_share_behind_the_plane_by_hand():
    a = np.deg2rad(40)
    plane = SupportPlane(np.array([0.0, -np.sin(a), -np.cos(a)]), 0.8, 1.0)
    pts = column([0.0, 0.01, 0.02, 0.03, 0.04, 0.05])
    assert below_support(pts, pose_on(plane, 0.0), plane, margin_m=0.005) == 0.0
    # sunk 3 cm: heights below 2.5 cm end more than 5 mm behind the plane: 0, 1 and 2 cm
    assert below_support(pts, pose_on(plane, 0.03), plane, margin_m=0.005) == 0.5
    assert below_support(pts, pose_on(plane, 0.2), plane, margin_m=0.005) == 1.0
    assert below_support(pts, pose_on(plane, 0.2), None) == 0.0
    assert below_support(np.zeros((0, 3)), pose_on(plane, 0.2), plane) == 0.0


def test_a_box_posed_flat_onto_the_table_lies_inside_it():
    """A box model on the fitted table: resting on it, nothing is behind the plane; its top
    face fitted onto the table (the wrong labels of set 8), its body is."""
    _, _, depth = table()
    plane = fit_support_plane(depth, K)
    g = np.linspace(-0.04, 0.04, 9)
    top = np.array([[x, y, 0.03] for x in g for y in g])
    box = np.concatenate([top, top * [1, 1, 0]])  # top and bottom faces of a 3 cm box
    resting = pose_on(plane, 0.0)
    assert below_support(box, resting, plane) == 0.0
    fitted_top_on_table = pose_on(plane, 0.03)
    assert below_support(box, fitted_top_on_table, plane) == 0.5  # the bottom face, 3 cm in


def test_the_support_bar_in_the_acceptance():
    from ossid.online import accepts
    from sim.configlib import ConfigError

    cfg = paper_adapt(variant="ossid", accept={"threshold": 0.5, "quantity": "confidence"})
    assert accepts(cfg.accept, 0.9, 0.0, below=1.0)  # unset: not read
    cfg = paper_adapt(
        variant="ossid", accept={"threshold": 0.5, "quantity": "confidence", "support": 0.2}
    )
    assert accepts(cfg.accept, 0.9, 0.0, below=0.2)
    assert not accepts(cfg.accept, 0.9, 0.0, below=0.21)
    assert not accepts(cfg.accept, 0.4, 0.0, below=0.0)
    for key, value in (("support", 1.5), ("support", -0.1), ("support_margin_m", -0.01)):
        with pytest.raises(ConfigError, match=f"accept.{key}"):
            paper_adapt(accept={key: value})


def test_the_loop_labels_only_poses_outside_the_table(monkeypatch):
    """With accept.support set, the loop reads each pose's share behind the support plane
    (the pose adapter's ``support_below``), records it and labels only poses at or under the
    bar; the baseline never asks."""
    from ossid.online import run_online
    from tests.test_online import FakeDetector, FakeLabeler, FakeStream, ScriptedPose

    class Sunk(ScriptedPose):
        """Odd targets' poses sit on the table, even ones' are half inside it."""

        def __init__(self):
            super().__init__([1.0], [0.9])
            self.asked = []

        def support_below(self, o, obj_id, T, margin_m):
            self.asked.append((o.im_id, obj_id, margin_m))
            return 0.0 if self.k % 2 else 0.5

    cfg = paper_adapt(
        variant="ossid", accept={"threshold": 0.5, "quantity": "confidence", "support": 0.2}
    )
    pose = Sunk()
    state = run_online(FakeStream(3), cfg, FakeDetector([]), pose, FakeLabeler(), None)
    assert [r.labelled for r in state.records] == [True, False] * 3
    assert [r.pose.below for r in state.records[:2]] == [0.0, 0.5]
    assert pose.asked[:2] == [(0, 1, 0.01), (0, 2, 0.01)]
    base = Sunk()
    run_online(
        FakeStream(3),
        paper_adapt(variant="baseline", accept={"threshold": 0.0, "support": 0.2}),
        FakeDetector([]),
        base,
        FakeLabeler(),
        None,
    )
    assert base.asked == []


def test_the_pose_adapter_fits_each_frames_plane_once(monkeypatch):
    import ossid.online.adapters as adapters
    from ossid.online import LoopPose

    class Obs:
        def __init__(self, im_id, depth_mm):
            self.scene_id, self.im_id, self.depth_mm, self.K = 0, im_id, depth_mm, K

    class Objects:
        def get(self, obj_id):
            return type("Obj", (), {"points_m": column([0.0, 0.01, 0.02, 0.03, 0.04, 0.05])})

    fits = []
    real = adapters.fit_support_plane
    monkeypatch.setattr(adapters, "fit_support_plane", lambda *a: fits.append(1) or real(*a))
    normal, offset, depth = table()
    pose = LoopPose(None, Objects())
    o = Obs(0, depth * 1000.0)
    plane = SupportPlane(normal, offset, 1.0)
    assert pose.support_below(o, 1, pose_on(plane, 0.03), 0.005) == pytest.approx(0.5)
    assert pose.support_below(o, 2, pose_on(plane, 0.0), 0.005) == 0.0
    assert len(fits) == 1
    pose.support_below(Obs(1, depth * 1000.0), 1, pose_on(plane, 0.0))
    assert len(fits) == 2
