"""The two skills of docs/formats.md, executed in the engine, bounded in steps and seconds.

``pick_place`` holds the object with a fixed constraint to the world (an
idealised gripper) and drives it along waypoints: out from under anything
above it, up to a clearance height, over, down (sliding in under a shelf
layer from the front where needed), then releases it with its orientation
unchanged and lets the world settle.  ``push`` drives a small paddle, held
by a force-limited constraint, from a centimetre behind the object's side
through the displacement.  Both return what was achieved, so that a
collector can measure tracking error, and report failure as
``ok=False`` with a reason instead of hanging or raising.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pybullet as p

from neurosym.sim.errors import SkillError
from neurosym.sim.world import (
    GRAVITY,
    TIME_STEP,
    WORKSPACE_HI,
    WORKSPACE_LO,
    Body,
    SettleResult,
    World,
)

#: Wall-clock bound of one skill including settling (seconds).
SKILL_TIME_LIMIT = 3.0
#: Simulation-step bound of one skill's motion (settling has its own bound).
MAX_MOTION_STEPS = 1500
CARRY_SPEED = 1.0  # m/s
#: Speed of the last centimetres of a descent and of sliding under a layer (m/s).
APPROACH_SPEED = 0.3
PUSH_SPEED = 0.3  # m/s
#: Height above the highest thing on the way at which an object is carried (metres).
CARRY_CLEARANCE = 0.04
#: An object under a shelf layer slides out until it is this far (metres) in front of it.
EXIT_MARGIN = 0.02
#: Side margin (metres) of the corridor whose contents the carry height must clear;
#: smaller than EXIT_MARGIN, so a layer just slid out from does not count.
CORRIDOR_MARGIN = 0.01
#: The object is released this far above its target (metres) and drops onto it.
RELEASE_GAP = 0.003
#: Pusher starts this far from the object's side (metres).
PUSH_GAP = 0.01
PUSHER_THICKNESS = 0.01
PUSHER_MASS = 0.5
PUSHER_FORCE = 40.0  # N
#: Held object lagging its command by more than this (metres) means the way was blocked.
BLOCKED_LAG = 0.03
#: An object ending more than this (metres) below where it started / was put has fallen.
FALL_DROP = 0.05
#: Hard sanity bounds on skill parameters: beyond them a call is a mistake, not a plan.
MAX_COORDINATE = 10.0
MAX_PUSH = 1.0


@dataclass(frozen=True)
class SkillResult:
    """What a skill did: commanded parameters, achieved ones, and whether it completed.

    For ``pick_place`` ``target``/``achieved`` are the object's box
    bottom-centre (x, y, z); for ``push`` the centre displacement (dx, dy).
    ``achieved`` is NaN where the skill stopped before anything was measured.
    """

    skill: str
    object: str
    ok: bool
    reason: str
    target: tuple[float, ...]
    achieved: tuple[float, ...]
    steps: int
    seconds: float

    @property
    def error(self) -> float:
        """Tracking error: distance between achieved and commanded parameters."""
        return float(np.linalg.norm(np.subtract(self.achieved, self.target)))


def _movable(world: World, name: str) -> Body:
    body = world.body(name)
    if body.kind != "object":
        raise SkillError(
            f"{name!r} is part of the environment ({body.type}); skills move objects only."
        )
    return body


def _check_finite(skill: str, values: dict[str, float], bound: float) -> None:
    for key, v in values.items():
        if not isinstance(v, (int, float)) or not math.isfinite(v) or abs(v) > bound:
            raise SkillError(
                f"{skill} parameter {key}={v!r} is not a finite number within +-{bound} m."
            )


def _bottom_centre(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    return np.array([(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, lo[2]])


class _Run:
    """Step and time accounting shared by a skill's phases."""

    def __init__(self, world: World, limit: float) -> None:
        self.world = world
        self.start = time.perf_counter()
        self.deadline = self.start + limit
        self.steps = 0

    def out_of_budget(self) -> bool:
        return self.steps >= MAX_MOTION_STEPS or time.perf_counter() > self.deadline

    def move(
        self, command: Callable[[np.ndarray], None], a: np.ndarray, b: np.ndarray, speed: float
    ) -> bool:
        """Drive ``command`` from a to b at ``speed``, one step each; False when out of budget."""
        n = max(1, int(math.ceil(float(np.linalg.norm(b - a)) / (speed * TIME_STEP))))
        for k in range(1, n + 1):
            if self.out_of_budget():
                return False
            command(a + (b - a) * (k / n))
            self.world.step()
            self.steps += 1
        return True

    def hold(self, n: int) -> None:
        self.world.step(n)
        self.steps += n

    def result(
        self,
        skill: str,
        name: str,
        ok: bool,
        reason: str,
        target: Sequence[float],
        achieved: Sequence[float],
    ) -> SkillResult:
        return SkillResult(
            skill,
            name,
            ok,
            reason,
            tuple(map(float, target)),
            tuple(map(float, achieved)),
            self.steps,
            time.perf_counter() - self.start,
        )


