"""Whether a pick-and-place or a push can work, judged on segment boxes.

Both successors predict what a skill does, but physics decides whether it is
done at all: a carried object must fit where it is put (and through the
slide-in corridor under a shelf layer), must be released close to where it
comes to rest, and must come to rest with its centre over what carries it; a
pushed object needs room for the pusher behind it, a free way, and must stay
on its support.  A skill that breaks one of these fails in the simulator
(the skill reports "blocked", "no room" or "fell") whatever a model says, so
the planner rules it out from the boxes before trusting a prediction.

Each rule is written once, over a batch: ``lo``/``hi`` are (B, S, 3), one
state per candidate, ``o`` and the parameters (B,), because a search judges a
few hundred candidates per expansion.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from neurosym.lang.domain import Domain
from neurosym.planner.containers import frames, known_containers, may_contain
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
#: Largest step (metres) between the points along a push at which the moved box must be
#: free of other boxes: thinner than any object the simulator makes.
PUSH_STEP = 0.01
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
    containers, into which an object released above the rim falls; nothing
    rests on the box top of ``topless`` parts (frames).
    """

    walls: np.ndarray
    hosts: np.ndarray
    open_tops: np.ndarray
    topless: np.ndarray | None = None

    @classmethod
    def of(cls, scene: Scene, domain: Domain | None, movable: np.ndarray) -> Hosts:
        movable = np.asarray(movable, bool)
        if domain is None:
            return cls(~movable, ~movable, np.zeros(len(movable), bool))
        containers = may_contain(scene, domain)
        return cls(
            ~movable,
            ~movable & containers,
            known_containers(scene, domain),
            frames(scene, domain),
        )


def _others(lo: np.ndarray, o: np.ndarray) -> np.ndarray:
    """(B, S): the observed segments other than each row's object."""
    mask = ~np.isnan(lo[..., 0])
    mask[np.arange(len(o)), o] = False
    return mask


