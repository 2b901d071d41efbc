"""A physics world: one pybullet DIRECT client and the named bodies in it.

Each World owns its own client (no pybullet global state), so several worlds
can live in one process, e.g. a data collector's episode and a planner's
look-ahead copy.  Bodies are kept in segment order: the order of the scene's
``names``.  The floor is a collision plane without a visual, so the camera
sees it as background.
"""

from __future__ import annotations

import ctypes
import difflib
import os
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, replace

import numpy as np
import pybullet as p
from pybullet_utils.bullet_client import BulletClient

from neurosym.sim.camera import CAMERA_EYE, CameraSpec
from neurosym.sim.errors import SkillError
from neurosym.sim.furniture import PartSpec
from neurosym.sim.objects import MESHES, ObjectSpec, mesh_bounds, mesh_vertices
from neurosym.sim.state import CUSTOM_FAMILY, SimState

TIME_STEP = 1.0 / 240.0
#: Fewer iterations than the engine's default 50: resting contacts of a few
#: light objects converge well before that, and stepping cost is linear in it.
SOLVER_ITERATIONS = 20
GRAVITY = -9.81
FURNITURE_FRICTION = 0.8
#: An object counts as at rest below these speeds (m/s, rad/s).
REST_LINEAR = 0.01
REST_ANGULAR = 0.15
#: Faster than this (m/s) means the simulation blew up.
UNSTABLE_SPEED = 20.0
#: Default bound on settling: two simulated seconds.
SETTLE_STEPS = 480
#: Objects whose box centre leaves this region (metres) have left the workspace.
WORKSPACE_LO = (-1.5, -0.6, -0.05)
WORKSPACE_HI = (1.5, 2.0, 2.0)


@contextmanager
def _quiet_stdout() -> Iterator[None]:
    """Swallow what the engine's C code prints on stdout ("argv[0]=" on every connect).

    A command that writes JSON to stdout must not have it interleaved with
    engine chatter; C's own buffer is flushed before stdout is restored.
    """
    sys.stdout.flush()
    saved, devnull = os.dup(1), os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    try:
        yield
    finally:
        ctypes.CDLL(None).fflush(None)
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)


@dataclass(frozen=True)
class Body:
    """A named body of the world: an environment part or a movable object."""

    name: str
    id: int
    kind: str  # "environment" or "object"
    type: str
    spec: PartSpec | ObjectSpec


@dataclass(frozen=True)
class SettleResult:
    steps: int
    settled: bool
    unstable: bool = False


