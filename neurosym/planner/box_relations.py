"""Relations of predicted boxes, as the planner grounds them.

The relations (docs/formats.md) on boxes (:func:`neurosym.relations.relation_tensor`)
with one better estimate: contact.  From points, two boxes within 5 mm
touch; a part whose box encloses others (a shelf's frame of side walls and
back panel encloses its layers and whatever stands on them) then touches
everything in it, so any two objects in a shelf share a support and relate
left/right/front/behind across layers, which the simulator's labels
(physics contact) never say.  Here an enclosing box touches what it
encloses only where that rests on its floor or reaches its sides.  And a
box does not touch what lies under something else that carries it: a can
in a bin on a table, a box in a tray, is a centimetre or two above the
table's top, near enough for a tolerant gap test, but rests on the bin's
or the tray's floor (:func:`carried_between`).
"""

from __future__ import annotations

import numpy as np

from neurosym.relations import CONTACT_TOLERANCE, Boxes, box_gap, relation_tensor

#: An enclosed box this close (metres) above the encloser's bottom rests on its floor.
FLOOR_TOLERANCE = 0.03
#: A box whose bottom lies no lower than this (metres) under another's top stands on it.
STANDS_TOLERANCE = 0.02


def enclosed(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(..., S, S): a's box lies within b's, clear of b's sides and floor and below its top."""
    lo_a, hi_a = lo[..., :, None, :], hi[..., :, None, :]
    lo_b, hi_b = lo[..., None, :, :], hi[..., None, :, :]
    tol = CONTACT_TOLERANCE
    sides = np.all(lo_a[..., :2] > lo_b[..., :2] + tol, -1) & np.all(
        hi_a[..., :2] < hi_b[..., :2] - tol, -1
    )
    floating = (lo_a[..., 2] > lo_b[..., 2] + FLOOR_TOLERANCE) & (lo_a[..., 2] < hi_b[..., 2] - tol)
    return sides & floating


def carried_between(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(..., S, S): [a, s] where another segment stands on s under a's centre and below
    a's bottom, so that a rests on it (or in it), not on s.

    "Stands on s": its bottom no lower than :data:`STANDS_TOLERANCE` below s's
    top; "below a's bottom": its bottom under a's; "under a's centre": a's centre
    lies within its footprint.
    """
    centre = (lo[..., :2] + hi[..., :2]) / 2.0
    # [a, c]: c's footprint holds a's centre and c's bottom is below a's.
    under = np.all(
        (lo[..., None, :, :2] <= centre[..., :, None, :])
        & (centre[..., :, None, :] <= hi[..., None, :, :2]),
        -1,
    ) & (lo[..., None, :, 2] <= lo[..., :, None, 2])
    # [c, s]: c's bottom is at or above s's top.
    stands = lo[..., :, None, 2] >= hi[..., None, :, 2] - STANDS_TOLERANCE
    n = lo.shape[-2]
    eye = np.eye(n, dtype=bool)
    under &= ~eye
    stands &= ~eye
    # [a, s] = any c (not s) with under[a, c] and stands[c, s]
    return np.einsum("...ac,...cs->...as", under.astype(np.int32), stands.astype(np.int32)) > 0


def touching(
    lo: np.ndarray,
    hi: np.ndarray,
    tolerance: float = CONTACT_TOLERANCE,
    fixed: np.ndarray | None = None,
) -> np.ndarray:
    """(..., S, S) boxes within ``tolerance`` of each other, enclosure-aware and not through
    what carries one of them (module doc).

    Two parts of the furniture (``fixed`` (S,)) are built together: a recessed
    basin's box floats inside its desk's, and still the basin is held by the
    desk, so that what stands on the desk relates to the basin beside it.
    """
    inner = enclosed(lo, hi) | carried_between(lo, hi)
    inner = inner | np.swapaxes(inner, -1, -2)
    if fixed is not None:
        inner &= ~(fixed[:, None] & fixed[None, :])
    return (box_gap(Boxes(lo, hi)) <= tolerance) & ~inner


def box_relations(
    lo: np.ndarray, hi: np.ndarray, relations: tuple[str, ...], fixed: np.ndarray | None = None
) -> np.ndarray:
    """(..., S, S, R) relations of boxes (..., S, 3) with the enclosure-aware contact;
    ``fixed`` (S,) marks the furniture (:func:`touching`)."""
    contact = touching(lo, hi, fixed=fixed)
    return relation_tensor(Boxes(lo, hi), contact=contact, relations=relations)