def settle_batch(
    lo: np.ndarray,
    hi: np.ndarray,
    o: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    z: np.ndarray,
    hosts: np.ndarray | None = None,
    open_tops: np.ndarray | None = None,
    topless: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Per row: the bottom height of ``o`` dropped at (x, y) from ``z``, and its carrier.

    The carrier is a segment index, or -1 for the floor.  ``hosts`` (S,) marks
    the segments an object may be lowered into (None: every segment);
    ``open_tops`` and ``topless`` as for :class:`Hosts`.
    """
    rows = np.arange(len(o))
    half = (hi[rows, o, :2] - lo[rows, o, :2]) / 2.0
    centre = np.stack([x, y], axis=1)
    f_lo, f_hi = (centre - half)[:, None], (centre + half)[:, None]
    over = np.all(f_lo < hi[..., :2], -1) & np.all(lo[..., :2] < f_hi, -1) & _others(lo, o)
    inside = np.all(f_lo >= lo[..., :2], -1) & np.all(f_hi <= hi[..., :2], -1)
    if hosts is not None:
        inside &= hosts[None]
    zc = z[:, None]
    lowered = (lo[..., 2] <= zc) & (zc < hi[..., 2] - SNAP)
    if open_tops is not None:
        lowered |= open_tops[None] & (zc >= lo[..., 2])
    into = inside & lowered
    on_top = hi[..., 2] <= zc + SNAP
    if topless is not None:
        on_top &= ~topless[None]
    height = np.where(into, lo[..., 2] + CONTAINER_FLOOR, np.where(on_top, hi[..., 2], -np.inf))
    height = np.where(over, height, -np.inf)
    best = np.argmax(height, axis=1)
    top = height[rows, best]
    carried = top > 0.0
    return np.where(carried, top, 0.0), np.where(carried, best, -1)


def collides_batch(
    lo: np.ndarray,
    hi: np.ndarray,
    o: np.ndarray,
    walls: np.ndarray | None = None,
    clearance: float = OBJECT_CLEARANCE,
) -> np.ndarray:
    """(B,) ``o``'s box overlaps some other segment's box by more than the slack.

    ``walls`` (S,) marks the environment parts: only those may hold ``o``
    inside their box, and from every other segment (an object) ``o`` keeps
    ``clearance`` sideways.  None: every segment is a wall.
    """
    rows = np.arange(len(o))
    lo_o, hi_o = lo[rows, o][:, None], hi[rows, o][:, None]
    overlap = np.minimum(hi_o, hi) - np.maximum(lo_o, lo)
    # An object in a container overlaps the container's whole box; only its walls
    # and floor would collide, so a box within a host's box, clear of its walls, is allowed.
    inset = np.array([WALL_INSET, WALL_INSET, -COLLISION_SLACK])
    within = np.all(lo_o >= lo + inset, -1) & np.all(hi_o[..., :2] <= hi[..., :2] - WALL_INSET, -1)
    side = np.full(lo.shape[1], COLLISION_SLACK)
    if walls is not None:
        within &= walls[None]
        side = np.where(walls, COLLISION_SLACK, -clearance)
    hit = np.all(overlap[..., :2] > side[None, :, None], -1) & (overlap[..., 2] > COLLISION_SLACK)
    return np.any(hit & ~within & _others(lo, o), axis=1)


def _moved(
    lo: np.ndarray, hi: np.ndarray, o: np.ndarray, new_lo: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Copies of the boxes with each row's object moved to ``new_lo`` (size kept)."""
    rows = np.arange(len(o))
    size = hi[rows, o] - lo[rows, o]
    lo, hi = lo.copy(), hi.copy()
    lo[rows, o], hi[rows, o] = new_lo, new_lo + size
    return lo, hi


def placement_free_batch(
    lo: np.ndarray,
    hi: np.ndarray,
    o: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    z: np.ndarray,
    walls: np.ndarray | None,
) -> np.ndarray:
    """(B,) ``o`` fits with its bottom-centre at (x, y, z).

    The spot must be free, and where something is right above it (a shelf
    layer, a cabinet top) the skill slides the object in from the robot's side
    at the target height: that corridor must be free too.
    """
    rows = np.arange(len(o))
    size = hi[rows, o] - lo[rows, o]
    lo, hi = _moved(lo, hi, o, np.stack([x - size[:, 0] / 2, y - size[:, 1] / 2, z], axis=1))
    free = ~collides_batch(lo, hi, o, walls)
    lo_o, hi_o = lo[rows, o], hi[rows, o]
    others = _others(lo, o)
    footprint = np.all(lo[..., :2] < hi_o[:, None, :2], -1) & np.all(
        lo_o[:, None, :2] < hi[..., :2], -1
    )
    overhead = others & footprint & (lo[..., 2] >= hi_o[:, None, 2] - HEADROOM)
    # The corridor: from in front of the overhead part to the spot, at the spot's height.
    # Only objects block it (furniture it passes was already cleared by the spot test
    # and its boxes, a shelf frame's say, enclose the corridor without touching it).
    start = np.where(overhead, lo[..., 1], np.inf).min(axis=1) - size[:, 1] - ENTRY_MARGIN
    c_lo = np.stack([lo_o[:, 0], np.minimum(start, lo_o[:, 1]), lo_o[:, 2]], axis=1)[:, None]
    c_hi = np.stack([hi_o[:, 0], hi_o[:, 1], hi_o[:, 2] - HEADROOM], axis=1)[:, None]
    objects = others if walls is None else others & ~walls[None]
    gap = np.minimum(c_hi, hi) - np.maximum(lo, c_lo)
    blocked = np.all(gap[..., :2] > -OBJECT_CLEARANCE, -1) & (gap[..., 2] > COLLISION_SLACK)
    return free & ~(np.any(blocked & objects, axis=1) & overhead.any(axis=1))


def balanced_batch(
    lo: np.ndarray, hi: np.ndarray, carrier: np.ndarray, x: np.ndarray, y: np.ndarray
) -> np.ndarray:
    """(B,) a bottom-centre at (x, y) lies over the carrier's footprint (the floor: always)."""
    rows, c = np.arange(len(carrier)), np.maximum(carrier, 0)
    c_lo, c_hi = lo[rows, c] + BALANCE_MARGIN, hi[rows, c] - BALANCE_MARGIN
    over = (c_lo[:, 0] <= x) & (x <= c_hi[:, 0]) & (c_lo[:, 1] <= y) & (y <= c_hi[:, 1])
    return (carrier < 0) | over


def place_batch(
    lo: np.ndarray,
    hi: np.ndarray,
    o: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    z: np.ndarray,
    hosts: Hosts,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per row, whether releasing ``o`` at (x, y, z) works, and where its box comes to rest.

    The skill puts the object where it is told, so the box is exact whatever a
    model predicts about the rest of the scene.
    """
    rows = np.arange(len(o))
    bottom, carrier = settle_batch(lo, hi, o, x, y, z, hosts.hosts, hosts.open_tops, hosts.topless)
    works = (z - bottom <= DROP_LIMIT) & balanced_batch(lo, hi, carrier, x, y)
    works &= placement_free_batch(lo, hi, o, x, y, np.maximum(z, bottom), hosts.walls)
    size = hi[rows, o] - lo[rows, o]
    new_lo = np.stack([x - size[:, 0] / 2, y - size[:, 1] / 2, bottom], axis=1)
    return works, new_lo, new_lo + size


def push_batch(
    lo: np.ndarray, hi: np.ndarray, o: np.ndarray, dx: np.ndarray, dy: np.ndarray, hosts: Hosts
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per row, whether sliding ``o`` by (dx, dy) works, and where its box ends."""
    rows = np.arange(len(o))
    d = np.stack([dx, dy, np.zeros_like(dx)], axis=1)
    length = np.linalg.norm(d, axis=1)
    still = length < 1e-6
    u = d / np.where(still, 1.0, length)[:, None]
    start_lo = lo[rows, o]
    works = ~collides_batch(*_moved(lo, hi, o, start_lo - u * PUSHER_ROOM), o, hosts.walls, 0.0)
    checks = max(1, int(np.ceil(length.max() / PUSH_STEP)))
    for t in np.linspace(1.0 / checks, 1.0, checks):
        works &= ~collides_batch(*_moved(lo, hi, o, start_lo + t * d), o, hosts.walls)
    end_lo, end_hi = _moved(lo, hi, o, start_lo + d)
    x, y = ((end_lo[rows, o] + end_hi[rows, o]) / 2.0)[:, :2].T
    bottom, carrier = settle_batch(
        end_lo, end_hi, o, x, y, start_lo[:, 2], hosts.hosts, hosts.open_tops, hosts.topless
    )
    works &= (start_lo[:, 2] - bottom <= DROP_LIMIT) & balanced_batch(lo, hi, carrier, x, y)
    return works | still, end_lo[rows, o], end_hi[rows, o]
