"""Whether a pick-and-place or a push can work, judged on segment boxes.

Both successors predict what a skill does, but physics decides whether it is
done at all: a carried object must get out from under a shelf layer without
shoving what stands in front of it, must fit where it is put (and through the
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
from neurosym.planner.free_space import CLEARANCE, MIN_POINTS, FreeSpace
from neurosym.planner.surfaces import SUPPORT_FRACTION, Surfaces
from neurosym.relations import others_mask, settle_batch
from neurosym.scene import Scene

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
#: Step (metres) by which a slide-in's start is searched toward the robot where the
#: furniture's points lie above a spot, and how far it is searched.
SLIDE_STEP = 0.01
MAX_SLIDE = 0.6
#: Height (metres) of the column above a spot in which furniture's points are looked for.
COLUMN = 1.5
#: A release more than this (metres) above where the object comes to rest is a drop; the
#: skill reports a fall beyond 5 cm, and a box's top can sit a little off the real surface.
DROP_LIMIT = 0.035
#: The bottom-centre must lie this far (metres) inside the footprint of what carries it.
BALANCE_MARGIN = 0.005
#: A release more than this (metres) below where the object comes to rest meets what
#: carries it on the way down.
RELEASE_SLACK = 0.005
#: An object's box whose bottom lies more than this (metres) above what carries it is
#: extended down to it (:func:`rested_boxes`).
REST_GAP = 0.01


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


def rested_boxes(lo: np.ndarray, hi: np.ndarray, movable: np.ndarray, hosts: Hosts) -> np.ndarray:
    """(S, 3) the box corners ``lo`` of one scene, each object's reaching down to what carries it.

    A camera that sees an object only from above (in a bin, behind another)
    gives a box as flat as its top face: carried elsewhere, such a box would
    slip past what the object hits.  Objects rest on something, so an object's
    bottom goes down to where it would settle (:func:`settle_batch`, released
    at its own bottom) when that lies more than :data:`REST_GAP` below it.
    """
    lo = np.array(lo, np.float64)
    o = np.flatnonzero(np.asarray(movable, bool) & np.isfinite(lo).all(axis=1))
    if not len(o):
        return lo
    centre = (lo[o] + hi[o]) / 2.0
    many_lo = np.repeat(lo[None], len(o), axis=0)
    many_hi = np.repeat(np.asarray(hi, np.float64)[None], len(o), axis=0)
    bottom, _ = settle_batch(
        many_lo, many_hi, o, centre[:, 0], centre[:, 1], lo[o, 2],
        hosts.hosts, hosts.open_tops, hosts.topless,
    )  # fmt: skip
    floating = bottom < lo[o, 2] - REST_GAP
    lo[o[floating], 2] = bottom[floating]
    return lo


def collides_batch(
    lo: np.ndarray,
    hi: np.ndarray,
    o: np.ndarray,
    walls: np.ndarray | None = None,
    clearance: float = OBJECT_CLEARANCE,
) -> np.ndarray:
    """(B,) ``o``'s box comes within ``clearance`` sideways of another segment's box.

    ``walls`` (S,) marks the environment parts: only those may hold ``o``
    inside their box.  None: every segment is a wall.
    """
    rows = np.arange(len(o))
    hits = _hits(lo[rows, o][:, None], hi[rows, o][:, None], lo, hi, walls, clearance)
    return np.any(hits & others_mask(lo, o), axis=1)


def _hits(
    lo_o: np.ndarray,
    hi_o: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    walls: np.ndarray | None,
    clearance: float,
) -> np.ndarray:
    """The moving box ``lo_o``/``hi_o`` collides with the boxes ``lo``/``hi`` (broadcast over
    their leading axes; ``walls`` along the last one, None: all walls)."""
    overlap = np.minimum(hi_o, hi) - np.maximum(lo_o, lo)
    # An object in a container overlaps the container's whole box; only its walls
    # and floor would collide, so a box within a host's box, clear of its walls, is allowed.
    inset = np.array([WALL_INSET, WALL_INSET, -COLLISION_SLACK])
    within = np.all(lo_o >= lo + inset, -1) & np.all(hi_o[..., :2] <= hi[..., :2] - WALL_INSET, -1)
    if walls is not None:
        within &= walls
    # A part's box, seen from one side, falls short of the part as an object's does: keep
    # the same gap sideways from both (a part that carries or encloses the box is exempt:
    # they do not overlap in height, or the box lies within).
    return _near(overlap, clearance) & ~within


def _near(overlap: np.ndarray, clearance: float) -> np.ndarray:
    """Boxes whose ``overlap`` (..., 3) comes within ``clearance`` sideways and overlaps in
    height."""
    return np.all(overlap[..., :2] > -clearance, -1) & (overlap[..., 2] > COLLISION_SLACK)


def path_collides_batch(
    lo: np.ndarray, hi: np.ndarray, o: np.ndarray, path: np.ndarray, walls: np.ndarray | None
) -> np.ndarray:
    """(B,) ``o``'s box, moved to any of the corners ``path`` (C, B, 3), collides
    (:func:`collides_batch`).

    Only the segments near the box swept along the whole path can be hit: the
    rest are left out before the stops are checked, which gives the same answer.
    """
    rows = np.arange(len(o))
    size = hi[rows, o] - lo[rows, o]
    sweep_lo, sweep_hi = path.min(axis=0), path.max(axis=0) + size
    near = _near(np.minimum(sweep_hi[:, None], hi) - np.maximum(sweep_lo[:, None], lo),
                 OBJECT_CLEARANCE)  # fmt: skip
    r, j = np.nonzero(near & others_mask(lo, o))
    stops_lo = path[:, r]
    hits = _hits(stops_lo, stops_lo + size[r], lo[r, j], hi[r, j],
                 None if walls is None else walls[j], OBJECT_CLEARANCE)  # fmt: skip
    blocked = np.zeros(len(o), bool)
    blocked[r[hits.any(axis=0)]] = True
    return blocked


def _moved(
    lo: np.ndarray, hi: np.ndarray, o: np.ndarray, new_lo: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Copies of the boxes with each row's object moved to ``new_lo`` (size kept)."""
    rows = np.arange(len(o))
    size = hi[rows, o] - lo[rows, o]
    lo, hi = lo.copy(), hi.copy()
    lo[rows, o], hi[rows, o] = new_lo, new_lo + size
    return lo, hi


