"""The placement rules (:mod:`neurosym.planner.placement`) for one candidate, for tests.

The planner only calls the batched rules; these wrap them with B = 1 so that
a test can state one placement and its outcome.
"""

from __future__ import annotations

import numpy as np

from neurosym.planner.placement import (
    OBJECT_CLEARANCE,
    REASONS,
    Hosts,
    _moved,
    balanced_batch,
    collides_batch,
    corridor_blocked_batch,
    place_batch,
    push_batch,
)
from neurosym.planner.surfaces import Surfaces
from neurosym.relations import settle_batch


def _one(*values: float) -> list[np.ndarray]:
    return [np.array([v], dtype=float) for v in values]


def settle(
    lo: np.ndarray,
    hi: np.ndarray,
    o: int,
    x: float,
    y: float,
    z: float,
    hosts: np.ndarray | None = None,
    open_tops: np.ndarray | None = None,
    topless: np.ndarray | None = None,
) -> tuple[float, int]:
    """:func:`settle_batch` for one object: its resting height and carrier (-1: the floor)."""
    o_, x_, y_, z_ = np.array([o]), *_one(x, y, z)
    bottom, carrier = settle_batch(lo[None], hi[None], o_, x_, y_, z_, hosts, open_tops, topless)
    return float(bottom[0]), int(carrier[0])


def collides(
    lo: np.ndarray,
    hi: np.ndarray,
    o: int,
    walls: np.ndarray | None = None,
    clearance: float = OBJECT_CLEARANCE,
) -> bool:
    """:func:`collides_batch` for one state."""
    return bool(collides_batch(lo[None], hi[None], np.array([o]), walls, clearance)[0])


def placement_free(
    lo: np.ndarray, hi: np.ndarray, o: int, x: float, y: float, z: float, walls: np.ndarray | None
) -> bool:
    """The spot is free and so is the slide-in corridor to it, for one placement."""
    o_ = np.array([o])
    size = hi[o] - lo[o]
    spot = np.array([[x - size[0] / 2, y - size[1] / 2, z]])
    s_lo, s_hi = _moved(lo[None], hi[None], o_, spot)
    blocked = corridor_blocked_batch(s_lo, s_hi, o_, walls)[0]
    return not (collides_batch(s_lo, s_hi, o_, walls)[0] or blocked)


def balanced(lo: np.ndarray, hi: np.ndarray, carrier: int, x: float, y: float) -> bool:
    """:func:`balanced_batch` for one bottom-centre."""
    return bool(balanced_batch(lo[None], hi[None], np.array([carrier]), *_one(x, y))[0])


def place_outcome(
    lo: np.ndarray,
    hi: np.ndarray,
    o: int,
    x: float,
    y: float,
    z: float,
    hosts: Hosts,
    surfaces: Surfaces | None = None,
) -> tuple[tuple[np.ndarray, np.ndarray] | None, str]:
    """Where ``o``'s box rests when released at (x, y, z) (None: it cannot work), and why not."""
    out = place_batch(lo[None], hi[None], np.array([o]), *_one(x, y, z), hosts, surfaces)
    box = (out.lo[0], out.hi[0]) if out.works[0] else None
    return box, REASONS[int(out.reason[0])]


def place(lo, hi, o, x, y, z, hosts, surfaces=None) -> tuple[np.ndarray, np.ndarray] | None:
    """:func:`place_outcome`'s box."""
    return place_outcome(lo, hi, o, x, y, z, hosts, surfaces)[0]


def place_reason(lo, hi, o, x, y, z, hosts, surfaces=None) -> str:
    """:func:`place_outcome`'s reason ("" where the placement works)."""
    return place_outcome(lo, hi, o, x, y, z, hosts, surfaces)[1]


def push_to(
    lo: np.ndarray, hi: np.ndarray, o: int, dx: float, dy: float, hosts: Hosts
) -> tuple[np.ndarray, np.ndarray] | None:
    """Where ``o``'s box ends after sliding by (dx, dy); None where the push cannot work."""
    out = push_batch(lo[None], hi[None], np.array([o]), *_one(dx, dy), hosts)
    return (out.lo[0], out.hi[0]) if out.works[0] else None
