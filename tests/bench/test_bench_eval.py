"""Benchmark evaluation: the oracle solves the tiny set, results resume and validate."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from neurosym.bench import evaluate as evaluate_module
from neurosym.bench import tasks as tasks_module
from neurosym.bench.evaluate import CATEGORIES, EvalConfig, TaskResult, evaluate
from neurosym.bench.report import plot_success, success_table, summarize, wilson
from neurosym.cli import main
from neurosym.errors import NeurosymError
from neurosym.lang.domain import default_domain
from neurosym.lang.goal import load_goal
from neurosym.scene import load_scene
from neurosym.sim.executor import SimExecutor
from neurosym.sim.scenes import world_from_scene

ORACLE = EvalConfig(model="oracle", planner="best-first")


@pytest.fixture(scope="module")
def oracle_run(tiny_tasks, tmp_path_factory) -> tuple[Path, list[TaskResult]]:
    folder = tmp_path_factory.mktemp("results") / "oracle"
    return folder, evaluate(tiny_tasks, ORACLE, folder)


def test_oracle_solves_every_task_in_physics(oracle_run):
    _, results = oracle_run
    failed = {r.id: (r.category, r.failed_literals, r.skill_failures, r.error) for r in results}
    assert all(r.success for r in results), {k: v for k, v in failed.items() if v[0] != "success"}
    for r in results:
        assert r.found and r.steps_executed == r.steps_planned >= 1
        assert r.successor_evaluations > 0 and r.planning_seconds > 0
        assert r.config["max_depth"] is None  # the depth follows each goal


def test_result_files_validate(oracle_run, tiny_tasks):
    folder, results = oracle_run
    assert sorted(p.name for p in folder.iterdir()) == [f"{t.id}.json" for t in tiny_tasks.tasks]
    for r in results:
        data = json.loads((folder / f"{r.id}.json").read_text())
        again = TaskResult.from_json(data, r.id)
        assert again == r and again.category in CATEGORIES
        assert again.fingerprint == tiny_tasks.tasks[int(r.id[-4:]) - 1].fingerprint()
    bad = {**results[0].as_json(), "category": "no_plan"}  # success=True contradicts it
    with pytest.raises(NeurosymError, match="inconsistent category"):
        TaskResult.from_json(bad, "bad.json")


def test_rerun_skips_finished_tasks(oracle_run, tiny_tasks, monkeypatch):
    folder, results = oracle_run
    ran = []
    real = evaluate_module.run_task

    def counting(task, *args):
        ran.append(task.id)
        return real(task, *args)

    monkeypatch.setattr(evaluate_module, "run_task", counting)
    assert evaluate(tiny_tasks, ORACLE, folder) == results and ran == []
    (folder / "task_0002.json").unlink()
    again = evaluate(tiny_tasks, ORACLE, folder)
    assert ran == ["task_0002"] and [r.id for r in again] == [r.id for r in results]
    with pytest.raises(NeurosymError, match="another configuration"):
        evaluate(tiny_tasks, EvalConfig(model="oracle", planner="random"), folder)


def test_a_model_retrained_into_the_same_folder_is_another_model(tiny_tasks, tmp_path):
    model = tmp_path / "model"
    shutil.copytree(Path(evaluate_module.__file__).parents[1] / "models" / "default", model)
    one = replace(tiny_tasks, tasks=tiny_tasks.tasks[:1])
    config = EvalConfig(model=str(model), planner="best-first")
    (first,) = evaluate(one, config, tmp_path / "results")
    assert len(first.model_digest) == 64
    assert evaluate(one, config, tmp_path / "results") == [first]  # the same files: resumed
    with (model / "metrics.json").open("a") as f:  # retrained: the same path, other files
        f.write(" ")
    with pytest.raises(NeurosymError, match="another model"):
        evaluate(one, config, tmp_path / "results")


def test_cli_eval_writes_summary_chart_and_reuses_results(oracle_run, tiny_tasks, capsys):
    folder, _ = oracle_run
    out = folder.with_suffix(".json")
    assert main(["eval", str(tiny_tasks.folder), "--model", "oracle", "--out", str(out)]) == 0
    summary = json.loads(out.read_text())
    assert summary["by_k"]["1"]["rate"] == 1.0 and summary["by_k"]["2"]["n"] == 3
    assert summary["categories"]["success"] == 6
    assert summary["command"].startswith(f"neurosym eval {tiny_tasks.folder} --model oracle")
    assert out.with_suffix(".png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "6/6 tasks solved" in capsys.readouterr().out
    # --json: stdout is only the summary, the same as the file, verdicts per k included.
    assert main(["eval", str(tiny_tasks.folder), "--model", "oracle", "--out", str(out),
                 "--json"]) == 0  # fmt: skip
    shown = json.loads(capsys.readouterr().out)
    assert shown["format"] == "neurosym.bench-summary/1"
    assert shown["by_k"] == json.loads(out.read_text())["by_k"]
    assert shown["false_no_plan_by_k"]["1"]["successes"] == 0


def test_the_cli_closed_loop_remembers_by_default(tiny_tasks, tmp_path, capsys):
    out = tmp_path / "closed.json"
    argv = ["eval", str(tiny_tasks.folder), "--model", "oracle", "--closed-loop", "--out"]
    assert main([*argv, str(out)]) == 0
    assert "--memory on" in json.loads(out.read_text())["command"]


def test_memory_is_for_the_closed_loop(tiny_tasks, capsys):
    with pytest.raises(NeurosymError, match="needs --closed-loop"):
        EvalConfig(model="oracle", memory=True)
    assert main(["eval", str(tiny_tasks.folder), "--model", "oracle", "--memory", "on"]) == 2
    assert "needs --closed-loop" in capsys.readouterr().err


@pytest.mark.parametrize("memory", [False, True])
def test_closed_loop_oracle_solves_one_task(tiny_tasks, tmp_path, memory):
    one = type(tiny_tasks)(tiny_tasks.folder, tiny_tasks.settings, tiny_tasks.tasks[3:4])
    config = EvalConfig(model="oracle", closed_loop=True, memory=memory)
    (result,) = evaluate(one, config, tmp_path)
    assert result.success, (result.category, result.failed_literals, result.error)
    # The oracle's plan still reaches the goal after its first step, so it is kept: one plan
    # for the steps and one that finds the goal done.
    assert result.steps_executed == 2 and result.plans == 2


def test_every_stop_of_the_loop_has_a_category():
    from neurosym.closed_loop import STOPS

    assert set(evaluate_module.LOOP_CATEGORIES) == set(STOPS)
    assert set(evaluate_module.LOOP_CATEGORIES.values()) <= set(CATEGORIES)


def two_step_task(tiny_tasks):
    return type(tiny_tasks)(
        tiny_tasks.folder, tiny_tasks.settings, [t for t in tiny_tasks.tasks if t.k == 2][:1]
    )


def test_a_first_plan_not_found_has_its_partial_plan_judged(tiny_tasks, tmp_path):
    """The verdict's other direction: which budget ran out, and the partial plan's fate."""
    config = EvalConfig(model="oracle", max_depth=1)
    (result,) = evaluate(two_step_task(tiny_tasks), config, tmp_path)
    assert not result.found and result.category == "no_plan" and result.exhausted == "depth"
    assert result.partial_success is False  # one step of a two-step task: judged, not reached


def test_the_closed_loop_follows_a_partial_plan_and_replans(tiny_tasks, tmp_path):
    """Depth 1 finds no plan for a two-step goal; one step at a time, it is reached."""
    config = EvalConfig(model="oracle", closed_loop=True, max_depth=1)
    (result,) = evaluate(two_step_task(tiny_tasks), config, tmp_path)
    assert not result.found and result.exhausted == "depth"
    assert result.success and result.steps_executed == 2, result.reason


def test_closed_loop_sees_a_task_through_its_camera_and_sensor(unseen_tasks, tmp_path, monkeypatch):
    """A held-out-camera, noisy task is re-observed from its camera through the noisy sensor
    after each step; the first view is the task's own scene."""
    seen = []
    real = tasks_module.observe

    def spy(world, noise=None, rng=None):
        seen.append((world.camera, noise is not None))
        return real(world, noise, rng)

    monkeypatch.setattr(tasks_module, "observe", spy)
    (task,) = unseen_tasks.tasks
    with world_from_scene(load_scene(task.scene_path)) as world:
        camera = world.camera  # the camera the task's scene was taken with
    (result,) = evaluate(unseen_tasks, EvalConfig(model="oracle", closed_loop=True), tmp_path)
    assert result.category != "error", result.error
    assert len(seen) == result.steps_executed >= 1
    assert all(c == camera and noisy for c, noisy in seen)


