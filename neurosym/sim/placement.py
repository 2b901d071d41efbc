"""Where an object can go: free spots on the furniture's surfaces, checked by the engine.

Free space is tested with the engine's closest points rather than with boxes:
a shelf frame's box covers the whole shelf and a bin's box covers its
inside, so box overlap would call every spot in them occupied.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, replace

import numpy as np
import pybullet as p

from neurosym.sim.furniture import Surface
from neurosym.sim.objects import ObjectSpec, unique_name
from neurosym.sim.world import Body, World

#: Clearance (metres) a new or target spot keeps from every other body.
CLEARANCE = 0.003
#: Candidate spots tried before giving up.
PLACE_TRIES = 30


def surfaces(world: World) -> list[tuple[Body, Surface]]:
    """Every surface of the world's environment parts, with its part."""
    return [(b, s) for b in world.parts() for s in b.spec.surfaces]


def collides(world: World, body_id: int, ignore: tuple[int, ...] = ()) -> bool:
    """The body comes closer than CLEARANCE to a segment body (or the floor)."""
    others = [b.id for b in world.bodies if b.id != body_id and b.id not in ignore]
    return any(
        world.bc.getClosestPoints(body_id, other, distance=CLEARANCE)
        for other in others + [world.floor]
    )


@contextmanager
def probe(world: World, half_extents: np.ndarray) -> Iterator[int]:
    """A temporary static box (never stepped with) for asking "would this fit here?"."""
    col = world.bc.createCollisionShape(p.GEOM_BOX, halfExtents=list(map(float, half_extents)))
    bid = world.bc.createMultiBody(0.0, col, -1, (0.0, 0.0, -10.0))
    try:
        yield bid
    finally:
        world.bc.removeBody(bid)  # the engine refuses to free a shape once used; it stays


def _fitting(world: World, height: float, radius: float) -> list[tuple[Body, Surface]]:
    return [
        (b, s)
        for b, s in surfaces(world)
        if s.max_height >= height and min(s.hi[0] - s.lo[0], s.hi[1] - s.lo[1]) > 2 * radius
    ]


def _choose(rng: np.random.Generator, options: list[tuple[Body, Surface]]) -> tuple[Body, Surface]:
    areas = np.array([s.area for _, s in options])
    return options[int(rng.choice(len(options), p=areas / areas.sum()))]


def place_new_object(world: World, spec: ObjectSpec, rng: np.random.Generator) -> Body | None:
    """Add ``spec`` (renamed if its name is taken) at a random free spot, upright, random yaw.

    Returns None and leaves the world unchanged when no spot fits.
    """
    radius = 0.5 * math.hypot(spec.size[0], spec.size[1])
    options = _fitting(world, spec.size[2], radius)
    if not options:
        return None
    spec = replace(spec, name=unique_name(spec.name, set(world.names)))
    body = None
    for _ in range(PLACE_TRIES):
        _, surf = _choose(rng, options)
        x, y = surf.to_world(
            rng.uniform(surf.lo[0] + radius, surf.hi[0] - radius),
            rng.uniform(surf.lo[1] + radius, surf.hi[1] - radius),
        )
        z = surf.z + spec.size[2] / 2.0 + CLEARANCE + 0.001
        yaw = rng.uniform(-math.pi, math.pi)
        pos = (float(x), float(y), float(z))
        orn = tuple(float(q) for q in p.getQuaternionFromEuler((0.0, 0.0, yaw)))
        if body is None:
            body = world.add_object(replace(spec, position=pos, orientation=orn))
        else:
            world.bc.resetBasePositionAndOrientation(body.id, pos, orn)
        if not collides(world, body.id):
            return body
    if body is not None:
        world.remove_object(body.name)
    return None


@dataclass(frozen=True)
class Spot:
    """A pick-and-place target: bottom-centre (x, y, z) and the part it rests on or in."""

    x: float
    y: float
    z: float
    support: str

    @property
    def xyz(self) -> tuple[float, float, float]:
        return self.x, self.y, self.z


def free_spot(
    world: World,
    name: str,
    rng: np.random.Generator,
    on: str | None = None,
    tries: int = PLACE_TRIES,
) -> Spot | None:
    """Where object ``name``, oriented as it is now, would fit on a surface.

    ``on`` limits the search to one environment part's surfaces.  The
    object's current box stands in for it; the spot it occupies now counts as
    free (it is the one being moved).
    """
    body = world.body(name)
    lo, hi = world.box(name)
    half = (hi - lo) / 2.0
    candidates = [
        (b, s)
        for b, s in _fitting(world, 2 * half[2], float(max(half[:2])))
        if on is None or b.name == on
    ]
    if on is not None:
        world.body(on)  # an unknown part name is the caller's mistake, not "no room"
    if not candidates:
        return None
    with probe(world, half) as pid:
        for _ in range(tries):
            part, surf = _choose(rng, candidates)
            reach = surf.reach(half)  # the object's half extents along a turned surface's sides
            if surf.hi[0] - surf.lo[0] <= 2 * reach[0] or surf.hi[1] - surf.lo[1] <= 2 * reach[1]:
                continue
            x, y = surf.to_world(
                rng.uniform(surf.lo[0] + reach[0], surf.hi[0] - reach[0]),
                rng.uniform(surf.lo[1] + reach[1], surf.hi[1] - reach[1]),
            )
            centre = (float(x), float(y), surf.z + half[2] + CLEARANCE + 0.001)
            world.bc.resetBasePositionAndOrientation(pid, centre, (0.0, 0.0, 0.0, 1.0))
            if not collides(world, pid, ignore=(body.id,)):
                return Spot(float(x), float(y), float(surf.z), part.name)
    return None
