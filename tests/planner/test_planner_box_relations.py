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


TABLE = ((-0.5, 0.2, 0.0), (0.5, 1.0, 0.377))
TRAY = ((-0.35, 0.6, 0.378), (-0.05, 0.9, 0.401))  # stands on the table
IN_TRAY = ((-0.27, 0.7, 0.392), (-0.16, 0.82, 0.419))  # 1.5 cm above the table's top
BESIDE = ((0.1, 0.4, 0.377), (0.2, 0.5, 0.45))  # on the table, clear of the tray


def test_what_a_tray_carries_does_not_touch_the_table_under_it():
    from neurosym.planner.box_relations import carried_between, touching

    lo, hi = arrays(TABLE, TRAY, IN_TRAY, BESIDE)
    between = carried_between(lo, hi)
    assert between[2, 0] and not between[1, 0] and not between[3, 0] and not between[2, 1]
    near = touching(lo, hi, 0.02)  # the planner's tolerant gap test
    assert not near[2, 0] and not near[0, 2]  # through the tray
    assert near[2, 1] and near[1, 0] and near[3, 0]
    # Batched states give the same answer per state.
    assert np.array_equal(touching(lo[None].repeat(2, 0), hi[None].repeat(2, 0), 0.02)[1], near)


def test_a_basin_floating_in_its_desk_is_held_by_it():
    # A recessed basin's box floats inside the desk's (legs to top); an object stands on
    # the desk to the basin's right.  Furniture parts are built together: they touch.
    desk = ((0.0, 0.3, 0.0), (0.8, 0.9, 0.7))
    basin = ((0.1, 0.4, 0.6), (0.4, 0.7, 0.7))
    can = ((0.55, 0.5, 0.7), (0.6, 0.55, 0.8))
    lo, hi = arrays(desk, basin, can)
    assert enclosed(lo, hi)[1, 0]
    fixed = np.array([True, True, False])
    unaware = box_relations(lo, hi, RELATIONS)
    aware = box_relations(lo, hi, RELATIONS, fixed)
    assert not unaware[0, 1, CONTACT] and not unaware[2, 1, RIGHT]
    assert aware[0, 1, CONTACT] and aware[1, 0, CONTACT]
    assert aware[2, 1, RIGHT] and aware[1, 2, LEFT]
    assert np.array_equal(np.delete(aware, 1, 0)[:, [0, 2]], np.delete(unaware, 1, 0)[:, [0, 2]])
