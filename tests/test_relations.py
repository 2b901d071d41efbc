"""Tests of the geometric relation definitions in :mod:`neurosym.relations`.

Every configuration is built by hand so that the expected answer can be read
off DESIGN.md's table; each threshold is tested on both sides of its edge.
Boxes are written as ``(lo, hi)`` corner triples, in metres, world frame
(+x right, +y away from the robot, +z up).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from neurosym.relations import (
    CONTACT_TOLERANCE,
    DIRECTION_COSINE,
    INSIDE_TOLERANCE,
    RELATIONS,
    Boxes,
    box_gap,
    boxes_from_points,
    lateral_offsets,
    relation_tensor,
)

NAN3 = (math.nan, math.nan, math.nan)


def make_boxes(*boxes: tuple[tuple[float, float, float], tuple[float, float, float]]) -> Boxes:
    lo = np.array([b[0] for b in boxes], dtype=float).reshape(len(boxes), 3)
    hi = np.array([b[1] for b in boxes], dtype=float).reshape(len(boxes), 3)
    return Boxes(lo, hi)


def cube(cx: float, cy: float, cz: float, size: float = 0.1):
    h = size / 2.0
    return (cx - h, cy - h, cz - h), (cx + h, cy + h, cz + h)


def rt(*boxes, **kwargs) -> np.ndarray:
    return relation_tensor(make_boxes(*boxes), **kwargs)


def true_set(tensor: np.ndarray, a: int, b: int, relations=RELATIONS) -> set[str]:
    return {r for i, r in enumerate(relations) if tensor[a, b, i]}


def pair(a_box, b_box, **kwargs) -> tuple[set[str], set[str]]:
    """(relations of (a, b), relations of (b, a)) for two boxes."""
    t = rt(a_box, b_box, **kwargs)
    return true_set(t, 0, 1), true_set(t, 1, 0)


# --------------------------------------------------------------------------- constants


def test_threshold_constants():
    assert CONTACT_TOLERANCE == 0.005
    assert INSIDE_TOLERANCE == 0.005
    assert DIRECTION_COSINE == pytest.approx(0.5)
    assert RELATIONS == (
        "left", "right", "front", "behind", "above", "below", "contact", "inside",
    )


# --------------------------------------------------------------------------- each relation


def test_left_and_right():
    ab, ba = pair(cube(-0.3, 0, 0), cube(0, 0, 0))
    assert ab == {"left"}
    assert ba == {"right"}


def test_front_and_behind():
    # front = nearer the robot = smaller y.
    ab, ba = pair(cube(0, -0.3, 0), cube(0, 0, 0))
    assert ab == {"front"}
    assert ba == {"behind"}


def test_above_and_below_floating():
    ab, ba = pair(cube(0, 0, 0.3), cube(0, 0, 0))
    assert ab == {"above"}
    assert ba == {"below"}


def test_resting_on_is_above_and_contact():
    a = ((-0.02, -0.02, 0.05), (0.02, 0.02, 0.09))
    ab, ba = pair(a, cube(0, 0, 0))
    assert ab == {"above", "contact"}
    assert ba == {"below", "contact"}


def test_side_by_side_touching_is_left_and_contact():
    a = ((-0.15, -0.05, -0.05), (-0.05, 0.05, 0.05))  # a's right face on b's left face
    ab, ba = pair(a, cube(0, 0, 0))
    assert ab == {"left", "contact"}
    assert ba == {"right", "contact"}


def test_inside_open_container():
    container = ((0.0, 0.0, 0.0), (0.4, 0.3, 0.2))
    item = ((0.1, 0.1, 0.01), (0.2, 0.2, 0.1))
    ab, ba = pair(item, container)
    assert ab == {"inside", "contact"}
    assert ba == {"contact"}


def test_identical_boxes_are_inside_each_other_and_in_contact():
    ab, ba = pair(cube(0, 0, 0), cube(0, 0, 0))
    assert ab == ba == {"inside", "contact"}


def test_far_diagonal_box_has_no_relation():
    # Up and to the left: no z-overlap, no support for left; no footprint overlap for above.
    ab, ba = pair(cube(-0.3, 0, 0.3), cube(0, 0, 0))
    assert ab == set()
    assert ba == set()


def test_cones_of_left_and_front_overlap_at_45_degrees():
    # cos(60 deg) leaves a band where an offset is "mainly x" and "mainly y" at once.
    ab, _ = pair(cube(-0.3, -0.3, 0), cube(0, 0, 0))
    assert ab == {"left", "front"}


# --------------------------------------------------------------------------- thresholds


@pytest.mark.parametrize(
    ("gap", "expected"),
    [(0.0, True), (0.0049, True), (0.005, True), (0.0051, False), (0.05, False)],
)
def test_contact_tolerance_edge(gap, expected):
    a = ((-0.1, 0.0, 0.0), (0.0, 0.1, 0.1))
    b = ((gap, 0.0, 0.0), (gap + 0.1, 0.1, 0.1))
    t = rt(a, b)
    assert bool(t[0, 1, RELATIONS.index("contact")]) is expected
    assert bool(t[1, 0, RELATIONS.index("contact")]) is expected
    assert box_gap(make_boxes(a, b))[0, 1] == pytest.approx(gap)


@pytest.mark.parametrize(("step", "expected"), [(0.0035, True), (0.004, False)])
def test_contact_gap_is_euclidean_across_an_edge(step, expected):
    # Both per-axis gaps are under 5 mm; the corner-to-corner distance decides.
    a = ((-0.1, -0.1, 0.0), (0.0, 0.0, 0.1))
    b = ((step, step, 0.0), (step + 0.1, step + 0.1, 0.1))
    t = rt(a, b)
    assert bool(t[0, 1, RELATIONS.index("contact")]) is expected


CONTAINER = ((0.0, 0.0, 0.0), (0.4, 0.3, 0.2))


def _poke(axis: int, side: str, amount: float):
    lo = [0.1, 0.1, 0.02]
    hi = [0.2, 0.2, 0.1]
    if side == "lo":
        lo[axis] = CONTAINER[0][axis] - amount
    else:
        hi[axis] = CONTAINER[1][axis] + amount
    return tuple(lo), tuple(hi)


@pytest.mark.parametrize(("axis", "side"), [(0, "lo"), (0, "hi"), (1, "lo"), (1, "hi")])
@pytest.mark.parametrize(("amount", "expected"), [(0.0049, True), (0.0051, False)])
def test_inside_footprint_tolerance_edge(axis, side, amount, expected):
    t = rt(_poke(axis, side, amount), CONTAINER)
    assert bool(t[0, 1, RELATIONS.index("inside")]) is expected


@pytest.mark.parametrize(("amount", "expected"), [(0.0, True), (0.0049, True), (0.0051, False)])
def test_inside_bottom_tolerance_edge(amount, expected):
    # DESIGN says "a's bottom is at or above b's bottom"; the code applies the same
    # INSIDE_TOLERANCE slack downwards ("a box may poke this far out of its container").
    t = rt(_poke(2, "lo", amount), CONTAINER)
    assert bool(t[0, 1, RELATIONS.index("inside")]) is expected


def test_inside_needs_centre_below_container_top():
    below_rim = ((0.1, 0.1, 0.15), (0.2, 0.2, 0.2498))  # centre 0.1999 < 0.2
    above_rim = ((0.1, 0.1, 0.15), (0.2, 0.2, 0.2502))  # centre 0.2001 > 0.2
    assert pair(below_rim, CONTAINER)[0] == {"inside", "contact"}
    # Sticking out with its centre above the rim, it rests *on* the container instead.
    assert pair(above_rim, CONTAINER)[0] == {"above", "contact"}


def test_inside_needs_bottom_not_far_below_container_bottom():
    hanging = ((0.1, 0.1, -0.05), (0.2, 0.2, 0.1))
    assert "inside" not in pair(hanging, CONTAINER)[0]


def _at_angle(degrees_from_axis: float, axis: int, negative: bool):
    """A small cube 0.5 m from a cube at the origin, ``degrees`` off the +/-axis in xy."""
    r = 0.5
    along = -r * math.cos(math.radians(degrees_from_axis)) if negative else r * math.cos(
        math.radians(degrees_from_axis)
    )
    across = r * math.sin(math.radians(degrees_from_axis))
    xy = (along, across) if axis == 0 else (across, along)
    return cube(xy[0], xy[1], 0.0, 0.02)


@pytest.mark.parametrize(
    ("axis", "negative", "name"),
    [(0, True, "left"), (0, False, "right"), (1, True, "front"), (1, False, "behind")],
)
@pytest.mark.parametrize(("degrees", "expected"), [(0.0, True), (59.0, True), (61.0, False)])
def test_direction_cosine_edge(axis, negative, name, degrees, expected):
    t = rt(_at_angle(degrees, axis, negative), cube(0, 0, 0, 0.02))
    assert bool(t[0, 1, RELATIONS.index(name)]) is expected


def test_direction_at_59_degrees_is_in_both_cones_and_at_61_in_one():
    t59 = rt(_at_angle(59.0, 0, True), cube(0, 0, 0, 0.02))
    t61 = rt(_at_angle(61.0, 0, True), cube(0, 0, 0, 0.02))
    assert true_set(t59, 0, 1) == {"left", "behind"}
    assert true_set(t61, 0, 1) == {"behind"}


@pytest.mark.parametrize(
    ("past", "margin", "expected"), [(0.015, 0.0, True), (0.015, 0.02, False), (0.025, 0.02, True)]
)
def test_a_margin_moves_the_box_toward_the_other_first(past, margin, expected):
    # a's centre lies ``past`` beyond b's left face; the margin asks that much more.
    b = cube(0.0, 0.0, 0.0, 0.1)
    a = cube(-0.05 - past, 0.0, 0.0, 0.02)
    lo, hi = make_boxes(a, b).lo, make_boxes(a, b).hi
    assert bool(lateral_offsets(lo, hi, ("left",), margin)[0, 1, 0]) is expected
    assert bool(lateral_offsets(lo, hi, ("right",), margin)[0, 1, 0]) is False


@pytest.mark.parametrize(("degrees", "expected"), [(50.0, True), (57.0, False)])
def test_a_margin_narrows_the_cone(degrees, expected):
    # 0.5 m away: 2 cm less along the axis and 2 cm more across it turns 57 degrees past
    # the cone's 60, while 50 degrees stays inside it.
    a, b = _at_angle(degrees, 1, False), cube(0, 0, 0, 0.02)
    lo, hi = make_boxes(a, b).lo, make_boxes(a, b).hi
    assert lateral_offsets(lo, hi, ("behind",), 0.0)[0, 1, 0]
    assert bool(lateral_offsets(lo, hi, ("behind",), 0.02)[0, 1, 0]) is expected


def test_lateral_offsets_without_a_margin_are_the_relations_beside():
    # Side by side at one height, the relation tensor's lateral relations are the offsets.
    boxes = make_boxes(cube(-0.3, 0.1, 0.0), cube(0.0, 0.0, 0.0), cube(0.05, 0.4, 0.0))
    names = ("left", "right", "front", "behind")
    t = relation_tensor(boxes, relations=names)
    offsets = lateral_offsets(boxes.lo, boxes.hi, names) & ~np.eye(3, dtype=bool)[..., None]
    assert offsets.any()
    np.testing.assert_array_equal(t, offsets)


def test_direction_ignores_height_difference():
    # The cone is measured in xy; a z offset does not tilt it (z-overlap still needed).
    a = ((-0.35, -0.05, 0.0), (-0.25, 0.05, 0.5))
    b = ((-0.05, -0.05, 0.0), (0.05, 0.05, 0.1))
    assert pair(a, b)[0] == {"left"}


@pytest.mark.parametrize(("a_hi", "expected"), [(0.09, True), (0.1, False), (0.15, False)])
def test_left_does_not_reach_across_centre(a_hi, expected):
    b = ((0.0, 0.0, 0.0), (0.2, 0.1, 0.1))  # centre x = 0.1
    a = ((-1.0, 0.0, 0.0), (a_hi, 0.1, 0.1))  # centre well left of b's left face
    t = rt(a, b)
    assert bool(t[0, 1, RELATIONS.index("left")]) is expected
    assert bool(t[1, 0, RELATIONS.index("right")]) is expected


def test_left_needs_centre_beyond_left_face():
    b = ((0.0, 0.0, 0.0), (0.2, 0.1, 0.1))
    a = ((-0.05, 0.0, 0.0), (0.04, 0.1, 0.1))  # centre -0.005 < 0: beyond
    a_in = ((-0.05, 0.0, 0.0), (0.06, 0.1, 0.1))  # centre 0.005 > 0: not beyond
    assert "left" in pair(a, b)[0]
    assert "left" not in pair(a_in, b)[0]


@pytest.mark.parametrize(("a_lo", "expected"), [(0.06, True), (0.05, False), (0.03, False)])
def test_above_bottom_must_be_above_centre(a_lo, expected):
    b = ((0.0, 0.0, 0.0), (0.1, 0.1, 0.1))  # centre z = 0.05, top 0.1
    a = ((0.0, 0.0, a_lo), (0.1, 0.1, 0.5))  # centre above b's top in every case
    t = rt(a, b)
    assert bool(t[0, 1, RELATIONS.index("above")]) is expected
    assert bool(t[1, 0, RELATIONS.index("below")]) is expected


# --------------------------------------------------------------------------- strict overlaps


@pytest.mark.parametrize(("overlap", "expected"), [(0.0, False), (0.001, True)])
def test_above_needs_strict_footprint_overlap(overlap, expected):
    b = ((0.0, 0.0, 0.0), (0.1, 0.1, 0.1))
    a = ((0.1 - overlap, 0.0, 0.1), (0.2 - overlap, 0.1, 0.2))  # resting on b's top face
    t = rt(a, b)
    assert bool(t[0, 1, RELATIONS.index("above")]) is expected
    assert bool(t[0, 1, RELATIONS.index("contact")]) is True


def test_above_footprint_overlap_needed_in_y_too():
    b = ((0.0, 0.0, 0.0), (0.1, 0.1, 0.1))
    a = ((0.0, 0.1, 0.1), (0.1, 0.2, 0.2))  # only the y faces touch
    assert pair(a, b)[0] == {"contact"}


@pytest.mark.parametrize(("a_lo_z", "expected"), [(0.1, False), (0.099, True)])
def test_left_needs_strict_z_overlap_without_support(a_lo_z, expected):
    b = ((0.0, 0.0, 0.0), (0.1, 0.1, 0.1))
    a = ((-0.3, 0.0, a_lo_z), (-0.2, 0.1, 0.2))
    t = rt(a, b)
    assert bool(t[0, 1, RELATIONS.index("left")]) is expected
    assert bool(t[1, 0, RELATIONS.index("right")]) is expected


@pytest.mark.parametrize(("a_lo_z", "expected"), [(0.1, False), (0.099, True)])
def test_front_needs_strict_z_overlap_without_support(a_lo_z, expected):
    b = ((0.0, 0.0, 0.0), (0.1, 0.1, 0.1))
    a = ((0.0, -0.3, a_lo_z), (0.1, -0.2, 0.2))
    assert bool(rt(a, b)[0, 1, RELATIONS.index("front")]) is expected


# --------------------------------------------------------------------------- share a support

# A shelf unit: its box is the whole body, from the floor to its top board.
SHELF = ((0.0, 0.0, 0.0), (1.0, 0.4, 1.0))
ON_LOWER_LAYER = ((0.1, 0.1, 0.2), (0.2, 0.2, 0.3))  # inside the shelf's box
ON_TOP = ((0.6, 0.1, 1.0), (0.7, 0.2, 1.1))  # resting on the top board
BESIDE_FLOATING = ((0.6, 0.1, 1.02), (0.7, 0.2, 1.12))  # 2 cm over the top board


def test_support_pieces_relate_to_the_shelf():
    t = rt(ON_LOWER_LAYER, ON_TOP, SHELF)
    assert true_set(t, 0, 2) == {"inside", "contact"}
    assert true_set(t, 1, 2) == {"above", "contact"}


def test_shared_support_makes_left_without_z_overlap():
    t = rt(ON_LOWER_LAYER, ON_TOP, SHELF)
    assert true_set(t, 0, 1) == {"left"}
    assert true_set(t, 1, 0) == {"right"}


def test_without_common_support_no_left():
    t = rt(ON_LOWER_LAYER, ON_TOP)  # the shelf is not a segment
    assert true_set(t, 0, 1) == set()
    assert true_set(t, 1, 0) == set()


def test_support_must_be_in_contact():
    t = rt(ON_LOWER_LAYER, BESIDE_FLOATING, SHELF)
    assert true_set(t, 1, 2) == {"above"}
    assert true_set(t, 0, 1) == set()


def test_two_supports_are_not_a_shared_one():
    shelf_a = ((0.0, 0.0, 0.0), (0.3, 0.4, 1.0))
    shelf_b = ((0.5, 0.0, 0.0), (0.8, 0.4, 0.5))
    on_a = ((0.1, 0.1, 1.0), (0.2, 0.2, 1.1))
    on_b = ((0.6, 0.1, 0.5), (0.7, 0.2, 0.6))
    t = rt(on_a, on_b, shelf_a, shelf_b)
    assert true_set(t, 0, 2) == {"above", "contact"}
    assert true_set(t, 1, 3) == {"above", "contact"}
    assert true_set(t, 0, 1) == set()  # no z-overlap, supports differ


def test_shared_support_on_same_table_at_different_heights():
    # A table's box is the whole body, legs and lower board included.
    table = ((0.0, 0.0, 0.0), (1.2, 0.8, 0.75))
    on_lower_board = ((0.1, 0.3, 0.2), (0.2, 0.4, 0.3))  # inside the table's box
    on_top = ((0.6, 0.3, 0.75), (0.7, 0.4, 0.85))
    t = rt(on_lower_board, on_top, table)
    assert true_set(t, 0, 2) == {"inside", "contact"}
    assert true_set(t, 1, 2) == {"above", "contact"}
    assert true_set(t, 0, 1) == {"left"}
    assert true_set(t, 1, 0) == {"right"}
    # Without the table among the segments the same two boxes are not left/right.
    t = rt(on_lower_board, on_top)
    assert true_set(t, 0, 1) == set()


def test_support_of_a_support_is_not_shared():
    table = ((0.0, 0.0, 0.0), (1.2, 0.8, 0.75))
    block = ((0.1, 0.3, 0.75), (0.2, 0.4, 0.80))  # low block on the table
    riser = ((0.5, 0.3, 0.75), (0.7, 0.4, 0.85))  # riser on the table
    lamp = ((0.55, 0.3, 0.85), (0.65, 0.4, 1.0))  # lamp on the riser
    t = rt(block, riser, lamp, table)
    assert true_set(t, 2, 1) == {"above", "contact"}
    assert true_set(t, 2, 3) == {"above"}  # over the table, 10 cm off it
    # block and lamp: no z-overlap, and the lamp's support is the riser, not the table.
    assert true_set(t, 0, 2) == set()
    # block and riser overlap in z: left anyway.
    assert true_set(t, 0, 1) == {"left"}


def test_shared_support_also_gives_front_and_behind():
    near = ((0.4, 0.05, 0.2), (0.5, 0.1, 0.3))  # inside the shelf, near the robot
    far = ((0.4, 0.3, 1.0), (0.5, 0.35, 1.1))  # on top, far
    t = rt(near, far, SHELF)
    assert true_set(t, 0, 1) == {"front"}
    assert true_set(t, 1, 0) == {"behind"}


# --------------------------------------------------------------------------- furniture cases

TABLE = ((0.0, 0.0, 0.0), (1.2, 0.8, 0.75))  # legs included: the box reaches the floor


def test_object_on_table_with_legs_is_on_not_inside():
    mug = ((0.5, 0.3, 0.75), (0.58, 0.38, 0.85))
    ab, ba = pair(mug, TABLE)
    assert ab == {"above", "contact"}
    assert ba == {"below", "contact"}


def test_object_in_open_drawer_is_inside_not_above():
    drawer = ((0.0, -0.3, 0.3), (0.4, 0.2, 0.45))  # pulled out towards the robot
    item = ((0.1, -0.2, 0.31), (0.2, -0.1, 0.39))
    ab, ba = pair(item, drawer)
    assert ab == {"inside", "contact"}
    assert ba == {"contact"}


# --------------------------------------------------------------------------- tensor mechanics


def test_nan_boxes_give_all_false_rows_and_columns():
    t = rt(cube(-0.3, 0, 0), (NAN3, NAN3), cube(0, 0, 0), cube(0, 0, 0.1))
    assert t.shape == (4, 4, len(RELATIONS))
    assert not t[1].any()
    assert not t[:, 1].any()
    # The observed ones are unaffected.
    assert true_set(t, 0, 2) == {"left"}
    assert true_set(t, 3, 2) == {"above", "contact"}


def test_nan_box_is_never_a_support():
    t = rt(ON_LOWER_LAYER, ON_TOP, (NAN3, NAN3))
    assert true_set(t, 0, 1) == set()


def test_partially_nan_box_is_unobserved():
    lo = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.1], [0.0, 0.0, 0.0]])
    hi = np.array([[0.1, 0.1, 0.1], [0.1, 0.1, np.nan], [np.nan, 0.1, 0.1]])
    t = relation_tensor(Boxes(lo, hi))
    assert not t[1].any() and not t[:, 1].any()
    assert not t[2].any() and not t[:, 2].any()
    t_all = relation_tensor(Boxes(lo, hi), contact=np.ones((3, 3), bool))
    assert not t_all[1].any() and not t_all[:, 1].any()


def test_diagonal_is_false_even_with_contact_override():
    t = rt(cube(0, 0, 0), cube(0.2, 0, 0), contact=np.ones((2, 2), bool))
    assert not t[0, 0].any()
    assert not t[1, 1].any()
    assert t[0, 1, RELATIONS.index("contact")]


def test_contact_override_replaces_box_gap():
    a = cube(-0.3, 0, 0)
    b = cube(0, 0, 0)
    forced = np.array([[False, True], [False, False]])
    t = rt(a, b, contact=forced)
    c = RELATIONS.index("contact")
    assert t[0, 1, c] and not t[1, 0, c]  # the override is taken as given
    touching = ((-0.15, -0.05, -0.05), (-0.05, 0.05, 0.05))
    t = rt(touching, b, contact=np.zeros((2, 2), bool))
    assert not t[..., c].any()
    assert true_set(t, 0, 1) == {"left"}


def test_contact_override_is_not_mutated():
    forced = np.ones((2, 2), bool)
    rt(cube(0, 0, 0), cube(0.2, 0, 0), contact=forced)
    assert forced.all()


def test_contact_override_decides_shared_support():
    # Without contact with the shelf, the two pieces share no support.
    no_contact = np.zeros((3, 3), bool)
    t = rt(ON_LOWER_LAYER, ON_TOP, SHELF, contact=no_contact)
    assert true_set(t, 0, 1) == set()
    # With it (as the physics engine would report), they do.
    with_contact = np.zeros((3, 3), bool)
    with_contact[[0, 1], 2] = with_contact[2, [0, 1]] = True
    t = rt(ON_LOWER_LAYER, ON_TOP, SHELF, contact=with_contact)
    assert true_set(t, 0, 1) == {"left"}


def test_relation_order_argument():
    order = ("contact", "left", "inside")
    t = rt(cube(-0.1, 0, 0), cube(0, 0, 0), relations=order)
    assert t.shape == (2, 2, 3)
    assert t.dtype == bool
    assert t[0, 1].tolist() == [True, True, False]
    assert t[1, 0].tolist() == [True, False, False]
    full = rt(cube(-0.1, 0, 0), cube(0, 0, 0))
    for i, r in enumerate(order):
        np.testing.assert_array_equal(t[..., i], full[..., RELATIONS.index(r)])


def test_unknown_relation_raises():
    with pytest.raises(ValueError, match="'on'"):
        rt(cube(0, 0, 0), cube(0.2, 0, 0), relations=("left", "on"))


def test_empty_scene():
    t = relation_tensor(Boxes(np.zeros((0, 3)), np.zeros((0, 3))))
    assert t.shape == (0, 0, len(RELATIONS))


def test_single_box():
    t = rt(cube(0, 0, 0))
    assert t.shape == (1, 1, len(RELATIONS))
    assert not t.any()


# --------------------------------------------------------------------------- helpers


def test_boxes_from_points():
    points = np.array(
        [[0.0, 0.0, 0.0], [1.0, 2.0, 3.0], [0.5, -1.0, 0.2], [5.0, 5.0, 5.0], [4.0, 6.0, 5.5]],
        dtype=np.float32,
    )
    segment = np.array([0, 0, 0, 2, 2], dtype=np.int32)
    boxes = boxes_from_points(points, segment, 4)
    assert len(boxes) == 4
    np.testing.assert_array_equal(boxes.lo[0], [0.0, -1.0, 0.0])
    np.testing.assert_array_equal(boxes.hi[0], [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(boxes.lo[2], [4.0, 5.0, 5.0])
    np.testing.assert_array_equal(boxes.hi[2], [5.0, 6.0, 5.5])
    assert np.isnan(boxes.lo[1]).all() and np.isnan(boxes.hi[1]).all()
    assert np.isnan(boxes.lo[3]).all() and np.isnan(boxes.hi[3]).all()
    np.testing.assert_allclose(boxes.centre[0], [0.5, 0.5, 1.5])
    t = relation_tensor(boxes)
    assert not t[1].any() and not t[3].any()


def test_boxes_from_single_point_is_degenerate_box():
    boxes = boxes_from_points(np.array([[1.0, 2.0, 3.0]]), np.array([0]), 1)
    np.testing.assert_array_equal(boxes.lo[0], boxes.hi[0])


def test_box_gap():
    boxes = make_boxes(
        ((0.0, 0.0, 0.0), (1.0, 1.0, 1.0)),
        ((0.5, 0.5, 0.5), (2.0, 2.0, 2.0)),  # overlaps box 0
        ((4.0, 0.0, 0.0), (5.0, 1.0, 1.0)),  # 3 m right of box 0
        ((4.0, 5.0, 0.0), (5.0, 6.0, 1.0)),  # 3 m right and 4 m behind box 0
        ((1.0, 0.0, 0.0), (2.0, 1.0, 1.0)),  # touches box 0
    )
    gap = box_gap(boxes)
    assert gap.shape == (5, 5)
    np.testing.assert_allclose(np.diag(gap), 0.0)
    assert gap[0, 1] == 0.0
    assert gap[0, 2] == pytest.approx(3.0)
    assert gap[0, 3] == pytest.approx(5.0)
    assert gap[0, 4] == 0.0
    assert gap[2, 3] == pytest.approx(4.0)
    np.testing.assert_array_equal(gap, gap.T)


# --------------------------------------------------------------------------- properties

GRID = 1.0 / 16.0  # exact in binary, so faces that touch really touch


@st.composite
def grid_boxes(draw, min_size=1, max_size=6, unobserved=False):
    n = draw(st.integers(min_size, max_size))
    lo = np.array(draw(st.lists(
        st.lists(st.integers(-8, 8), min_size=3, max_size=3), min_size=n, max_size=n
    )), dtype=float) * GRID
    size = np.array(draw(st.lists(
        st.lists(st.integers(0, 8), min_size=3, max_size=3), min_size=n, max_size=n
    )), dtype=float) * GRID
    hi = lo + size
    if unobserved:
        hidden = np.array(draw(st.lists(st.booleans(), min_size=n, max_size=n)))
        lo[hidden] = np.nan
        hi[hidden] = np.nan
    return Boxes(lo, hi)


coord = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)
extent = st.floats(0.0, 0.6, allow_nan=False, allow_infinity=False)


@st.composite
def float_boxes(draw):
    n = draw(st.integers(1, 6))
    lo = np.array(draw(st.lists(st.tuples(coord, coord, coord), min_size=n, max_size=n)))
    size = np.array(draw(st.lists(st.tuples(extent, extent, extent), min_size=n, max_size=n)))
    return Boxes(lo, lo + size)


def idx(name: str) -> int:
    return RELATIONS.index(name)


CONVERSES = [("left", "right"), ("front", "behind"), ("above", "below"), ("contact", "contact")]
EXCLUSIVE = [("left", "right"), ("front", "behind"), ("above", "below"), ("above", "inside")]


def check_properties(t: np.ndarray) -> None:
    for r, conv in CONVERSES:
        # r(a, b) <=> conv(b, a): both definitions are the same inequalities read
        # from the other side, and share-a-support is symmetric.
        np.testing.assert_array_equal(t[..., idx(r)], t[..., idx(conv)].T, err_msg=r)
    for r, s in EXCLUSIVE:
        assert not (t[..., idx(r)] & t[..., idx(s)]).any(), (r, s)
    for r in ("left", "right", "front", "behind", "above", "below"):
        assert not (t[..., idx(r)] & t[..., idx(r)].T).any(), r  # antisymmetric
    n = t.shape[0]
    assert not t[np.arange(n), np.arange(n)].any()


@settings(max_examples=150, deadline=None)
@given(grid_boxes(unobserved=True))
def test_properties_on_grid_boxes(boxes):
    check_properties(relation_tensor(boxes))


@settings(max_examples=150, deadline=None)
@given(float_boxes())
def test_properties_on_float_boxes(boxes):
    check_properties(relation_tensor(boxes))


@settings(max_examples=100, deadline=None)
@given(grid_boxes(min_size=2), st.data())
def test_properties_hold_with_any_contact_override(boxes, data):
    n = len(boxes)
    flat = data.draw(st.lists(st.booleans(), min_size=n * n, max_size=n * n))
    contact = np.array(flat).reshape(n, n)
    t = relation_tensor(boxes, contact=contact)
    for r, conv in CONVERSES[:3]:
        np.testing.assert_array_equal(t[..., idx(r)], t[..., idx(conv)].T)
    expected = contact & ~np.eye(n, dtype=bool)
    np.testing.assert_array_equal(t[..., idx("contact")], expected)


@settings(max_examples=100, deadline=None)
@given(grid_boxes(min_size=2), st.randoms(use_true_random=False))
def test_permutation_equivariance(boxes, random):
    n = len(boxes)
    perm = list(range(n))
    random.shuffle(perm)
    t = relation_tensor(boxes)
    tp = relation_tensor(Boxes(boxes.lo[perm], boxes.hi[perm]))
    np.testing.assert_array_equal(tp, t[np.ix_(perm, perm)])


@settings(max_examples=100, deadline=None)
@given(grid_boxes(min_size=1), st.integers(-4, 4), st.integers(-4, 4), st.integers(-4, 4))
def test_translation_invariance(boxes, dx, dy, dz):
    shift = np.array([dx, dy, dz], dtype=float) * GRID
    t = relation_tensor(boxes)
    ts = relation_tensor(Boxes(boxes.lo + shift, boxes.hi + shift))
    np.testing.assert_array_equal(ts, t)


@settings(max_examples=100, deadline=None)
@given(grid_boxes(min_size=1, max_size=5, unobserved=True))
def test_unobserved_boxes_change_nothing_else(boxes):
    seen = ~np.isnan(boxes.lo).any(axis=1)
    t = relation_tensor(boxes)
    assert not t[~seen].any() and not t[:, ~seen].any()
    sub = relation_tensor(Boxes(boxes.lo[seen], boxes.hi[seen]))
    np.testing.assert_array_equal(t[np.ix_(seen, seen)], sub)


@settings(max_examples=100, deadline=None)
@given(grid_boxes(min_size=1))
def test_contact_matches_box_gap(boxes):
    t = relation_tensor(boxes)
    gap = box_gap(boxes)
    expected = (gap <= CONTACT_TOLERANCE) & ~np.eye(len(boxes), dtype=bool)
    np.testing.assert_array_equal(t[..., idx("contact")], expected)
    np.testing.assert_array_equal(gap, gap.T)


# --------------------------------------------------------------------------- batches


@st.composite
def grid_box_batches(draw, max_states=4, max_size=5):
    """(B, S, 3) boxes on the grid; state 0 always has an unobserved segment."""
    b = draw(st.integers(1, max_states))
    n = draw(st.integers(1, max_size))
    ints = st.lists(st.integers(-8, 8), min_size=3, max_size=3)
    sizes = st.lists(st.integers(0, 8), min_size=3, max_size=3)
    lo = np.array(draw(st.lists(ints, min_size=b * n, max_size=b * n)), float) * GRID
    size = np.array(draw(st.lists(sizes, min_size=b * n, max_size=b * n)), float) * GRID
    lo, hi = lo.reshape(b, n, 3), (lo + size).reshape(b, n, 3)
    hidden = np.array(draw(st.lists(st.booleans(), min_size=b * n, max_size=b * n)))
    hidden = hidden.reshape(b, n)
    hidden[0, draw(st.integers(0, n - 1))] = True
    lo[hidden] = np.nan
    hi[hidden] = np.nan
    return Boxes(lo, hi)


@settings(max_examples=100, deadline=None)
@given(grid_box_batches())
def test_batched_boxes_match_per_state_calls(boxes):
    t = relation_tensor(boxes)
    b, n = boxes.lo.shape[:2]
    assert t.shape == (b, n, n, len(RELATIONS))
    assert t.dtype == bool
    per_state = np.stack([relation_tensor(Boxes(boxes.lo[i], boxes.hi[i])) for i in range(b)])
    np.testing.assert_array_equal(t, per_state)


def test_batched_boxes_hand_made_states():
    # State 0: two pieces sharing the shelf (left by shared support); state 1: the
    # shelf unobserved, so they share nothing; state 2: a piece unobserved.
    states = [
        (ON_LOWER_LAYER, ON_TOP, SHELF),
        (ON_LOWER_LAYER, ON_TOP, (NAN3, NAN3)),
        ((NAN3, NAN3), ON_TOP, SHELF),
    ]
    lo = np.array([[s[0] for s in state] for state in states], float)
    hi = np.array([[s[1] for s in state] for state in states], float)
    t = relation_tensor(Boxes(lo, hi))
    assert t.shape == (3, 3, 3, len(RELATIONS))
    for i, state in enumerate(states):
        np.testing.assert_array_equal(t[i], rt(*state))
    assert true_set(t[0], 0, 1) == {"left"}
    assert true_set(t[1], 0, 1) == set()
    assert not t[1, 2].any() and not t[1, :, 2].any()
    assert not t[2, 0].any() and not t[2, :, 0].any()
    assert true_set(t[2], 1, 2) == {"above", "contact"}
    # Two leading batch dimensions, and a relation order, work the same way.
    order = ("inside", "left", "contact")
    t2 = relation_tensor(Boxes(lo.reshape(3, 1, 3, 3), hi.reshape(3, 1, 3, 3)), relations=order)
    assert t2.shape == (3, 1, 3, 3, 3)
    np.testing.assert_array_equal(t2[:, 0], t[..., [RELATIONS.index(r) for r in order]])


def test_one_direction_states_each_converse_pair_once() -> None:
    from neurosym.relations import one_direction

    facts = [
        ("right", "b", "a"),
        ("left", "a", "b"),
        ("contact", "b", "a"),
        ("contact", "a", "b"),
        ("inside", "a", "b"),
        ("right", "c", "a"),  # its converse left(a, c) is not listed: kept
    ]
    assert one_direction(facts) == [
        ("left", "a", "b"),
        ("contact", "b", "a"),
        ("inside", "a", "b"),
        ("right", "c", "a"),
    ]
