"""The object memory: update rules, augmented scenes, files, predicted motion, closed loop.

Scenes are hand-made boxes (corners plus face points, so each segment's box
is exactly the one written here) on a table, in metres and the world frame.
The closed-loop tests run the shipped occlusion example in the simulator,
where the plan's first step hides ``red_box`` and the second needs it.
"""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from neurosym.cli import main
from neurosym.closed_loop import LoopConfig, require_seen, run_closed_loop
from neurosym.errors import NeurosymError
from neurosym.lang.domain import default_domain
from neurosym.lang.goal import compile_goal
from neurosym.memory import (
    MemoryFileError,
    ObjectMemory,
    load_memory,
    observed_only,
    predicted_motion,
    save_memory,
)
from neurosym.memory.files import memory_arrays
from neurosym.plan import PlanStep, StepOutcome
from neurosym.planner.registry import make_successor
from neurosym.scene import Scene, load_scene, save_scene, scene_arrays, validate

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "occlusion"
TABLE = ((-0.4, 0.3, 0.0), (0.4, 0.9, 0.4))
BOXES = {
    "red_box": ((0.0, 0.5, 0.4), (0.05, 0.55, 0.45)),
    "blue_box": ((-0.2, 0.5, 0.4), (-0.14, 0.56, 0.46)),
}


def box_points(lo, hi, n: int = 40, seed: int = 0) -> np.ndarray:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    rng = np.random.default_rng(seed)
    corners = np.array([[(lo, hi)[b >> k & 1][k] for k in range(3)] for b in range(8)])
    faces = rng.uniform(lo, hi, size=(n, 3))
    axis = rng.integers(0, 3, size=n)
    faces[np.arange(n), axis] = np.where(rng.random(n) < 0.5, lo[axis], hi[axis])
    return np.concatenate([corners, faces]).astype(np.float32)


def make_scene(
    boxes: dict | None = None, hidden: tuple[str, ...] = (), extra_names: tuple[str, ...] = ()
) -> Scene:
    """The table and ``boxes`` (default BOXES); ``hidden`` are listed without points."""
    boxes = BOXES if boxes is None else boxes
    names = ("table", *boxes, *extra_names)
    points, segment = [], []
    for i, name in enumerate(names):
        if name in hidden or name in extra_names:
            continue
        lo, hi = TABLE if name == "table" else boxes[name]
        pts = box_points(lo, hi, seed=i)
        points.append(pts)
        segment.append(np.full(len(pts), i, np.int32))
    pts = np.concatenate(points)
    return Scene(
        points=pts,
        segment=np.concatenate(segment),
        names=names,
        rgb=np.full(pts.shape, 200, np.uint8),
        kind=tuple("environment" if n == "table" else "object" for n in names),
        types=tuple("support" if n == "table" else "box" for n in names),
    )


def step(obj: str = "red_box", dx: float = 0.1, dy: float = 0.0) -> PlanStep:
    return PlanStep("push", obj, {"dx": dx, "dy": dy})


def centre_of(scene: Scene, name: str) -> np.ndarray:
    return scene.boxes().centre[scene.index(name)]


def test_memory_and_loop_do_not_import_the_simulator() -> None:
    code = (
        "import sys, neurosym.memory, neurosym.closed_loop, neurosym.cli.episode; "
        "sys.exit('pybullet' in sys.modules)"
    )
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0


# -- update rules ------------------------------------------------------------


def test_seen_objects_are_remembered_with_their_pose() -> None:
    memory = ObjectMemory()
    memory.update((), {}, make_scene())
    assert memory.names == ("table", "red_box", "blue_box")
    red = memory.entry("red_box")
    np.testing.assert_allclose(red.centre, [0.025, 0.525, 0.425], atol=1e-6)
    assert red.kind == "object" and red.type == "box" and red.last_seen == 1
    assert memory.unobserved() == ()


