"""``neurosym.sim.execute``: plans run in physics and judged on the world's full geometry.

The scene is the shipped table example (it carries a ``sim`` key); a witness plan
puts one of its cans on a free spot of another part, found with the engine.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from neurosym.errors import NeurosymError
from neurosym.lang.domain import default_domain
from neurosym.lang.goal import compile_goal
from neurosym.plan import Plan, PlanStep, parse_plan
from neurosym.scene import Scene, load_scene
from neurosym.sim.execute import execute_plan, goal_achieved, world_literals
from neurosym.sim.placement import free_spot
from neurosym.sim.scenes import world_from_scene

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "table" / "scene.npz"
OBJECT, SUPPORT = "pink_can", "low_table"


@pytest.fixture(scope="module")
def scene() -> Scene:
    return load_scene(EXAMPLE)


@pytest.fixture(scope="module")
def spot(scene: Scene):
    with world_from_scene(scene) as world:
        found = free_spot(world, OBJECT, np.random.default_rng(0), on=SUPPORT)
    assert found is not None and found.support == SUPPORT
    return found


def place_plan(x: float, y: float, z: float, obj: str = OBJECT) -> Plan:
    return Plan("", True, (PlanStep("pick_place", obj, {"x": x, "y": y, "z": z}, SUPPORT),))


def test_a_witness_plan_achieves_its_goal(scene: Scene, spot) -> None:
    domain = default_domain()
    goal = compile_goal(f"on({OBJECT}, {SUPPORT})", scene, domain)
    assert not goal_achieved(goal, domain, execute_plan(scene, Plan("", True, ())).after)[0]
    execution = execute_plan(scene, place_plan(*spot.xyz))
    assert len(execution.results) == 1 and execution.completed, execution.results
    result = execution.results[0]
    assert result.ok and result.error < 0.02
    holds, truth = goal_achieved(goal, domain, execution.after)
    assert holds and truth.tolist() == [True]
    gained, lost = execution.changed()
    assert f"above({OBJECT}, {SUPPORT})" in gained and f"contact({OBJECT}, {SUPPORT})" in gained
    assert f"contact({OBJECT}, table)" in lost
    # the observation after the plan sees the can where it was put, and keeps the sim key
    after = execution.scene
    assert after.names == scene.names and "sim" in after.extra
    centre = after.segment_points(after.names.index(OBJECT)).mean(axis=0)
    assert np.linalg.norm(centre[:2] - np.array(spot.xyz[:2])) < 0.05
    # a goal that the plan breaks is reported as not achieved
    other = compile_goal(f"on({OBJECT}, table)", scene, domain)
    assert world_literals(other, domain, execution.before).tolist() == [1.0]
    assert not goal_achieved(other, domain, execution.after)[0]


def test_parameters_are_taken_by_name_not_by_order(scene: Scene, spot) -> None:
    x, y, z = spot.xyz
    shuffled = PlanStep("pick_place", OBJECT, {"z": z, "y": y, "x": x}, SUPPORT)
    execution = execute_plan(scene, Plan("", True, (shuffled,)))
    assert execution.completed
    np.testing.assert_allclose(execution.results[0].target, spot.xyz)


def plan_json(**step) -> dict:
    base = {"skill": "pick_place", "object": OBJECT, "params": {"x": 0.0, "y": 0.6, "z": 0.4}}
    ok = dict(base)
    return {"goal": "", "found": True, "steps": [ok, {**base, **step}]}


def test_a_plan_naming_an_unknown_object_names_the_step(scene: Scene) -> None:
    with pytest.raises(NeurosymError, match=r"plan.json: step 2: unknown object 'pnk_can'"):
        parse_plan(plan_json(object="pnk_can"), "plan.json", default_domain(), scene.names)
    with pytest.raises(NeurosymError, match=r"step 2: unknown support 'shelf'"):
        parse_plan(plan_json(support="shelf"), "plan.json", default_domain(), scene.names)
    # a plan built in code, not read from a file, fails as cleanly
    first, second = place_plan(0.0, 0.6, 0.4).steps[0], place_plan(0, 0.6, 0.4, "pnk").steps[0]
    bad = Plan("", True, (first, second))
    with pytest.raises(NeurosymError, match=r"step 2: .*no segment named 'pnk'"):
        execute_plan(scene, bad)
    # checked before anything runs: a first step that fails does not hide the second's mistake
    far = PlanStep("pick_place", OBJECT, {"x": 5.0, "y": 0.6, "z": 0.4})
    table = Plan("", True, (far, PlanStep("push", "table", {"dx": 0.05, "dy": 0.0})))
    with pytest.raises(NeurosymError, match=r"step 2: 'table' is part of the environment"):
        execute_plan(scene, table)


@pytest.mark.parametrize(
    "step, message",
    [
        ({"params": {"x": 2.0, "y": 0.6, "z": 0.4}}, r"step 2: parameter x=2.0 is outside"),
        ({"params": {"x": 0.0, "y": 0.6, "z": -0.1}}, r"step 2: parameter z=-0.1 is outside"),
        ({"skill": "push", "params": {"dx": 0.5, "dy": 0.0}}, r"step 2: parameter dx=0.5 "),
        ({"params": {"x": 0.0, "y": 0.6}}, r"step 2: pick_place needs params \{x, y, z\}"),
        ({"params": {"x": 0.0, "y": 0.6, "z": float("nan")}}, r"step 2: .* finite number"),
        ({"skill": "fly"}, r"step 2: unknown skill 'fly'"),
    ],
)
def test_bad_parameters_name_the_step(scene: Scene, step: dict, message: str) -> None:
    with pytest.raises(NeurosymError, match=message):
        parse_plan(plan_json(**step), "plan.json", default_domain(), scene.names)


def test_a_skill_the_simulator_lacks_is_an_error_not_a_push(scene: Scene) -> None:
    plan = Plan("", True, (PlanStep("pull", OBJECT, {"dx": 0.05, "dy": 0.0}),))
    with pytest.raises(NeurosymError, match=r"step 1: the simulator cannot execute skill 'pull'"):
        execute_plan(scene, plan)
    plan = Plan("", True, (PlanStep("push", OBJECT, {"x": 0.05, "y": 0.0}),))
    with pytest.raises(NeurosymError, match=r"step 1: push needs params \{dx, dy\}"):
        execute_plan(scene, plan)


def test_a_scene_without_a_sim_key_is_a_user_error(scene: Scene) -> None:
    bare = Scene(scene.points, scene.segment, scene.names, kind=scene.kind)
    with pytest.raises(NeurosymError, match="no 'sim' key"):
        execute_plan(bare, place_plan(0.0, 0.6, 0.4))


def test_a_target_off_the_workspace_fails_quickly_and_stops_the_plan(scene: Scene, spot) -> None:
    far = PlanStep("pick_place", OBJECT, {"x": 5.0, "y": 0.6, "z": 0.4})
    then = place_plan(*spot.xyz).steps[0]
    execution = execute_plan(scene, Plan("", True, (far, then)))
    assert len(execution.results) == 1 and not execution.completed
    result = execution.results[0]
    assert not result.ok and "outside the workspace" in result.reason and result.steps == 0
    assert np.isnan(result.achieved).all()
    # nothing moved: the world after equals the world before
    assert execution.changed() == ([], [])
    # without stop_on_failure the next step still runs
    both = execute_plan(scene, Plan("", True, (far, then)), stop_on_failure=False)
    assert [r.ok for r in both.results] == [False, True]
