"""Feasibility of placements and pushes judged on boxes (:mod:`neurosym.planner.placement`).

The planner rules out skills that would fail in the simulator ("blocked", "no
room", "fell") before it trusts a model's prediction of them, so each rule is
tested on both sides of its threshold on a tiny hand-made scene, with no
simulator: boxes in metres, world frame (+x right, +y away from the robot, +z up).

* 0 ``table``: environment, x -0.4..0.4, y 0.3..0.9, z 0..TABLE_TOP;
* 1 ``bin``: environment, a known open-top container on the table, x 0.1..0.3,
  y 0.5..0.7, rim 10 cm above the table (1 cm walls implied);
* 2 ``a``: a 5 cm cube on the table centred at (-0.2, 0.5);
* 3 ``b``: a 4 cm cube on the table centred at (-0.05, 0.7).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from placekit import (
    balanced,
    collides,
    place,
    place_reason,
    placement_free,
    push_to,
    settle,
)
from plankit import make_scene

from neurosym.lang.domain import default_domain
from neurosym.planner.placement import (
    BALANCE_MARGIN,
    DROP_LIMIT,
    EDGE_ROOM,
    OBJECT_CLEARANCE,
    PUSHER_ROOM,
    ROOM,
    WALL_INSET,
    Hosts,
    collides_batch,
    path_collides_batch,
    place_batch,
)
from neurosym.relations import CONTAINER_FLOOR
from neurosym.relations import SUPPORT_SNAP as SNAP

TABLE_TOP = 0.4
TABLE, BIN, A, B = 0, 1, 2, 3

_TABLE = ((-0.4, 0.3, 0.0), (0.4, 0.9, TABLE_TOP))
_BIN = ((0.1, 0.5, TABLE_TOP), (0.3, 0.7, TABLE_TOP + 0.1))
_A = ((-0.225, 0.475, TABLE_TOP), (-0.175, 0.525, TABLE_TOP + 0.05))
_B = ((-0.07, 0.68, TABLE_TOP), (-0.03, 0.72, TABLE_TOP + 0.04))

#: The first two segments are environment parts; the bin is a known container.
HOSTS = Hosts(
    walls=np.array([True, True, False, False]),
    hosts=np.array([False, True, False, False]),
    open_tops=np.array([False, True, False, False]),
)


def boxes(*extra) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) of the scene, with ``extra`` (lo, hi) object boxes appended."""
    segments = (_TABLE, _BIN, _A, _B, *extra)
    lo = np.array([s[0] for s in segments], float)
    hi = np.array([s[1] for s in segments], float)
    return lo, hi


def hosts_with_objects(n: int) -> Hosts:
    """HOSTS extended by ``n`` more objects (neither walls, hosts nor open tops)."""
    no = np.zeros(n, bool)
    return Hosts(
        np.concatenate([HOSTS.walls, no]),
        np.concatenate([HOSTS.hosts, no]),
        np.concatenate([HOSTS.open_tops, no]),
    )


def cube_at(x: float, y: float, z: float, size: float) -> tuple[tuple, tuple]:
    """A cube of edge ``size`` with its bottom-centre at (x, y, z)."""
    h = size / 2.0
    return (x - h, y - h, z), (x + h, y + h, z + size)


def _moved(lo, hi, o, box):
    """Copies of (lo, hi) with segment ``o``'s box replaced by ``box``."""
    lo, hi = lo.copy(), hi.copy()
    lo[o], hi[o] = box
    return lo, hi


def assert_box(result, lo, hi) -> None:
    assert result is not None
    new_lo, new_hi = result
    assert new_lo.tolist() == pytest.approx(list(lo), abs=1e-9)
    assert new_hi.tolist() == pytest.approx(list(hi), abs=1e-9)


# --------------------------------------------------------------------------- constants


def test_constants():
    assert DROP_LIMIT == 0.035
    assert BALANCE_MARGIN == 0.005
    assert OBJECT_CLEARANCE == 0.01
    assert WALL_INSET == 0.015
    assert PUSHER_ROOM == 0.02
    assert SNAP == 0.02
    assert CONTAINER_FLOOR == 0.01


# --------------------------------------------------------------------------- Hosts