def test_vanished_object_keeps_its_points_moved_by_the_predicted_motion() -> None:
    memory = ObjectMemory()
    memory.update((), {}, make_scene())
    first = memory.entry("red_box").points.copy()
    memory.update([step()], {"red_box": np.array([0.1, 0.0, 0.0])}, make_scene(hidden=("red_box",)))
    memory.update([step(dy=0.05)], {"red_box": [0.0, 0.05, 0.0]}, make_scene(hidden=("red_box",)))
    red = memory.entry("red_box")
    assert memory.unobserved() == ("red_box",)
    np.testing.assert_array_equal(red.points, first)  # the last observed points, unchanged
    np.testing.assert_allclose(red.motion, [0.1, 0.05, 0.0])
    np.testing.assert_allclose(red.predicted_centre, [0.125, 0.575, 0.425], atol=1e-6)
    assert len(red.missed) == 2 and red.missed[0].startswith("push(red_box")
    assert red.last_seen == 1 and memory.step == 3


def test_reappeared_object_is_refreshed_and_its_motion_reset() -> None:
    memory = ObjectMemory()
    memory.update((), {}, make_scene())
    memory.update([step()], {"red_box": [0.1, 0.0, 0.0]}, make_scene(hidden=("red_box",)))
    moved = dict(BOXES, red_box=((0.2, 0.6, 0.4), (0.25, 0.65, 0.45)))
    memory.update((), {"red_box": [5.0, 5.0, 5.0]}, make_scene(moved))
    red = memory.entry("red_box")
    np.testing.assert_allclose(red.predicted_centre, [0.225, 0.625, 0.425], atol=1e-6)
    np.testing.assert_array_equal(red.motion, np.zeros(3))
    assert red.missed == () and red.last_seen == 3


def test_an_object_a_failed_step_hid_is_forgotten_not_believed_at_the_target() -> None:
    """It fell or stuck on its way: the predicted motion was for the step working."""
    memory = ObjectMemory()
    memory.update((), {}, make_scene())
    change = {"red_box": np.array([0.1, 0.0, 0.0]), "blue_box": np.array([0.0, 0.1, 0.0])}
    memory.update([step()], change, make_scene(hidden=("red_box", "blue_box")), failed=("red_box",))
    assert "red_box" not in memory and "blue_box" in memory
    np.testing.assert_allclose(memory.entry("blue_box").motion, [0.0, 0.1, 0.0])
    # Seen after the failed step, it is where the view shows it.
    moved = dict(BOXES, red_box=((0.2, 0.6, 0.4), (0.25, 0.65, 0.45)))
    memory.update([step()], change, make_scene(moved), failed=("red_box",))
    np.testing.assert_allclose(
        memory.entry("red_box").predicted_centre, [0.225, 0.625, 0.425], atol=1e-6
    )


def test_renamed_away_object_is_dropped() -> None:
    memory = ObjectMemory()
    memory.update((), {}, make_scene())
    renamed = {"red_box_2" if k == "red_box" else k: v for k, v in BOXES.items()}
    memory.update([step()], {"red_box": [0.1, 0.0, 0.0]}, make_scene(renamed))
    assert "red_box" not in memory and "red_box_2" in memory
    assert memory.names == ("table", "blue_box", "red_box_2")


def test_never_seen_object_cannot_be_named() -> None:
    memory = ObjectMemory()
    scene = make_scene(extra_names=("ghost",))
    memory.update((), {}, scene)
    assert "ghost" not in memory
    with pytest.raises(NeurosymError, match="never observed 'ghost'"):
        memory.entry("ghost")
    augmented = memory.augment(scene)
    assert augmented.unobserved_names == ("ghost",)
    goal = compile_goal("on(ghost, table)", augmented, default_domain())
    with pytest.raises(NeurosymError, match="ghost, which no observation has shown"):
        require_seen(goal, memory)
    assert observed_only(augmented).names == ("table", "red_box", "blue_box")


