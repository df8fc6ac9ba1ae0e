"""Physics adapter: drops a scene's objects on the table in pybullet and writes the settled
poses back. One pybullet client per :class:`PhysicsSimulator` (DIRECT mode, no global state).

World frame: z up, metres, the table top is the plane z = 0 centred on the origin.
"""

from __future__ import annotations

import hashlib
import logging
from dataclasses import dataclass, replace

import numpy as np
import trimesh

from sim.assets import ObjectAsset, cache_dir
from sim.atomic import atomic_write_text
from sim.config import PhysicsConfig
from sim.transforms import T_from_pybullet, T_to_pybullet, make_T, random_rotation
from sim.types import SceneObject

log = logging.getLogger(__name__)

TABLE_THICKNESS_M = 0.04
FLOOR_Z_M = -0.75


def _collision_file(asset: ObjectAsset) -> str:
    """An .obj holding one convex hull per collision part (pybullet builds a compound of
    convex hulls from a multi-object .obj); cached by the parts' content."""
    h = hashlib.sha256()
    for part in asset.collision_parts:
        h.update(np.ascontiguousarray(part, np.float64).tobytes())
    path = cache_dir() / "collision" / f"{h.hexdigest()[:24]}.obj"
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        lines, offset = [], 1
        for i, part in enumerate(asset.collision_parts):
            hull = trimesh.convex.convex_hull(part)
            lines.append(f"o part{i}")
            lines += [f"v {x:.9f} {y:.9f} {z:.9f}" for x, y, z in hull.vertices]
            lines += [f"f {a + offset} {b + offset} {c + offset}" for a, b, c in hull.faces]
            offset += len(hull.vertices)
        atomic_write_text(path, "\n".join(lines) + "\n")
    return str(path)


@dataclass
class SettleStats:
    steps: int
    settled: bool
    removed: list[tuple[str, str]]


class PhysicsSimulator:
    """A table (and a floor below it) in its own pybullet DIRECT client."""

    def __init__(self, cfg: PhysicsConfig, table_size_m: tuple[float, float]):
        import pybullet as p

        self._p = p
        self.cfg = cfg
        self.table_size_m = table_size_m
        self.client = p.connect(p.DIRECT)
        p.setGravity(0, 0, -9.81, physicsClientId=self.client)
        p.setTimeStep(cfg.time_step_s, physicsClientId=self.client)
        half = [table_size_m[0] / 2, table_size_m[1] / 2, TABLE_THICKNESS_M / 2]
        table_shape = p.createCollisionShape(
            p.GEOM_BOX, halfExtents=half, physicsClientId=self.client
        )
        self.table = p.createMultiBody(
            0, table_shape, basePosition=[0, 0, -TABLE_THICKNESS_M / 2], physicsClientId=self.client
        )
        floor_shape = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=self.client)
        self.floor = p.createMultiBody(
            0, floor_shape, basePosition=[0, 0, FLOOR_Z_M], physicsClientId=self.client
        )
        for body in (self.table, self.floor):
            p.changeDynamics(
                body,
                -1,
                lateralFriction=cfg.lateral_friction,
                restitution=cfg.restitution,
                physicsClientId=self.client,
            )
        self.bodies: dict[int, int] = {}  # object index -> body id

    def close(self) -> None:
        if self.client is not None:
            self._p.disconnect(self.client)
            self.client = None

    def __enter__(self) -> PhysicsSimulator:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def add(self, index: int, asset: ObjectAsset, T_world_obj: np.ndarray) -> None:
        p, c = self._p, self.client
        shape = p.createCollisionShape(
            p.GEOM_MESH, fileName=_collision_file(asset), physicsClientId=c
        )
        pos, quat_xyzw = T_to_pybullet(T_world_obj)
        body = p.createMultiBody(
            asset.mass_kg, shape, basePosition=pos, baseOrientation=quat_xyzw, physicsClientId=c
        )
        p.changeDynamics(
            body,
            -1,
            lateralFriction=self.cfg.lateral_friction,
            rollingFriction=self.cfg.rolling_friction,
            spinningFriction=self.cfg.spinning_friction,
            restitution=self.cfg.restitution,
            physicsClientId=c,
        )
        self.bodies[index] = body

    def remove(self, index: int) -> None:
        self._p.removeBody(self.bodies.pop(index), physicsClientId=self.client)

    def pose(self, index: int) -> np.ndarray:
        pos, quat_xyzw = self._p.getBasePositionAndOrientation(
            self.bodies[index], physicsClientId=self.client
        )
        return T_from_pybullet(pos, quat_xyzw)

    def _at_rest(self) -> bool:
        p, c = self._p, self.client
        for body in self.bodies.values():
            lin, ang = p.getBaseVelocity(body, physicsClientId=c)
            if (
                np.linalg.norm(lin) > self.cfg.linear_velocity_threshold
                or np.linalg.norm(ang) > self.cfg.angular_velocity_threshold
            ):
                return False
        return True

    def step_until_rest(
        self, max_time_s: float | None = None, check_every: int = 10
    ) -> tuple[int, bool]:
        """Steps until every body is at rest for 3 consecutive checks, or the time limit."""
        max_steps = int(round((max_time_s or self.cfg.max_time_s) / self.cfg.time_step_s))
        calm, steps = 0, 0
        while steps < max_steps:
            for _ in range(check_every):
                self._p.stepSimulation(physicsClientId=self.client)
            steps += check_every
            calm = calm + 1 if self._at_rest() else 0
            if calm >= 3:
                return steps, True
        return steps, False

    def off_table(self, index: int) -> bool:
        T = self.pose(index)
        x, y, z = T[:3, 3]
        return z < 0.0 or abs(x) > self.table_size_m[0] / 2 or abs(y) > self.table_size_m[1] / 2

    def deepest_penetration(self) -> tuple[int | None, float]:
        """The object with the deepest contact (penetration depth in metres, >= 0)."""
        p, c = self._p, self.client
        p.performCollisionDetection(physicsClientId=c)  # contacts of the current poses
        worst, worst_depth = None, 0.0
        for index, body in self.bodies.items():
            for contact in p.getContactPoints(bodyA=body, physicsClientId=c):
                depth = -contact[8]  # contactDistance < 0 means penetration
                if depth > worst_depth:
                    worst, worst_depth = index, depth
        return worst, worst_depth