def test_hosts_of_without_domain_treats_every_environment_part_as_host():
    scene = make_scene(
        {"table": ("environment", "support", *_TABLE), "bin": ("environment", "container", *_BIN),
         "a": ("object", "box", *_A), "b": ("object", "box", *_B)}
    )  # fmt: skip
    movable = np.array([False, False, True, True])
    h = Hosts.of(scene, None, movable)
    assert h.walls.tolist() == [True, True, False, False]
    assert h.hosts.tolist() == [True, True, False, False]
    assert h.open_tops.tolist() == [False, False, False, False]


def test_hosts_of_with_domain_uses_types():
    scene = make_scene(
        {"table": ("environment", "support", *_TABLE), "bin": ("environment", "container", *_BIN),
         "a": ("object", "box", *_A), "b": ("object", "box", *_B)}
    )  # fmt: skip
    h = Hosts.of(scene, default_domain(), np.array([False, False, True, True]))
    assert h.walls.tolist() == [True, True, False, False]
    assert h.hosts.tolist() == [False, True, False, False]  # a support takes nothing in
    assert h.open_tops.tolist() == [False, True, False, False]


# --------------------------------------------------------------------------- place


def test_place_on_table_top():
    lo, hi = boxes()
    result = place(lo, hi, B, -0.2, 0.8, TABLE_TOP, HOSTS)
    assert_box(result, (-0.22, 0.78, TABLE_TOP), (-0.18, 0.82, TABLE_TOP + 0.04))
    assert settle(lo, hi, B, -0.2, 0.8, TABLE_TOP, HOSTS.hosts, HOSTS.open_tops) == (
        pytest.approx(TABLE_TOP),
        TABLE,
    )


def test_place_does_not_move_the_input_boxes():
    lo, hi = boxes()
    lo0, hi0 = lo.copy(), hi.copy()
    place(lo, hi, B, -0.2, 0.8, TABLE_TOP, HOSTS)
    np.testing.assert_array_equal(lo, lo0)
    np.testing.assert_array_equal(hi, hi0)


def test_release_just_under_drop_limit_lands_on_the_table():
    lo, hi = boxes()
    result = place(lo, hi, B, -0.2, 0.8, TABLE_TOP + DROP_LIMIT - 0.005, HOSTS)
    assert_box(result, (-0.22, 0.78, TABLE_TOP), (-0.18, 0.82, TABLE_TOP + 0.04))


def test_release_above_drop_limit_is_a_drop():
    lo, hi = boxes()
    assert place(lo, hi, B, -0.2, 0.8, TABLE_TOP + DROP_LIMIT + 0.005, HOSTS) is None


def test_stacking_centred_on_an_object_is_accepted():
    lo, hi = boxes()
    top = TABLE_TOP + 0.05
    # b's bottom face lies exactly on a's top face: a z overlap of 0 is no collision.
    assert not collides(*_moved(lo, hi, B, cube_at(-0.2, 0.5, top, 0.04)), B, HOSTS.walls)
    result = place(lo, hi, B, -0.2, 0.5, top, HOSTS)
    assert_box(result, (-0.22, 0.48, top), (-0.18, 0.52, top + 0.04))
    assert settle(lo, hi, B, -0.2, 0.5, top, HOSTS.hosts, HOSTS.open_tops) == (
        pytest.approx(top),
        A,
    )


def test_stacking_with_bottom_centre_off_the_object_is_rejected():
    lo, hi = boxes()
    top = TABLE_TOP + 0.05
    # a spans x -0.225..-0.175; b's footprint (-0.19..-0.15) still overlaps it,
    # so b would rest on a, but with its centre beyond a's edge: it tips over.
    assert settle(lo, hi, B, -0.17, 0.5, top, HOSTS.hosts, HOSTS.open_tops)[1] == A
    assert place(lo, hi, B, -0.17, 0.5, top, HOSTS) is None


@pytest.mark.parametrize(("inset", "ok"), [(BALANCE_MARGIN + 0.001, True), (0.004, False)])
def test_balance_margin_edge(inset, ok):
    lo, hi = boxes()
    top = TABLE_TOP + 0.05
    x = -0.175 - inset  # a's right face minus the inset
    assert balanced(lo, hi, A, x, 0.5) is ok
    assert (place(lo, hi, B, x, 0.5, top, HOSTS) is not None) is ok