#: A placement that comes this close (metres) sideways to another segment's box works on
#: the boxes, but the real objects may meet: a partial view sees an object's far sides
#: short, and the skill centres the real object at the target (benchmarks/RESULTS.md,
#: session 19, "How short the boxes are").  The search takes roomier ones first
#: (:attr:`Outcome.crowding`); ruling such placements out lost more plans than it saved.
ROOM = 0.03
#: Likewise, a footprint this close (metres) to its carrier's edge, or partly over a gap,
#: rests there on the boxes (its centre is over the carrier) but may tip off the real one.
EDGE_ROOM = 0.02

#: Why the boxes rule a skill out, as :class:`Outcome` codes index it (0: it works).
REASONS: tuple[str, ...] = (
    "",
    "occupied",  # the object's box would overlap another's
    "corridor",  # the slide-in path under an overhead part is blocked
    "slide_out",  # the way out from under an overhead part would shove another object
    "drop",  # released too far above where it comes to rest
    "overhang",  # its centre would not be over what carries it
    "no_surface",  # no seen surface carries it there (a gap, a cut-out, a recess)
    "pusher_room",  # no room for the pusher behind the object
    "path_blocked",  # something is in the way of the push
    "off_support",  # the push slides it off (or over the edge of) its support
    "tried",  # a closed loop already took this step from here (neurosym.planner.avoid)
)


