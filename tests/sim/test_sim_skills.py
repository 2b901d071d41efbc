"""Skills do what DESIGN.md says within stated tolerances, and fail fast and politely.

Tolerances: pick_place onto a free spot puts the box bottom-centre within
2 cm of the target; a 10 cm push on a table moves the centre within 3 cm of
the commanded displacement.
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pytest
from simkit import TABLE_TOP, slab, thing

from neurosym.sim.errors import SkillError
from neurosym.sim.parts import BoxPiece, PartSpec
from neurosym.sim.placement import free_spot
from neurosym.sim.skills import MAX_MOTION_STEPS, pick_place, push, push_has_room
from neurosym.sim.world import World

PICK_TOLERANCE = 0.02
PUSH_TOLERANCE = 0.03


def yaw_of(world: World, name: str) -> float:
    return p.getEulerFromQuaternion(world.pose(name)[1])[2]


def test_pick_place_onto_a_free_spot_tracks_and_keeps_yaw(table_world: World) -> None:
    table_world.add_object(thing("red_box", (0.05, 0.07, 0.06), (-0.2, 0.5, TABLE_TOP), yaw=0.6))
    table_world.add_object(thing("blue_can", (0.06, 0.06, 0.1), (0.0, 0.6, TABLE_TOP), "cylinder"))
    table_world.settle()
    yaw = yaw_of(table_world, "red_box")
    result = pick_place(table_world, "red_box", 0.2, 0.7, TABLE_TOP)
    assert result.ok, result.reason
    assert result.error < PICK_TOLERANCE
    lo, hi = table_world.box("red_box")
    np.testing.assert_allclose(result.achieved, [(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2]])
    assert abs(yaw_of(table_world, "red_box") - yaw) < math.radians(3)
    assert result.steps < MAX_MOTION_STEPS  # the target reached, not the step cap


def test_pick_place_from_under_one_shelf_layer_to_under_another() -> None:
    with World() as world:
        for name, z in (("shelf_bottom", 0.1), ("shelf_middle", 0.35), ("shelf_top", 0.6)):
            world.add_part(slab(name, (-0.4, 0.5, z - 0.02), (0.4, 0.8, z), room=0.2))
        world.add_object(thing("green_chips", (0.08, 0.03, 0.12), (0.1, 0.7, 0.1), "chip"))
        world.settle()
        result = pick_place(world, "green_chips", -0.2, 0.7, 0.35)
        assert result.ok, result.reason
        assert result.error < PICK_TOLERANCE


def test_pick_place_slides_in_under_a_cabinet_top_whose_box_reaches_the_floor() -> None:
    """The carcass is one body (top on two sides): its top is overhead piece by piece."""
    top = BoxPiece((0.3, 0.2, 0.01), (0.0, 0.0, 0.41))
    sides = [BoxPiece((0.01, 0.2, 0.2), (sx, 0.0, 0.2)) for sx in (-0.29, 0.29)]
    carcass = PartSpec("cabinet", "support", (0.0, 0.85, 0.0), (top, *sides), (0.5, 0.4, 0.3, 1))
    with World() as world:
        world.add_part(carcass)
        world.add_part(slab("drawer", (-0.25, 0.4, 0.2), (0.25, 0.95, 0.22)))  # pulled out
        world.add_object(thing("box", (0.06, 0.06, 0.06), (0.0, 0.5, 0.22)))
        world.settle()
        result = pick_place(world, "box", 0.0, 0.8, 0.22)  # under the cabinet's top
        assert result.ok, result.reason
        assert result.error < PICK_TOLERANCE


def test_pick_place_to_a_sampled_free_spot_on_a_tray_like_surface(table_world: World) -> None:
    table_world.add_object(thing("a", (0.05, 0.05, 0.05), (0.0, 0.6, TABLE_TOP)))
    spot = free_spot(table_world, "a", np.random.default_rng(0))
    assert spot is not None and spot.support == "table"
    result = pick_place(table_world, "a", *spot.xyz)
    assert result.ok and result.error < PICK_TOLERANCE


def test_push_ten_centimetres_on_a_table(table_world: World) -> None:
    table_world.add_object(thing("red_box", (0.06, 0.06, 0.08), (0.0, 0.6, TABLE_TOP)))
    table_world.settle()
    for dx, dy in ((0.1, 0.0), (0.0, -0.1), (-0.07, 0.07)):
        result = push(table_world, "red_box", dx, dy)
        assert result.ok, result.reason
        assert result.error < PUSH_TOLERANCE, (dx, dy, result.achieved)
        assert result.steps < MAX_MOTION_STEPS  # the target reached, not the step cap


def test_push_of_a_rotated_can(table_world: World) -> None:
    table_world.add_object(thing("can", (0.07, 0.07, 0.09), (0.0, 0.6, TABLE_TOP), "cylinder"))
    table_world.settle()
    result = push(table_world, "can", 0.05, 0.08)
    assert result.ok and result.error < PUSH_TOLERANCE


def test_target_off_the_world_fails_quickly_without_simulating(table_world: World) -> None:
    table_world.add_object(thing("a", (0.05, 0.05, 0.05), (0.0, 0.6, TABLE_TOP)))
    result = pick_place(table_world, "a", 5.0, 0.6, 0.4)
    assert not result.ok and "outside the workspace" in result.reason and result.steps == 0
    assert all(math.isnan(v) for v in result.achieved)


def test_place_in_mid_air_beside_the_table_reports_the_fall(table_world: World) -> None:
    table_world.add_object(thing("a", (0.05, 0.05, 0.05), (0.0, 0.6, TABLE_TOP)))
    result = pick_place(table_world, "a", 0.7, 0.6, TABLE_TOP)
    assert not result.ok and "fell" in result.reason
    assert result.achieved[2] == pytest.approx(0.0, abs=0.01)  # it is on the floor


def test_push_off_the_table_edge_reports_the_fall(table_world: World) -> None:
    table_world.add_object(thing("a", (0.05, 0.05, 0.05), (0.33, 0.6, TABLE_TOP)))
    table_world.settle()
    result = push(table_world, "a", 0.2, 0.0)
    assert not result.ok and "fell" in result.reason


def test_push_without_room_for_the_pusher_fails_at_once(table_world: World) -> None:
    table_world.add_object(thing("wall", (0.3, 0.04, 0.2), (0.0, 0.7, TABLE_TOP), mass=3.0))
    table_world.add_object(thing("a", (0.05, 0.05, 0.05), (0.0, 0.6525, TABLE_TOP)))
    table_world.settle()
    assert not push_has_room(table_world, "a", 0.0, -0.1)
    result = push(table_world, "a", 0.0, -0.1)
    assert not result.ok and "no room" in result.reason and result.steps == 0


def test_skill_errors_for_unknown_objects_parts_and_bad_numbers(table_world: World) -> None:
    table_world.add_object(thing("a", (0.05, 0.05, 0.05), (0.0, 0.6, TABLE_TOP)))
    with pytest.raises(SkillError, match="no segment named 'b'"):
        pick_place(table_world, "b", 0.0, 0.6, 0.4)
    with pytest.raises(SkillError, match="environment"):
        push(table_world, "table", 0.1, 0.0)
    with pytest.raises(SkillError, match="x=nan"):
        pick_place(table_world, "a", math.nan, 0.6, 0.4)
    with pytest.raises(SkillError, match="dx=2.0"):
        push(table_world, "a", 2.0, 0.0)


def test_zero_push_is_a_no_op(table_world: World) -> None:
    table_world.add_object(thing("a", (0.05, 0.05, 0.05), (0.0, 0.6, TABLE_TOP)))
    result = push(table_world, "a", 0.0, 0.0)
    assert result.ok and result.achieved == (0.0, 0.0)
