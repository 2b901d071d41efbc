"""Plan steps as actions on one scene's segment indices (neurosym.planner.actions)."""

from __future__ import annotations

import pytest
from plankit import flat_scene

from neurosym.errors import NeurosymError
from neurosym.lang.domain import default_domain
from neurosym.plan import PlanStep
from neurosym.planner.actions import Action, as_action, step_action

PLACE = PlanStep("pick_place", "red_box", {"z": 0.4, "x": 0.2, "y": 0.6}, "tray")
PUSH = PlanStep("push", "green_box", {"dy": 0.0, "dx": -0.05})


def test_a_step_names_segments_and_parameters_an_action_indexes_them():
    scene, domain = flat_scene(), default_domain()
    red, tray, green = (scene.names.index(n) for n in ("red_box", "tray", "green_box"))
    # Parameters in the order the domain declares them, whatever the step's order.
    assert as_action(PLACE, scene, domain) == Action("pick_place", red, tray, (0.2, 0.6, 0.4))
    assert as_action(PUSH, scene, domain) == Action("push", green, -1, (-0.05, 0.0))
    batch = step_action(PLACE, scene, domain)
    assert len(batch) == 1 and batch.action(0) == as_action(PLACE, scene, domain)


def test_a_step_on_a_segment_the_scene_lacks_has_no_action():
    scene, domain = flat_scene(), default_domain()
    ghost = PlanStep("pick_place", "red_box", {"x": 0.2, "y": 0.6, "z": 0.4}, "ghost_shelf")
    assert as_action(ghost, scene, domain) is None
    with pytest.raises(NeurosymError, match="names support 'ghost_shelf'"):
        step_action(ghost, scene, domain)
    with pytest.raises(NeurosymError, match="unknown to the domain"):
        step_action(PlanStep("wave", "red_box", {}), scene, domain)