@dataclass
class Outcome:
    """Per row of a batch: whether the skill works, why not, and the moved object's box.

    ``reason`` (B,) indexes :data:`REASONS`; ``lo``/``hi`` (B, 3) are where
    the object's box comes to rest and ``carrier`` (B,) the segment it rests
    on or in (-1: the floor), meaningful where ``works``; ``crowding`` (B,)
    says how little room a placement leaves (:func:`_crowding`; 0: enough).
    """

    reason: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    carrier: np.ndarray
    crowding: np.ndarray

    @property
    def works(self) -> np.ndarray:
        return self.reason == 0

    def take(self, rows: np.ndarray) -> Outcome:
        """The rows ``rows`` of the batch, in that order."""
        return Outcome(
            self.reason[rows], self.lo[rows], self.hi[rows], self.carrier[rows], self.crowding[rows]
        )


def _first_failure(*failures: tuple[str, np.ndarray]) -> np.ndarray:
    """(B,) the code of the first failing check per row, 0 where none fails."""
    reason = np.zeros(len(failures[0][1]), np.int8)
    for name, failed in reversed(failures):
        reason[failed] = REASONS.index(name)
    return reason


def _corridor(
    lo: np.ndarray, hi: np.ndarray, o: np.ndarray, free: FreeSpace | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Where ``o``, at its box, slides under what is right above it: (B,) covered, (B,)
    reachable, and the corridor's corners (B, 1, 3) from in front of the overhead part
    to the box.

    What is above is read from the boxes and, where ``free`` has the furniture's
    points, from those: a cabinet's top lies over the drawers inside it, although
    the cabinet's box reaches the floor.
    """
    rows = np.arange(len(o))
    size = hi[rows, o] - lo[rows, o]
    lo_o, hi_o = lo[rows, o], hi[rows, o]
    others = others_mask(lo, o)
    footprint = np.all(lo[..., :2] < hi_o[:, None, :2], -1) & np.all(
        lo_o[:, None, :2] < hi[..., :2], -1
    )
    overhead = others & footprint & (lo[..., 2] >= hi_o[:, None, 2] - HEADROOM)
    front = np.where(overhead, lo[..., 1], np.inf).min(axis=1) - size[:, 1]
    covered = overhead.any(axis=1)
    if free is not None:
        seen = _clear_of_points_above(free, lo_o, hi_o)
        under = seen < lo_o[:, 1]
        front = np.where(under, np.minimum(front, seen), front)
        covered |= under
    reachable = np.isfinite(front) | ~covered
    start = np.where(np.isfinite(front), front, lo_o[:, 1]) - ENTRY_MARGIN
    c_lo = np.stack([lo_o[:, 0], np.minimum(start, lo_o[:, 1]), lo_o[:, 2]], axis=1)[:, None]
    c_hi = np.stack([hi_o[:, 0], hi_o[:, 1], hi_o[:, 2] - HEADROOM], axis=1)[:, None]
    return covered, reachable, c_lo, c_hi


def _objects_in(
    lo: np.ndarray, hi: np.ndarray, o: np.ndarray, walls: np.ndarray | None,
    c_lo: np.ndarray, c_hi: np.ndarray, clearance: float,
) -> np.ndarray:  # fmt: skip
    """(B,) another object's box comes within ``clearance`` sideways of the corridor
    (c_lo, c_hi) of ``o`` (a negative clearance: overlaps it by more than that)."""
    others = others_mask(lo, o)
    objects = others if walls is None else others & ~walls[None]
    gap = np.minimum(c_hi, hi) - np.maximum(lo, c_lo)
    meets = np.all(gap[..., :2] > -clearance, -1) & (gap[..., 2] > COLLISION_SLACK)
    return np.any(meets & objects, axis=1)


def corridor_blocked_batch(
    lo: np.ndarray,
    hi: np.ndarray,
    o: np.ndarray,
    walls: np.ndarray | None,
    free: FreeSpace | None = None,
) -> np.ndarray:
    """(B,) ``o``, already at its spot, cannot slide in under what is right above it.

    Where something is right above the spot (a shelf layer, a cabinet top) the
    skill slides the object in from the robot's side at the target height;
    objects' boxes block that corridor, and so do furniture's points (its
    boxes, a shelf frame's say, enclose the corridor without touching it).
    """
    covered, reachable, c_lo, c_hi = _corridor(lo, hi, o, free)
    blocked = _objects_in(lo, hi, o, walls, c_lo, c_hi, OBJECT_CLEARANCE) | ~reachable
    if free is not None:
        blocked |= free.blocked(c_lo[:, 0], c_hi[:, 0])
    return blocked & covered


def slide_out_blocked_batch(
    lo: np.ndarray,
    hi: np.ndarray,
    o: np.ndarray,
    walls: np.ndarray | None,
    free: FreeSpace | None = None,
) -> np.ndarray:
    """(B,) picking ``o`` from under what is right above it would shove another object.

    The skill first slides such an object toward the robot, a centimetre up,
    until it is clear of the part above: an object standing in front of it on
    that way is pushed ahead of it, off the front of a board or a shelf layer.
    What stands beside it is not, so only boxes that overlap the way in front
    count, with no clearance (a centimetre's, as a placement keeps, turned
    neighbours a few millimetres aside into blockers and solved tasks into "no
    plan").  Furniture's points do not count either: they read a way as
    blocked where the skill gets out (tried in session 9).
    """
    covered, _, c_lo, c_hi = _corridor(lo, hi, o, free)
    c_hi = c_hi.copy()
    c_hi[:, 0, 1] = lo[np.arange(len(o)), o, 1]  # the way in front of the object
    return covered & _objects_in(lo, hi, o, walls, c_lo, c_hi, -COLLISION_SLACK)


def _clear_of_points_above(free: FreeSpace, lo_o: np.ndarray, hi_o: np.ndarray) -> np.ndarray:
    """(B,) the front (y) of the footprint moved toward the robot until no furniture point
    lies above it: its own front where none does, -inf where none is found within MAX_SLIDE.
    """
    # points_in widens a box by CLEARANCE: narrowed first, the column is the footprint
    c_lo = np.column_stack([lo_o[:, :2] + CLEARANCE, hi_o[:, 2]])
    c_hi = np.column_stack([hi_o[:, :2] - CLEARANCE, hi_o[:, 2] + COLUMN])
    out = lo_o[:, 1].copy()
    under = np.flatnonzero(free.blocked(c_lo, c_hi))
    if not len(under):  # the usual case, one lookup per spot
        return out
    shifts = np.arange(SLIDE_STEP, MAX_SLIDE + 1e-9, SLIDE_STEP)
    box_lo = np.repeat(c_lo[under, None], len(shifts), axis=1)
    box_hi = np.repeat(c_hi[under, None], len(shifts), axis=1)
    box_lo[..., 1] -= shifts
    box_hi[..., 1] -= shifts
    clear = ~free.blocked(box_lo.reshape(-1, 3), box_hi.reshape(-1, 3)).reshape(box_lo.shape[:2])
    first = np.argmax(clear, axis=1)
    found = clear[np.arange(len(under)), first]
    out[under] = np.where(found, out[under] - shifts[first], -np.inf)
    return out


def balanced_batch(
    lo: np.ndarray, hi: np.ndarray, carrier: np.ndarray, x: np.ndarray, y: np.ndarray
) -> np.ndarray:
    """(B,) a bottom-centre at (x, y) lies over the carrier's footprint (the floor: always)."""
    rows, c = np.arange(len(carrier)), np.maximum(carrier, 0)
    c_lo, c_hi = lo[rows, c] + BALANCE_MARGIN, hi[rows, c] - BALANCE_MARGIN
    over = (c_lo[:, 0] <= x) & (x <= c_hi[:, 0]) & (c_lo[:, 1] <= y) & (y <= c_hi[:, 1])
    return (carrier < 0) | over


def _coverage(
    lo: np.ndarray,
    hi: np.ndarray,
    o: np.ndarray,
    carrier: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    surfaces: Surfaces | None,
) -> np.ndarray:
    """(B,) the share of ``o``'s footprint at (x, y) over its carrier's seen surface
    (:meth:`Surfaces.coverage`; None: boxes only, all of it)."""
    if surfaces is None:
        return np.ones(len(o))
    rows = np.arange(len(o))
    half = (hi[rows, o, :2] - lo[rows, o, :2]) / 2.0
    return surfaces.coverage(lo, carrier, x, y, half)


def _no_surface(
    hi: np.ndarray,
    carrier: np.ndarray,
    bottom: np.ndarray,
    coverage: np.ndarray,
    fraction: np.ndarray | float = SUPPORT_FRACTION,
) -> np.ndarray:
    """(B,) the object would rest on its carrier's box top where no surface was seen: under
    more than ``1 - fraction`` of its footprint (``coverage``), or under its centre."""
    return _on_carrier_top(hi, carrier, bottom) & (coverage < fraction)


def _share(rest_share: np.ndarray | None, o: np.ndarray) -> np.ndarray | float:
    """Per row, the share of the object's footprint that must lie over seen surface."""
    return SUPPORT_FRACTION if rest_share is None else rest_share[o]


def _on_carrier_top(hi: np.ndarray, carrier: np.ndarray, bottom: np.ndarray) -> np.ndarray:
    """(B,) the object rests on its carrier's box top (not on the floor, not lowered into it)."""
    c = np.maximum(carrier, 0)
    return (carrier >= 0) & np.isclose(bottom, hi[np.arange(len(carrier)), c, 2])


def _crowding(
    lo: np.ndarray, hi: np.ndarray, o: np.ndarray, carrier: np.ndarray, hosts: Hosts,
    off_surface: np.ndarray,
) -> np.ndarray:  # fmt: skip
    """(B,) how little room ``o``, placed (its box in ``lo``/``hi``), leaves: 2 less than
    :data:`ROOM` to another segment; else 1 less than :data:`EDGE_ROOM` to its carrier's
    edge, or resting partly where no surface was seen (``off_surface``); else 0.

    Room to the neighbours ranks first: a way blocked by what a partial view
    missed is the commonest failure of found plans, and the search should not
    give that room up for room at an edge."""
    rows, c = np.arange(len(o)), np.maximum(carrier, 0)
    inner_lo, inner_hi = lo[rows, c, :2] + EDGE_ROOM, hi[rows, c, :2] - EDGE_ROOM
    within = np.all((lo[rows, o, :2] >= inner_lo) & (hi[rows, o, :2] <= inner_hi), axis=1)
    crowding = (((carrier >= 0) & ~within) | off_surface).astype(np.int8)
    crowding[collides_batch(lo, hi, o, hosts.walls, ROOM)] = 2
    return crowding


def place_batch(
    lo: np.ndarray,
    hi: np.ndarray,
    o: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    z: np.ndarray,
    hosts: Hosts,
    surfaces: Surfaces | None = None,
    free: FreeSpace | None = None,
    reach: np.ndarray | None = None,
    rest_share: np.ndarray | None = None,
) -> Outcome:
    """Per row, whether releasing ``o`` with its bottom-centre at (x, y, z) works, and where.

    The skill puts the object where it is told, so the box is exact whatever a
    model predicts about the rest of the scene.  ``surfaces`` and ``free``
    (the furniture's points) refine what the boxes allow; None: boxes only.
    ``reach`` (S, 2) widens each object's box along x and y on both sides
    where the camera may have missed part of it (:mod:`neurosym.planner.hidden_reach`):
    the skill centres the real object at the spot, so a placement must have
    room for that part too, and surface under it.  ``rest_share`` (S,) is the share
    of each object's footprint that must lie over seen surface (None:
    :data:`~neurosym.planner.surfaces.SUPPORT_FRACTION` for all).
    """
    rows = np.arange(len(o))
    bottom, carrier = settle_batch(lo, hi, o, x, y, z, hosts.hosts, hosts.open_tops, hosts.topless)
    size = hi[rows, o] - lo[rows, o]
    new_lo = np.stack([x - size[:, 0] / 2, y - size[:, 1] / 2, np.maximum(z, bottom)], axis=1)
    spot_lo, spot_hi = _moved(lo, hi, o, new_lo)
    if reach is not None:
        widen = np.zeros((len(o), 3))
        widen[:, :2] = reach[o]
        spot_lo[rows, o] -= widen
        spot_hi[rows, o] += widen
    occupied = collides_batch(spot_lo, spot_hi, o, hosts.walls)
    # Released below the top it would rest on, the object is lowered into what is there (a
    # flat object on the aimed support), and the skill stops short of its target.  (Into a
    # container the floor's height is assumed, not seen: no such test there.)
    occupied |= _on_carrier_top(hi, carrier, bottom) & (bottom > z + RELEASE_SLACK)
    if free is not None:
        occupied |= free.blocked(spot_lo[rows, o], spot_hi[rows, o])
    # What the camera may have missed of the object rests on the carrier too.
    coverage = _coverage(spot_lo, spot_hi, o, carrier, x, y, surfaces)
    reason = _first_failure(
        ("slide_out", slide_out_blocked_batch(lo, hi, o, hosts.walls, free)),
        ("occupied", occupied),
        ("corridor", corridor_blocked_batch(spot_lo, spot_hi, o, hosts.walls, free)),
        ("drop", z - bottom > DROP_LIMIT),
        ("overhang", ~balanced_batch(lo, hi, carrier, x, y)),
        ("no_surface", _no_surface(hi, carrier, bottom, coverage, _share(rest_share, o))),
    )
    new_lo[:, 2] = bottom
    off_surface = _no_surface(hi, carrier, bottom, coverage, fraction=1.0)
    crowding = _crowding(spot_lo, spot_hi, o, carrier, hosts, off_surface)
    return Outcome(reason, new_lo, new_lo + size, carrier, crowding)


def push_batch(
    lo: np.ndarray,
    hi: np.ndarray,
    o: np.ndarray,
    dx: np.ndarray,
    dy: np.ndarray,
    hosts: Hosts,
    surfaces: Surfaces | None = None,
    free: FreeSpace | None = None,
    rest_share: np.ndarray | None = None,
) -> Outcome:
    """Per row, whether sliding ``o`` by (dx, dy) works, and where its box ends.

    Along the way the box may not meet more furniture points (``free``) than
    it touched where it started: an object pushed away from a wall is free.
    The pusher's room behind the object is held to the same rule.  ``rest_share``
    as in :func:`place_batch`.
    """
    rows = np.arange(len(o))
    d = np.stack([dx, dy, np.zeros_like(dx)], axis=1)
    length = np.linalg.norm(d, axis=1)
    still = length < 1e-6
    u = d / np.where(still, 1.0, length)[:, None]
    start_lo = lo[rows, o]
    behind = start_lo - u * PUSHER_ROOM
    no_room = collides_batch(*_moved(lo, hi, o, behind), o, hosts.walls, 0.0)
    checks = max(1, int(np.ceil(length.max() / PUSH_STEP))) if len(o) else 1
    size = hi[rows, o] - start_lo
    path = start_lo[None] + np.linspace(1.0 / checks, 1.0, checks)[:, None, None] * d[None]
    blocked = path_collides_batch(lo, hi, o, path, hosts.walls)
    if free is not None:
        touched = free.points_in(start_lo, start_lo + size)
        no_room |= free.points_in(behind, behind + size) >= touched + MIN_POINTS
        stops = path.reshape(-1, 3)
        met = free.points_in(stops, stops + np.tile(size, (checks, 1))).reshape(checks, -1)
        blocked |= np.any(met >= touched + MIN_POINTS, axis=0)
    end_lo, end_hi = _moved(lo, hi, o, start_lo + d)
    x, y = ((end_lo[rows, o] + end_hi[rows, o]) / 2.0)[:, :2].T
    bottom, carrier = settle_batch(
        end_lo, end_hi, o, x, y, start_lo[:, 2], hosts.hosts, hosts.open_tops, hosts.topless
    )
    off = (start_lo[:, 2] - bottom > DROP_LIMIT) | ~balanced_batch(lo, hi, carrier, x, y)
    coverage = _coverage(lo, hi, o, carrier, x, y, surfaces)
    reason = _first_failure(
        ("pusher_room", no_room),
        ("path_blocked", blocked),
        ("off_support", off),
        ("no_surface", _no_surface(hi, carrier, bottom, coverage, _share(rest_share, o))),
    )
    reason[still] = 0
    return Outcome(reason, end_lo[rows, o], end_hi[rows, o], carrier, np.zeros(len(o), np.int8))