def test_floor_always_balances():
    lo, hi = boxes()
    assert balanced(lo, hi, -1, 5.0, -5.0)


@pytest.mark.parametrize(
    ("gap", "ok"), [(OBJECT_CLEARANCE - 0.005, False), (OBJECT_CLEARANCE + 0.005, True)]
)
def test_object_clearance_beside_another_object(gap, ok):
    lo, hi = boxes()
    x = -0.175 + gap + 0.02  # b's left face ``gap`` right of a's right face
    result = place(lo, hi, B, x, 0.5, TABLE_TOP, HOSTS)
    if ok:
        assert_box(result, (x - 0.02, 0.48, TABLE_TOP), (x + 0.02, 0.52, TABLE_TOP + 0.04))
    else:
        assert result is None


@pytest.mark.parametrize(("gap", "crowding"), [(ROOM - 0.005, 2), (ROOM + 0.005, 0)])
def test_a_workable_placement_with_little_room_to_a_neighbour_is_crowded(gap, crowding):
    lo, hi = boxes()
    x = -0.175 + gap + 0.02  # b's left face ``gap`` right of a's right face
    out = place_batch(lo[None], hi[None], np.array([B]), np.array([x]), np.array([0.5]),
                      np.array([TABLE_TOP]), HOSTS)  # fmt: skip
    assert out.works[0] and out.crowding[0] == crowding


@pytest.mark.parametrize(("room", "crowding"), [(EDGE_ROOM - 0.005, 1), (EDGE_ROOM + 0.005, 0)])
def test_a_workable_placement_near_its_carriers_edge_is_less_crowded(room, crowding):
    """Near the edge ranks between roomy and near a neighbour."""
    lo, hi = boxes()
    x = 0.4 - room - 0.02  # b's right face ``room`` in from the table's right edge
    out = place_batch(lo[None], hi[None], np.array([B]), np.array([x]), np.array([0.8]),
                      np.array([TABLE_TOP]), HOSTS)  # fmt: skip
    assert out.works[0] and out.crowding[0] == crowding


def test_a_placement_well_inside_a_container_is_not_crowded():
    lo, hi = boxes()
    out = place_batch(lo[None], hi[None], np.array([B]), np.array([0.2]), np.array([0.6]),
                      np.array([TABLE_TOP + CONTAINER_FLOOR]), HOSTS)  # fmt: skip
    assert out.works[0] and out.crowding[0] == 0


def test_a_part_beside_the_spot_keeps_the_clearance_an_object_does():
    # Seen from one side, a part's box falls short of the part as an object's does.
    lo, hi = boxes()
    for gap, fits in ((OBJECT_CLEARANCE - 0.005, False), (OBJECT_CLEARANCE + 0.005, True)):
        x = 0.1 - gap - 0.02  # b's right face ``gap`` left of the bin's outer side
        result = place(lo, hi, B, x, 0.6, TABLE_TOP, HOSTS)
        if fits:
            assert_box(result, (x - 0.02, 0.58, TABLE_TOP), (x + 0.02, 0.62, TABLE_TOP + 0.04))
        else:
            assert result is None


def test_collides_with_clearance_argument():
    lo, hi = boxes()
    # b 5 mm right of a: within the default clearance, clear of a zero one.
    moved = _moved(lo, hi, B, cube_at(-0.175 + 0.005 + 0.02, 0.5, TABLE_TOP, 0.04))
    assert collides(*moved, B, HOSTS.walls)
    assert not collides(*moved, B, HOSTS.walls, clearance=0.0)


def test_unobserved_segment_is_ignored():
    lo, hi = boxes()
    lo[A] = hi[A] = np.nan
    # Where a would be, b now lands on the table.
    result = place(lo, hi, B, -0.2, 0.5, TABLE_TOP, HOSTS)
    assert_box(result, (-0.22, 0.48, TABLE_TOP), (-0.18, 0.52, TABLE_TOP + 0.04))


# --------------------------------------------------------------------------- containers

FLOOR = TABLE_TOP + CONTAINER_FLOOR  # the bin's inner floor


