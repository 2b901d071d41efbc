"""Skill proposals for data collection, including the ones meant to hide an object."""

from __future__ import annotations

import numpy as np
import pytest
from simkit import TABLE_TOP, thing

from neurosym.sim.camera import CameraSpec, render
from neurosym.sim.labels import compute_labels, newly_hidden
from neurosym.sim.proposals import (
    PUSH_LENGTH,
    execute_step,
    occluding_place,
    occluding_push,
    predicted_hidden,
    random_pick_place,
    random_push,
    random_skill,
)
from neurosym.sim.scenes import generate_world
from neurosym.sim.skills import push_has_room
from neurosym.sim.world import World

CAMERA = CameraSpec((0.0, -0.4, 1.2), (0.0, 0.6, 0.3))


@pytest.mark.parametrize("family", ["shelf", "table", "drawer"])
def test_random_proposals_are_executable(family: str) -> None:
    rng = np.random.default_rng(5)
    with generate_world(family, 21) as world:
        pushed = random_push(world, rng)
        assert pushed is not None and pushed.skill == "push"
        length = float(np.hypot(pushed.params["dx"], pushed.params["dy"]))
        assert PUSH_LENGTH[0] - 1e-9 <= length <= PUSH_LENGTH[1] + 1e-9
        assert push_has_room(world, pushed.object, pushed.params["dx"], pushed.params["dy"])
        placed = random_pick_place(world, rng)
        assert placed is not None and placed.support in world.names
        assert world.body(placed.support).kind == "environment"
        result = execute_step(world, placed)
        assert result.skill == "pick_place" and result.object == placed.object
        assert random_skill(world, rng) is not None
        assert set(placed.params) == {"x", "y", "z"}


def walled_table(world: World) -> None:
    world.camera = CAMERA
    world.add_object(thing("wall", (0.4, 0.05, 0.3), (0.0, 0.5, TABLE_TOP), mass=2.0))
    world.add_object(thing("pebble", (0.04, 0.04, 0.04), (0.3, 0.4, TABLE_TOP)))
    world.settle()


def test_prediction_sees_what_the_camera_sees(table_world: World) -> None:
    walled_table(table_world)
    lo, hi = table_world.box("pebble")
    assert not predicted_hidden(table_world, "pebble", lo, hi)
    behind = np.array([-0.3, 0.18, 0.0])
    assert predicted_hidden(table_world, "pebble", lo + behind, hi + behind)


def test_occluding_place_hides_the_object(table_world: World) -> None:
    walled_table(table_world)
    before = compute_labels(table_world, render(table_world))
    proposal = occluding_place(table_world, np.random.default_rng(0), tries=64)
    assert proposal is not None and proposal.object == "pebble"
    result = execute_step(table_world, proposal)
    after = compute_labels(table_world, render(table_world))
    assert result.ok and "pebble" in newly_hidden(before, after)


def test_occluding_push_hides_the_object(table_world: World) -> None:
    walled_table(table_world)
    # beside the wall and a little behind it: a straight push slides it in behind
    table_world.bc.resetBasePositionAndOrientation(
        table_world.body("pebble").id, (0.22, 0.6, TABLE_TOP + 0.021), (0, 0, 0, 1)
    )
    table_world.settle()
    before = compute_labels(table_world, render(table_world))
    proposal = occluding_push(table_world, np.random.default_rng(0), tries=64)
    assert proposal is not None and proposal.object == "pebble"
    execute_step(table_world, proposal)
    after = compute_labels(table_world, render(table_world))
    assert "pebble" in newly_hidden(before, after)