def test_bad_pose_change_is_refused() -> None:
    memory = ObjectMemory()
    with pytest.raises(NeurosymError, match="pose change of 'red_box' must be 3 finite"):
        memory.update((), {"red_box": [0.1, np.nan, 0.0]}, make_scene())


# -- augmented scenes --------------------------------------------------------


def test_augment_inserts_the_moved_points_of_unobserved_objects() -> None:
    memory = ObjectMemory()
    memory.update((), {}, make_scene())
    view = make_scene(hidden=("red_box",))
    memory.update([step()], {"red_box": [0.1, 0.02, 0.0]}, view)
    augmented = memory.augment(view)
    assert augmented.names == view.names and augmented.observed.all()
    np.testing.assert_allclose(centre_of(augmented, "red_box"), [0.125, 0.545, 0.425], atol=1e-6)
    np.testing.assert_allclose(centre_of(augmented, "blue_box"), centre_of(view, "blue_box"))
    assert list(augmented.extra["remembered"]) == ["red_box"]
    assert augmented.kind == view.kind and augmented.rgb.shape == augmented.points.shape
    validate(scene_arrays(augmented))  # an ordinary, valid scene


def test_augment_appends_objects_the_scene_does_not_list() -> None:
    memory = ObjectMemory()
    memory.update((), {}, make_scene())
    short = make_scene({"blue_box": BOXES["blue_box"]})
    augmented = memory.augment(short)
    assert augmented.names == ("table", "blue_box", "red_box")
    assert augmented.kind[-1] == "object" and augmented.types[-1] == "box"
    np.testing.assert_allclose(centre_of(augmented, "red_box"), [0.025, 0.525, 0.425], atol=1e-6)


def test_belief_holds_every_remembered_segment_where_it_is_believed() -> None:
    memory = ObjectMemory()
    memory.update((), {}, make_scene())
    memory.update([step()], {"red_box": [0.1, 0.0, 0.0]}, make_scene(hidden=("red_box",)))
    belief = memory.belief()
    assert belief.names == ("table", "red_box", "blue_box") and belief.observed.all()
    np.testing.assert_allclose(centre_of(belief, "red_box"), [0.125, 0.525, 0.425], atol=1e-6)
    assert "remembered" not in belief.extra


# -- predicted motion --------------------------------------------------------


def test_predicted_motion_is_the_successors_centre_change() -> None:
    domain = default_domain()
    motion = predicted_motion(
        make_successor("oracle", domain), make_scene(), [step(dx=0.1, dy=0.05)], domain
    )
    np.testing.assert_allclose(motion["red_box"], [0.1, 0.05, 0.0], atol=1e-9)
    np.testing.assert_allclose(motion["blue_box"], np.zeros(3))
    assert predicted_motion(make_successor("oracle", domain), make_scene(), [], domain) == {}


def test_predicted_motion_rejects_a_step_on_an_unknown_object() -> None:
    domain = default_domain()
    with pytest.raises(NeurosymError, match="'ghost'"):
        predicted_motion(make_successor("oracle", domain), make_scene(), [step("ghost")], domain)


# -- files -------------------------------------------------------------------


def remembering_memory() -> ObjectMemory:
    memory = ObjectMemory()
    memory.update((), {}, make_scene())
    memory.update([step()], {"red_box": [0.1, 0.0, 0.0]}, make_scene(hidden=("red_box",)))
    return memory


def test_memory_file_round_trip(tmp_path: Path) -> None:
    memory = remembering_memory()
    path = tmp_path / "memory.npz"
    save_memory(memory, path)
    again = load_memory(path)
    assert again.names == memory.names and again.step == memory.step
    assert again.order == memory.order and again.last_input == memory.last_input
    for name in memory.names:
        a, b = memory.entry(name), again.entry(name)
        np.testing.assert_array_equal(a.points, b.points)
        np.testing.assert_array_equal(a.rgb, b.rgb)
        np.testing.assert_array_equal(a.motion, b.motion)
        assert (a.kind, a.type, a.last_seen, a.missed) == (b.kind, b.type, b.last_seen, b.missed)
    np.testing.assert_array_equal(again.belief().points, memory.belief().points)
    empty = tmp_path / "empty.npz"
    save_memory(ObjectMemory(), empty)
    assert len(load_memory(empty)) == 0