def test_lowered_into_container_well_inside():
    lo, hi = boxes()
    assert settle(lo, hi, B, 0.2, 0.6, FLOOR, HOSTS.hosts, HOSTS.open_tops) == (
        pytest.approx(FLOOR),
        BIN,
    )
    result = place(lo, hi, B, 0.2, 0.6, FLOOR, HOSTS)
    assert_box(result, (0.18, 0.58, FLOOR), (0.22, 0.62, FLOOR + 0.04))


@pytest.mark.parametrize(
    ("side_gap", "ok"), [(WALL_INSET - 0.005, False), (WALL_INSET + 0.005, True)]
)
def test_wall_inset_edge(side_gap, ok):
    lo, hi = boxes()
    x = 0.1 + side_gap + 0.02  # b's left face ``side_gap`` inside the bin's left side
    assert settle(lo, hi, B, x, 0.6, FLOOR, HOSTS.hosts, HOSTS.open_tops)[1] == BIN
    result = place(lo, hi, B, x, 0.6, FLOOR, HOSTS)
    if ok:
        assert_box(result, (x - 0.02, 0.58, FLOOR), (x + 0.02, 0.62, FLOOR + 0.04))
    else:
        assert result is None


def test_wall_inset_applies_on_the_far_side_too():
    lo, hi = boxes()
    y = 0.7 - (WALL_INSET - 0.005) - 0.02  # b's back face 1 cm inside the bin's back side
    assert place(lo, hi, B, 0.2, y, FLOOR, HOSTS) is None
    y = 0.7 - (WALL_INSET + 0.005) - 0.02
    assert place(lo, hi, B, 0.2, y, FLOOR, HOSTS) is not None


def test_release_above_rim_of_known_container_falls_in():
    lo, hi = boxes()
    z = TABLE_TOP + 0.15  # 5 cm above the rim
    assert settle(lo, hi, B, 0.2, 0.6, z, HOSTS.hosts, HOSTS.open_tops) == (
        pytest.approx(FLOOR),
        BIN,
    )
    # The rim is 9 cm above the floor: the object falls far more than DROP_LIMIT.
    assert place(lo, hi, B, 0.2, 0.6, z, HOSTS) is None


def test_release_at_rim_of_unknown_host_rests_on_it():
    lo, hi = boxes()
    rim = TABLE_TOP + 0.1
    closed = Hosts(HOSTS.walls, HOSTS.hosts, np.zeros(4, bool))
    assert settle(lo, hi, B, 0.2, 0.6, rim, closed.hosts, closed.open_tops) == (
        pytest.approx(rim),
        BIN,
    )
    assert settle(lo, hi, B, 0.2, 0.6, rim, HOSTS.hosts, HOSTS.open_tops) == (
        pytest.approx(FLOOR),
        BIN,
    )


def test_release_into_shallow_known_container_is_not_a_drop():
    # A tray-like container whose rim is 3 cm above its floor: released at the rim,
    # the object falls in by less than DROP_LIMIT.
    lo, hi = boxes()
    hi[BIN, 2] = FLOOR + 0.03
    result = place(lo, hi, B, 0.2, 0.6, FLOOR + 0.03, HOSTS)
    assert_box(result, (0.18, 0.58, FLOOR), (0.22, 0.62, FLOOR + 0.04))


# --------------------------------------------------------------------------- overhead parts


def test_slide_in_corridor_under_a_layer_must_be_free():
    # A shelf layer (environment) over the back of the table, 10 cm up; the object
    # is slid in from the robot's side (-y) at the target height.
    layer = ((-0.4, 0.75, TABLE_TOP + 0.1), (0.4, 0.9, TABLE_TOP + 0.12))
    lo, hi = boxes(layer)
    walls = np.array([True, True, False, False, True])
    assert placement_free(lo, hi, B, -0.2, 0.82, TABLE_TOP, walls)
    # An object in front of the spot, in the corridor: blocked.
    blocker = cube_at(-0.2, 0.7, TABLE_TOP, 0.03)
    lo2, hi2 = boxes(layer, blocker)
    walls2 = np.append(walls, False)
    assert not placement_free(lo2, hi2, B, -0.2, 0.82, TABLE_TOP, walls2)


