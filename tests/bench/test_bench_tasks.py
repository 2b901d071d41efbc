"""Benchmark task generation: deterministic, and every goal needs all k witness steps."""

from __future__ import annotations

import json
import os
import shutil
from dataclasses import replace

import numpy as np
import pytest
from benchkit import TINY, UNSEEN
from datakit import task_snapshot

from neurosym.bench import tasks as bench_tasks
from neurosym.bench.tasks import TaskSettings, generate_tasks, load_tasks
from neurosym.cli import bench as bench_cli
from neurosym.cli import main
from neurosym.errors import NeurosymError
from neurosym.lang.domain import default_domain
from neurosym.lang.goal import load_goal
from neurosym.plan import Plan, load_plan
from neurosym.scene import load_scene
from neurosym.sim.camera import CAMERA_RANGES, pinhole
from neurosym.sim.execute import execute_plan, goal_achieved
from neurosym.sim.objects import LIBRARIES
from neurosym.sim.scenes import observe, world_from_scene

#: The settings that say what the worlds were drawn with, and their defaults.
WORLD_KEYS = ("camera", "library", "noise")


def test_index_and_files_describe_each_task(tiny_tasks):
    index = json.loads((tiny_tasks.folder / "tasks.json").read_text())
    assert index["settings"] == TINY.as_json()
    assert [t["id"] for t in index["tasks"]] == [f"task_{i:04d}" for i in range(1, 7)]
    assert [(t.k, t.env) for t in tiny_tasks.tasks] == [
        (k, env) for k in (1, 2) for env in ("shelf", "table", "drawer")
    ]
    domain = default_domain()
    for task in tiny_tasks.tasks:
        meta = json.loads((task.folder / "meta.json").read_text())
        assert (meta["k"], meta["env"], meta["split"]) == (task.k, task.env, "heldout")
        scene = load_scene(task.scene_path)
        goal = load_goal(task.goal_path, scene, domain)
        assert len(goal.literals) == task.k == len(meta["literals"])
        witness = load_plan(str(task.witness_path), domain, scene.names)
        moved = [s.object for s in witness.steps]
        assert moved == meta["moved"] and len(set(moved)) == task.k
        # one literal per step, about the object that step moved, whose goal segments are in view
        for lit, obj in zip(meta["literals"], moved, strict=True):
            assert lit.split("(")[1].startswith(obj + ",")
        for lit in goal.literals:
            assert all(scene.observed[i] for i in lit.args)


def test_goal_needs_every_witness_step(tiny_tasks):
    """False at the start; the last literal false after steps 0..k-1 and true after step k."""
    domain = default_domain()
    for task in tiny_tasks.tasks:
        scene = load_scene(task.scene_path)
        goal = load_goal(task.goal_path, scene, domain)
        witness = load_plan(str(task.witness_path), domain, scene.names)
        for j in range(task.k + 1):
            execution = execute_plan(scene, Plan(witness.goal, True, witness.steps[:j]))
            assert execution.completed
            holds, truth = goal_achieved(goal, domain, execution.after)
            if j == 0:
                assert not truth.any(), task.id
            assert holds == (j == task.k), task.id
            assert truth[-1] == (j == task.k), task.id


def test_same_settings_make_the_same_tasks(tiny_tasks, tmp_path):
    settings = TaskSettings(ks=(2,), n=1, envs=("shelf",), split="heldout", seed=0)
    generate_tasks(tmp_path / "a", settings)
    generate_tasks(tmp_path / "b", settings)
    first, second = task_snapshot(tmp_path / "a"), task_snapshot(tmp_path / "b")
    assert first == second and list(first) == ["task_0001"]
    # a task depends on (seed, k, index), not on the rest of the set: it is task_0004 of TINY
    small = json.loads(first["task_0001"][3])
    big = json.loads((tiny_tasks.folder / "task_0004" / "meta.json").read_text())
    assert (small["seed"], small["literals"]) == (big["seed"], big["literals"])


