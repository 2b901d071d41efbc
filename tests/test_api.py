"""The Python API (neurosym.api, exported lazily by the neurosym package)."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scenekit import tiled

import neurosym
from neurosym.errors import NeurosymError
from neurosym.lang.goal import Goal
from neurosym.plan import load_plan
from neurosym.scene import PLANNING_POINTS_PER_SEGMENT, Scene

ROOT = Path(__file__).resolve().parents[1]
SHELF = ROOT / "examples" / "shelf"
TABLE = ROOT / "examples" / "table"


@pytest.fixture(scope="module")
def oracle() -> neurosym.Planner:
    return neurosym.Planner(model="oracle", max_nodes=50)


def test_import_is_cheap_and_lists_the_api() -> None:
    code = (
        "import sys, neurosym; "
        "print(sorted(m for m in ('torch', 'lark', 'pybullet', 'open3d') if m in sys.modules)); "
        "print(dir(neurosym))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.splitlines()
    assert out[0] == "[]"
    for name in ("Planner", "load_scene", "compile_goal", "check"):
        assert name in out[1]
    assert sorted(neurosym.__all__) == sorted([*neurosym._LAZY, "__version__"])


def test_unknown_attribute_is_an_attribute_error() -> None:
    with pytest.raises(AttributeError, match="solve_everything"):
        neurosym.solve_everything  # noqa: B018


def test_solve_from_paths_saves_a_valid_plan(oracle, tmp_path) -> None:
    plan = oracle.solve(SHELF / "scene.npz", SHELF / "goal.g")
    assert plan.found and len(plan.steps) == 1
    assert plan.steps[0].object == "cyan_chips"
    out = tmp_path / "plan.json"
    plan.save(out)
    assert json.loads(out.read_text()) == json.loads(plan.to_json())
    (read,) = load_plan(str(out), oracle.domain).steps
    assert (read.skill, read.object, read.support) == (
        plan.steps[0].skill,
        plan.steps[0].object,
        plan.steps[0].support,
    )
    assert read.params == pytest.approx(plan.steps[0].params, abs=1e-5)


def test_goal_text_path_and_compiled_goal_plan_alike(oracle) -> None:
    scene = neurosym.load_scene(SHELF / "scene.npz")
    assert isinstance(scene, Scene)
    text = "on(cyan_chips, shelf_bottom)"
    goal = neurosym.compile_goal(text, scene)
    assert isinstance(goal, Goal)
    assert goal == neurosym.compile_goal(str(SHELF / "goal.g"), scene)
    plans = [oracle.solve(scene, g) for g in (text, str(SHELF / "goal.g"), goal)]
    assert plans[0].steps == plans[1].steps == plans[2].steps


def test_a_goal_compiled_for_another_scene_is_refused(oracle) -> None:
    goal = neurosym.compile_goal("on(cyan_chips, shelf_bottom)", SHELF / "scene.npz")
    with pytest.raises(NeurosymError, match="compiled for a scene"):
        oracle.solve(TABLE / "scene.npz", goal)


def test_a_missing_goal_file_is_reported_as_a_file(oracle) -> None:
    with pytest.raises(NeurosymError, match="no_such_goal.g"):
        oracle.solve(SHELF / "scene.npz", "no_such_goal.g")


def test_a_dense_scene_is_thinned_and_the_solution_says_so(oracle) -> None:
    big = tiled(neurosym.load_scene(SHELF / "scene.npz"), 150_000)
    assert big.point_counts.max() > PLANNING_POINTS_PER_SEGMENT
    solution = oracle.search(big, SHELF / "goal.g")
    assert solution.scene.point_counts.max() == PLANNING_POINTS_PER_SEGMENT
    (note,) = solution.notes
    assert "big.npz" in note and "thinned" in note
    assert solution.plan.found and solution.plan.steps[0].object == "cyan_chips"
    assert oracle.search(SHELF / "scene.npz", SHELF / "goal.g").notes == ()


def test_unknown_search_setting_names_the_known_ones() -> None:
    with pytest.raises(NeurosymError, match="max_nodez.*max_nodes"):
        neurosym.Planner(model="oracle", max_nodez=3)


def test_search_settings_reach_the_search() -> None:
    plan = neurosym.Planner(model="oracle", max_nodes=0).solve(
        SHELF / "scene.npz", SHELF / "goal.g"
    )
    assert not plan.found and plan.stats["expanded"] == 0


def test_check_reports_each_literal() -> None:
    result = neurosym.check(SHELF / "scene.npz", SHELF / "expect.g")
    assert result.holds and len(result.rows) == 4
    failing = neurosym.check(SHELF / "scene.npz", "on(cyan_chips, shelf_bottom)")
    assert not failing.holds and not failing.rows[0].passed


def test_learned_planner_solves_the_shelf() -> None:
    planner = neurosym.Planner()
    plan = planner.solve(SHELF / "scene.npz", SHELF / "goal.g")
    assert plan.found and plan.stats["successor"].startswith("model:")
    assert plan.steps[0].object == "cyan_chips"


def test_a_plan_resting_things_on_a_top_seen_edge_on_says_so(oracle) -> None:
    """A camera level with the bin's top sees its rim, not where its floor is."""
    scene = neurosym.load_scene(TABLE / "scene.npz")
    rim = float(scene.boxes().hi[scene.index("bin"), 2])

    def seen_from(height: float) -> Scene:
        pose = np.eye(4)
        pose[:3, 3] = (0.0, -0.6, height)
        return dataclasses.replace(scene, extra={**scene.extra, "camera_to_world": pose})

    level = oracle.search(seen_from(rim + 0.01), TABLE / "goal.g")
    assert [s.support for s in level.plan.steps] == ["bin"]
    (note,) = level.notes
    assert "table/scene.npz" in note and "bin +0.4 deg" in note and "guessed" in note
    above = oracle.search(seen_from(1.5), TABLE / "goal.g")
    assert [s.support for s in above.plan.steps] == ["bin"] and above.notes == ()
