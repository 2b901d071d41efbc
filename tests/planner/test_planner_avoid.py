"""Steps to avoid: matching, and every planner leaving them out at the root only."""

from __future__ import annotations

import numpy as np
import pytest
from plankit import ONE_STEP, flat_scene, replay, solve

from neurosym.planner.actions import Action, ActionBatch
from neurosym.planner.avoid import AVOID_DISTANCE, Avoid
from neurosym.planner.baselines import GreedyCEM, RandomShooting
from neurosym.planner.search import BestFirstSearch


def test_matches_same_skill_object_support_and_near_parameters() -> None:
    tried = Action("pick_place", 2, 1, (0.2, 0.6, 0.42))
    batch = ActionBatch(
        "pick_place",
        np.array([2, 2, 2, 3]),
        np.array([1, 1, 0, 1]),
        np.array(
            [
                [0.21, 0.61, 0.42],  # near: the same step
                [0.2 + 2 * AVOID_DISTANCE, 0.6, 0.42],  # elsewhere on the support
                [0.2, 0.6, 0.42],  # onto another support
                [0.2, 0.6, 0.42],  # another object
            ]
        ),
    )
    assert Avoid((tried,)).matches(batch).tolist() == [True, False, False, False]
    push = ActionBatch("push", np.array([2]), np.array([-1]), np.array([[0.2, 0.6]]))
    assert not Avoid((tried,)).matches(push).any()
    assert not Avoid() and Avoid((tried,))


@pytest.mark.parametrize("planner", [BestFirstSearch, GreedyCEM, RandomShooting])
def test_no_plan_begins_with_an_avoided_step(planner) -> None:
    scene = flat_scene()
    first, _ = solve(scene, ONE_STEP, planner=planner, seed=0)
    assert first.found
    tried = first.plan[0].action
    again, _ = solve(scene, ONE_STEP, planner=planner, seed=0, avoid=Avoid((tried,)))
    assert again.found
    step = again.plan[0].action
    gap = np.linalg.norm(np.subtract(step.params, tried.params))
    same = (step.skill, step.target, step.support) == (tried.skill, tried.target, tried.support)
    assert not same or gap > AVOID_DISTANCE
    _, valid = replay(scene, again.plan)
    assert all(valid)


def test_the_tree_says_which_proposals_were_tried_before() -> None:
    scene = flat_scene()
    first, _ = solve(scene, ONE_STEP)
    tried = first.plan[0].action
    again, _ = solve(scene, ONE_STEP, avoid=Avoid((tried,), near=0.2))
    root = again.tree.nodes[0]
    assert root.rejected.get("tried", 0) > 0
    # Only the root is held to it: deeper expansions never reject a proposal as tried.
    assert all("tried" not in n.rejected for n in again.tree.nodes[1:])