def test_picking_from_under_a_layer_may_not_shove_an_object_in_front():
    # b stands under a layer; the skill slides it out toward the robot (-y) before it
    # lifts it, so a cube in front of it on that way would be pushed ahead of it.
    layer = ((-0.4, 0.6, TABLE_TOP + 0.1), (0.4, 0.9, TABLE_TOP + 0.12))

    def hosts(*objects: bool) -> Hosts:
        extra = [False] * len(objects)
        return Hosts(
            walls=np.array([True, True, False, False, True, *objects]),
            hosts=np.array([False, True, False, False, False, *extra]),
            open_tops=np.array([False, True, False, False, False, *extra]),
        )

    lo, hi = boxes(layer)
    assert place_reason(lo, hi, B, -0.3, 0.4, TABLE_TOP, hosts()) == ""
    lo, hi = boxes(layer, cube_at(-0.05, 0.55, TABLE_TOP, 0.03))
    assert place_reason(lo, hi, B, -0.3, 0.4, TABLE_TOP, hosts(False)) == "slide_out"
    # Beside that way, 5 mm clear of b's footprint, the cube is not shoved (a placement
    # would keep a centimetre from it), nor is a cube beside b itself.
    lo, hi = boxes(layer, cube_at(-0.01, 0.55, TABLE_TOP, 0.03))
    assert place_reason(lo, hi, B, -0.3, 0.4, TABLE_TOP, hosts(False)) == ""
    lo, hi = boxes(layer, cube_at(-0.01, 0.69, TABLE_TOP, 0.03))
    assert place_reason(lo, hi, B, -0.3, 0.4, TABLE_TOP, hosts(False)) == ""
    # A layer behind b, none above it: b is lifted straight up, and the cube stays.
    behind = ((-0.4, 0.75, TABLE_TOP + 0.1), (0.4, 0.9, TABLE_TOP + 0.12))
    lo, hi = boxes(behind, cube_at(-0.05, 0.55, TABLE_TOP, 0.03))
    assert place_reason(lo, hi, B, -0.3, 0.4, TABLE_TOP, hosts(False)) == ""


# --------------------------------------------------------------------------- push_to


def test_free_push_shifts_the_box_exactly():
    lo, hi = boxes()
    result = push_to(lo, hi, B, 0.1, 0.0, HOSTS)
    assert_box(result, (0.03, 0.68, TABLE_TOP), (0.07, 0.72, TABLE_TOP + 0.04))


def test_free_diagonal_push():
    lo, hi = boxes()
    result = push_to(lo, hi, A, 0.05, -0.1, HOSTS)
    assert_box(result, (-0.175, 0.375, TABLE_TOP), (-0.125, 0.425, TABLE_TOP + 0.05))


def test_push_does_not_move_the_input_boxes():
    lo, hi = boxes()
    lo0, hi0 = lo.copy(), hi.copy()
    push_to(lo, hi, B, 0.1, 0.0, HOSTS)
    np.testing.assert_array_equal(lo, lo0)
    np.testing.assert_array_equal(hi, hi0)


@pytest.mark.parametrize("dy", [0.2, 0.3])
def test_push_off_the_table_is_rejected(dy):
    # dy=0.2: b's centre ends on the table's back edge, overhanging; 0.3: clear off it.
    lo, hi = boxes()
    assert push_to(lo, hi, B, 0.0, dy, HOSTS) is None
    assert push_to(lo, hi, B, 0.0, 0.15, HOSTS) is not None


def test_push_into_an_object_on_the_way_is_rejected():
    lo, hi = boxes()
    assert_box(
        push_to(lo, hi, A, 0.2, 0.0, HOSTS),
        (-0.025, 0.475, TABLE_TOP),
        (0.025, 0.525, TABLE_TOP + 0.05),
    )
    blocker = ((-0.1, 0.48, TABLE_TOP), (-0.06, 0.52, TABLE_TOP + 0.04))
    lo, hi = boxes(blocker)
    assert push_to(lo, hi, A, 0.2, 0.0, hosts_with_objects(1)) is None


def test_long_push_finds_a_thin_object_anywhere_on_its_way():
    # A 1 cm slab 5.5 cm ahead of a: between the checks of a push judged at 4 points.
    slab = ((-0.155, 0.48, TABLE_TOP), (-0.145, 0.52, TABLE_TOP + 0.04))
    lo, hi = boxes(slab)
    assert push_to(lo, hi, A, 0.4, 0.0, hosts_with_objects(1)) is None