def _overhead(world: World, skip: int, lo: np.ndarray, hi: np.ndarray) -> list[np.ndarray]:
    """Lower-front corners of what is right above the box (lo, hi): what blocks a vertical lift.

    Furniture counts piece by piece: a cabinet's top lies over the drawers inside it,
    although the cabinet's whole box reaches the floor.
    """
    out = []
    for b in world.bodies:
        if b.id == skip:
            continue
        boxes = b.spec.piece_bounds() if b.kind == "environment" else [world.box(b.name)]
        for blo, bhi in boxes:
            over_xy = np.all(blo[:2] < hi[:2]) and np.all(lo[:2] < bhi[:2])
            if over_xy and blo[2] >= hi[2] - 0.005:
                out.append(blo)
    return out


def _exit_y(world: World, skip: int, lo: np.ndarray, hi: np.ndarray) -> float | None:
    """How far toward the robot (y) the box must slide before it can go up, or None if free."""
    blockers = _overhead(world, skip, lo, hi)
    if not blockers:
        return None
    return min(float(b[1]) for b in blockers) - EXIT_MARGIN - (hi[1] - lo[1])


def _carry_height(world: World, skip: int, lo: np.ndarray, hi: np.ndarray) -> float:
    """Bottom height that clears every body whose footprint meets the corridor (lo, hi)."""
    top = max(float(lo[2]), 0.0)
    for b in world.bodies:
        if b.id == skip:
            continue
        blo, bhi = world.box(b.name)
        if blo[0] < hi[0] and lo[0] < bhi[0] and blo[1] < hi[1] and lo[1] < bhi[1]:
            top = max(top, float(bhi[2]))
    return top + CARRY_CLEARANCE


def _fell_or_left(world: World, name: str, settle: SettleResult, run: _Run) -> str:
    if settle.unstable:
        return "the simulation became unstable while settling"
    if not world.in_workspace(name):
        return f"{name} left the workspace"
    if time.perf_counter() > run.deadline:
        return f"ran past the {SKILL_TIME_LIMIT} s time limit"
    return ""


