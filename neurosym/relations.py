"""Geometric grounding of DESIGN.md's relations on axis-aligned boxes.

This is the single definition of what a relation *means*: simulator labels,
the geometric oracle successor, ``neurosym check --grounding geometric`` and the
tests all go through :func:`relation_tensor`.  Every threshold is a named
constant here, and each has a test at its edge.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Surfaces closer than this (metres) are in contact.
CONTACT_TOLERANCE = 0.005
#: Footprint slack (metres) for ``inside``: a box may poke this far out of its container.
INSIDE_TOLERANCE = 0.005
#: left/right/front/behind need the offset to point mainly along their axis:
#: ``abs(d.axis) >= DIRECTION_COSINE * norm(d.xy)``, i.e. within 60 degrees.
DIRECTION_COSINE = math.cos(math.radians(60.0))

#: The base relations, in the order the classifier heads use unless a domain says otherwise.
RELATIONS: tuple[str, ...] = (
    "left",
    "right",
    "front",
    "behind",
    "above",
    "below",
    "contact",
    "inside",
)


@dataclass(frozen=True)
class Boxes:
    """Axis-aligned boxes of S segments: lower and upper corners, (S, 3) each."""

    lo: np.ndarray
    hi: np.ndarray

    @property
    def centre(self) -> np.ndarray:
        return (self.lo + self.hi) / 2.0

    def __len__(self) -> int:
        return int(self.lo.shape[0])


def boxes_from_points(points: np.ndarray, segment: np.ndarray, num_segments: int) -> Boxes:
    """Boxes of each segment's points; a segment without points gets NaN corners."""
    lo = np.full((num_segments, 3), np.nan)
    hi = np.full((num_segments, 3), np.nan)
    for i in range(num_segments):
        pts = points[segment == i]
        if len(pts):
            lo[i] = pts.min(axis=0)
            hi[i] = pts.max(axis=0)
    return Boxes(lo, hi)


def box_gap(boxes: Boxes) -> np.ndarray:
    """Euclidean distance between every pair of boxes, 0 where they overlap: (..., S, S)."""
    lo, hi = boxes.lo, boxes.hi
    ahead = lo[..., None, :, :] - hi[..., :, None, :]  # b starts after a ends
    behind = lo[..., :, None, :] - hi[..., None, :, :]  # a starts after b ends
    sep = np.maximum(0.0, np.maximum(ahead, behind))
    return np.linalg.norm(sep, axis=-1)


def _strict_overlap(lo: np.ndarray, hi: np.ndarray, axes: slice) -> np.ndarray:
    """(..., S, S): the boxes' open intervals overlap on every axis in ``axes``."""
    a_lo, a_hi = lo[..., :, None, axes], hi[..., :, None, axes]
    b_lo, b_hi = lo[..., None, :, axes], hi[..., None, :, axes]
    return np.all((a_lo < b_hi) & (b_lo < a_hi), axis=-1)