def _damaged(tmp_path: Path, **changes) -> Path:
    arrays = memory_arrays(remembering_memory())
    for key, value in changes.items():
        if value is None:
            del arrays[key]
        else:
            arrays[key] = value
    path = tmp_path / "bad.npz"
    np.savez(path, **arrays)
    return path


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"points": None}, "key 'points' is missing"),
        ({"format": np.array("other/1")}, "expected 'neurosym.memory/1'"),
        ({"motion": np.zeros((3, 2))}, "key 'motion' must have shape"),
        ({"centre": np.full((3, 3), np.nan)}, "key 'centre' holds NaN"),
        ({"segment": np.zeros(3, np.int32)}, "one row per point"),
        ({"names": np.array(["table", "table", "x"])}, "lists a segment twice"),
        ({"names": np.array(["table", "red box", "x"])}, "not a segment name"),
        ({"last_seen": np.array([1, 9, 1])}, "0 <= last_seen <= step"),
        ({"kind": np.array(["object", "furniture", ""])}, "expected object, environment"),
        ({"step": np.array(1.5)}, "key 'step' must be a 0-D array of dtype kind 'i'"),
    ],
)
def test_damaged_memory_files_are_refused(tmp_path: Path, changes: dict, message: str) -> None:
    path = _damaged(tmp_path, **changes)
    with pytest.raises(MemoryFileError, match=message) as info:
        load_memory(path)
    text = str(info.value)
    assert text.startswith(str(path)) and "\n" not in text and "neurosym.memory/1" in text


def test_unreadable_memory_files_are_refused(tmp_path: Path) -> None:
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip at all")
    with pytest.raises(MemoryFileError, match="not an .npz archive .* but a text file"):
        load_memory(junk)
    pickled = tmp_path / "pickled.npz"
    np.savez(pickled, format=np.array([{"a": 1}], dtype=object))
    with pytest.raises(MemoryFileError, match="pickled"):
        load_memory(pickled)
    with pytest.raises(MemoryFileError, match="cannot read the memory file"):
        load_memory(tmp_path / "missing.npz")
    single = tmp_path / "single.npy"
    np.save(single, np.zeros(3))
    with pytest.raises(MemoryFileError, match="single .npy array"):
        load_memory(single)


# -- closed loop in the simulator ------------------------------------------------


def example_episode(memory: bool, replan: str = "needed", successor=None, **hooks):
    from neurosym.sim.executor import SimExecutor

    domain = default_domain()
    scene = load_scene(EXAMPLE / "scene.npz")
    goal = (EXAMPLE / "goal.g").read_text()
    config = LoopConfig(max_steps=4, time_limit=60.0, memory=memory, replan=replan)
    successor = successor or make_successor("oracle", domain)
    with SimExecutor.from_scene(scene) as executor:
        return run_closed_loop(executor, goal, domain, successor, config, **hooks)


def test_closed_loop_needs_the_memory_when_the_plan_hides_an_object() -> None:
    with_memory = example_episode(memory=True)
    assert with_memory.reached and len(with_memory.steps) == 2 and with_memory.stop == "goal_holds"
    assert "red_box" in with_memory.steps[0].unobserved
    assert "red_box" in with_memory.steps[0].remembered
    without = example_episode(memory=False)
    assert not without.reached and "red_box" in without.reason and without.stop == "lost"


def test_the_loop_keeps_a_plan_whose_rest_still_reaches_the_goal() -> None:
    plans, lines = [], []
    kept = example_episode(True, "needed", on_plan=plans.append, report=lines.append)
    assert kept.reached and [s.replanned for s in kept.steps] == [True, False]
    assert len(plans) == 1 and any("still reaches the goal" in line for line in lines)
    # Replanning after every step plans again on the second view.
    plans.clear()
    each = example_episode(True, "each", on_plan=plans.append)
    assert each.reached and [s.replanned for s in each.steps] == [True, True]
    assert len(plans) == 2