def test_the_closed_loop_begins_with_the_open_loop_s_plan_on_a_noisy_task(unseen_tasks, tmp_path):
    """Both plan first on the task's scene, not the closed loop on a fresh noisy draw."""
    open_, closed = (
        evaluate(unseen_tasks, EvalConfig(model="oracle", closed_loop=loop), tmp_path / str(loop))
        for loop in (False, True)
    )
    assert open_[0].executed and closed[0].executed, (open_[0].error, closed[0].error)
    assert closed[0].executed[0] == open_[0].executed[0]


def test_the_closed_loop_executor_sees_through_the_task_s_camera_and_sensor(unseen_tasks):
    """neurosym.closed_loop's simulator (SimExecutor): the scene's camera, the noise if asked."""
    task = unseen_tasks.tasks[0]
    scene = load_scene(task.scene_path)
    pose = scene.extra["camera_to_world"]
    with SimExecutor.from_scene(scene) as exact:
        clean = exact.observe()
    with SimExecutor.from_scene(scene, task.observer(0)) as noisy:
        seen = noisy.observe()
    assert np.array_equal(clean.extra["camera_to_world"], pose)
    assert np.array_equal(seen.extra["camera_to_world"], pose)
    assert seen.points.shape != clean.points.shape or not np.allclose(seen.points, clean.points)