@pytest.mark.parametrize(("gap", "ok"), [(PUSHER_ROOM - 0.01, False), (PUSHER_ROOM + 0.01, True)])
def test_pusher_room_behind_the_object(gap, ok):
    # An object ``gap`` behind b (on the -x side) for a push in +x.
    behind = ((-0.07 - gap - 0.04, 0.68, TABLE_TOP), (-0.07 - gap, 0.72, TABLE_TOP + 0.04))
    lo, hi = boxes(behind)
    result = push_to(lo, hi, B, 0.1, 0.0, hosts_with_objects(1))
    if ok:
        assert_box(result, (0.03, 0.68, TABLE_TOP), (0.07, 0.72, TABLE_TOP + 0.04))
    else:
        assert result is None


def test_pusher_room_depends_on_push_direction():
    # An object 1.5 cm right of b: behind b for a push in -x (no room for the pusher),
    # beside it for a push in -y (clear of it by more than OBJECT_CLEARANCE).
    ahead = ((-0.015, 0.68, TABLE_TOP), (0.025, 0.72, TABLE_TOP + 0.04))
    lo, hi = boxes(ahead)
    assert push_to(lo, hi, B, -0.1, 0.0, hosts_with_objects(1)) is None
    assert_box(
        push_to(lo, hi, B, 0.0, -0.1, hosts_with_objects(1)),
        (-0.07, 0.58, TABLE_TOP),
        (-0.03, 0.62, TABLE_TOP + 0.04),
    )


def test_zero_push_returns_the_box_unchanged():
    lo, hi = boxes()
    result = push_to(lo, hi, B, 0.0, 0.0, HOSTS)
    assert_box(result, _B[0], _B[1])
    assert not np.shares_memory(result[0], lo) and not np.shares_memory(result[1], hi)


# --------------------------------------------------------------------------- properties

# a's footprint is 5 cm: from these strips it keeps clear of b, the bin
# and the table's edges (in front of everything, or behind everything).
_X = st.floats(-0.37, 0.37, allow_nan=False)
_Y = st.one_of(st.floats(0.33, 0.43, allow_nan=False), st.floats(0.77, 0.87, allow_nan=False))
_LIFT = st.floats(0.0, DROP_LIMIT - 0.001, allow_nan=False)


@settings(max_examples=100, deadline=None)
@given(_X, _Y, _LIFT)
def test_place_on_open_table_puts_bottom_centre_where_told(x, y, lift):
    lo, hi = boxes()
    result = place(lo, hi, A, x, y, TABLE_TOP + lift, HOSTS)
    assert result is not None
    new_lo, new_hi = result
    centre = (new_lo + new_hi) / 2.0
    assert centre[:2].tolist() == pytest.approx([x, y], abs=1e-12)
    assert new_lo[2] == pytest.approx(TABLE_TOP, abs=1e-12)
    assert (new_hi - new_lo).tolist() == pytest.approx((hi[A] - lo[A]).tolist(), abs=1e-12)


def test_nothing_rests_on_a_frame_top():
    # A shelf frame (side walls, back) around a layer: its box top is no surface.
    frame = ((-0.4, 0.3, TABLE_TOP), (0.4, 0.9, TABLE_TOP + 0.5))
    layer = ((-0.38, 0.3, TABLE_TOP + 0.2), (0.38, 0.88, TABLE_TOP + 0.22))
    lo, hi = boxes(frame, layer)
    walls = np.array([True, True, False, False, True, True])
    no = np.zeros(6, bool)
    plain = Hosts(walls, no, no)
    topless = Hosts(walls, no, no, np.array([False, False, False, False, True, False]))
    top = TABLE_TOP + 0.5
    assert settle(lo, hi, A, 0.0, 0.6, top, plain.hosts, plain.open_tops) == (
        pytest.approx(top),
        4,
    )
    assert settle(lo, hi, A, 0.0, 0.6, top, no, no, topless.topless) == (
        pytest.approx(TABLE_TOP + 0.22),
        5,
    )
    assert place(lo, hi, A, 0.0, 0.6, top, plain) is not None
    assert place(lo, hi, A, 0.0, 0.6, top, topless) is None  # a 28 cm drop onto the layer