def test_rerun_keeps_finished_tasks_and_refuses_another_set(tiny_tasks):
    stamps = {t.id: os.stat(t.folder / "meta.json").st_mtime_ns for t in tiny_tasks.tasks}
    again = generate_tasks(tiny_tasks.folder, TINY)
    assert [t.id for t in again.tasks] == list(stamps)
    assert {t.id: os.stat(t.folder / "meta.json").st_mtime_ns for t in again.tasks} == stamps
    other = TaskSettings(ks=(1, 2), n=3, envs=TINY.envs, split="heldout", seed=1)
    with pytest.raises(NeurosymError, match="another task set"):
        generate_tasks(tiny_tasks.folder, other)
    assert load_tasks(tiny_tasks.folder).tasks == again.tasks


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"ks": (0,)}, "plan lengths must be integers from 1"),
        ({"ks": (9,)}, "plan lengths must be integers from 1"),
        ({"family": "stacks"}, "unknown task family"),
        ({"ks": (1, 1)}, "listed twice"),
        ({"n": 0}, "tasks per plan length"),
        ({"envs": ("kitchen",)}, "unknown environment"),
        ({"split": "all"}, "unknown object split"),
        ({"seed": -1}, "seed must be"),
        (
            {"camera": "top"},
            "unknown camera range 'top'; expected one of default, wide, train, heldout",
        ),
        ({"camera": ["heldout"]}, "unknown camera range"),
        ({"library": "ycb"}, "unknown object library 'ycb'; expected classic or extended"),
        ({"noise": "yes"}, "noise must be true or false"),
    ],
)
def test_bad_settings_are_one_readable_error(kwargs, message):
    base = {"ks": (1,), "n": 1, "envs": ("shelf",), "split": "heldout", "seed": 0}
    with pytest.raises(NeurosymError, match=message):
        TaskSettings(**{**base, **kwargs})


@pytest.mark.parametrize(
    "attempts, limit, says",
    [
        (3, 60.0, r"from all 3 world seeds it may try: no room \(3x\)"),
        (3, 0.0, r"from 0 world seeds in the 0 s it may take: out of time"),
    ],
)
def test_a_task_that_cannot_be_made_says_which_bound_ended_it(
    monkeypatch, attempts, limit, says
):
    def rejected(*args):
        raise bench_tasks._Rejected("no room")

    monkeypatch.setattr(bench_tasks, "_attempt", rejected)
    monkeypatch.setattr(bench_tasks, "SEED_ATTEMPTS", attempts)
    monkeypatch.setattr(bench_tasks, "TASK_TIME_LIMIT", limit)
    settings = TaskSettings((1,), 1, ("shelf",), "heldout", 0)
    with pytest.raises(NeurosymError, match=f"could not make task_0001 .*{says}"):
        bench_tasks.make_task(settings, settings.slots()[0])


def test_cli_reports_bad_input_with_exit_2(tmp_path, capsys):
    assert main(["tasks", "--k", "9", "--n", "1", "--out", str(tmp_path / "t")]) == 2
    assert "plan lengths must be integers from 1 to 8" in capsys.readouterr().err
    assert main(["eval", str(tmp_path / "nothing"), "--model", "oracle"]) == 2
    assert "no tasks.json" in capsys.readouterr().err


def test_missing_task_files_are_reported(tiny_tasks, tmp_path):
    broken = tmp_path / "set"
    broken.mkdir()
    (broken / "tasks.json").write_text((tiny_tasks.folder / "tasks.json").read_text())
    with pytest.raises(NeurosymError, match="missing scene.npz"):
        load_tasks(broken)


def test_one_support_tasks_put_every_object_on_the_same_support(tmp_path):
    settings = TaskSettings((2,), 1, ("shelf",), "heldout", 3, "one_support")
    tasks = generate_tasks(tmp_path / "one", settings)
    (task,) = tasks.tasks
    witness = json.loads(task.witness_path.read_text())
    supports = {s["support"] for s in witness["steps"]}
    assert [s["skill"] for s in witness["steps"]] == ["pick_place", "pick_place"]
    assert len(supports) == 1
    (support,) = supports
    assert all(lit.endswith(f", {support})") for lit in task.literals)
    assert tasks.settings.family == "one_support"


