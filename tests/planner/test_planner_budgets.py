"""Every budget of the best-first search holds, and running out returns the best partial plan."""

from __future__ import annotations

import numpy as np
import pytest
from plankit import (
    IMPOSSIBLE,
    THREE_STEP,
    SoftOracle,
    flat_scene,
    goal,
    solve,
    stacked_scene,
)

from neurosym.errors import NeurosymError
from neurosym.lang.domain import default_domain
from neurosym.planner.budget import fewest_moves
from neurosym.planner.search import SearchConfig

#: Seconds allowed beyond +10 % of a time limit for set-up (first successor call, scoring).
SETUP_SECONDS = 0.05


def best_end(tree) -> int:
    """The node a partial plan must end at: best score, then shallowest, then first."""
    return max(tree.nodes, key=lambda n: (n.score, -n.depth, -n.id)).id


@pytest.mark.parametrize("max_nodes", [0, 1, 3, 7])
def test_max_nodes_bounds_expansions(max_nodes):
    result, _ = solve(stacked_scene(), IMPOSSIBLE, max_nodes=max_nodes)
    assert not result.found
    expanded = [n for n in result.tree.nodes if n.expanded]
    assert len(expanded) <= max_nodes
    assert result.stats["expanded"] == len(expanded)
    # The budget, not the frontier, stopped it: it used every expansion it had.
    assert len(expanded) == max_nodes
    assert result.stats["generated"] == len(result.tree.nodes) - 1


@pytest.mark.parametrize("max_depth", [0, 1, 2])
def test_max_depth_bounds_the_plan(max_depth):
    """The 3-step goal cannot be reached in fewer steps; nothing goes deeper than allowed."""
    result, _ = solve(stacked_scene(), THREE_STEP, max_depth=max_depth, max_nodes=15)
    assert not result.found
    assert len(result.plan) <= max_depth
    assert max(n.depth for n in result.tree.nodes) <= max_depth
    assert all(not n.expanded for n in result.tree.nodes if n.depth == max_depth)


def test_max_depth_three_is_enough_for_the_three_step_goal():
    result, _ = solve(stacked_scene(), THREE_STEP, max_depth=3)
    assert result.found and len(result.plan) == 3


@pytest.mark.parametrize("samples", [16, 128])
def test_time_limit_holds(samples):
    """A goal no state satisfies, unbounded nodes and depth: only the clock stops it."""
    limit = 0.3
    result, wall = solve(
        stacked_scene(),
        IMPOSSIBLE,
        time_limit=limit,
        max_nodes=10**6,
        max_depth=50,
        samples=samples,
    )
    assert not result.found
    assert wall <= limit * 1.1 + SETUP_SECONDS, wall
    assert result.stats["seconds"] <= wall + 1e-4  # stats round to 0.1 ms
    assert result.stats["expanded"] >= 1  # it did search


def test_zero_time_limit_returns_the_start():
    result, wall = solve(stacked_scene(), THREE_STEP, time_limit=0.0)
    assert not result.found and result.plan == []
    assert result.stats["expanded"] == 0
    assert wall < SETUP_SECONDS * 2


@pytest.mark.parametrize("budget", [{"max_nodes": 4}, {"max_depth": 1}, {"time_limit": 0.05}])
def test_out_of_budget_returns_the_best_scoring_path(budget):
    result, _ = solve(stacked_scene(), IMPOSSIBLE, **{"max_nodes": 10**6, **budget})
    assert not result.found
    tree = result.tree
    end = best_end(tree)
    assert tree.plan == tree.path(end)
    assert [n.id for n in result.plan] == tree.plan[1:]


def test_partial_plan_makes_progress_with_graded_scores():
    """With graded probabilities the best partial plan is real progress, not the start.

    Both boxes clear, goal needs 2 steps (red onto the tray, blue onto red); with
    one step allowed, the plan is one of them and scores above the start.
    """
    result, _ = solve(
        flat_scene(), THREE_STEP, successor=SoftOracle(), max_depth=1, max_nodes=50
    )
    assert not result.found
    tree = result.tree
    assert len(result.plan) == 1
    assert result.plan[-1].score == max(n.score for n in tree.nodes)
    assert result.plan[-1].score > tree.nodes[0].score * 10
    # one literal achieved (0.9 * 0.9), the other not
    assert np.sum(result.plan[-1].literals >= 0.5) == 1


def test_soft_oracle_still_solves_with_enough_depth():
    result, _ = solve(flat_scene(), THREE_STEP, successor=SoftOracle())
    assert result.found and len(result.plan) == 2


@pytest.mark.parametrize(
    "setting",
    [
        {"samples": 0},
        {"samples": -3},
        {"max_nodes": -1},
        {"max_depth": -1},
        {"time_limit": -1.0},
        {"time_limit": float("nan")},
        {"threshold": 0.0},
        {"threshold": 1.5},
        {"samples": 2.5},
        {"cem_samples": 0},
        {"shooting_sequences": 0},
    ],
)
def test_settings_no_search_can_run_with_are_user_errors(setting):
    with pytest.raises(NeurosymError, match=next(iter(setting))):
        SearchConfig(**setting)


def moves(text: str, holding: tuple[str, ...] = (), cap: int = 8) -> int:
    scene = flat_scene()
    g = goal(text, scene)
    probs = np.array([1.0 if lit.text in holding else 0.0 for lit in g.literals])
    movable = np.array([k == "object" for k in scene.kind])
    return fewest_moves(g, probs, 0.5, movable, default_domain(), cap)


def test_fewest_moves_counts_the_objects_that_must_move():
    assert moves("on(red_box, tray) and on(blue_box, tray)") == 2
    assert moves("on(red_box, tray) and left(red_box, green_box)") == 1  # red_box meets both
    assert moves("on(red_box, tray) and on(blue_box, tray)", holding=("on(blue_box, tray)",)) == 1
    assert moves("on(red_box, tray) and on(blue_box, tray) or on(green_box, tray)") == 1
    assert moves("on(red_box, tray) and on(blue_box, tray) and on(green_box, tray)", cap=2) == 2
    assert moves("on(tray, table)") == 0  # no object to move: no bound
    assert moves("clear(tray)") == 1  # whatever is on the tray, one move