class World:
    """A pybullet world in its own DIRECT client; close it (or use ``with``)."""

    def __init__(
        self,
        family: str = CUSTOM_FAMILY,
        seed: int = 0,
        split: str = "train",
        camera: CameraSpec | None = None,
    ) -> None:
        self.family, self.seed, self.split = family, seed, split
        self.camera = camera or CameraSpec(CAMERA_EYE, (0.0, 0.6, 0.3))
        with _quiet_stdout():
            self.bc = BulletClient(connection_mode=p.DIRECT)
        self.bc.setGravity(0.0, 0.0, GRAVITY)
        self.bc.setPhysicsEngineParameter(
            fixedTimeStep=TIME_STEP,
            numSolverIterations=SOLVER_ITERATIONS,
            deterministicOverlappingPairs=1,
        )
        plane = self.bc.createCollisionShape(p.GEOM_PLANE)
        # Without a visual of its own the renderer would draw the plane's
        # collision shape (most of the 20 ms of a render); a transparent speck
        # far beyond the far clip plane keeps the floor out of the image.
        speck = self.bc.createVisualShape(
            p.GEOM_BOX,
            halfExtents=(0.001,) * 3,
            visualFramePosition=(0.0, 0.0, -50.0),
            rgbaColor=(0.0, 0.0, 0.0, 0.0),
        )
        self.floor = self.bc.createMultiBody(0.0, plane, speck, (0.0, 0.0, 0.0))
        self.bc.changeDynamics(self.floor, -1, lateralFriction=FURNITURE_FRICTION)
        self._parts: list[Body] = []
        self._objects: list[Body] = []
        self._by_name: dict[str, Body] = {}
        self._vertices: dict[int, np.ndarray] = {}  # object body id -> local hull vertices
        self._closed = False

    # -- lifetime ---------------------------------------------------------
    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self.bc.disconnect()

    @property
    def closed(self) -> bool:
        return self._closed

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- building ---------------------------------------------------------
    def _register(self, body: Body) -> Body:
        if body.name in self._by_name:
            raise SkillError(f"the world already has a segment named {body.name!r}.")
        (self._objects if body.kind == "object" else self._parts).append(body)
        self._by_name[body.name] = body
        return body

    def add_part(self, spec: PartSpec) -> Body:
        """Add a fixed environment part made of its box pieces, turned by its yaw."""
        n = len(spec.pieces)
        halves = [list(pc.half_extents) for pc in spec.pieces]
        offsets = [list(pc.offset) for pc in spec.pieces]
        col = self.bc.createCollisionShapeArray(
            [p.GEOM_BOX] * n, halfExtents=halves, collisionFramePositions=offsets
        )
        vis = self.bc.createVisualShapeArray(
            [p.GEOM_BOX] * n,
            halfExtents=halves,
            visualFramePositions=offsets,
            rgbaColors=[list(spec.colour)] * n,
        )
        orn = p.getQuaternionFromEuler((0.0, 0.0, spec.yaw))
        bid = self.bc.createMultiBody(0.0, col, vis, spec.position, orn)
        self.bc.changeDynamics(bid, -1, lateralFriction=FURNITURE_FRICTION)
        return self._register(Body(spec.name, bid, "environment", spec.type, spec))

    def add_object(self, spec: ObjectSpec) -> Body:
        """Add a movable object at its spec's pose."""
        bc, rgba = self.bc, list(spec.colour)
        local: np.ndarray | None = None
        if spec.shape in ("box", "chip"):
            half = [s / 2.0 for s in spec.size]
            local = (
                np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
                * half
            )
            col = bc.createCollisionShape(p.GEOM_BOX, halfExtents=half)
            vis = bc.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=rgba)
        elif spec.shape == "cylinder":
            r, h = spec.size[0] / 2.0, spec.size[2]
            col = bc.createCollisionShape(p.GEOM_CYLINDER, radius=r, height=h)
            vis = bc.createVisualShape(p.GEOM_CYLINDER, radius=r, length=h, rgbaColor=rgba)
        else:
            lo, hi = mesh_bounds(spec.mesh)
            scale = [spec.scale] * 3
            # Put the body frame (and so the centre of mass) at the middle of the mesh.
            shift = list(-(lo + hi) / 2.0 * spec.scale)
            path = MESHES[spec.mesh].path
            local = mesh_vertices(spec.mesh) * spec.scale + shift
            col = bc.createCollisionShape(
                p.GEOM_MESH, fileName=path, meshScale=scale, collisionFramePosition=shift
            )
            vis = bc.createVisualShape(
                p.GEOM_MESH,
                fileName=path,
                meshScale=scale,
                visualFramePosition=shift,
                rgbaColor=rgba,
            )
        bid = bc.createMultiBody(spec.mass, col, vis, spec.position, spec.orientation)
        if local is not None:
            self._vertices[bid] = local
        bc.changeDynamics(
            bid,
            -1,
            lateralFriction=spec.friction,
            spinningFriction=0.001,
            rollingFriction=0.0005,
            restitution=0.0,
        )
        return self._register(Body(spec.name, bid, "object", spec.shape, spec))

    def remove_object(self, name: str) -> None:
        """Take an object out of the world (a placement that found no room)."""
        body = self.body(name)
        if body.kind != "object":
            raise SkillError(f"{name!r} is part of the environment; only objects can be removed.")
        self.bc.removeBody(body.id)
        self._vertices.pop(body.id, None)
        self._objects.remove(body)
        del self._by_name[name]

    # -- looking up -------------------------------------------------------
    @property
    def bodies(self) -> list[Body]:
        """Segment order: environment parts, then objects, each in the order added."""
        return self._parts + self._objects

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(b.name for b in self.bodies)

    def objects(self) -> list[Body]:
        return list(self._objects)

    def parts(self) -> list[Body]:
        return list(self._parts)

    def segment_ids(self) -> set[int]:
        return {b.id for b in self.bodies}

    def body(self, name: str) -> Body:
        """The body called ``name``; a name the world lacks is the caller's mistake."""
        if name in self._by_name:
            return self._by_name[name]
        close = difflib.get_close_matches(name, self.names, n=3)
        hint = f" Did you mean {', '.join(close)}?" if close else ""
        raise SkillError(
            f"the world has no segment named {name!r}; it has {', '.join(self.names)}.{hint}"
        )

    def _frame(self, body: Body) -> tuple[np.ndarray, np.ndarray]:
        pos, orn = self.bc.getBasePositionAndOrientation(body.id)
        return np.asarray(pos), np.asarray(p.getMatrixFromQuaternion(orn)).reshape(3, 3)

    def box(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """The exact axis-aligned box (lo, hi) of the whole body, from its geometry.

        Not the engine's ``getAABB``: that encloses a rotated mesh's local box
        and a yawed can's square, up to 40 % too large, which would put a
        resting object's box several centimetres into its support.
        """
        body = self.body(name)
        if body.kind == "environment":
            return body.spec.bounds()
        pos, rot = self._frame(body)
        if body.type == "cylinder":
            r, h = body.spec.size[0] / 2.0, body.spec.size[2]
            axis = rot[:, 2]
            half = 0.5 * h * np.abs(axis) + r * np.sqrt(np.clip(1.0 - axis**2, 0.0, 1.0))
            return pos - half, pos + half
        verts = self._vertices[body.id] @ rot.T + pos
        return verts.min(axis=0), verts.max(axis=0)

    def support(self, name: str, direction: np.ndarray) -> float:
        """How far the body reaches from its box centre along unit vector ``direction``.

        A pusher advancing against ``direction`` first touches the body this
        far from the centre; the box would overstate it for a rotated object.
        """
        body = self.body(name)
        lo, hi = self.box(name)
        centre, u = (lo + hi) / 2.0, np.asarray(direction, float)
        if body.kind == "environment":
            return float(np.abs(u) @ ((hi - lo) / 2.0))
        pos, rot = self._frame(body)
        if body.type == "cylinder":
            r, h = body.spec.size[0] / 2.0, body.spec.size[2]
            c = float(rot[:, 2] @ u)
            return float(0.5 * h * abs(c) + r * np.sqrt(max(0.0, 1.0 - c * c)) + (pos - centre) @ u)
        verts = self._vertices[body.id] @ rot.T + pos
        return float(np.max((verts - centre) @ u))

    def pose(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        pos, orn = self.bc.getBasePositionAndOrientation(self.body(name).id)
        return np.asarray(pos), np.asarray(orn)

    def in_workspace(self, name: str) -> bool:
        lo, hi = self.box(name)
        c = (lo + hi) / 2.0
        return bool(
            np.all(np.isfinite(c)) and np.all(c >= WORKSPACE_LO) and np.all(c <= WORKSPACE_HI)
        )

    # -- simulating -------------------------------------------------------
    def step(self, n: int = 1) -> None:
        for _ in range(n):
            self.bc.stepSimulation()

    def max_speed(self) -> tuple[float, float]:
        """Largest linear and angular speed over the movable objects."""
        lin = ang = 0.0
        for b in self.objects():
            v, w = self.bc.getBaseVelocity(b.id)
            lin = max(lin, float(np.linalg.norm(v)))
            ang = max(ang, float(np.linalg.norm(w)))
        return lin, ang

    def settle(self, max_steps: int = SETTLE_STEPS, deadline: float | None = None) -> SettleResult:
        """Step until every object rests (twice in a row, checked every 4 steps).

        Bounded by ``max_steps`` and by the wall-clock ``deadline``
        (``time.perf_counter()`` value), so that a jittering stack cannot hang
        a data collector.
        """
        calm, steps = 0, 0
        while steps < max_steps:
            self.step(4)
            steps += 4
            lin, ang = self.max_speed()
            if not (np.isfinite(lin) and np.isfinite(ang)) or lin > UNSTABLE_SPEED:
                return SettleResult(steps, False, unstable=True)
            calm = calm + 1 if lin < REST_LINEAR and ang < REST_ANGULAR else 0
            if calm >= 2:
                return SettleResult(steps, True)
            if deadline is not None and time.perf_counter() > deadline:
                break
        return SettleResult(steps, False)

    # -- recreation -------------------------------------------------------
    def sim_state(self) -> SimState:
        """The recreation record of the world as it is now (objects at their current poses)."""
        parts = tuple(b.spec for b in self._parts)
        objects = []
        for b in self.objects():
            pos, orn = self.bc.getBasePositionAndOrientation(b.id)
            objects.append(replace(b.spec, position=tuple(pos), orientation=tuple(orn)))
        return SimState(self.family, self.seed, self.split, parts, tuple(objects), self.camera)

    @classmethod
    def from_sim_state(cls, state: SimState | dict | str) -> World:
        """Rebuild a world from its record (a SimState, its dict or its JSON)."""
        if isinstance(state, str):
            state = SimState.from_json(state)
        elif isinstance(state, dict):
            state = SimState.from_dict(state)
        world = cls(state.family, state.seed, state.split, state.camera)
        try:
            for part in state.parts:
                world.add_part(part)
            for obj in state.objects:
                world.add_object(obj)
        except BaseException:
            world.close()
            raise
        return world
