"""Skill proposals for data collection: random ones, and ones meant to hide an object.

A collector that only pushed at random would almost never see an object
vanish behind another, yet the planner's object memory is trained on exactly
those steps.  :func:`occluding_push` and :func:`occluding_place` look for
actions after which an object is predicted hidden: rays from the camera to
points of the object's box at its new place all meet something else first.
The prediction is cheap and approximate; :func:`neurosym.sim.labels.newly_hidden`
on the next observation is the ground truth.
"""

from __future__ import annotations

import math

import numpy as np

from neurosym.plan import PlanStep
from neurosym.sim.errors import SkillError
from neurosym.sim.placement import CLEARANCE, collides, free_spot, probe
from neurosym.sim.skills import SkillResult, pick_place, push, push_has_room
from neurosym.sim.world import World

#: Range of random push lengths (metres).
PUSH_LENGTH = (0.03, 0.15)
#: Longest push an occluding proposal may ask for (metres).
MAX_OCCLUDING_PUSH = 0.25


#: The skills the simulator executes and their parameters, in call order.
SIM_SKILLS = {"pick_place": ("x", "y", "z"), "push": ("dx", "dy")}


def skill_step(
    skill: str, name: str, values: tuple[float, ...], support: str | None = None
) -> PlanStep:
    """A skill call of the simulator's as a plan step: its parameters named in call order."""
    params = dict(zip(SIM_SKILLS[skill], (float(v) for v in values), strict=True))
    return PlanStep(skill, name, params, support)


def execute_step(world: World, step: PlanStep) -> SkillResult:
    """Run one plan step in the world, parameters taken by name.

    A skill the simulator lacks, or other parameter names, is a SkillError
    naming the step's call and what the simulator knows.
    """
    names = SIM_SKILLS.get(step.skill)
    if names is None or set(names) != set(step.params):
        known = "; ".join(f"{k}({', '.join(v)})" for k, v in SIM_SKILLS.items())
        raise SkillError(
            f"the simulator cannot execute {step.skill}({step.object}) with parameters "
            f"({', '.join(step.params)}); it knows {known}."
        )
    values = [step.params[n] for n in names]
    if step.skill == "pick_place":
        return pick_place(world, step.object, *values)
    return push(world, step.object, *values)


def random_pick_place(world: World, rng: np.random.Generator, tries: int = 4) -> PlanStep | None:
    """Move a random object to a random free spot on any surface that fits it."""
    objects = world.objects()
    for _ in range(tries):
        name = objects[int(rng.integers(len(objects)))].name
        spot = free_spot(world, name, rng)
        if spot is not None:
            return skill_step("pick_place", name, spot.xyz, spot.support)
    return None


def random_push(world: World, rng: np.random.Generator, tries: int = 8) -> PlanStep | None:
    """Push a random object in a random direction where the pusher has room."""
    objects = world.objects()
    for _ in range(tries):
        name = objects[int(rng.integers(len(objects)))].name
        angle = rng.uniform(-math.pi, math.pi)
        length = rng.uniform(*PUSH_LENGTH)
        dx, dy = length * math.cos(angle), length * math.sin(angle)
        if push_has_room(world, name, dx, dy):
            return skill_step("push", name, (dx, dy))
    return None


def random_skill(world: World, rng: np.random.Generator, p_push: float = 0.5) -> PlanStep | None:
    first, second = (random_push, random_pick_place)
    if rng.random() >= p_push:
        first, second = second, first
    return first(world, rng) or second(world, rng)


def predicted_hidden(world: World, name: str, lo: np.ndarray, hi: np.ndarray) -> bool:
    """Whether object ``name`` would be hidden from the camera with its box at (lo, hi).

    Casts rays from the camera eye to a 3x3x3 grid inside the box; the object
    is hidden if every ray first meets a body other than a stand-in box at
    the new place (hits on the object at its old place are ambiguous and
    count as seen).
    """
    me = world.body(name).id
    eye = tuple(float(v) for v in world.camera.eye)
    centre, half = (lo + hi) / 2.0, (hi - lo) / 2.0
    grid = np.stack(np.meshgrid(*[(-0.85, 0.0, 0.85)] * 3, indexing="ij"), -1).reshape(-1, 3)
    pts = centre + grid * half
    with probe(world, half) as pid:
        world.bc.resetBasePositionAndOrientation(pid, tuple(centre), (0.0, 0.0, 0.0, 1.0))
        hits = world.bc.rayTestBatch([eye] * len(pts), [tuple(q) for q in pts])
        return all(h[0] not in (pid, me, -1) for h in hits)


