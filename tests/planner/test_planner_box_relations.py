"""The planner's box relations: DESIGN.md's, with a contact estimate that knows enclosures.

A shelf in the simulator is a frame (side walls, back panel) around its
layers; the frame's box encloses every object on every layer.  DESIGN.md's
point grounding lets that box touch all of them, so objects on different
layers share a support; physics does not, and the planner must not either.
"""

from __future__ import annotations

import numpy as np
import pytest

from neurosym.planner.box_relations import FLOOR_TOLERANCE, box_relations, enclosed
from neurosym.relations import RELATIONS, Boxes, relation_tensor

FRAME = ((0.0, 0.5, 0.0), (0.8, 0.9, 1.0))
LOW_LAYER = ((0.02, 0.5, 0.3), (0.78, 0.88, 0.32))
HIGH_LAYER = ((0.02, 0.5, 0.7), (0.78, 0.88, 0.72))
ON_LOW = ((0.1, 0.6, 0.32), (0.2, 0.7, 0.42))  # left, on the low layer
ON_HIGH = ((0.5, 0.6, 0.72), (0.6, 0.7, 0.82))  # right, on the high layer
LEFT, RIGHT = RELATIONS.index("left"), RELATIONS.index("right")
CONTACT = RELATIONS.index("contact")


def arrays(*boxes):
    return np.array([b[0] for b in boxes], float), np.array([b[1] for b in boxes], float)


def test_objects_on_different_layers_share_no_support():
    lo, hi = arrays(ON_LOW, ON_HIGH, LOW_LAYER, HIGH_LAYER, FRAME)
    design = relation_tensor(Boxes(lo, hi))
    planner = box_relations(lo, hi, RELATIONS)
    assert design[0, 1, LEFT] and design[1, 0, RIGHT]  # via the frame's box
    assert not planner[0, 1, LEFT] and not planner[1, 0, RIGHT]
    assert not planner[0, 4, CONTACT] and not planner[4, 0, CONTACT]
    assert planner[0, 2, CONTACT] and planner[1, 3, CONTACT]  # each on its layer


def test_objects_on_one_layer_still_relate():
    beside = ((0.5, 0.6, 0.32), (0.6, 0.7, 0.40))
    lo, hi = arrays(ON_LOW, beside, LOW_LAYER, FRAME)
    planner = box_relations(lo, hi, RELATIONS)
    assert planner[0, 1, LEFT] and planner[1, 0, RIGHT]


@pytest.mark.parametrize(
    ("lift", "touches"), [(FLOOR_TOLERANCE - 0.01, True), (FLOOR_TOLERANCE + 0.01, False)]
)
def test_a_container_touches_what_rests_on_its_floor(lift, touches):
    drawer = ((0.0, 0.0, 0.2), (0.4, 0.4, 0.35))
    box = ((0.1, 0.1, 0.2 + lift), (0.2, 0.2, 0.3 + lift))
    lo, hi = arrays(box, drawer)
    assert bool(enclosed(lo, hi)[0, 1]) is not touches
    assert bool(box_relations(lo, hi, RELATIONS)[0, 1, CONTACT]) is touches


def test_an_object_against_the_side_wall_touches_the_frame():
    against = ((0.0, 0.6, 0.32), (0.1, 0.7, 0.42))
    lo, hi = arrays(against, FRAME)
    assert box_relations(lo, hi, RELATIONS)[0, 1, CONTACT]


def test_batches_match_single_states():
    lo, hi = arrays(ON_LOW, ON_HIGH, LOW_LAYER, HIGH_LAYER, FRAME)
    moved_lo, moved_hi = lo.copy(), hi.copy()
    moved_lo[1, 2] = moved_hi[1, 2] = np.nan
    batch = box_relations(np.stack([lo, moved_lo]), np.stack([hi, moved_hi]), RELATIONS)
    assert np.array_equal(batch[0], box_relations(lo, hi, RELATIONS))
    assert np.array_equal(batch[1], box_relations(moved_lo, moved_hi, RELATIONS))
