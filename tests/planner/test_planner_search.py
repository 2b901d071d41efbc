"""Best-first search on the geometric oracle: known plans, goal checks, determinism, pruning."""

from __future__ import annotations

import json

import numpy as np
import plankit
import pytest
from placekit import place
from plankit import (
    CLEAR_FIRST,
    IMPOSSIBLE,
    ONE_STEP,
    THREE_STEP,
    flat_scene,
    goal,
    goal_holds,
    on_matrix,
    replay,
    solve,
    stacked_scene,
)

from neurosym.grounding import literal_probabilities
from neurosym.lang.domain import default_domain
from neurosym.planner.actions import Action
from neurosym.planner.choices import Choice
from neurosym.planner.placement import EDGE_ROOM, ROOM
from neurosym.planner.scoring import score_prediction
from neurosym.planner.search import BestFirstSearch, Clock, SearchConfig

THRESHOLD = 0.5


def moves(result) -> list[tuple[str, str]]:
    """(skill, object name) per plan step."""
    names = result.tree.names
    return [(n.action.skill, names[n.action.target]) for n in result.plan]


@pytest.mark.parametrize(
    "scene, text, steps, first_mover",
    [
        (flat_scene, ONE_STEP, 1, "red_box"),
        (stacked_scene, CLEAR_FIRST, 2, "blue_box"),
        (stacked_scene, THREE_STEP, 3, "blue_box"),
    ],
    ids=["1-step", "2-step-clear-first", "3-step"],
)
def test_finds_the_known_plan(scene, text, steps, first_mover):
    s = scene()
    result, _ = solve(s, text)
    assert result.found
    assert len(result.plan) == steps
    # The first step frees (or, for one step, moves) the right object, and red_box
    # moves only once nothing rests on it.
    assert moves(result)[0][1] == first_mover
    assert ("pick_place", "red_box") in moves(result)
    # Predicted literals at the end reach the threshold ...
    assert np.all(result.plan[-1].literals >= THRESHOLD)
    assert result.plan[-1].goal and result.tree.plan[-1] == result.plan[-1].id
    # ... and replaying the actions with a fresh oracle confirms the goal, every step valid.
    final, valid = replay(s, result.plan)
    assert all(valid)
    assert goal_holds(s, text, final)


def test_three_step_plan_has_blue_back_on_red():
    result, _ = solve(stacked_scene(), THREE_STEP)
    assert [m[1] for m in moves(result)] == ["blue_box", "red_box", "blue_box"]
    last = result.plan[-1]
    assert result.tree.names[last.action.target] == "blue_box"


def test_predicted_literals_match_the_replayed_states():
    """Each step's per-literal probabilities are the oracle's for that state."""
    s = stacked_scene()
    result, _ = solve(s, THREE_STEP)
    g = goal(THREE_STEP, s)
    for k in range(1, len(result.plan) + 1):
        state, _ = replay(s, result.plan[:k])
        probs = np.asarray(
            literal_probabilities(g, default_domain(), state.relations, state.movable)
        )[0]
        np.testing.assert_allclose(result.plan[k - 1].literals, probs)


def test_goal_already_true_gives_an_empty_plan():
    s = stacked_scene()
    result, _ = solve(s, "on(blue_box, red_box)")
    assert result.found
    assert result.plan == []
    assert result.stats["expanded"] == 0
    assert result.tree.plan == [0] and result.tree.nodes[0].goal


def test_or_goal_picks_the_satisfiable_disjunct():
    s = stacked_scene()
    text = f"({IMPOSSIBLE}) or on(green_box, tray)"
    g = goal(text, s)
    assert len(g.disjuncts) == 2
    result, _ = solve(s, text)
    assert result.found
    final, valid = replay(s, result.plan)
    assert all(valid)
    assert goal_holds(s, "on(green_box, tray)", final)
    assert not goal_holds(s, IMPOSSIBLE, final)


def test_or_goal_whose_cheap_disjunct_needs_clearing():
    """Either disjunct may be chosen; the plan must satisfy one of them after replay."""
    s = stacked_scene()
    text = "on(red_box, tray) or (on(green_box, red_box) and on(red_box, blue_box))"
    result, _ = solve(s, text)
    assert result.found
    final, valid = replay(s, result.plan)
    assert all(valid)
    assert goal_holds(s, text, final)
    # The per-literal probabilities of the last node satisfy some whole disjunct.
    cols = goal(text, s).disjunct_indices
    assert any(np.all(result.plan[-1].literals[list(d)] >= THRESHOLD) for d in cols)