def test_an_executor_that_does_not_judge_leaves_the_verdict_to_the_planner(tiny_tasks):
    task = tiny_tasks.tasks[0]
    scene = load_scene(task.scene_path)
    goal = load_goal(task.goal_path, scene, default_domain())
    with SimExecutor.from_scene(scene) as judge, SimExecutor.from_scene(scene, judge=False) as not_:
        assert judge.goal_holds(goal, default_domain()) is False  # a task's goal starts unmet
        assert not_.goal_holds(goal, default_domain()) is None


def test_wilson_interval():
    assert wilson(5, 10) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    assert wilson(10, 10) == pytest.approx((0.7225, 1.0), abs=1e-4)
    assert wilson(0, 10) == pytest.approx((0.0, 0.2775), abs=1e-4)
    assert wilson(0, 0) == (0.0, 1.0)


def test_table_and_chart(oracle_run, tmp_path):
    _, results = oracle_run
    summary = summarize("oracle", results)
    table = success_table([summary])
    assert table.splitlines()[0] == "| configuration | 1 step | 2 steps | all |"
    assert "| oracle | 1.00 [0.44, 1.00] | 1.00 [0.44, 1.00] | 1.00 [0.61, 1.00] |" in table
    plot_success([summary, summary], tmp_path / "chart.png")
    assert (tmp_path / "chart.png").stat().st_size > 1000


def test_a_bad_goal_in_a_worker_ends_eval_with_status_2(tiny_tasks, tmp_path) -> None:
    """Before SourceError pickled, the pool's result thread died on it and eval hung."""
    broken = tmp_path / "tasks"
    shutil.copytree(tiny_tasks.folder, broken)
    (broken / "task_0001" / "goal.g").write_text("on(red_box,\n")
    argv = [sys.executable, "-m", "neurosym", "eval", str(broken), "--model", "oracle"]
    run = subprocess.run(
        [*argv, "--workers", "2", "--quiet"], capture_output=True, text=True, timeout=120
    )
    assert run.returncode == 2, run.stderr
    assert f"{broken / 'task_0001' / 'goal.g'}:1:12" in run.stderr, run.stderr
    assert "Traceback" not in run.stderr