# --------------------------------------------------------------------------- resting boxes


def test_a_release_below_a_flat_object_under_the_spot_is_occupied():
    from placekit import place_reason

    plate = ((-0.3, 0.7, TABLE_TOP), (-0.2, 0.8, TABLE_TOP + 0.012))  # 1.2 cm thin
    lo, hi = boxes(plate)
    hosts = hosts_with_objects(1)
    # Aimed at the table's top, the box would come down on the plate: stopped short.
    assert place_reason(lo, hi, B, -0.25, 0.75, TABLE_TOP, hosts) == "occupied"
    # Released at the plate's top it stacks on it, and beside the plate it rests on the table.
    assert place_reason(lo, hi, B, -0.25, 0.75, TABLE_TOP + 0.012, hosts) == ""
    assert place_reason(lo, hi, B, -0.3, 0.4, TABLE_TOP, hosts) == ""


def test_an_object_seen_only_from_above_reaches_down_to_what_carries_it():
    from neurosym.planner.placement import REST_GAP, rested_boxes

    in_bin = ((0.15, 0.55, TABLE_TOP + 0.04), (0.2, 0.6, TABLE_TOP + 0.04))  # its top face
    hovering = ((-0.3, 0.7, TABLE_TOP + REST_GAP / 2), (-0.25, 0.75, TABLE_TOP + 0.05))
    lo, hi = boxes(in_bin, hovering)
    movable = np.array([False, False, True, True, True, True])
    rested = rested_boxes(lo, hi, movable, hosts_with_objects(2))
    assert rested[4, 2] == pytest.approx(TABLE_TOP + CONTAINER_FLOOR)  # the bin's floor
    assert rested[5, 2] == lo[5, 2]  # within REST_GAP of the table: left as seen
    np.testing.assert_array_equal(np.delete(rested, 4, axis=0), np.delete(lo, 4, axis=0))


def test_a_uniform_release_at_the_table_over_a_tray_lands_on_the_tray():
    from plankit import domain, flat_scene

    from neurosym.planner.geometry import SceneGeometry, skill_geometries

    s = flat_scene()  # the tray: a 2 cm slab on the table's right half
    geometry = SceneGeometry.of(s, domain(), np.array([k == "object" for k in s.kind]))
    place_skill = skill_geometries(domain())["pick_place"]
    b = s.boxes()
    red, tray = s.index("red_box"), s.index("tray")
    # Centred 1 cm inside the tray's left edge: the box overhangs onto the table.
    params = np.array([[float(b.lo[tray, 0]) + 0.01, 0.6, TABLE_TOP - 0.01]])
    support = place_skill.land(b.lo[None], b.hi[None], np.array([red]), params, geometry)
    assert support.tolist() == [tray] and params[0, 2] == pytest.approx(b.hi[tray, 2])


@settings(max_examples=60, deadline=None)
@given(
    st.integers(0, 2**32 - 1),
    st.integers(1, 12),
    st.sampled_from([None, np.array([True, True, False, False, False])]),
)
def test_a_path_is_blocked_exactly_where_one_of_its_stops_collides(seed, checks, walls):
    rng = np.random.default_rng(seed)
    b, s = 6, 5
    lo = rng.uniform(-0.3, 0.3, (b, s, 3))
    hi = lo + rng.uniform(0.02, 0.3, (b, s, 3))
    lo[0, 3] = hi[0, 3] = np.nan  # a segment without a box
    o = rng.integers(2, s, b)
    o[0] = 2
    rows = np.arange(b)
    path = lo[rows, o][None] + rng.uniform(-0.2, 0.2, (checks, b, 3))
    each = []
    for stop in path:  # every stop on its own, as boxes with the object moved there
        at_lo, at_hi = lo.copy(), hi.copy()
        at_lo[rows, o], at_hi[rows, o] = stop, stop + hi[rows, o] - lo[rows, o]
        each.append(collides_batch(at_lo, at_hi, o, walls))
    np.testing.assert_array_equal(path_collides_batch(lo, hi, o, path, walls), np.any(each, 0))
