"""Greedy CEM and random shooting on the oracle: they solve easy goals within every budget."""

from __future__ import annotations

import json

import numpy as np
import pytest
from plankit import (
    CLEAR_FIRST,
    IMPOSSIBLE,
    ONE_STEP,
    THREE_STEP,
    SlowOracle,
    flat_scene,
    goal_holds,
    on_matrix,
    replay,
    solve,
    stacked_scene,
)

from neurosym.planner.baselines import GreedyCEM, RandomShooting

#: Small sample counts keep these fast; the 1-step goal needs no more on the oracle.
FAST = {
    GreedyCEM: {"cem_samples": 120, "cem_iterations": 2},
    RandomShooting: {"shooting_sequences": 1000},
}
BASELINES = [GreedyCEM, RandomShooting]
SETUP_SECONDS = 0.05


def run(planner, scene, text, **settings):
    return solve(scene, text, planner=planner, **{**FAST[planner], **settings})


def covered_at_each_step(scene, plan) -> list[set[int]]:
    """Per step: the movable segments with a movable segment on top, before the step."""
    out = []
    for k in range(len(plan)):
        state, _ = replay(scene, plan[:k])
        on = on_matrix(state.relations[0])
        movable = state.movable[0] >= 0.5
        out.append({int(b) for b in np.flatnonzero((on & movable[:, None]).any(axis=0))})
    return out


@pytest.mark.parametrize("planner", BASELINES, ids=lambda p: p.name)
@pytest.mark.parametrize("seed", [0, 1])
def test_solves_the_one_step_goal(planner, seed):
    s = flat_scene()
    result, _ = run(planner, s, ONE_STEP, seed=seed)
    assert result.found
    assert len(result.plan) == 1
    assert result.tree.names[result.plan[0].action.target] == "red_box"
    assert np.all(result.plan[-1].literals >= 0.5)
    final, valid = replay(s, result.plan)
    assert all(valid) and goal_holds(s, ONE_STEP, final)


@pytest.mark.parametrize("planner", BASELINES, ids=lambda p: p.name)
def test_goal_already_true(planner):
    result, _ = run(planner, stacked_scene(), "on(blue_box, red_box)")
    assert result.found and result.plan == []


@pytest.mark.parametrize("planner", BASELINES, ids=lambda p: p.name)
@pytest.mark.parametrize("max_depth", [0, 1, 2])
def test_max_depth_bounds_the_plan(planner, max_depth):
    result, _ = run(planner, stacked_scene(), THREE_STEP, max_depth=max_depth, time_limit=2.0)
    assert len(result.plan) <= max_depth
    assert max(n.depth for n in result.tree.nodes) <= max_depth
    if max_depth < 3:
        assert not result.found


@pytest.mark.parametrize("planner", BASELINES, ids=lambda p: p.name)
def test_time_limit_holds(planner):
    """A successor at 2 ms per state, so that one CEM choice (2 x 100 samples) or one
    depth of random shooting (2000 sequences) alone takes longer than the 0.3 s limit:
    the clock must cut them short, not wait for them."""
    limit = 0.3
    big = {"cem_samples": 100, "shooting_sequences": 2000, "chunk": 32}
    slow = SlowOracle(seconds_per_state=2e-3)
    result, wall = solve(
        stacked_scene(),
        IMPOSSIBLE,
        planner=planner,
        successor=slow,
        time_limit=limit,
        max_depth=20,
        **big,
    )
    assert not result.found
    assert wall <= limit * 1.1 + SETUP_SECONDS, wall


@pytest.mark.parametrize("planner", BASELINES, ids=lambda p: p.name)
def test_time_limit_holds_on_the_plain_oracle(planner):
    limit = 0.3
    result, wall = solve(stacked_scene(), IMPOSSIBLE, planner=planner, time_limit=limit)
    assert not result.found
    assert wall <= limit * 1.1 + SETUP_SECONDS, wall


@pytest.mark.parametrize("planner", BASELINES, ids=lambda p: p.name)
def test_deterministic_for_a_seed(planner):
    a, _ = run(planner, flat_scene(), ONE_STEP, seed=4)
    b, _ = run(planner, flat_scene(), ONE_STEP, seed=4)
    assert json.dumps(a.tree.to_json()) == json.dumps(b.tree.to_json())


@pytest.mark.parametrize("planner", BASELINES, ids=lambda p: p.name)
def test_plans_respect_preconditions(planner):
    """No step acts on an object that has something on it when the step starts."""
    s = stacked_scene()
    for seed in (0, 1) if planner is RandomShooting else (0,):
        result, _ = run(planner, s, THREE_STEP, seed=seed, max_depth=3, time_limit=2.0)
        for step, covered in zip(result.plan, covered_at_each_step(s, result.plan), strict=True):
            assert step.action.target not in covered, result.tree.describe(step)
        _, valid = replay(s, result.plan)
        assert all(valid)


def test_random_shooting_clears_before_moving():
    """A goal that needs blue_box off red_box first: each sequence's choices come from
    the state it has reached, not from the start (where red_box may not be picked)."""
    s = stacked_scene()
    result, _ = run(RandomShooting, s, CLEAR_FIRST, shooting_sequences=2000, max_depth=2)
    assert result.found
    assert len(result.plan) == 2
    final, valid = replay(s, result.plan)
    assert all(valid) and goal_holds(s, CLEAR_FIRST, final)


def test_greedy_cem_clears_before_moving():
    s = stacked_scene()
    result, _ = run(GreedyCEM, s, CLEAR_FIRST, max_depth=3)
    names = [result.tree.names[n.action.target] for n in result.plan]
    assert "red_box" not in names[:1]
    for step, covered in zip(result.plan, covered_at_each_step(s, result.plan), strict=True):
        assert step.action.target not in covered
