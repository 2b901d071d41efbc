"""Relations of predicted boxes, as the planner grounds them.

The relations (docs/formats.md) on boxes (:func:`neurosym.relations.relation_tensor`)
with one better estimate: contact.  From points, two boxes within 5 mm
touch; a part whose box encloses others (a shelf's frame of side walls and
back panel encloses its layers and whatever stands on them) then touches
everything in it, so any two objects in a shelf share a support and relate
left/right/front/behind across layers, which the simulator's labels
(physics contact) never say.  Here an enclosing box touches what it
encloses only where that rests on its floor or reaches its sides.
"""

from __future__ import annotations

import numpy as np

from neurosym.relations import CONTACT_TOLERANCE, Boxes, box_gap, relation_tensor

#: An enclosed box this close (metres) above the encloser's bottom rests on its floor.
FLOOR_TOLERANCE = 0.03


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


def touching(lo: np.ndarray, hi: np.ndarray, tolerance: float = CONTACT_TOLERANCE) -> np.ndarray:
    """(..., S, S) boxes within ``tolerance`` of each other, enclosure-aware (module doc)."""
    inner = enclosed(lo, hi)
    return (box_gap(Boxes(lo, hi)) <= tolerance) & ~inner & ~np.swapaxes(inner, -1, -2)


def box_relations(lo: np.ndarray, hi: np.ndarray, relations: tuple[str, ...]) -> np.ndarray:
    """(..., S, S, R) relations of boxes (..., S, 3) with the enclosure-aware contact."""
    return relation_tensor(Boxes(lo, hi), contact=touching(lo, hi), relations=relations)