def path_clear(world: World, name: str, d: np.ndarray, step: float = 0.02) -> bool:
    """Whether the object's box, slid by ``d`` just above its support, meets nothing on the way."""
    lo, hi = world.box(name)
    half = (hi - lo) / 2.0
    centre = (lo + hi) / 2.0 + np.array([0.0, 0.0, 2 * CLEARANCE])
    n = max(1, int(np.ceil(float(np.linalg.norm(d)) / step)))
    me = world.body(name).id
    with probe(world, half) as pid:
        for k in range(1, n + 1):
            at = centre + np.array([d[0], d[1], 0.0]) * (k / n)
            world.bc.resetBasePositionAndOrientation(pid, tuple(at), (0.0, 0.0, 0.0, 1.0))
            if collides(world, pid, ignore=(me,)):
                return False
    return True


def occluding_push(world: World, rng: np.random.Generator, tries: int = 24) -> PlanStep | None:
    """A push predicted to hide an object behind another or under a shelf layer.

    Candidates aim an object at the far side (from the camera) of a taller
    neighbour, or straight away from the camera, deeper under a layer; the
    object's box must slide there without meeting anything on the way.
    """
    objects = world.objects()
    eye = np.asarray(world.camera.eye)
    for _ in range(tries):
        obj = objects[int(rng.integers(len(objects)))]
        lo, hi = world.box(obj.name)
        if predicted_hidden(world, obj.name, lo, hi):
            continue  # already out of sight: pushing it cannot hide it
        c = (lo + hi) / 2.0
        others = [b for b in world.bodies if b.name != obj.name]
        target = others[int(rng.integers(len(others)))]
        tlo, thi = world.box(target.name)
        tc = (tlo + thi) / 2.0
        away = tc[:2] - eye[:2]
        away /= max(float(np.linalg.norm(away)), 1e-9)
        if target.kind == "object" and thi[2] > hi[2] and abs(tlo[2] - lo[2]) < 0.02:
            reach = float(np.abs(away) @ ((thi - tlo)[:2] / 2 + (hi - lo)[:2] / 2)) + 0.02
            d = tc[:2] + away * reach - c[:2]
        else:
            d = (c[:2] - eye[:2]) / max(float(np.linalg.norm(c[:2] - eye[:2])), 1e-9)
            d *= rng.uniform(0.05, MAX_OCCLUDING_PUSH)
        if not 0.02 <= float(np.linalg.norm(d)) <= MAX_OCCLUDING_PUSH:
            continue
        shift = np.array([d[0], d[1], 0.0])
        if (
            predicted_hidden(world, obj.name, lo + shift, hi + shift)
            and push_has_room(world, obj.name, float(d[0]), float(d[1]))
            and path_clear(world, obj.name, d)
        ):
            return skill_step("push", obj.name, (d[0], d[1]))
    return None


def occluding_place(world: World, rng: np.random.Generator, tries: int = 24) -> PlanStep | None:
    """A pick-and-place to a free spot predicted to be hidden (a drawer's back, under a layer)."""
    objects = world.objects()
    for _ in range(tries):
        obj = objects[int(rng.integers(len(objects)))]
        lo, hi = world.box(obj.name)
        if predicted_hidden(world, obj.name, lo, hi):
            continue
        spot = free_spot(world, obj.name, rng, tries=4)
        if spot is None:
            continue
        half = (hi - lo) / 2.0
        new_lo = np.array([spot.x - half[0], spot.y - half[1], spot.z])
        if predicted_hidden(world, obj.name, new_lo, new_lo + 2 * half):
            return skill_step("pick_place", obj.name, spot.xyz, spot.support)
    return None
