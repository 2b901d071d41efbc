"""The learned world model behind the planner's geometric layer, with the shipped default model."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import plankit

from neurosym.grounding import BELIEF
from neurosym.planner.actions import ActionBatch
from neurosym.planner.box_relations import box_relations, touching
from neurosym.planner.choices import ChoiceGenerator
from neurosym.planner.export import to_plan
from neurosym.planner.geometric_successor import (
    CARRIER_RELATIONS,
    CONTACT_GAP,
    GEOMETRY_DISCOUNT,
    LATERAL_MARGIN,
    MOTION_DEADBAND,
    RESTING_BELIEF,
    GeometricSuccessor,
)
from neurosym.planner.latent import LearnedModel, model_probabilities
from neurosym.relations import LATERAL, lateral_offsets
from neurosym.scene import load_scene

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def learned(domain, discount: bool = True) -> GeometricSuccessor:
    """The shipped model in the planner's geometric layer."""
    return GeometricSuccessor(LearnedModel.load(None, domain), domain, discount)


def test_default_model_plans_a_one_step_goal_that_works_in_physics():
    # A camera's view of a simulated table (the model was trained on such views, not on
    # the solid point grids of plankit's scenes).  The shipped model gives the can put
    # straight into the bin 0.58 and plans two short pushes first (benchmarks/RESULTS.md,
    # session 12): the plan is judged by where it ends and by executing it.
    from neurosym.sim.executor import SimExecutor

    scene = load_scene(EXAMPLES / "table" / "scene.npz")
    domain = plankit.domain()
    result, _ = plankit.solve(scene, "inside(pink_can, bin)", successor=learned(domain))
    assert result.found and 1 <= len(result.plan) <= 3
    last = result.plan[-1].action
    assert last.skill == "pick_place" and scene.names[last.target] == "pink_can"
    assert scene.names[last.support] == "bin" and result.plan[-1].literals[0] >= 0.7
    plan = to_plan(result.tree, result.plan, True, "inside(pink_can, bin)", result.stats)
    with SimExecutor.from_scene(scene) as executor:
        assert all(executor.execute(step).ok for step in plan.steps)
        assert executor.goal_holds(plankit.goal("inside(pink_can, bin)", scene), domain)


def test_placements_into_occupied_space_are_invalid():
    scene = plankit.flat_scene()
    successor = learned(plankit.domain())
    root = successor.initial(scene)
    red, green = scene.index("red_box"), scene.index("green_box")
    tray = scene.index("tray")
    g_lo, g_hi = root.lo[0, green], root.hi[0, green]
    t_lo, t_hi = root.lo[0, tray], root.hi[0, tray]
    onto_green = [(g_lo[0] + g_hi[0]) / 2, (g_lo[1] + g_hi[1]) / 2, g_lo[2]]  # inside green
    onto_tray = [(t_lo[0] + t_hi[0]) / 2, (t_lo[1] + t_hi[1]) / 2, t_hi[2]]
    batch = ActionBatch(
        "pick_place",
        np.array([red, red]),
        np.array([green, tray]),
        np.array([onto_green, onto_tray]),
    )
    pred = successor.successors(root, 0, batch)
    assert pred.valid.tolist() == [False, True]


def test_objects_outside_the_goal_are_no_supports():
    scene = plankit.flat_scene()
    goal = plankit.goal("on(red_box, tray)", scene)
    choices = ChoiceGenerator(scene, plankit.domain(), goal)
    movable = np.array([k == "object" for k in scene.kind], float)
    supports = {scene.names[c.support] for c in choices.candidates(movable) if c.support >= 0}
    assert "green_box" not in supports and "blue_box" not in supports
    assert {"table", "tray"} <= supports


def test_root_boxes_are_the_observed_boxes():
    # The pose head is only trusted for change: the root's boxes are the observation's.
    scene = plankit.flat_scene()
    root = learned(plankit.domain()).initial(scene)
    boxes = scene.boxes()
    np.testing.assert_allclose(root.lo[0], boxes.lo, atol=1e-9)
    np.testing.assert_allclose(root.hi[0], boxes.hi, atol=1e-9)