def test_same_seed_same_plan_and_tree():
    s = stacked_scene()
    first, _ = solve(s, THREE_STEP, seed=3)
    second, _ = solve(stacked_scene(), THREE_STEP, seed=3)
    assert [n.action for n in first.plan] == [n.action for n in second.plan]
    assert json.dumps(first.tree.to_json()) == json.dumps(second.tree.to_json())


def test_another_seed_may_give_another_tree():
    s = stacked_scene()
    trees = {json.dumps(solve(s, THREE_STEP, seed=seed)[0].tree.to_json()) for seed in range(4)}
    assert len(trees) > 1


def test_seed_is_the_only_source_of_randomness():
    """A global numpy seed does not leak in: the config's seed alone fixes the tree."""
    s = flat_scene()
    np.random.seed(1)
    a, _ = solve(s, ONE_STEP, seed=5)
    np.random.seed(2)
    b, _ = solve(s, ONE_STEP, seed=5)
    assert a.tree.to_json() == b.tree.to_json()


def covered_objects(node, tree) -> set[int]:
    """Movable segments with a movable segment on top of them, in ``node``'s state."""
    pred, i = node.ref
    on = on_matrix(pred.relations[i])
    movable = pred.movable[i] >= 0.5
    return {int(b) for b in np.flatnonzero((on & movable[:, None]).any(axis=0))}


@pytest.mark.parametrize("focus", [True, False])
@pytest.mark.parametrize("text", [CLEAR_FIRST, THREE_STEP, IMPOSSIBLE])
def test_preconditions_prune_every_generated_node(text, focus):
    """No pick_place or push of an object that has something on it, anywhere in the tree."""
    s = stacked_scene()
    result, _ = solve(s, text, max_nodes=6, focus=focus)
    tree = result.tree
    acted_on_after_clearing = False
    for node in tree.nodes[1:]:
        parent = tree.nodes[node.parent]
        covered = covered_objects(parent, tree)
        assert node.action.target not in covered, tree.describe(node)
        acted_on_after_clearing |= tree.names[node.action.target] == "red_box"
    # red_box is covered at the start: nothing from the root may move it ...
    red = s.index("red_box")
    assert red in covered_objects(tree.nodes[0], tree)
    assert all(tree.nodes[c].action.target != red for c in tree.children(0))
    if focus:
        # ... but it is moved later, once blue_box is off it (the check is not vacuous).
        assert acted_on_after_clearing
    else:
        # Without the focus on the goal's objects, green_box is acted on too.
        assert any(tree.names[n.action.target] == "green_box" for n in tree.nodes[1:])


def overlapping_objects(pred, i: int, slack: float = 0.002) -> list[tuple[int, int]]:
    """Pairs of movable segments whose boxes interpenetrate by more than ``slack``."""
    lo, hi = pred.lo[i], pred.hi[i]
    movable = np.flatnonzero(pred.movable[i] >= 0.5)
    return [
        (int(a), int(b))
        for a in movable
        for b in movable
        if a < b and np.all(np.minimum(hi[a], hi[b]) - np.maximum(lo[a], lo[b]) > slack)
    ]


def test_an_object_never_shares_space_with_another():
    """green_box onto red_box while blue_box sits there: blue must go first.

    (The oracle used to let an object drop *into* another object's box as if it
    were a container, giving a one-step plan with green_box inside blue_box.)
    """
    s = stacked_scene()
    result, _ = solve(s, "on(green_box, red_box)")
    assert result.found
    assert [m[1] for m in moves(result)] == ["blue_box", "green_box"]
    for node in result.tree.nodes:
        pred, i = node.ref
        assert overlapping_objects(pred, i) == [], result.tree.describe(node)


def test_every_generated_child_is_a_valid_oracle_state():
    """Collisions (invalid successor states) never enter the tree."""
    s = stacked_scene()
    result, _ = solve(s, THREE_STEP)
    for node in result.tree.nodes[1:]:
        pred, i = node.ref
        assert pred.valid[i]


def test_depth_and_cost_follow_the_parent():
    result, _ = solve(stacked_scene(), THREE_STEP)
    cfg = SearchConfig()
    for node in result.tree.nodes[1:]:
        parent = result.tree.nodes[node.parent]
        assert node.depth == parent.depth + 1
        assert node.cost == pytest.approx(parent.cost + cfg.step_cost)
        assert parent.expanded