def pick_place(
    world: World, name: str, x: float, y: float, z: float, time_limit: float = SKILL_TIME_LIMIT
) -> SkillResult:
    """Carry object ``name`` so that its box bottom-centre rests at (x, y, z), orientation kept."""
    body = _movable(world, name)
    _check_finite("pick_place", {"x": x, "y": y, "z": z}, MAX_COORDINATE)
    target = np.array([x, y, z], float)
    run = _Run(world, time_limit)
    nan3 = (math.nan,) * 3
    if np.any(target < WORKSPACE_LO) or np.any(target > WORKSPACE_HI):
        return run.result(
            "pick_place",
            name,
            False,
            f"target ({x:.3f}, {y:.3f}, {z:.3f}) is outside the workspace",
            target,
            nan3,
        )
    bc = world.bc
    lo, hi = world.box(name)
    pos, orn = (np.asarray(v) for v in bc.getBasePositionAndOrientation(body.id))
    offset = pos - _bottom_centre(lo, hi)  # base relative to bottom-centre; orientation is kept
    size = hi - lo
    goal = target + offset + np.array([0.0, 0.0, RELEASE_GAP])
    t_lo = np.array([x - size[0] / 2, y - size[1] / 2, z])
    t_hi = t_lo + size

    # Waypoints of the body's base: out from under, up, over, down, in, release.
    way = [pos, pos + [0.0, 0.0, 0.01]]
    exit_y = _exit_y(world, body.id, lo, hi)
    if exit_y is not None:
        way.append(np.array([pos[0], pos[1] + exit_y - lo[1], pos[2] + 0.01]))
    entry_y = _exit_y(world, body.id, t_lo, t_hi)
    entry = (
        goal.copy()
        if entry_y is None
        else np.array([goal[0], goal[1] + entry_y - t_lo[1], goal[2]])
    )
    a, b = way[-1], entry
    corridor_lo = np.minimum(a, b) - offset - size / 2 - CORRIDOR_MARGIN
    corridor_hi = np.maximum(a, b) - offset + size / 2 + CORRIDOR_MARGIN
    bottom = _carry_height(world, body.id, corridor_lo, corridor_hi)
    carry_z = max(bottom + offset[2], a[2], b[2] + 0.03)
    way.append(np.array([a[0], a[1], carry_z]))
    way.append(np.array([b[0], b[1], carry_z]))
    way.append(entry + [0.0, 0.0, 0.03])
    legs = [(u, v, CARRY_SPEED) for u, v in zip(way[:-1], way[1:], strict=True)]
    legs.append((way[-1], entry, APPROACH_SPEED))
    if entry_y is not None:  # slide in under the layer above the target
        legs.append((entry, goal, CARRY_SPEED))

    cid = bc.createConstraint(
        body.id,
        -1,
        -1,
        -1,
        p.JOINT_FIXED,
        (0, 0, 0),
        (0, 0, 0),
        tuple(pos),
        childFrameOrientation=tuple(orn),
    )
    force = 15.0 * body.spec.mass * -GRAVITY + 5.0

    def command(at: np.ndarray) -> None:
        bc.changeConstraint(cid, tuple(at), jointChildFrameOrientation=tuple(orn), maxForce=force)

    done = all(run.move(command, u, v, speed) for u, v, speed in legs)
    run.hold(6)
    lag = float(np.linalg.norm(np.asarray(bc.getBasePositionAndOrientation(body.id)[0]) - goal))
    bc.removeConstraint(cid)
    bc.resetBaseVelocity(body.id, (0, 0, 0), (0, 0, 0))
    settle = world.settle(deadline=run.deadline)
    run.steps += settle.steps
    achieved = _bottom_centre(*world.box(name))
    reason = _fell_or_left(world, name, settle, run)
    if not reason and not done:
        reason = "ran out of steps or time before reaching the target"
    if not reason and lag > BLOCKED_LAG:
        reason = f"the way was blocked: {name} stopped {lag:.3f} m short of the target"
    if not reason and achieved[2] < z - FALL_DROP:
        reason = f"{name} fell {z - achieved[2]:.3f} m below the target after release"
    return run.result("pick_place", name, not reason, reason, target, achieved)


def _pusher_path(
    world: World, name: str, d: np.ndarray
) -> tuple[np.ndarray, np.ndarray, tuple[float, float, float], tuple[float, ...]]:
    """Start and end of the paddle's centre, its half extents and orientation, for push d.

    The paddle ends where the object's back would be had it slid by ``d``,
    so its travel is the displacement plus the starting gap.
    """
    lo, hi = world.box(name)
    c0, half = (lo + hi) / 2.0, (hi - lo) / 2.0
    u2 = d / float(np.linalg.norm(d))
    u = np.array([u2[0], u2[1], 0.0])
    back = world.support(name, -u)
    across = abs(u[1]) * half[0] + abs(u[0]) * half[1]
    paddle = (
        PUSHER_THICKNESS / 2,
        float(np.clip(0.8 * across, 0.01, 0.05)),
        min(0.01, half[2] / 2),
    )
    centre = np.array([c0[0], c0[1], lo[2] + half[2]])
    start = centre - u * (back + paddle[0] + PUSH_GAP)
    end = centre + np.array([d[0], d[1], 0.0]) - u * (back + paddle[0])
    return start, end, paddle, p.getQuaternionFromEuler((0.0, 0.0, math.atan2(u[1], u[0])))


