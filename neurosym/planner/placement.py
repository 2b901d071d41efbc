"""Whether a pick-and-place or a push can work, judged on segment boxes.

Both successors predict what a skill does, but physics decides whether it is
done at all: a carried object must fit where it is put (and through the
slide-in corridor under a shelf layer), must be released close to where it
comes to rest, and must come to rest with its centre over what carries it; a
pushed object needs room for the pusher behind it, a free way, and must stay
on its support.  A skill that breaks one of these fails in the simulator
(the skill reports "blocked", "no room" or "fell") whatever a model says, so
the planner rules it out from the boxes before trusting a prediction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from neurosym.lang.domain import Domain
from neurosym.planner.containers import known_containers, may_contain
from neurosym.scene import Scene

#: A placement this far below a surface's top still lands on it (metres).
SNAP = 0.02
#: Thickness assumed for a container's floor when an object is lowered into it.
CONTAINER_FLOOR = 0.01
#: Boxes may interpenetrate this much before a placement counts as a collision.
COLLISION_SLACK = 0.002
#: Horizontal gap (metres) kept between a placed object and other objects.  A partial view
#: sees less than the whole object: observed boxes fall short of the real ones at the back
#: by 6 mm at the median and 2 cm at the 90th percentile (held-out objects, tasks seed 1).
OBJECT_CLEARANCE = 0.01
#: Distance (metres) an object inside a part's box keeps from the box's sides: a
#: container's wall (1 cm in the simulator's furniture) plus some of the object that the
#: camera does not see.
WALL_INSET = 0.015
#: Free space (metres) the pusher needs behind an object: its gap and its thickness.
PUSHER_ROOM = 0.02
#: Points along a push at which the moved box must be free of other boxes.
PUSH_CHECKS = 4
#: How far in front of an overhead part a slid-in object starts (metres), as the skill does.
ENTRY_MARGIN = 0.02
#: Vertical play between a slid-in object and the part above it.
HEADROOM = 0.006
#: A release more than this (metres) above where the object comes to rest is a drop; the
#: skill reports a fall beyond 5 cm, and a box's top can sit a little off the real surface.
DROP_LIMIT = 0.035
#: The bottom-centre must lie this far (metres) inside the footprint of what carries it.
BALANCE_MARGIN = 0.005


@dataclass(frozen=True)
class Hosts:
    """Which segments may enclose an object, from the scene's movability and types.

    ``walls`` (environment parts) may enclose an object's box without collision
    (a shelf's frame encloses its layers); ``hosts`` may take in an object
    lowered into them (possible containers); ``open_tops`` are known
    containers, into which an object released above the rim falls.
    """

    walls: np.ndarray
    hosts: np.ndarray
    open_tops: np.ndarray

    @classmethod
    def of(cls, scene: Scene, domain: Domain | None, movable: np.ndarray) -> Hosts:
        movable = np.asarray(movable, bool)
        if domain is None:
            return cls(~movable, ~movable, np.zeros(len(movable), bool))
        containers = may_contain(scene, domain)
        return cls(~movable, ~movable & containers, known_containers(scene, domain))


def settle(
    lo: np.ndarray,
    hi: np.ndarray,
    o: int,
    x: float,
    y: float,
    z: float,
    hosts: np.ndarray | None = None,
    open_tops: np.ndarray | None = None,
) -> tuple[float, int]:
    """Bottom height of object ``o`` dropped at (x, y) from height ``z``, and what carries it.

    The carrier is a segment index, or -1 for the floor.  ``hosts`` (S,) marks
    the segments an object may be lowered into (None: every segment);
    ``open_tops`` as for :class:`Hosts`.
    """
    half = (hi[o, :2] - lo[o, :2]) / 2.0
    f_lo, f_hi = np.array([x, y]) - half, np.array([x, y]) + half
    rest, carrier = 0.0, -1  # the floor
    for s in range(len(lo)):
        if s == o or np.isnan(lo[s, 0]):
            continue
        if not (np.all(f_lo < hi[s, :2]) and np.all(lo[s, :2] < f_hi)):
            continue
        inside = (
            (hosts is None or hosts[s]) and np.all(f_lo >= lo[s, :2]) and np.all(f_hi <= hi[s, :2])
        )
        falls_in = open_tops is not None and open_tops[s] and z >= lo[s, 2]
        if inside and (falls_in or lo[s, 2] <= z < hi[s, 2] - SNAP):
            height = lo[s, 2] + CONTAINER_FLOOR
        elif hi[s, 2] <= z + SNAP:
            height = hi[s, 2]
        else:
            continue
        if height > rest:
            rest, carrier = float(height), s
    return rest, carrier


def collides(
    lo: np.ndarray,
    hi: np.ndarray,
    o: int,
    walls: np.ndarray | None = None,
    clearance: float = OBJECT_CLEARANCE,
) -> bool:
    """Object ``o``'s box overlaps some other segment's box by more than the slack.

    ``walls`` (S,) marks the environment parts: only those may hold ``o``
    inside their box, and from every other segment (an object) ``o`` keeps
    ``clearance`` sideways.  None: every segment is a wall.
    """
    others = np.ones(len(lo), bool)
    others[o] = False
    others &= ~np.isnan(lo[:, 0])
    overlap = np.minimum(hi[o], hi[others]) - np.maximum(lo[o], lo[others])
    if not len(overlap):
        return False
    # An object in a container overlaps the container's whole box; only its walls
    # and floor would collide, so a box within a host's box, clear of its walls, is allowed.
    inset = np.array([WALL_INSET, WALL_INSET, -COLLISION_SLACK])
    within = np.all(lo[o] >= lo[others] + inset, axis=1) & np.all(
        hi[o][:2] <= hi[others][:, :2] - WALL_INSET, axis=1
    )
    side = np.full(len(overlap), COLLISION_SLACK)
    if walls is not None:
        within &= walls[others]
        side[~walls[others]] = -clearance
    hit = np.all(overlap[:, :2] > side[:, None], axis=1) & (overlap[:, 2] > COLLISION_SLACK)
    return bool((hit & ~within).any())


def placement_free(
    lo: np.ndarray, hi: np.ndarray, o: int, x: float, y: float, z: float, walls: np.ndarray | None
) -> bool:
    """Whether object ``o`` fits with its bottom-centre at (x, y, z).

    The spot must be free, and where something is right above it (a shelf
    layer, a cabinet top) the skill slides the object in from the robot's side
    at the target height: that corridor must be free too.
    """
    lo, hi = lo.copy(), hi.copy()
    size = hi[o] - lo[o]
    lo[o] = (x - size[0] / 2, y - size[1] / 2, z)
    hi[o] = (x + size[0] / 2, y + size[1] / 2, z + size[2])
    if collides(lo, hi, o, walls):
        return False
    others = np.ones(len(lo), bool)
    others[o] = False
    others &= ~np.isnan(lo[:, 0])
    footprint = np.all(lo[:, :2] < hi[o, :2], axis=1) & np.all(lo[o, :2] < hi[:, :2], axis=1)
    overhead = others & footprint & (lo[:, 2] >= hi[o, 2] - HEADROOM)
    if not overhead.any():
        return True
    # The corridor: from in front of the overhead part to the spot, at the spot's height.
    # Only objects block it (furniture it passes was already cleared by the spot test
    # and its boxes, a shelf frame's say, enclose the corridor without touching it).
    start = float(lo[overhead, 1].min()) - size[1] - ENTRY_MARGIN
    c_lo = np.array([lo[o, 0], min(start, lo[o, 1]), lo[o, 2]])
    c_hi = np.array([hi[o, 0], hi[o, 1], hi[o, 2] - HEADROOM])
    objects = others if walls is None else others & ~walls
    overlap = np.minimum(c_hi, hi[objects]) - np.maximum(lo[objects], c_lo)
    blocked = np.all(overlap[:, :2] > -OBJECT_CLEARANCE, axis=1) & (overlap[:, 2] > COLLISION_SLACK)
    return not bool(blocked.any())


def balanced(lo: np.ndarray, hi: np.ndarray, carrier: int, x: float, y: float) -> bool:
    """Whether a bottom-centre at (x, y) lies over ``carrier``'s footprint (the floor: always)."""
    if carrier < 0:
        return True
    m = BALANCE_MARGIN
    return bool(
        lo[carrier, 0] + m <= x <= hi[carrier, 0] - m
        and lo[carrier, 1] + m <= y <= hi[carrier, 1] - m
    )


def place(
    lo: np.ndarray, hi: np.ndarray, o: int, x: float, y: float, z: float, hosts: Hosts
) -> tuple[np.ndarray, np.ndarray] | None:
    """Where ``o``'s box comes to rest when released with its bottom-centre at (x, y, z).

    None where the placement cannot work (see the module docstring).  The
    skill puts the object where it is told, so the box is exact whatever a
    model predicts about the rest of the scene.
    """
    bottom, carrier = settle(lo, hi, o, x, y, z, hosts.hosts, hosts.open_tops)
    if z - bottom > DROP_LIMIT or not balanced(lo, hi, carrier, x, y):
        return None
    if not placement_free(lo, hi, o, x, y, max(z, bottom), hosts.walls):
        return None
    size = hi[o] - lo[o]
    new_lo = np.array([x - size[0] / 2, y - size[1] / 2, bottom])
    return new_lo, new_lo + size


def push_to(
    lo: np.ndarray, hi: np.ndarray, o: int, dx: float, dy: float, hosts: Hosts
) -> tuple[np.ndarray, np.ndarray] | None:
    """Where ``o``'s box ends after sliding by (dx, dy), or None where the push cannot work."""
    d = np.array([dx, dy, 0.0])
    length = float(np.linalg.norm(d))
    if length < 1e-6:
        return lo[o].copy(), hi[o].copy()
    lo, hi = lo.copy(), hi.copy()
    start_lo, start_hi = lo[o].copy(), hi[o].copy()
    lo[o], hi[o] = start_lo - d / length * PUSHER_ROOM, start_hi - d / length * PUSHER_ROOM
    if collides(lo, hi, o, hosts.walls, clearance=0.0):
        return None  # no room for the pusher
    for t in np.linspace(1.0 / PUSH_CHECKS, 1.0, PUSH_CHECKS):
        lo[o], hi[o] = start_lo + t * d, start_hi + t * d
        if collides(lo, hi, o, hosts.walls):
            return None
    x, y = (lo[o, :2] + hi[o, :2]) / 2.0
    bottom, carrier = settle(lo, hi, o, x, y, float(start_lo[2]), hosts.hosts, hosts.open_tops)
    if start_lo[2] - bottom > DROP_LIMIT or not balanced(lo, hi, carrier, x, y):
        return None
    return lo[o], hi[o]