def drop_poses(
    assets: list[ObjectAsset], cfg: PhysicsConfig, rng: np.random.Generator
) -> list[np.ndarray]:
    """Random initial poses above the table whose bounding spheres do not overlap."""
    placed: list[tuple[np.ndarray, float]] = []
    poses = []
    for asset in assets:
        # Bounding sphere about the origin (meshes may not be centred, e.g. BOP models).
        r = float(np.linalg.norm(asset.vertices, axis=1).max())
        for attempt in range(200):
            ang, rad = rng.uniform(0, 2 * np.pi), cfg.drop_radius_m * np.sqrt(rng.random())
            lift = 0.05 * (attempt // 20)  # widen upwards if the volume is crowded
            z = rng.uniform(*cfg.drop_height_m) + r + lift
            c = np.array([rad * np.cos(ang), rad * np.sin(ang), z])
            if all(np.linalg.norm(c - c2) > r + r2 + 0.005 for c2, r2 in placed):
                break
        else:  # crowded: stack it above everything placed so far
            c[2] = max(c2[2] + r2 for c2, r2 in placed) + r + 0.005
        placed.append((c, r))
        poses.append(make_T(random_rotation(rng), c))
    return poses


class SettleError(RuntimeError):
    """Physics kept removing objects for ``max_rounds`` rounds; the caller should re-drop."""


def settle(
    objects: list[SceneObject],
    assets: list[ObjectAsset],
    cfg: PhysicsConfig,
    table_size_m: tuple[float, float],
    max_rounds: int = 6,
) -> tuple[list[SceneObject], SettleStats]:
    """Drops ``objects`` (their ``T_world_obj`` are the start poses) and returns the objects
    that came to rest on the table, with their settled poses, plus what was removed and why.

    Objects that fall off the table or stay interpenetrated are removed and the rest
    re-settled, until a round removes nothing: no object is written with a pose physics could
    not make consistent. Raises :class:`SettleError` if that takes more than ``max_rounds``.
    """
    removed: list[tuple[str, str]] = []
    total_steps, settled = 0, False
    with PhysicsSimulator(cfg, table_size_m) as sim:
        for i, (obj, asset) in enumerate(zip(objects, assets)):
            sim.add(i, asset, obj.T_world_obj)
        for round_ in range(max_rounds):
            steps, settled = sim.step_until_rest(
                cfg.max_time_s if round_ == 0 else cfg.max_time_s / 2
            )
            total_steps += steps
            changed = False
            for i in sorted(sim.bodies):
                if sim.off_table(i):
                    removed.append((objects[i].name, "left the table"))
                    sim.remove(i)
                    changed = True
            # One interpenetrating body per round (the deepest): removing it often frees the
            # others it was stuck in.
            worst, depth = sim.deepest_penetration()
            if worst is not None and depth > cfg.max_penetration_m:
                removed.append((objects[worst].name, f"interpenetrating by {depth * 1000:.1f} mm"))
                sim.remove(worst)
                changed = True
            if not changed:
                break
        else:
            raise SettleError(f"objects still being removed after {max_rounds} settle rounds")
        if not settled:
            log.info(
                "scene not fully at rest after %d steps; poses are the final snapshot", total_steps
            )
        kept = [replace(objects[i], T_world_obj=sim.pose(i)) for i in sorted(sim.bodies)]
    for name, reason in removed:
        log.info("removed %s: %s", name, reason)
    return kept, SettleStats(steps=total_steps, settled=settled, removed=removed)