def relation_tensor(
    boxes: Boxes,
    contact: np.ndarray | None = None,
    relations: tuple[str, ...] = RELATIONS,
) -> np.ndarray:
    """All ordered-pair relations as a boolean (S, S, R) tensor, ``[a, b, r] = r(a, b)``.

    ``contact`` overrides the box-gap contact test with a better one where it
    exists (the physics engine's closest points in simulation).  Pairs
    involving a segment with NaN corners (unobserved) are all false, and so
    is every relation of a segment with itself.  Boxes with leading batch
    dimensions, (..., S, 3), give (..., S, S, R): a planner grounds a whole
    batch of predicted states in one call.
    """
    lo, hi = np.asarray(boxes.lo, float), np.asarray(boxes.hi, float)
    c = (lo + hi) / 2.0
    n = lo.shape[-2]
    valid = ~(np.isnan(lo).any(axis=-1) | np.isnan(hi).any(axis=-1))
    lo = np.where(valid[..., None], lo, 0.0)
    hi = np.where(valid[..., None], hi, 0.0)
    c = np.where(valid[..., None], c, 0.0)
    d = c[..., :, None, :] - c[..., None, :, :]  # d[a, b] = c_a - c_b
    dxy = np.linalg.norm(d[..., :2], axis=-1)

    if contact is None:
        touching = box_gap(Boxes(lo, hi)) <= CONTACT_TOLERANCE
    else:
        touching = np.asarray(contact, bool).copy()
    footprint = _strict_overlap(lo, hi, slice(0, 2))
    z_overlap = _strict_overlap(lo, hi, slice(2, 3))

    ca, cb = c[..., :, None, :], c[..., None, :, :]
    lo_a, lo_b = lo[..., :, None, :], lo[..., None, :, :]
    hi_a, hi_b = hi[..., :, None, :], hi[..., None, :, :]

    above = (ca[..., 2] > hi_b[..., 2]) & (lo_a[..., 2] > cb[..., 2]) & footprint
    below = (ca[..., 2] < lo_b[..., 2]) & (hi_a[..., 2] < cb[..., 2]) & footprint
    tol = INSIDE_TOLERANCE
    inside = (
        np.all(lo_a[..., :2] >= lo_b[..., :2] - tol, axis=-1)
        & np.all(hi_a[..., :2] <= hi_b[..., :2] + tol, axis=-1)
        & (lo_a[..., 2] >= lo_b[..., 2] - tol)
        & (ca[..., 2] < hi_b[..., 2])
    )

    eye = np.eye(n, dtype=bool)
    pair_ok = valid[..., :, None] & valid[..., None, :] & ~eye
    touching = touching & pair_ok
    # s carries x: x rests on s or sits in it.
    carries = (touching & (above | inside) & pair_ok).astype(np.int32)  # carries[x, s]
    share_support = (carries @ np.swapaxes(carries, -1, -2)) > 0
    side_ok = z_overlap | share_support

    def lateral(axis: int, sign: float) -> np.ndarray:
        if sign < 0:  # a lies on the negative side of b
            beyond = (ca[..., axis] < lo_b[..., axis]) & (hi_a[..., axis] < cb[..., axis])
        else:
            beyond = (ca[..., axis] > hi_b[..., axis]) & (lo_a[..., axis] > cb[..., axis])
        mainly = np.abs(d[..., axis]) >= DIRECTION_COSINE * dxy
        return beyond & mainly & side_ok

    table = {
        "left": lambda: lateral(0, -1.0),
        "right": lambda: lateral(0, +1.0),
        "front": lambda: lateral(1, -1.0),
        "behind": lambda: lateral(1, +1.0),
        "above": lambda: above,
        "below": lambda: below,
        "contact": lambda: touching,
        "inside": lambda: inside,
    }
    unknown = [r for r in relations if r not in table]
    if unknown:
        raise ValueError(f"no geometric definition for relation(s) {unknown}")
    out = np.stack([table[r]() for r in relations], axis=-1)
    return out & pair_ok[..., None]


#: A placement target counts as resting on a segment whose top is this close below it.
SUPPORT_SNAP = 0.03


def support_under(lo: np.ndarray, hi: np.ndarray, target: int, x: float, y: float, z: float) -> int:
    """The segment a bottom-centre released at (x, y, z) would rest on or in; -1 for the floor.

    This is how an action's support is named when its parameters were not
    aimed at one (uniform samples): the collector labels its data with it and
    the sampling planners use it, so the model sees the same convention.
    """
    best, best_top = -1, -np.inf
    for s in range(len(lo)):
        if s == target or np.isnan(lo[s, 0]):
            continue
        if not (lo[s, 0] <= x <= hi[s, 0] and lo[s, 1] <= y <= hi[s, 1]):
            continue
        top = hi[s, 2] if hi[s, 2] <= z + SUPPORT_SNAP else lo[s, 2]
        if top <= z + SUPPORT_SNAP and top > best_top:
            best, best_top = s, top
    return best