def test_a_placement_puts_the_box_where_the_skill_puts_it():
    scene = plankit.flat_scene()
    successor = learned(plankit.domain())
    root = successor.initial(scene)
    red, tray = scene.index("red_box"), scene.index("tray")
    size = root.hi[0, red] - root.lo[0, red]
    x, y, top = 0.2, 0.6, root.hi[0, tray, 2]
    batch = ActionBatch("pick_place", np.array([red]), np.array([tray]), np.array([[x, y, top]]))
    pred = successor.successors(root, 0, batch)
    assert pred.valid.tolist() == [True]
    np.testing.assert_allclose(pred.lo[0, red], [x - size[0] / 2, y - size[1] / 2, top])
    np.testing.assert_allclose(pred.hi[0, red], pred.lo[0, red] + size)


def test_what_a_placement_rests_on_is_believed_until_either_moves():
    """The model doubts one of red_box's above / below / contact with the tray it was just
    put on; the geometry released it on the tray's top, so what the boxes show holds."""
    scene = plankit.flat_scene()
    domain = plankit.domain()
    successor, raw_model = learned(domain), learned(domain, discount=False)
    red, tray, green = scene.index("red_box"), scene.index("tray"), scene.index("green_box")
    root = successor.initial(scene)
    onto_tray = ActionBatch(
        "pick_place", np.array([red]), np.array([tray]),
        np.array([[0.2, 0.6, root.hi[0, tray, 2]]]),
    )  # fmt: skip
    placed = successor.successors(root, 0, onto_tray)
    raw = raw_model.successors(raw_model.initial(scene), 0, onto_tray).relations[0]
    assert placed.valid.tolist() == [True] and placed.resting[0, red] == tray
    k = [domain.relations.index(r) for r in CARRIER_RELATIONS if r in domain.relations]
    shown = box_relations(placed.lo, placed.hi, domain.relations)[0]
    both = [(red, tray, j) for j in k if shown[red, tray, j]]
    both += [(tray, red, j) for j in k if shown[tray, red, j]]
    assert {domain.relations[j] for _, _, j in both} >= {"above", "below", "contact"}
    assert min(raw[a, b, j] for a, b, j in both) < RESTING_BELIEF  # the model doubts one
    assert all(placed.relations[0, a, b, j] >= RESTING_BELIEF for a, b, j in both)
    # What the boxes do not show keeps the model's discounted reading.
    inside = domain.relations.index("inside")
    assert not shown[red, tray, inside]
    assert placed.relations[0, red, tray, inside] <= raw[red, tray, inside]
    # Moving green_box leaves red_box where it rests; moving red_box off the tray does not.
    away = ActionBatch(
        "pick_place", np.array([green, red]), np.array([0, 0]),
        np.array([[0.0, 0.8, plankit.TABLE_TOP], [-0.3, 0.8, plankit.TABLE_TOP]]),
    )  # fmt: skip
    later = successor.successors(placed, np.array([0, 0]), away)
    assert later.valid.tolist() == [True, True]
    assert later.resting[0, red] == tray and later.resting[1, red] == 0


def test_what_rested_on_a_moved_object_is_forgotten():
    scene = plankit.stacked_scene()  # blue_box on red_box
    successor = learned(plankit.domain())
    red, blue, tray = scene.index("red_box"), scene.index("blue_box"), scene.index("tray")
    root = successor.initial(scene)
    r_lo, r_hi = root.lo[0, red], root.hi[0, red]
    onto_red = [(r_lo[0] + r_hi[0]) / 2, (r_lo[1] + r_hi[1]) / 2, r_hi[2]]
    up = successor.successors(
        root, 0, ActionBatch("pick_place", np.array([blue]), np.array([red]), np.array([onto_red]))
    )
    assert up.valid.tolist() == [True] and up.resting[0, blue] == red
    red_to_tray = ActionBatch(
        "pick_place", np.array([red]), np.array([tray]),
        np.array([[0.2, 0.6, root.hi[0, tray, 2]]]),
    )  # fmt: skip
    moved = successor.successors(up, 0, red_to_tray)
    assert moved.resting[0, red] == tray and moved.resting[0, blue] == -1


