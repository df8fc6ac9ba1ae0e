"""Physics adapter: free fall against the integrator's closed form, resting on the table,
removal off the table, penetration depth, drop poses, determinism and client isolation."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from sim.assets import CollisionShape, ObjectAsset, process_object
from sim.config import PhysicsConfig
from sim.physics import PhysicsSimulator, SettleError, drop_poses, settle
from sim.transforms import make_T, random_rotation, transform_points
from sim.types import SceneObject
from tests.helpers import assert_close

TABLE = (1.0, 0.8)
G = 9.81


@pytest.fixture(autouse=True)
def _cache_in_tmp(tmp_path, monkeypatch):
    """Collision meshes are cached under $OSSID_SIM_CACHE: keep them out of the home dir."""
    monkeypatch.setenv("OSSID_SIM_CACHE", str(tmp_path / "cache"))


def cube_asset(size: float = 0.05, name: str = "cube", density: float = 400.0) -> ObjectAsset:
    """A cube centred on its origin, with one convex collision part."""
    mesh = trimesh.creation.box(extents=[size] * 3)
    v = np.asarray(mesh.vertices, np.float64)
    f = np.asarray(mesh.faces, np.int64)
    return ObjectAsset(
        name=name,
        vertices=v,
        faces=f,
        uv=np.zeros((3 * len(f), 2)),
        texture=np.zeros((4, 4, 3), np.uint8),
        collision=CollisionShape([v.copy()], size**3 * density),
        roughness=0.5,
        geometry_hash=f"cube{size}",
    )


def lowest_z(asset: ObjectAsset, T: np.ndarray) -> float:
    return float(transform_points(T, asset.vertices)[:, 2].min())


def at(x: float, y: float, z: float, R: np.ndarray | None = None) -> np.ndarray:
    return make_T(np.eye(3) if R is None else R, [x, y, z])


@pytest.fixture(scope="module")
def box_000() -> ObjectAsset:
    return process_object("proc/box_000", use_cache=False)


# --- free fall --------------------------------------------------------------------------


def test_free_fall_matches_semi_implicit_euler():
    cfg = PhysicsConfig()
    dt = cfg.time_step_s
    z0 = 2.0
    asset = cube_asset()
    with PhysicsSimulator(cfg, TABLE) as sim:
        sim.add(0, asset, at(0.1, -0.05, z0))
        body = sim.bodies[0]
        sim._p.changeDynamics(
            body, -1, linearDamping=0, angularDamping=0, physicsClientId=sim.client
        )
        n_steps = 120  # t = 0.5 s: falls 1.23 m, well above the table (lowest point 1.975 m)
        zs, vzs = [], []
        for _ in range(n_steps):
            sim._p.stepSimulation(physicsClientId=sim.client)
            zs.append(sim.pose(0)[2, 3])
            vzs.append(sim._p.getBaseVelocity(body, physicsClientId=sim.client)[0][2])
        T_end = sim.pose(0)
    n = np.arange(1, n_steps + 1)
    t = n * dt
    zs = np.array(zs)
    # pybullet: v_n = v_{n-1} - g dt, z_n = z_{n-1} + v_n dt  ->  z_n = z0 - g dt^2 n (n + 1) / 2
    assert_close(zs, z0 - G * dt**2 * n * (n + 1) / 2, atol=1e-6, what="z (semi-implicit)")
    assert_close(vzs, -G * t, atol=1e-6, what="vz")
    # the closed form z0 - g t^2 / 2, within the integrator's error g dt t / 2
    err = np.abs(zs - (z0 - G * t**2 / 2))
    assert np.all(err <= G * dt * t / 2 + 1e-9), f"worst excess {np.max(err - G * dt * t / 2)}"
    assert zs[-1] < z0 - 1.2  # it really fell
    # no lateral motion or rotation in free fall
    assert_close(T_end[:2, 3], [0.1, -0.05], atol=1e-9, what="x, y")
    assert_close(T_end[:3, :3], np.eye(3), atol=1e-9, what="orientation")


def test_default_damping_slows_free_fall():
    """Without switching damping off, pybullet's default linear damping (0.04) makes the
    body fall less than the undamped integrator."""
    cfg = PhysicsConfig()
    dt = cfg.time_step_s
    with PhysicsSimulator(cfg, TABLE) as sim:
        sim.add(0, cube_asset(), at(0.0, 0.0, 2.0))
        for _ in range(100):
            sim._p.stepSimulation(physicsClientId=sim.client)
        z = sim.pose(0)[2, 3]
    undamped = 2.0 - G * dt**2 * 100 * 101 / 2
    assert z > undamped + 1e-4


# --- coming to rest ---------------------------------------------------------------------


@pytest.mark.parametrize("seed", [0, 1])
def test_box_comes_to_rest_on_table(box_000, seed):
    cfg = PhysicsConfig()
    rng = np.random.default_rng(seed)
    T0 = at(0.05, -0.03, 0.3, random_rotation(rng))
    assert lowest_z(box_000, T0) > 0.05
    obj = SceneObject(name=box_000.name, obj_id=3, T_world_obj=T0)
    kept, stats = settle([obj], [box_000], cfg, TABLE)
    assert stats.settled and stats.removed == [] and stats.steps > 0
    assert len(kept) == 1
    out = kept[0]
    assert out.name == box_000.name and out.obj_id == 3 and out is not obj
    assert np.array_equal(obj.T_world_obj, T0)  # the input is not modified
    T = out.T_world_obj
    assert_close(T[:3, :3].T @ T[:3, :3], np.eye(3), atol=1e-9, what="R^T R")
    # lowest vertex on the table top; a box rests on a face, so its 4 lowest corners do
    z = np.sort(transform_points(T, box_000.vertices)[:, 2])
    assert_close(z[:4], 0.0, atol=3e-3, what="lowest 4 corners")
    assert z[4] > 0.03
    # its centre is half an extent above the table
    half = box_000.extents_m / 2
    assert np.min(np.abs(half - T[2, 3])) < 3e-3, (half, T[2, 3])
    assert abs(T[0, 3]) < TABLE[0] / 2 and abs(T[1, 3]) < TABLE[1] / 2


def test_settle_returns_the_simulators_pose():
    cfg = PhysicsConfig()
    asset = cube_asset(0.06)
    T0 = at(0.02, 0.01, 0.25, random_rotation(np.random.default_rng(4)))
    kept, stats = settle([SceneObject("c", 1, T0)], [asset], cfg, TABLE)
    with PhysicsSimulator(cfg, TABLE) as sim:
        sim.add(0, asset, T0)
        steps, settled = sim.step_until_rest(cfg.max_time_s)
        T_sim = sim.pose(0)
    assert settled and stats.settled and steps == stats.steps
    assert np.array_equal(kept[0].T_world_obj, T_sim)
    assert_close(lowest_z(asset, T_sim), 0.0, atol=3e-3, what="lowest vertex")


def test_step_until_rest_times_out_in_free_fall():
    cfg = PhysicsConfig()
    with PhysicsSimulator(cfg, TABLE) as sim:
        sim.add(0, cube_asset(), at(0.0, 0.0, 2.0))
        steps, settled = sim.step_until_rest(max_time_s=0.25)
    assert not settled and steps == 60


# --- removal ----------------------------------------------------------------------------


def test_object_dropped_off_the_table_is_removed():
    cfg = PhysicsConfig()
    cube = cube_asset()
    off = SceneObject("off", 1, at(TABLE[0] / 2 + 0.3, 0.0, 0.2))
    on = SceneObject("on", 2, at(0.0, 0.0, 0.2))
    kept, stats = settle([off, on], [cube, cube], cfg, TABLE)
    assert [o.name for o in kept] == ["on"]
    assert len(stats.removed) == 1
    name, reason = stats.removed[0]
    assert name == "off" and "left the table" in reason
    assert_close(lowest_z(cube, kept[0].T_world_obj), 0.0, atol=3e-3, what="kept on table")


def test_off_table_predicate():
    cfg = PhysicsConfig()
    with PhysicsSimulator(cfg, TABLE) as sim:
        sim.add(0, cube_asset(), at(0.0, 0.0, 0.1))
        sim.add(1, cube_asset(), at(0.0, TABLE[1] / 2 + 0.01, 0.1))
        sim.add(2, cube_asset(), at(0.0, 0.0, -0.1))
        sim.add(3, cube_asset(), at(-TABLE[0] / 2 - 0.01, 0.0, 0.1))
        assert [sim.off_table(i) for i in range(4)] == [False, True, True, True]
        sim.remove(1)
        assert sorted(sim.bodies) == [0, 2, 3]


# --- penetration ------------------------------------------------------------------------


def overlapping_sim(gap_m: float) -> PhysicsSimulator:
    """Two 5 cm cubes in the air, centres 5 cm + gap apart along x (negative gap = overlap)."""
    sim = PhysicsSimulator(PhysicsConfig(), TABLE)
    sim.add(0, cube_asset(), at(0.0, 0.0, 0.5))
    sim.add(1, cube_asset(), at(0.05 + gap_m, 0.0, 0.5))
    return sim


def test_deepest_penetration_of_overlapping_boxes():
    with overlapping_sim(-0.02) as sim:
        sim._p.performCollisionDetection(physicsClientId=sim.client)
        index, depth = sim.deepest_penetration()
    assert index in (0, 1)
    assert_close(depth, 0.02, atol=5e-3, what="penetration depth")


def test_deepest_penetration_separated_boxes():
    with overlapping_sim(0.01) as sim:
        sim._p.performCollisionDetection(physicsClientId=sim.client)
        assert sim.deepest_penetration() == (None, 0.0)


def test_deepest_penetration_before_any_step():
    with overlapping_sim(-0.02) as sim:
        index, depth = sim.deepest_penetration()
    assert index in (0, 1)
    assert_close(depth, 0.02, atol=5e-3, what="penetration depth")


# --- determinism ------------------------------------------------------------------------


def test_settle_is_deterministic():
    cfg = PhysicsConfig()
    assets = [cube_asset(s, f"c{i}") for i, s in enumerate([0.05, 0.07, 0.04, 0.06])]
    poses = drop_poses(assets, cfg, np.random.default_rng(12))
    objs = [SceneObject(a.name, i + 1, T) for i, (a, T) in enumerate(zip(assets, poses))]
    kept1, stats1 = settle(objs, assets, cfg, TABLE)
    kept2, stats2 = settle(objs, assets, cfg, TABLE)
    assert len(kept1) == len(kept2) >= 3
    assert [o.name for o in kept1] == [o.name for o in kept2]
    assert stats1 == stats2
    for a, b in zip(kept1, kept2):
        assert np.array_equal(a.T_world_obj, b.T_world_obj)
    # and they did move: the piles lie on the table, not at the drop poses
    for o in kept1:
        a = assets[int(o.name[1:])]
        assert lowest_z(a, o.T_world_obj) < 0.01


# --- drop poses -------------------------------------------------------------------------


def check_drop_poses(assets, cfg, poses, margin=0.005):
    assert len(poses) == len(assets)
    centres = np.array([T[:3, 3] for T in poses])
    radii = np.array([np.linalg.norm(a.extents_m) / 2 for a in assets])
    for T in poses:
        R = T[:3, :3]
        assert_close(R.T @ R, np.eye(3), atol=1e-12, what="R^T R")
        assert_close(np.linalg.det(R), 1.0, atol=1e-12, what="det R")
    # above the table by at least the minimum drop height
    assert np.all(centres[:, 2] - radii >= cfg.drop_height_m[0] - 1e-12)
    for i in range(len(assets)):
        for j in range(i):
            d = np.linalg.norm(centres[i] - centres[j])
            assert d > radii[i] + radii[j] + margin, (i, j, d, radii[i] + radii[j])
    return centres, radii


def test_drop_poses_non_overlapping_and_deterministic():
    cfg = PhysicsConfig()
    sizes = [0.04, 0.05, 0.06, 0.07, 0.08, 0.05, 0.06, 0.09]
    assets = [cube_asset(s, f"c{i}") for i, s in enumerate(sizes)]
    poses = drop_poses(assets, cfg, np.random.default_rng(5))
    centres, radii = check_drop_poses(assets, cfg, poses)
    # in the drop disc (for uncrowded first attempts the height is within the drop range)
    assert np.all(np.linalg.norm(centres[:, :2], axis=1) <= cfg.drop_radius_m + 1e-12)
    assert centres[0, 2] - radii[0] <= cfg.drop_height_m[1]
    again = drop_poses(assets, cfg, np.random.default_rng(5))
    assert all(np.array_equal(a, b) for a, b in zip(poses, again))
    other = drop_poses(assets, cfg, np.random.default_rng(6))
    assert not np.array_equal(poses[0], other[0])


@pytest.mark.parametrize("seed", range(5))
def test_drop_poses_several_seeds(seed):
    cfg = PhysicsConfig()
    assets = [cube_asset(0.05 + 0.01 * (i % 4)) for i in range(8)]
    check_drop_poses(assets, cfg, drop_poses(assets, cfg, np.random.default_rng(seed)))


def test_drop_poses_crowded_ycbv_like_pile_does_not_overlap():
    # scenes/ycbv_novel.yaml physics settings, 10 objects of 10 cm (8 targets + 2 distractors)
    cfg = PhysicsConfig(drop_height_m=(0.05, 0.3), drop_radius_m=0.12)
    assets = [cube_asset(0.1) for _ in range(10)]
    check_drop_poses(assets, cfg, drop_poses(assets, cfg, np.random.default_rng(0)), margin=0.0)


# --- one client per simulator -----------------------------------------------------------


def test_two_simulators_are_isolated():
    cfg = PhysicsConfig()
    T0 = at(0.0, 0.0, 1.0)
    with PhysicsSimulator(cfg, TABLE) as a, PhysicsSimulator(cfg, TABLE) as b:
        assert a.client != b.client
        a.add(0, cube_asset(), T0)
        b.add(0, cube_asset(), T0)
        for _ in range(60):
            a._p.stepSimulation(physicsClientId=a.client)
        assert np.array_equal(b.pose(0), T0)
        assert a.pose(0)[2, 3] < 1.0 - 0.05
        for _ in range(30):
            b._p.stepSimulation(physicsClientId=b.client)
        z_a = a.pose(0)[2, 3]
        assert b.pose(0)[2, 3] < 1.0 - 0.01
        assert b.pose(0)[2, 3] > z_a  # b stepped half as long
        a.close()
        assert a.client is None
        a.close()  # closing twice is harmless
        # b still works after a is gone
        b._p.stepSimulation(physicsClientId=b.client)
        assert b.pose(0)[2, 3] < 1.0


def test_settle_that_keeps_removing_objects_raises_settle_error():
    # Round 1 removes the object that fell off the table; with no round left to confirm the
    # rest is settled, settle must refuse instead of returning unconfirmed poses.
    cfg = PhysicsConfig()
    on = SceneObject("on", 1, make_T(np.eye(3), [0.0, 0.0, 0.05]))
    off = SceneObject("off", 2, make_T(np.eye(3), [0.8, 0.0, 0.05]))  # table half-width 0.5
    with pytest.raises(SettleError):
        settle([on, off], [cube_asset(), cube_asset()], cfg, (1.0, 0.8), max_rounds=1)
    kept, stats = settle([on, off], [cube_asset(), cube_asset()], cfg, (1.0, 0.8), max_rounds=2)
    assert [o.name for o in kept] == ["on"] and stats.removed[0][0] == "off"