def push_has_room(world: World, name: str, dx: float, dy: float) -> bool:
    """Whether the paddle fits at the start of push (dx, dy): a cheap test for samplers."""
    start, _, paddle, orn = _pusher_path(world, name, np.array([dx, dy], float))
    bc = world.bc
    col = bc.createCollisionShape(p.GEOM_BOX, halfExtents=paddle)
    pid = bc.createMultiBody(0.0, col, -1, tuple(start), orn)
    try:
        return not _touches_anything(world, pid)
    finally:
        bc.removeBody(pid)


def _touches_anything(world: World, body_id: int) -> bool:
    return any(
        world.bc.getClosestPoints(body_id, other, distance=0.0)
        for other in [b.id for b in world.bodies] + [world.floor]
    )


def push(
    world: World, name: str, dx: float, dy: float, time_limit: float = SKILL_TIME_LIMIT
) -> SkillResult:
    """Push object ``name`` at half height so its centre would move by (dx, dy) sliding."""
    _movable(world, name)
    _check_finite("push", {"dx": dx, "dy": dy}, MAX_PUSH)
    run = _Run(world, time_limit)
    d = np.array([dx, dy], float)
    length = float(np.linalg.norm(d))
    lo, hi = world.box(name)
    c0 = (lo + hi) / 2.0
    if length < 1e-4:
        return run.result("push", name, True, "", d, (0.0, 0.0))
    u = d / length
    start, end, paddle, orn = _pusher_path(world, name, d)
    bc = world.bc
    col = bc.createCollisionShape(p.GEOM_BOX, halfExtents=paddle)
    pusher = bc.createMultiBody(PUSHER_MASS, col, -1, tuple(start), orn)
    try:
        if _touches_anything(world, pusher):
            return run.result(
                "push",
                name,
                False,
                "no room for the pusher behind the object",
                d,
                (math.nan, math.nan),
            )
        cid = bc.createConstraint(
            pusher,
            -1,
            -1,
            -1,
            p.JOINT_FIXED,
            (0, 0, 0),
            (0, 0, 0),
            tuple(start),
            childFrameOrientation=orn,
        )

        def command(at: np.ndarray) -> None:
            bc.changeConstraint(
                cid, tuple(at), jointChildFrameOrientation=orn, maxForce=PUSHER_FORCE
            )

        done = run.move(command, start, end, PUSH_SPEED)
        run.hold(10)  # let the force-limited paddle catch up with its command
        lag = float(np.linalg.norm(np.asarray(bc.getBasePositionAndOrientation(pusher)[0]) - end))
        retreat = end - np.array([u[0], u[1], 0.0]) * 0.02
        run.move(command, end, retreat, PUSH_SPEED)
        bc.removeConstraint(cid)
    finally:
        bc.removeBody(pusher)
    settle = world.settle(deadline=run.deadline)
    run.steps += settle.steps
    lo1, hi1 = world.box(name)
    achieved = ((lo1 + hi1) / 2.0 - c0)[:2]
    reason = _fell_or_left(world, name, settle, run)
    if not reason and not done:
        reason = "ran out of steps or time during the push"
    if not reason and lag > BLOCKED_LAG:
        reason = f"the pusher was blocked {lag:.3f} m short of its end"
    if not reason and lo1[2] < lo[2] - FALL_DROP:
        reason = f"{name} fell {lo[2] - lo1[2]:.3f} m off its support"
    return run.result("push", name, not reason, reason, d, achieved)