def test_relations_the_boxes_contradict_are_discounted():
    scene = plankit.flat_scene()
    domain = plankit.domain()
    checked = learned(domain).initial(scene).relations[0]
    raw = learned(domain, discount=False).initial(scene).relations[0]
    boxes = scene.boxes()
    holds = box_relations(boxes.lo, boxes.hi, domain.relations)
    # Contact is contradicted only by a clear gap: partial views leave a few millimetres.
    contact = domain.relations.index("contact")
    holds[..., contact] = touching(boxes.lo, boxes.hi, CONTACT_GAP)
    assert (~holds).any() and (raw[~holds] > 0.01).any()
    assert (~holds[..., contact]).any()
    # Where the boxes show a lateral relation by less than the margin, it is capped instead.
    k = [domain.relations.index(r) for r in LATERAL]
    marginal = np.zeros_like(holds)
    marginal[..., k] = holds[..., k] & ~lateral_offsets(boxes.lo, boxes.hi, LATERAL, LATERAL_MARGIN)
    sure = holds & ~marginal
    np.testing.assert_allclose(checked[sure], raw[sure])
    np.testing.assert_allclose(checked[~holds], raw[~holds] * GEOMETRY_DISCOUNT, rtol=1e-6)
    np.testing.assert_allclose(checked[marginal], np.minimum(raw[marginal], BELIEF))


def test_a_lateral_relation_shown_by_less_than_the_margin_is_not_counted_on():
    # blue_box stands beside red_box on the table, its centre past red_box's right face by
    # 1 cm (less than the margin) or by 6 cm: the model reads right(blue, red) either way.
    domain = plankit.domain()
    right = domain.relations.index("right")
    top = plankit.TABLE_TOP
    table = ("environment", "support", (-0.4, 0.3, 0.0), (0.4, 0.9, top))
    red = ("object", "box", (-0.25, 0.45, top), (-0.19, 0.51, top + 0.06))
    p = {}
    for past in (0.01, 0.06):
        x = -0.19 + past
        blue = ("object", "box", (x - 0.025, 0.45, top), (x + 0.025, 0.50, top + 0.05))
        scene = plankit.make_scene({"table": table, "red_box": red, "blue_box": blue})
        raw = learned(domain, discount=False).initial(scene).relations[0, 2, 1, right]
        assert raw >= 0.7
        p[past] = learned(domain).initial(scene).relations[0, 2, 1, right]
    assert p[0.01] <= BELIEF
    assert p[0.06] >= 0.7


def test_a_frame_is_no_support():
    scene = plankit.make_scene(
        {
            "table": plankit._TABLE,
            "frame": ("environment", "frame", (-0.4, 0.3, 0.0), (0.4, 0.9, 1.0)),
            "red_box": plankit._RED,
        }
    )
    goal = plankit.goal("on(red_box, table)", scene)
    choices = ChoiceGenerator(scene, plankit.domain(), goal)
    movable = np.array([k == "object" for k in scene.kind], float)
    supports = {scene.names[c.support] for c in choices.candidates(movable) if c.support >= 0}
    assert supports == {"table"}


def test_check_reports_the_models_own_probabilities():
    scene = plankit.flat_scene()
    domain = plankit.domain()
    rel, _ = model_probabilities(scene, domain, None)
    raw = learned(domain, discount=False).initial(scene).relations[0]
    planned = learned(domain).initial(scene).relations[0]
    np.testing.assert_allclose(rel, raw, rtol=1e-6)
    assert not np.allclose(rel, planned)


def test_a_placed_object_keeps_its_placed_box_in_later_steps():
    # Boxes travel along the branch: a later step moves the placed box only by that step's
    # predicted change, so the pose head's absolute error does not come back.
    scene = plankit.flat_scene()
    successor = learned(plankit.domain())
    root = successor.initial(scene)
    red, green, tray, table = (scene.index(n) for n in ("red_box", "green_box", "tray", "table"))
    top = root.hi[0, tray, 2]
    onto_tray = np.array([[0.2, 0.6, top]])
    first = ActionBatch("pick_place", np.array([red]), np.array([tray]), onto_tray)
    one = successor.successors(root, 0, first)
    placed = one.lo[0, red].copy()
    x, y = -0.3, 0.4
    second = ActionBatch(
        "pick_place", np.array([green]), np.array([table]), np.array([[x, y, plankit.TABLE_TOP]])
    )
    two = successor.successors(one, 0, second)
    assert one.valid.all() and two.valid.all()
    # The model's own estimate of red_box moved a little; that is its noise, not motion.
    assert 0 < np.linalg.norm(two.anchor[0, red] - one.anchor[0, red]) < MOTION_DEADBAND
    np.testing.assert_array_equal(two.lo[0, red], placed)
    # Furniture never moves, whatever the pose head says.
    np.testing.assert_array_equal(two.lo[0, [tray, table]], root.lo[0, [tray, table]])