def test_proposals_the_boxes_accept_come_first():
    # The tray is mostly taken: uniform spots on it are mostly blocked, kept ones are not.
    top = plankit.TABLE_TOP
    crate = ("object", "box", (0.1, 0.5, top + 0.02), (0.2, 0.74, top + 0.1))
    s = plankit.make_scene(
        {"table": plankit._TABLE, "tray": plankit._TRAY, "red_box": plankit._RED, "crate": crate}
    )
    domain = default_domain()
    successor = plankit.oracle()
    goal = plankit.goal("on(red_box, tray)", s)
    planner = BestFirstSearch(successor, s, goal, domain, SearchConfig())
    root = successor.initial(s)
    red, tray = s.index("red_box"), s.index("tray")
    node = planner._add(None, None, root, 0, planner_scores(planner, root), 0.0)
    params, outcome = planner._params(node, [Choice("pick_place", red, tray)], root, 0, 8)
    lo, hi = root.lo[0], root.hi[0]
    assert len(params) == 8 and outcome.works.all()
    hosts = root.scene.hosts
    assert all(place(lo, hi, red, *p, hosts) is not None for p in params)
    # The proposals the geometry turned down are on the node, by reason.
    assert node.rejected.get("occupied", 0) > 0
    assert node.rejected_examples and node.rejected_examples[0].skill == "pick_place"


def test_roomy_placements_come_before_crowded_ones():
    """Of the workable spots beside the crate, those leaving ROOM to it and EDGE_ROOM to
    the tray's edges are kept first: a partial view sees an object's far side short, and a
    crowded spot may meet it or tip off."""
    top = plankit.TABLE_TOP
    crate = ("object", "box", (0.1, 0.5, top + 0.02), (0.16, 0.74, top + 0.1))
    s = plankit.make_scene(
        {"table": plankit._TABLE, "tray": plankit._TRAY, "red_box": plankit._RED, "crate": crate}
    )
    successor = plankit.oracle()
    planner = BestFirstSearch(
        successor, s, plankit.goal("on(red_box, tray)", s), default_domain(), SearchConfig()
    )
    root = successor.initial(s)
    red, tray = s.index("red_box"), s.index("tray")
    node = planner._add(None, None, root, 0, planner_scores(planner, root), 0.0)
    params, outcome = planner._params(node, [Choice("pick_place", red, tray)], root, 0, 8)
    assert outcome.works.all() and not outcome.crowding.any()
    # red_box is 6 cm wide: its sides lie ROOM right of the crate's, EDGE_ROOM in from the tray's.
    assert np.all(params[:, 0] - 0.03 >= 0.16 + ROOM - 1e-9)
    assert np.all(params[:, 0] + 0.03 <= 0.34 - EDGE_ROOM + 1e-9)
    assert np.all(np.abs(params[:, 1] - 0.62) <= 0.12 - EDGE_ROOM - 0.03 + 1e-9)


def planner_scores(planner, pred):
    return score_prediction(planner.goal, planner.domain, pred, planner.config.threshold)


def test_a_step_the_plan_does_not_need_is_dropped():
    scene = flat_scene()
    result, _ = solve(scene, ONE_STEP)
    place = result.plan[0].action
    assert len(result.plan) == 1 and result.stats["steps_dropped"] == 0
    search = BestFirstSearch(
        plankit.oracle(), scene, goal(ONE_STEP, scene), default_domain(), SearchConfig()
    )
    search.run()
    green = scene.names.index("green_box")
    aside = Action("push", green, -1, (-0.05, 0.0))  # pushes green_box, which the goal ignores
    assert search._first_unneeded([aside, place]) == 0
    assert search._first_unneeded([place, aside]) == 1
    detour = search._branch([aside, place])
    assert detour.depth == 2 and detour.goal
    end, dropped = search._shorten(detour, Clock())
    assert dropped == 1 and [search.tree.nodes[i].action for i in search.tree.path(end.id)[1:]] == [
        place
    ]
    # A step the goal needs stays: blue_box must leave red_box before red_box can move.
    stacked = stacked_scene()
    needed, _ = solve(stacked, CLEAR_FIRST)
    assert len(needed.plan) == 2 and needed.stats["steps_dropped"] == 0


