"""Geometric grounding of the relations (docs/formats.md) on axis-aligned boxes.

This is the single definition of what a relation *means*: simulator labels,
the geometric oracle successor, ``neurosym check --grounding geometric`` and the
tests all go through :func:`relation_tensor`.  Every threshold is a named
constant here, and each has a test at its edge.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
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

#: r(a, b) holds exactly when CONVERSE[r](b, a) does (contact is its own converse; inside has
#: none): reports state each such fact once.
CONVERSE = {
    "left": "right",
    "right": "left",
    "front": "behind",
    "behind": "front",
    "above": "below",
    "below": "above",
    "contact": "contact",
}


def one_direction(facts: Iterable[tuple[str, str, str]]) -> list[tuple[str, str, str]]:
    """``(relation, a, b)`` facts with each pair's converse dropped where both are listed.

    Of ``left(a, b)`` and ``right(b, a)`` the one whose relation comes first in
    :data:`CONVERSE` stays; of ``contact(a, b)`` and ``contact(b, a)`` the first listed.
    """
    listed = list(dict.fromkeys(facts))
    present = set(listed)
    rank = {r: k for k, r in enumerate(CONVERSE)}
    kept, dropped = [], set()
    for fact in listed:
        r, a, b = fact
        mirror = (CONVERSE.get(r, ""), b, a)
        if fact in dropped:
            continue
        if mirror in present and mirror != fact and rank.get(mirror[0], 99) < rank.get(r, 99):
            continue
        kept.append(fact)
        dropped.add(mirror)
    return kept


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
    return gap_between(lo[..., :, None, :], hi[..., :, None, :], lo[..., None, :, :],
                       hi[..., None, :, :])  # fmt: skip


def gap_between(
    a_lo: np.ndarray, a_hi: np.ndarray, b_lo: np.ndarray, b_hi: np.ndarray
) -> np.ndarray:
    """Euclidean distance between boxes a and b (corners (..., 3), broadcast), 0 where they
    overlap."""
    ahead = b_lo - a_hi  # b starts after a ends
    behind = a_lo - b_hi  # a starts after b ends
    sep = np.maximum(0.0, np.maximum(ahead, behind))
    return np.linalg.norm(sep, axis=-1)


def _strict_overlap(lo: np.ndarray, hi: np.ndarray, axes: slice) -> np.ndarray:
    """(..., S, S): the boxes' open intervals overlap on every axis in ``axes``."""
    a_lo, a_hi = lo[..., :, None, axes], hi[..., :, None, axes]
    b_lo, b_hi = lo[..., None, :, axes], hi[..., None, :, axes]
    return np.all((a_lo < b_hi) & (b_lo < a_hi), axis=-1)


#: The relations of where a lies beside b, by (horizontal axis, side of b): left is a's
#: centre on the lower x side.
LATERAL = {"left": (0, -1.0), "right": (0, 1.0), "front": (1, -1.0), "behind": (1, 1.0)}