class Nudged:
    """The shipped model, its pose head putting one segment ``change`` away from where it
    read it in the observation."""

    def __init__(self, domain, segment: int, change: tuple[float, float, float]) -> None:
        self.model, self.segment = LearnedModel.load(None, domain), segment
        self.change, self.name = np.array(change), "nudged"

    def encode(self, scene):
        out = self.model.encode(scene)
        self.seen = out.centre[0, self.segment]
        return out

    def step(self, states, actions):
        out = self.model.step(states, actions)
        centre = out.centre.copy()
        centre[:, self.segment] = self.seen + self.change
        return replace(out, centre=centre)


def test_an_untouched_object_moves_across_but_keeps_its_height():
    # After a push the pose head sinks a can in a bin by a centimetre or two; its box would
    # then stand on the table, and "on the table" would hold for the boxes as well.
    scene = plankit.flat_scene()
    domain = plankit.domain()
    red, green = scene.index("red_box"), scene.index("green_box")
    push = ActionBatch("push", np.array([green]), np.array([-1]), np.array([[0.0, 0.05]]))
    for change, moved in [((0.0, 0.0, -0.015), (0.0, 0.0, 0.0)),
                          ((0.012, 0.0, -0.015), (0.012, 0.0, 0.0))]:  # fmt: skip
        successor = GeometricSuccessor(Nudged(domain, red, change), domain)
        root = successor.initial(scene)
        child = successor.successors(root, 0, push)
        assert child.valid.all()
        np.testing.assert_allclose(child.lo[0, red] - root.lo[0, red], moved, atol=1e-6)
        np.testing.assert_allclose(child.hi[0, red] - root.hi[0, red], moved, atol=1e-6)


def _pushed(scene, name: str, successor: GeometricSuccessor):
    """The root and the child after ``name`` is pushed 5 cm to the back."""
    target = scene.index(name)
    push = ActionBatch("push", np.array([target]), np.array([-1]), np.array([[0.0, 0.05]]))
    root = successor.initial(scene)
    child = successor.successors(root, 0, push)
    assert child.valid.all()
    return root.relations[0], child.relations[0]


def test_what_a_step_leaves_alone_keeps_its_relations():
    # The model re-reads every pair after every step, and over a long rollout its reading
    # of the pairs nothing touched drifts; they have not moved, so their relations hold.
    scene = plankit.flat_scene()
    domain = plankit.domain()
    before, after = _pushed(scene, "green_box", learned(domain))
    raw_before, raw_after = _pushed(scene, "green_box", learned(domain, discount=False))
    green = scene.index("green_box")
    alone = np.ix_(*[[s for s in range(len(scene.names)) if s != green]] * 2)
    assert np.abs(raw_after - raw_before)[alone].max() > 0.01  # the model's drift
    np.testing.assert_array_equal(after[alone], before[alone])
    assert np.abs(after[green] - before[green]).max() > 0.01  # the pushed box is read again


def test_what_rests_on_the_object_a_step_moves_is_read_again():
    # blue_box stands on red_box: a push of red_box may carry it, or drop it.
    scene = plankit.stacked_scene()
    before, after = _pushed(scene, "red_box", learned(plankit.domain()))
    blue, green, tray = (scene.index(n) for n in ("blue_box", "green_box", "tray"))
    assert not np.array_equal(after[blue, green], before[blue, green])  # read again
    assert not np.array_equal(after[blue, tray], before[blue, tray])
    np.testing.assert_array_equal(after[green, tray], before[green, tray])
