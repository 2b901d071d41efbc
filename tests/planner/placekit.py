"""The placement rules (:mod:`neurosym.planner.placement`) for one candidate, for tests.

The planner only calls the batched rules; these wrap them with B = 1 so that
a test can state one placement and its outcome.
"""

from __future__ import annotations

import numpy as np

from neurosym.planner.placement import (
    OBJECT_CLEARANCE,
    Hosts,
    balanced_batch,
    collides_batch,
    place_batch,
    placement_free_batch,
    push_batch,
    settle_batch,
)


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
    """:func:`placement_free_batch` for one placement."""
    return bool(placement_free_batch(lo[None], hi[None], np.array([o]), *_one(x, y, z), walls)[0])


def balanced(lo: np.ndarray, hi: np.ndarray, carrier: int, x: float, y: float) -> bool:
    """:func:`balanced_batch` for one bottom-centre."""
    return bool(balanced_batch(lo[None], hi[None], np.array([carrier]), *_one(x, y))[0])


def place(
    lo: np.ndarray, hi: np.ndarray, o: int, x: float, y: float, z: float, hosts: Hosts
) -> tuple[np.ndarray, np.ndarray] | None:
    """Where ``o``'s box comes to rest when released at (x, y, z); None where it cannot work."""
    works, new_lo, new_hi = place_batch(lo[None], hi[None], np.array([o]), *_one(x, y, z), hosts)
    return (new_lo[0], new_hi[0]) if works[0] else None


def push_to(
    lo: np.ndarray, hi: np.ndarray, o: int, dx: float, dy: float, hosts: Hosts
) -> tuple[np.ndarray, np.ndarray] | None:
    """Where ``o``'s box ends after sliding by (dx, dy); None where the push cannot work."""
    works, new_lo, new_hi = push_batch(lo[None], hi[None], np.array([o]), *_one(dx, dy), hosts)
    return (new_lo[0], new_hi[0]) if works[0] else None
