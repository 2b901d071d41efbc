"""What a closed loop tried: which steps it will not begin a plan with again."""

from __future__ import annotations

import numpy as np
from test_memory import EXAMPLE, FakesFirst, make_scene

from neurosym.closed_loop import LoopConfig, run_closed_loop
from neurosym.lang.domain import default_domain
from neurosym.plan import PlanStep, StepOutcome
from neurosym.planner.actions import as_action
from neurosym.planner.avoid import AVOID_DISTANCE
from neurosym.planner.registry import make_successor
from neurosym.scene import load_scene
from neurosym.tried_steps import STATE_DISTANCE, TriedSteps

PLACE = PlanStep("pick_place", "red_box", {"x": 0.2, "y": 0.6, "z": 0.4}, "table")
PUSH = PlanStep("push", "red_box", {"dx": 0.1, "dy": 0.0})


def movable(scene) -> np.ndarray:
    return np.array([k == "object" for k in scene.kind])


def moved(dx: float):
    """The example boxes with blue_box moved ``dx`` along x."""
    return make_scene(
        {
            "red_box": ((0.0, 0.5, 0.4), (0.05, 0.55, 0.45)),
            "blue_box": ((-0.2 + dx, 0.5, 0.4), (-0.14 + dx, 0.56, 0.46)),
        }
    )


def test_a_step_from_the_same_state_is_avoided_from_there_only() -> None:
    domain, before = default_domain(), moved(0.0)
    tried = TriedSteps()
    tried.add(PUSH, True, before, movable(before))
    assert tried.avoid(moved(STATE_DISTANCE / 2), movable(before), domain).actions == (
        as_action(PUSH, before, domain),
    )
    assert not tried.avoid(moved(2 * STATE_DISTANCE), movable(before), domain)


def test_a_failed_placement_is_avoided_from_any_state_a_failed_push_is_not() -> None:
    domain, before, after = default_domain(), moved(0.0), moved(0.2)
    tried = TriedSteps()
    tried.add(PLACE, False, before, movable(before))
    tried.add(PUSH, False, before, movable(before))
    avoid = tried.avoid(after, movable(after), domain)
    assert avoid.actions == (as_action(PLACE, after, domain),)
    assert avoid.actions[0].params == (0.2, 0.6, 0.4)


def test_a_step_on_a_segment_no_longer_in_the_scene_is_left_out() -> None:
    domain, before = default_domain(), moved(0.0)
    ghost = PlanStep("pick_place", "ghost", {"x": 0.2, "y": 0.6, "z": 0.4}, "table")
    tried = TriedSteps()
    tried.add(ghost, False, before, movable(before))
    assert as_action(ghost, before, domain) is None
    assert not tried.avoid(before, movable(before), domain)


def test_the_loop_does_not_retry_a_failed_step_on_an_unchanged_view() -> None:
    from neurosym.sim.executor import SimExecutor

    domain = default_domain()
    lines: list[str] = []
    config = LoopConfig(max_steps=5, time_limit=120.0)
    with SimExecutor.from_scene(load_scene(EXAMPLE / "scene.npz")) as sim:
        episode = run_closed_loop(
            FakesFirst(sim, StepOutcome(False, "refused")),
            (EXAMPLE / "goal.g").read_text(),
            domain,
            make_successor("oracle", domain),
            config,
            report=lines.append,
        )
    failed, retry = episode.steps[0], episode.steps[1]
    assert not failed.outcome.ok and retry.outcome.ok
    same = (failed.step.skill, failed.step.object, failed.step.support) == (
        retry.step.skill,
        retry.step.object,
        retry.step.support,
    )
    gap = np.linalg.norm([failed.step.params[k] - retry.step.params[k] for k in failed.step.params])
    assert not same or gap > AVOID_DISTANCE
    assert any("tried from here before" in line for line in lines)
    assert episode.reached

