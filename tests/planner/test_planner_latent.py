"""The learned successor behind the planner, with the shipped default model."""

from __future__ import annotations

import numpy as np
import plankit

from neurosym.planner.actions import ActionBatch
from neurosym.planner.choices import ChoiceGenerator
from neurosym.planner.latent import LatentSuccessor


def test_default_model_plans_a_one_step_goal():
    scene = plankit.flat_scene()
    successor = LatentSuccessor.load(None, plankit.domain())
    result, _ = plankit.solve(scene, "on(red_box, tray)", successor=successor)
    assert result.found
    assert [n.action.skill for n in result.plan] == ["pick_place"]
    assert result.plan[-1].literals[0] >= 0.5


def test_placements_into_occupied_space_are_invalid():
    scene = plankit.flat_scene()
    successor = LatentSuccessor.load(None, plankit.domain())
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
