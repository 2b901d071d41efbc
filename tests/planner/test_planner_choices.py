"""Which (skill, object, support) choices the planner considers."""

from __future__ import annotations

import numpy as np
import plankit

from neurosym.planner.choices import ChoiceGenerator


def placements(scene, text: str) -> dict[str, set[str]]:
    goal = plankit.goal(text, scene)
    choices = ChoiceGenerator(scene, plankit.domain(), goal)
    movable = np.array([k == "object" for k in scene.kind], float)
    out: dict[str, set[str]] = {}
    for c in choices.candidates(movable):
        if c.support >= 0:
            out.setdefault(scene.names[c.target], set()).add(scene.names[c.support])
    return out


def test_an_object_whose_goal_is_where_it_goes_is_placed_only_there():
    scene = plankit.flat_scene()
    found = placements(scene, "on(red_box, tray) and left(green_box, blue_box)")
    assert found["red_box"] == {"tray"}
    # A relation: anywhere it may hold, onto its partner too (the goal relates the two).
    assert found["green_box"] == {"table", "tray", "blue_box"}
    assert found["blue_box"] == {"table", "tray"}  # the reference may move too


def test_a_stacked_object_may_make_way_anywhere():
    # blue_box rests on red_box: it may have to go elsewhere before it goes onto red_box.
    found = placements(plankit.stacked_scene(), "on(blue_box, tray)")
    assert found["blue_box"] == {"table", "tray"}


def test_a_negated_placement_restricts_nothing():
    found = placements(plankit.flat_scene(), "not on(red_box, tray)")
    assert found["red_box"] == {"table", "tray"}