def test_a_plan_as_short_as_its_goal_allows_is_not_replayed(monkeypatch):
    scene = flat_scene()
    text = "on(red_box, tray) and on(green_box, tray)"  # two objects move: no step to spare
    search = BestFirstSearch(
        plankit.oracle(), scene, goal(text, scene), default_domain(), SearchConfig()
    )
    result = search.run()
    assert result.found and len(result.plan) == 2

    def replay(actions):
        raise AssertionError("replayed a plan with no step to spare")

    monkeypatch.setattr(search, "_first_unneeded", replay)
    end = result.tree.nodes[result.tree.plan[-1]]
    assert search._shorten(end, Clock()) == (end, 0)


def test_choices_off_the_unmet_literals_wait_until_they_are_needed():
    """green_box is where the goal wants it: moving it is deferred, and never paid for."""
    scene = flat_scene()
    text = "on(red_box, tray) and on(green_box, table)"
    lazy, _ = solve(scene, text)
    eager, _ = solve(scene, text, defer=False)
    assert lazy.found and eager.found
    assert moves(lazy) == moves(eager) == [("pick_place", "red_box")]
    green = scene.index("green_box")
    assert all(lazy.tree.nodes[c].action.target != green for c in lazy.tree.children(0))
    assert any(eager.tree.nodes[c].action.target == green for c in eager.tree.children(0))
    assert lazy.stats["successor_states"] < eager.stats["successor_states"]


def test_deferred_choices_are_expanded_when_the_first_ones_do_not_serve():
    """The crate fills the tray: red_box fits only once the crate (deferred) has moved."""
    top = plankit.TABLE_TOP
    crate = ("object", "box", (0.1, 0.5, top + 0.02), (0.34, 0.74, top + 0.1))
    scene = plankit.make_scene(
        {"table": plankit._TABLE, "tray": plankit._TRAY, "red_box": plankit._RED, "crate": crate}
    )
    result, _ = solve(scene, "on(red_box, tray)")
    assert result.found
    assert [name for _, name in moves(result)] == ["crate", "red_box"]
    # The root was expanded twice: red_box's choices, then the rest (the crate's).
    assert result.stats["expanded"] > sum(n.expanded for n in result.tree.nodes)
    targets = [result.tree.nodes[c].action.target for c in result.tree.children(0)]
    crate_id = scene.index("crate")
    assert crate_id in targets
    assert targets == sorted(targets, key=lambda t: t == crate_id)
    unlazy, _ = solve(scene, "on(red_box, tray)", defer=False)
    assert unlazy.stats["expanded"] == sum(n.expanded for n in unlazy.tree.nodes)


def test_proposals_the_geometry_turned_down_never_reach_the_model():
    """The crate fills the tray: none of red_box's placements there goes to the successor."""
    top = plankit.TABLE_TOP
    crate = ("object", "box", (0.1, 0.5, top + 0.02), (0.34, 0.74, top + 0.1))
    scene = plankit.make_scene(
        {"table": plankit._TABLE, "tray": plankit._TRAY, "red_box": plankit._RED, "crate": crate}
    )
    successor = plankit.oracle()
    judged = successor.successors
    verdicts = []

    def recording(parent, index, actions, outcome=None):
        if outcome is not None:  # the expansion's batches come with the geometry's verdict
            verdicts.append(outcome.works.copy())
        return judged(parent, index, actions, outcome)

    successor.successors = recording
    search = BestFirstSearch(
        successor, scene, goal("on(red_box, tray)", scene), default_domain(), SearchConfig()
    )
    result = search.run()
    assert result.found and verdicts
    assert all(works.all() for works in verdicts)
    assert sum(n.rejected.get("occupied", 0) for n in result.tree.nodes) > 0


def test_a_state_meeting_other_goal_literals_is_not_one_seen():
    # Relations are read at BELIEF and the goal at its threshold: a state whose literal
    # reads 0.5 and one where it reads 0.99 share their relations, and the second, a goal,
    # was dropped as seen.
    s = flat_scene()
    planner = BestFirstSearch(plankit.oracle(), s, goal("on(red_box, tray)", s),
                              default_domain(), SearchConfig(threshold=0.7))  # fmt: skip
    root = plankit.oracle().initial(s)
    unmet, met, surer = (planner._key(root, 0, np.array([p])) for p in (0.5, 0.99, 0.8))
    assert unmet != met and met == surer