def test_the_loop_reads_each_view_once() -> None:
    # Movability, the kept plan's replay, the search and the memory's predicted motion
    # share one encoding of each view.
    successor = make_successor("oracle", default_domain())
    read, encodings = successor.initial, []
    successor.initial = lambda scene: encodings.append(scene.names) or read(scene)
    plans = []
    episode = example_episode(True, "needed", successor, on_plan=plans.append)
    assert episode.reached and len(episode.steps) == 2 and len(plans) == 1
    assert len(encodings) == len(episode.steps)


def test_a_loop_that_never_replans_compiles_the_goal_for_its_first_plan_alone(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import neurosym.closed_loop as loop

    compiled: list[str] = []

    def counting(*args, **kwargs):
        compiled.append(args[0])
        return compile_goal(*args, **kwargs)

    monkeypatch.setattr(loop, "compile_goal", counting)
    never = example_episode(True, "never")
    assert never.reached and len(never.steps) == 2
    assert len(compiled) == 2  # the episode's goal text, then the first plan's
    compiled.clear()
    needed = example_episode(True, "needed")
    assert needed.reached and len(compiled) == 3  # the second view's kept plan is replayed


class FakesFirst:
    """An executor that answers its first step with ``outcome`` without doing it."""

    def __init__(self, inner, outcome: StepOutcome) -> None:
        self.inner, self.outcome = inner, outcome

    def observe(self):
        return self.inner.observe()

    def execute(self, step: PlanStep) -> StepOutcome:
        if self.outcome is not None:
            outcome, self.outcome = self.outcome, None
            return outcome
        return self.inner.execute(step)

    def goal_holds(self, goal, domain):
        return self.inner.goal_holds(goal, domain)


def test_the_loop_plans_again_when_the_new_view_undoes_the_rest_of_the_plan() -> None:
    from neurosym.sim.executor import SimExecutor

    domain = default_domain()
    config = LoopConfig(max_steps=4, time_limit=60.0)
    lines: list[str] = []
    with SimExecutor.from_scene(load_scene(EXAMPLE / "scene.npz")) as sim:
        episode = run_closed_loop(
            FakesFirst(sim, StepOutcome(True)),
            (EXAMPLE / "goal.g").read_text(),
            domain,
            make_successor("oracle", domain),
            config,
            report=lines.append,
        )
    # The first step "worked", but the view shows nothing moved: the plan's second step
    # alone does not reach the goal from there, so the loop plans again.
    assert episode.steps[0].outcome.ok and episode.steps[1].replanned
    first, second = (
        next(i for i, t in enumerate(lines) if t.startswith(s)) for s in ("step 1:", "step 2:")
    )
    assert not any("still reaches the goal" in line for line in lines[first:second])
    assert episode.reached


def test_run_command_exit_codes_and_episode_log(tmp_path: Path, capsys) -> None:
    scene, goal = str(EXAMPLE / "scene.npz"), str(EXAMPLE / "goal.g")
    log = tmp_path / "episode"
    assert main(["run", scene, goal, "--model", "oracle", "--log", str(log)]) == 0
    out = capsys.readouterr().out
    assert "out of view: red_box, remembered at" in out and "REACHED" in out
    record = json.loads((log / "episode.json").read_text())
    assert record["reached"] and len(record["steps"]) == 2
    for name in ("observation.npz", "belief.npz", "memory.npz", "plan.json", "tree.json"):
        assert (log / "step_00" / name).is_file()
    assert load_memory(log / "step_01" / "memory.npz").unobserved() == ("red_box",)
    # The first plan still reached the goal from the second view: kept, not planned again.
    assert not record["steps"][1]["replanned"] and not (log / "step_01" / "plan.json").exists()
    assert main(["tree", str(log / "step_00" / "tree.json")]) == 0
    picture = tmp_path / "belief.png"
    assert main(["show", str(log / "step_01" / "belief.npz"), "--out", str(picture)]) == 0
    assert picture.stat().st_size > 0
    assert main(["run", scene, goal, "--model", "oracle", "--memory", "off"]) == 1
    assert "NOT reached" in capsys.readouterr().out


def test_run_command_bad_input_exits_2(tmp_path: Path, capsys) -> None:
    goal = str(EXAMPLE / "goal.g")
    handmade = tmp_path / "handmade.npz"
    save_scene(make_scene(), handmade)
    assert main(["run", str(handmade), goal, "--model", "oracle"]) == 2
    assert "no 'sim' key" in capsys.readouterr().err
    scene = str(EXAMPLE / "scene.npz")
    assert main(["run", scene, str(tmp_path / "none.g"), "--model", "oracle"]) == 2
    assert main(["run", scene, goal, "--model", "oracle", "--max-steps", "-1"]) == 2
    assert "max_steps" in capsys.readouterr().err
    ghost = tmp_path / "ghost.g"
    ghost.write_text("on(ghost, table)\n")
    assert main(["run", scene, str(ghost), "--model", "oracle"]) == 2


def test_solve_with_memory_across_executed_steps(tmp_path: Path, capsys) -> None:
    memory, plan = tmp_path / "memory.npz", tmp_path / "plan.json"
    scene, goal = str(EXAMPLE / "scene.npz"), str(EXAMPLE / "goal.g")
    common = ["--model", "oracle", "--memory", str(memory)]
    assert main(["solve", scene, goal, *common, "--out", str(plan)]) == 0
    assert json.loads(plan.read_text())["steps"][0]["object"] == "red_box"
    after = tmp_path / "after.npz"
    assert main(["execute", scene, f"{plan}:1", "--out", str(after)]) == 0
    assert "red_box" in load_scene(after).unobserved_names
    again = ["solve", str(after), goal, *common, "--executed", f"{plan}:1", "--execute"]
    assert main(again) == 0
    assert "goal achieved in simulation" in capsys.readouterr().out
    assert load_memory(memory).unobserved() == ("red_box",)
    assert main(again) == 0  # the same input again is not applied twice
    assert "not applied again" in capsys.readouterr().err
    memory.write_bytes(b"garbage")
    assert main(["solve", str(after), goal, *common]) == 2
    assert f"{memory}: it is not an .npz" in capsys.readouterr().err
    assert main(["solve", str(after), goal, "--model", "oracle", "--executed", str(plan)]) == 2


def test_solve_forgets_the_object_of_a_step_that_failed(tmp_path: Path, capsys) -> None:
    """--failed: the object of a failed step, out of view, is not believed at its target."""
    memory, plan = tmp_path / "memory.npz", tmp_path / "plan.json"
    scene, goal = str(EXAMPLE / "scene.npz"), str(EXAMPLE / "goal.g")
    common = ["--model", "oracle", "--memory", str(memory)]
    assert main(["solve", scene, goal, *common, "--out", str(plan)]) == 0
    after = tmp_path / "after.npz"
    assert main(["execute", scene, f"{plan}:1", "--out", str(after)]) == 0
    capsys.readouterr()
    kept = memory.read_bytes()
    failed = ["solve", str(after), goal, *common, "--executed", f"{plan}:1", "--failed"]
    assert main([*failed, "red_box"]) == 2  # out of view: where it went is unknown
    err = capsys.readouterr().err
    assert "names red_box, whose executed step failed" in err and "Traceback" not in err
    assert memory.read_bytes() == kept
    assert main([*failed, "blue_box"]) == 2
    assert "--failed names blue_box, which no executed step" in capsys.readouterr().err
    assert main(["solve", str(after), goal, *common, "--failed", "red_box"]) == 2
    assert "it needs --executed" in capsys.readouterr().err
    # The grasp failed and red_box stayed in view: it is planned with where it is seen.
    again = tmp_path / "again.json"
    retry = ["solve", scene, goal, *common, "--executed", f"{plan}:1", "--failed", "red_box"]
    assert main([*retry, "--out", str(again)]) == 0
    assert json.loads(again.read_text())["steps"][0]["object"] == "red_box"
    assert load_memory(memory).unobserved() == ()


def test_closed_loop_budgets_and_open_loop_mode(capsys) -> None:
    scene, goal = str(EXAMPLE / "scene.npz"), str(EXAMPLE / "goal.g")
    oracle = ["--model", "oracle"]
    assert main(["run", scene, goal, *oracle, "--max-steps", "1"]) == 1
    assert "step budget of 1 used up" in capsys.readouterr().out
    # Without replanning the first plan runs blind: it needs no memory.
    assert main(["run", scene, goal, *oracle, "--memory", "off", "--replan", "never"]) == 0
    domain = default_domain()
    from neurosym.sim.executor import SimExecutor

    config = LoopConfig(time_limit=1e-9)
    with SimExecutor.from_scene(load_scene(scene)) as executor:
        goal_text = (EXAMPLE / "goal.g").read_text()
        episode = run_closed_loop(
            executor, goal_text, domain, make_successor("oracle", domain), config
        )
    assert not episode.reached and episode.steps == [] and "time limit" in episode.reason
    assert episode.stop == "time_limit" and episode.as_json()["stop"] == "time_limit"


def test_loop_config_refuses_unusable_settings() -> None:
    for bad in (
        {"max_steps": -1},
        {"max_steps": 2.5},
        {"time_limit": float("nan")},
        {"replan": "sometimes"},
        {"planner": "magic"},
    ):
        with pytest.raises(NeurosymError):
            LoopConfig(**bad)


def test_occlusion_benchmark_compares_memory_with_none() -> None:
    from neurosym.bench.occlusion import (
        evaluate_memory,
        memory_conditions,
        occlusion_tasks,
        results_table,
    )

    domain = default_domain()
    tasks = occlusion_tasks(2, seed=0, families=("table",), domain=domain)
    assert [t.category for t in tasks] == ["support", "relation"]
    for task in tasks:
        assert task.split == "heldout" and task.hidden in task.goal and 2 <= len(task.witness) <= 3
    config = LoopConfig(max_steps=3)
    conditions = memory_conditions(config)
    results = evaluate_memory(tasks, make_successor("oracle", domain), domain, conditions)
    by_condition = {}
    for task, r in results:
        assert r.id == task.id and r.fingerprint == task.fingerprint() and r.env == "table"
        by_condition.setdefault(r.config["condition"], []).append(r)
    assert all(r.success and r.category == "success" for r in by_condition["memory"])
    assert all(r.belief_error is not None for r in by_condition["memory"])
    # Without memory the hidden object is lost: the loop cannot plan about it.
    assert [(r.success, r.category, r.belief_error) for r in by_condition["no memory"]] == [
        (False, "no_plan", None)
    ] * 2
    assert "| memory | 1/1 (100%) | 1/1 (100%) | 2/2 (100%) | 2/2 (100%)" in results_table(results)


def test_a_placement_repeats_the_last_only_at_the_same_spot_and_support() -> None:
    from neurosym.closed_loop import REPEAT_DISTANCE, repeats

    done = PlanStep("pick_place", "can", {"x": 0.5, "y": 0.8, "z": 0.6}, "bin")
    near = PlanStep("pick_place", "can", {"x": 0.51, "y": 0.81, "z": 0.6}, "bin")
    far = PlanStep("pick_place", "can", {"x": 0.5 + 2 * REPEAT_DISTANCE, "y": 0.8, "z": 0.6}, "bin")
    elsewhere = PlanStep("pick_place", "can", {"x": 0.51, "y": 0.81, "z": 0.6}, "table")
    other = PlanStep("pick_place", "box", {"x": 0.5, "y": 0.8, "z": 0.6}, "bin")
    push = PlanStep("push", "can", {"dx": 0.05, "dy": 0.0})
    assert repeats(near, done) and not repeats(far, done)
    assert not repeats(elsewhere, done) and not repeats(other, done)
    assert not repeats(push, push)  # a push is a displacement: again moves the object further


class Still:
    """An executor whose camera never sees ``red_box`` (listed, without points)."""

    def observe(self):
        return make_scene(hidden=("red_box",))

    def execute(self, step: PlanStep) -> StepOutcome:
        return StepOutcome(True)

    def goal_holds(self, goal, domain):
        return None


def test_a_goal_object_never_seen_ends_the_episode_as_lost_not_as_an_error() -> None:
    domain = default_domain()
    successor = make_successor("oracle", domain)
    for memory in (True, False):
        config = LoopConfig(max_steps=3, time_limit=30.0, memory=memory)
        episode = run_closed_loop(Still(), "on(red_box, table)", domain, successor, config)
        assert episode.stop == "lost" and episode.steps == [] and not episode.reached
        assert ("never seen" if memory else "not remembered") in episode.reason


def test_a_loop_given_its_first_view_plans_on_it_without_observing() -> None:
    """``first``: a view already taken (a task's own scene) that shows what the camera will not."""
    domain = default_domain()
    successor = make_successor("oracle", domain)
    config = LoopConfig(max_steps=1, time_limit=30.0, memory=True)
    episode = run_closed_loop(
        Still(), "left(red_box, blue_box)", domain, successor, config, first=make_scene()
    )
    assert episode.stop != "lost" and episode.steps[0].step.object == "red_box"


def test_a_loop_says_where_its_first_plan_rests_things_on_a_top_seen_edge_on() -> None:
    domain = default_domain()
    successor = make_successor("oracle", domain)
    config = LoopConfig(max_steps=1, time_limit=30.0, memory=True)
    said = {}
    for height in (TABLE[1][2] + 0.01, 1.5):  # level with the table's top, then above it
        pose = np.eye(4)
        pose[:3, 3] = (0.0, -0.6, height)
        scene = dataclasses.replace(make_scene(), extra={"camera_to_world": pose})
        lines: list[str] = []
        episode = run_closed_loop(
            Still(), "front(red_box, blue_box)", domain, successor, config, report=lines.append,
            first=scene,
        )  # fmt: skip
        # (Seen level with the top, this table's surface is a strip behind its front edge:
        # `front` plans under every search seed, `left` under half of them.)
        assert episode.steps[0].step.support == "table"
        said[height] = [line for line in lines if "guessed, not seen" in line]
    low, high = said.values()
    assert len(low) == 1 and "table +" in low[0] and high == []


class Dropping:
    """An executor whose one step fails and drops ``red_box`` out of view; the goal never holds."""

    def __init__(self) -> None:
        self.dropped = False

    def observe(self):
        return make_scene(hidden=("red_box",) if self.dropped else ())

    def execute(self, step: PlanStep) -> StepOutcome:
        self.dropped = True
        return StepOutcome(False, "red_box fell 0.4 m below the target after release")

    def goal_holds(self, goal, domain):
        return False


def test_a_goal_object_lost_by_a_failed_step_ends_the_episode_as_lost() -> None:
    """Believed at the failed step's target, the planner would say the goal holds."""
    domain = default_domain()
    successor = make_successor("oracle", domain)
    config = LoopConfig(max_steps=3, time_limit=30.0, memory=True)
    episode = run_closed_loop(Dropping(), "on(red_box, blue_box)", domain, successor, config)
    assert len(episode.steps) == 1 and not episode.steps[0].outcome.ok
    assert episode.stop == "lost" and not episode.reached
    assert "red_box" in episode.reason and "a step on it failed" in episode.reason
