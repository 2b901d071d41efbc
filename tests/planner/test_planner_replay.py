"""Known steps replayed on a view: do they still reach the goal (neurosym.planner.replay)?"""

from __future__ import annotations

from dataclasses import replace

import plankit
import pytest
from plankit import CLEAR_FIRST, flat_scene, goal, solve, stacked_scene

from neurosym.lang.domain import default_domain
from neurosym.planner.actions import as_action
from neurosym.planner.avoid import Avoid
from neurosym.planner.choices import ChoiceGenerator
from neurosym.planner.export import to_plan
from neurosym.planner.replay import reaching, still_reaches

THRESHOLD = 0.7


def two_steps():
    """The stacked scene's plan: blue_box off red_box, then red_box onto the tray."""
    scene = stacked_scene()
    result, _ = solve(scene, CLEAR_FIRST)
    assert result.found and len(result.plan) == 2
    plan = to_plan(result.tree, result.plan, True, CLEAR_FIRST, result.stats)
    return scene, plan.steps


def reaches(scene, steps, avoid=None) -> bool:
    return still_reaches(
        plankit.oracle(), scene, goal(CLEAR_FIRST, scene), default_domain(), steps, THRESHOLD, avoid
    )


def test_a_found_plan_still_reaches_its_goal_on_its_own_view():
    scene, steps = two_steps()
    assert reaches(scene, steps)


def test_the_rest_of_a_plan_is_judged_on_the_new_view():
    scene, (clear, place) = two_steps()
    # After the first step worked, the new view has blue_box off red_box: the rest works.
    assert reaches(flat_scene(), [place])
    # On a view where blue_box is still on red_box, red_box cannot be picked up.
    assert not reaches(scene, [place])


def test_steps_that_cannot_be_replayed_do_not_reach_the_goal():
    scene, steps = two_steps()
    assert not reaches(scene, [])
    ghost = replace(steps[0], object="ghost")
    assert not reaches(scene, [ghost, steps[1]])
    # A first step the loop tried from here before is turned down, as the search does.
    avoid = Avoid((as_action(steps[0], scene, default_domain()),))
    assert not reaches(scene, steps, avoid)


def test_plans_replayed_together_have_one_length():
    scene, steps = two_steps()
    domain = default_domain()
    actions = [as_action(s, scene, domain) for s in steps]
    successor = plankit.oracle()
    choices = ChoiceGenerator(scene, domain, goal(CLEAR_FIRST, scene))
    root = successor.initial(scene)
    assert reaching(successor, choices, root, [actions, actions[::-1]], THRESHOLD).tolist() == [
        True,
        False,
    ]
    with pytest.raises(ValueError, match="one length"):
        reaching(successor, choices, root, [actions, actions[:1]], THRESHOLD)