def lateral_offsets(
    lo: np.ndarray, hi: np.ndarray, relations: tuple[str, ...], margin: float = 0.0
) -> np.ndarray:
    """(..., S, S, L) whether a lies beside b as each of ``relations`` (of :data:`LATERAL`)
    says, with a's box moved by up to ``margin`` (metres) along each horizontal axis.

    Beside is the offset part of left/right/front/behind: a's centre past b's side
    and a's side past b's centre, the centres' offset mainly along the axis
    (:data:`DIRECTION_COSINE`).  :func:`relation_tensor` adds that the two stand
    at one height or share a support; a planner asks for a margin on a predicted
    state, where a placed object lands a centimetre or two from its aim and a box
    seen from one side lacks its back.
    """
    c = (lo + hi) / 2.0
    d = c[..., :, None, :] - c[..., None, :, :]  # d[a, b] = c_a - c_b
    ca, cb = c[..., :, None, :], c[..., None, :, :]
    lo_a, lo_b = lo[..., :, None, :], lo[..., None, :, :]
    hi_a, hi_b = hi[..., :, None, :], hi[..., None, :, :]
    out = []
    for r in relations:
        axis, sign = LATERAL[r]
        m = margin
        if sign < 0:  # a lies on the negative side of b
            beyond = (ca[..., axis] + m < lo_b[..., axis]) & (hi_a[..., axis] + m < cb[..., axis])
        else:
            beyond = (ca[..., axis] - m > hi_b[..., axis]) & (lo_a[..., axis] - m > cb[..., axis])
        # The offset's worst shift: m less along the axis, m more across it.
        along, across = np.abs(d[..., axis]) - m, np.abs(d[..., 1 - axis]) + m
        out.append(beyond & (along >= DIRECTION_COSINE * np.hypot(along, across)))
    return np.stack(out, axis=-1)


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

    asked = tuple(r for r in LATERAL if r in relations)
    beside = {}
    if asked:
        offsets = np.moveaxis(lateral_offsets(lo, hi, asked), -1, 0)
        beside = dict(zip(asked, offsets, strict=True))

    table = {
        "left": lambda: beside["left"] & side_ok,
        "right": lambda: beside["right"] & side_ok,
        "front": lambda: beside["front"] & side_ok,
        "behind": lambda: beside["behind"] & side_ok,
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


#: A release this far (metres) below a surface's top still lands on it: the one snap for
#: naming a placement's support (the collector's labels, the planners and the oracle).
SUPPORT_SNAP = 0.02
#: Thickness assumed for a container's floor when an object is lowered into it.
CONTAINER_FLOOR = 0.01


def others_mask(lo: np.ndarray, o: np.ndarray) -> np.ndarray:
    """(B, S): the segments with a box other than each row's object ``o`` (B,)."""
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
    """Per row: the bottom height of ``o`` released at (x, y) from ``z``, and what carries it.

    This is the one rule for a placement's support.  ``lo``/``hi`` are
    (B, S, 3), one state per row, ``o`` and the parameters (B,).  The object
    comes to rest on the highest top under its footprint that is at most
    :data:`SUPPORT_SNAP` above the release, or on the floor of a segment it
    is lowered into.  The carrier is a segment index, or -1 for the floor.
    ``hosts`` (S,) marks the segments an object may be lowered into (None:
    every segment), ``open_tops`` the known containers, into which an object
    released above the rim falls, and ``topless`` the parts with nothing to
    rest on at their box top (frames).
    """
    rows = np.arange(len(o))
    half = (hi[rows, o, :2] - lo[rows, o, :2]) / 2.0
    centre = np.stack([x, y], axis=1)
    f_lo, f_hi = (centre - half)[:, None], (centre + half)[:, None]
    over = np.all(f_lo < hi[..., :2], -1) & np.all(lo[..., :2] < f_hi, -1) & others_mask(lo, o)
    inside = np.all(f_lo >= lo[..., :2], -1) & np.all(f_hi <= hi[..., :2], -1)
    if hosts is not None:
        inside &= hosts[None]
    zc = z[:, None]
    lowered = (lo[..., 2] <= zc) & (zc < hi[..., 2] - SUPPORT_SNAP)
    if open_tops is not None:
        lowered |= open_tops[None] & (zc >= lo[..., 2])
    into = inside & lowered
    on_top = hi[..., 2] <= zc + SUPPORT_SNAP
    if topless is not None:
        on_top &= ~topless[None]
    height = np.where(into, lo[..., 2] + CONTAINER_FLOOR, np.where(on_top, hi[..., 2], -np.inf))
    height = np.where(over, height, -np.inf)
    best = np.argmax(height, axis=1)
    top = height[rows, best]
    carried = top > 0.0
    return np.where(carried, top, 0.0), np.where(carried, best, -1)


def support_under(lo: np.ndarray, hi: np.ndarray, target: int, x: float, y: float, z: float) -> int:
    """The segment ``target`` released with its bottom-centre at (x, y, z) rests on; -1: floor.

    :func:`settle_batch` for one release: how an action's support is named
    when its parameters were not aimed at one (the collector's labels).
    """
    one = np.array([float(v) for v in (x, y, z)])
    _, carrier = settle_batch(lo[None], hi[None], np.array([target]), *one[:, None])
    return int(carrier[0])