def test_unseen_worlds_are_recorded_and_seen_from_their_own_camera(unseen_tasks, tmp_path):
    """--camera heldout --library extended --noise: valid tasks, recorded, from another pose."""
    (task,) = unseen_tasks.tasks
    worlds = {"camera": "heldout", "library": "extended", "noise": True}
    assert task.worlds() == worlds
    meta = json.loads((task.folder / "meta.json").read_text())
    index = json.loads((unseen_tasks.folder / "tasks.json").read_text())
    assert {key: meta[key] for key in WORLD_KEYS} == worlds
    assert meta["settings"] == index["settings"] == UNSEEN.as_json()
    assert load_tasks(unseen_tasks.folder) == unseen_tasks
    domain = default_domain()
    scene = load_scene(task.scene_path)
    goal = load_goal(task.goal_path, scene, domain)
    assert all(scene.observed[i] for lit in goal.literals for i in lit.args)
    execution = execute_plan(scene, load_plan(str(task.witness_path), domain, scene.names))
    assert execution.completed and goal_achieved(goal, domain, execution.after)[0]
    # The same seed with the default camera, library and sensor: the camera is elsewhere.
    plain = replace(UNSEEN, camera="default", library="classic", noise=False)
    (other,) = generate_tasks(tmp_path / "plain", plain).tasks
    pose = scene.extra["camera_to_world"]
    assert not np.allclose(pose, load_scene(other.scene_path).extra["camera_to_world"])
    # The world rebuilt from the task (replay, eval) is seen from the task's camera, and the
    # scene is the noisy sensor's view, not the exact one.
    with world_from_scene(scene) as world:
        assert np.allclose(pinhole(world.camera)[1], pose)
        exact, _ = observe(world)
    assert np.array_equal(exact.extra["camera_to_world"], pose)
    assert exact.points.shape != scene.points.shape or not np.allclose(exact.points, scene.points)
    # A result of the noisy task is not a result of the same files read as a clean one.
    assert task.fingerprint() != replace(task, noise=False).fingerprint()
    with pytest.raises(NeurosymError, match="another task set"):
        generate_tasks(unseen_tasks.folder, plain)


def test_cli_makes_the_unseen_set(unseen_tasks, tmp_path, capsys):
    out = tmp_path / "cli"
    args = ["--k", "1", "--n", "1", "--env", "table", "--seed", "3", "--out", str(out)]
    world = ["--camera", "heldout", "--library", "extended", "--noise", "--quiet"]
    assert main(["tasks", *args, *world]) == 0
    assert task_snapshot(out) == task_snapshot(unseen_tasks.folder)
    assert load_tasks(out).settings == UNSEEN
    # the same folder with other world settings is another set
    assert main(["tasks", *args, "--quiet"]) == 2
    assert "holds another task set" in capsys.readouterr().err


@pytest.mark.parametrize("flag, value", [("--camera", "top"), ("--library", "ycb")])
def test_cli_refuses_unknown_world_settings_with_exit_2(tmp_path, capsys, flag, value):
    with pytest.raises(SystemExit) as stop:
        main(["tasks", "--k", "1", "--n", "1", flag, value, "--out", str(tmp_path / "t")])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert f"argument {flag}: invalid choice: '{value}'" in err
    assert not (tmp_path / "t").exists()


def test_cli_choices_are_the_simulator_s():
    """The parser names them itself, so that building it imports no simulator."""
    assert bench_cli.CAMERAS == tuple(CAMERA_RANGES)
    assert bench_cli.LIBRARIES == LIBRARIES


def test_sets_made_before_the_world_settings_load_as_the_defaults(tiny_tasks, tmp_path):
    old = tmp_path / "old"
    shutil.copytree(tiny_tasks.folder, old)
    index = json.loads((old / "tasks.json").read_text())
    for key in WORLD_KEYS:
        del index["settings"][key]
    (old / "tasks.json").write_text(json.dumps(index))
    for task in tiny_tasks.tasks:
        path = old / task.id / "meta.json"
        meta = json.loads(path.read_text())
        for key in WORLD_KEYS:
            del meta[key], meta["settings"][key]
        path.write_text(json.dumps(meta))
    loaded = load_tasks(old)
    assert loaded.settings == TINY
    assert [replace(t, folder=tiny_tasks.folder / t.id) for t in loaded.tasks] == list(
        tiny_tasks.tasks
    )
    assert [t.fingerprint() for t in loaded.tasks] == [t.fingerprint() for t in tiny_tasks.tasks]
    # Finishing such a set keeps its tasks and writes the settings out in full.
    stamps = {t.id: os.stat(t.folder / "meta.json").st_mtime_ns for t in loaded.tasks}
    again = generate_tasks(old, TINY)
    assert {t.id: os.stat(t.folder / "meta.json").st_mtime_ns for t in again.tasks} == stamps
    assert json.loads((old / "tasks.json").read_text())["settings"] == TINY.as_json()


@pytest.mark.parametrize(
    "key, value", [("camera", "top"), ("library", ["extended"]), ("noise", "yes")]
)
def test_a_task_record_with_unknown_world_settings_is_refused(tiny_tasks, tmp_path, key, value):
    broken = tmp_path / "set"
    shutil.copytree(tiny_tasks.folder, broken)
    path = broken / "task_0001" / "meta.json"
    path.write_text(json.dumps({**json.loads(path.read_text()), key: value}))
    with pytest.raises(NeurosymError, match=f"meta.json: malformed task record.*{key}"):
        load_tasks(broken)
