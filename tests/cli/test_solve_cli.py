"""``neurosym solve`` and ``neurosym tree`` as a user runs them: exit status, output files, errors.

Exit status (``neurosym solve --help``): 0 when a plan is found, 1 when the budget
ran out (the best partial plan is still written), 2 on bad input, with a
one-paragraph message on stderr, no traceback, and no output file.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from plankit import IMPOSSIBLE, PLAN_SCHEMA, THREE_STEP, TREE_SCHEMA, schema_errors, stacked_scene

from neurosym.lang.domain import default_domain
from neurosym.plan import load_plan
from neurosym.planner.tree import load_tree
from neurosym.scene import save_scene

OUTPUTS = ("plan.json", "tree.json", "tree.html", "tree.dot")


def neurosym(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "neurosym", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=60,
    )


def solve(cwd: Path, scene: str, goal: str, *extra: str) -> subprocess.CompletedProcess:
    outputs = ["--out", "plan.json", "--tree", "tree.json", "--html", "tree.html"]
    return neurosym(
        "solve", scene, goal, "--model", "oracle", *outputs, "--dot", "tree.dot", *extra, cwd=cwd
    )


@pytest.fixture
def work(tmp_path: Path) -> Path:
    """A folder with the stacked scene and a few goal files."""
    save_scene(stacked_scene(), tmp_path / "scene.npz")
    goals = {
        "three.g": f"# blue off red, red onto the tray, blue back\n{THREE_STEP}\n",
        "impossible.g": IMPOSSIBLE + "\n",
        "malformed.g": "on(red_box, \n",
        "unknown.g": "on(purple_box, tray)\n",
        "done.g": "on(blue_box, red_box)\n",
    }
    for name, text in goals.items():
        (tmp_path / name).write_text(text)
    return tmp_path


def assert_user_error(proc: subprocess.CompletedProcess, command: str, *words: str) -> None:
    assert proc.returncode == 2, proc.stderr
    err = proc.stderr.strip()
    assert err.startswith(f"neurosym {command}: error: "), err
    assert "Traceback" not in proc.stderr and 'File "' not in proc.stderr
    assert "\n\n" not in err  # one paragraph (a caret block under a goal line is part of it)
    for w in words:
        assert w in err


def test_found_exits_0_and_writes_every_output(work):
    proc = solve(work, "scene.npz", "three.g")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("plan found for: on(red_box, tray) and on(blue_box, red_box)")
    assert "Traceback" not in proc.stderr
    for name in OUTPUTS:
        assert (work / name).is_file(), name
    data = json.loads((work / "plan.json").read_text())
    assert schema_errors(data, PLAN_SCHEMA) == []
    assert data["found"] is True and len(data["steps"]) == 3
    assert data["stats"]["planner"] == "best-first" and data["stats"]["successor"] == "oracle"
    plan = load_plan(str(work / "plan.json"), default_domain(), stacked_scene().names)
    assert [s.object for s in plan.steps] == ["blue_box", "red_box", "blue_box"]
    tree = json.loads((work / "tree.json").read_text())
    assert schema_errors(tree, TREE_SCHEMA) == []
    assert (work / "tree.dot").read_text().startswith("digraph ")
    html = (work / "tree.html").read_text()
    assert "http://" not in html and "https://" not in html
    # the table on stdout: one row per step
    for k, obj in enumerate(["blue_box", "red_box", "blue_box"], start=1):
        assert any(
            line.split()[:3] == [str(k), "pick_place", obj] for line in proc.stdout.split("\n")
        )


def test_goal_already_true_exits_0_with_no_steps(work):
    proc = solve(work, "scene.npz", "done.g")
    assert proc.returncode == 0, proc.stderr
    assert "the goal already holds" in proc.stdout
    assert json.loads((work / "plan.json").read_text())["steps"] == []


def test_not_found_exits_1_and_writes_the_partial_plan(work):
    proc = solve(work, "scene.npz", "impossible.g", "--max-nodes", "2")
    assert proc.returncode == 1, proc.stderr
    # It names the budget that ran out, and by how much.
    assert proc.stdout.startswith("no plan found: all 2 expansions were used (in ")
    assert "raise --max-nodes" in proc.stdout
    assert "Traceback" not in proc.stderr
    data = json.loads((work / "plan.json").read_text())
    assert schema_errors(data, PLAN_SCHEMA) == []
    assert data["found"] is False and data["stats"]["expanded"] == 2
    assert data["stats"]["exhausted"]["reason"] == "nodes"


def test_a_baseline_planner_from_the_command_line(work):
    planner = "random"
    proc = solve(work, "scene.npz", "impossible.g", "--planner", planner, "--time-limit", "0.1")
    assert proc.returncode == 1, proc.stderr
    data = json.loads((work / "plan.json").read_text())
    assert data["found"] is False and data["stats"]["planner"] == planner


@pytest.mark.parametrize(
    "scene, goal, extra, words",
    [
        ("missing.npz", "three.g", (), ("missing.npz", "cannot read the scene file")),
        ("scene.npz", "missing.g", (), ("missing.g",)),
        ("scene.npz", "malformed.g", (), ("malformed.g:1:", "expected")),
        ("scene.npz", "unknown.g", (), ("unknown object 'purple_box'", "red_box")),
        ("scene.npz", "three.g", ("--samples", "0"), ("samples", ">= 1")),
        ("scene.npz", "three.g", ("--threshold", "1.5"), ("threshold",)),
    ],
    ids=[
        "missing-scene",
        "missing-goal",
        "malformed-goal",
        "unknown-object",
        "no-samples",
        "threshold-above-1",
    ],
)
def test_bad_input_exits_2_without_output(work, scene, goal, extra, words):
    proc = solve(work, scene, goal, *extra)
    assert_user_error(proc, "solve", *words)
    for name in OUTPUTS:
        assert not (work / name).exists(), name
    assert proc.stdout == ""


def test_bad_input_leaves_an_earlier_plan_alone(work):
    (work / "plan.json").write_text("earlier\n")
    proc = solve(work, "scene.npz", "unknown.g")
    assert proc.returncode == 2
    assert (work / "plan.json").read_text() == "earlier\n"


@pytest.fixture(scope="module")
def solved(tmp_path_factory) -> Path:
    """A folder where ``neurosym solve`` found the 3-step plan and wrote tree.json."""
    folder = tmp_path_factory.mktemp("solved")
    save_scene(stacked_scene(), folder / "scene.npz")
    (folder / "three.g").write_text(THREE_STEP + "\n")
    assert solve(folder, "scene.npz", "three.g").returncode == 0
    return folder


def test_tree_prints_the_plan_branch(solved):
    work = solved
    proc = neurosym("tree", "tree.json", "--top", "3", cwd=work)
    assert proc.returncode == 0, proc.stderr
    tree = load_tree(str(work / "tree.json"))
    out = proc.stdout
    assert out.startswith("plan branch:")
    for i in tree.plan:
        node = tree.nodes[i]
        assert f"#{i:<5} depth {node.depth}" in out
        assert tree.describe(node) in out
    assert "most promising unexpanded nodes" in out
    listed = out.split("most promising unexpanded nodes")[1].split("\n")
    assert sum(line.lstrip().startswith("#") for line in listed) == 3  # --top 3
    assert f"{len(tree.nodes)} nodes, {sum(n.expanded for n in tree.nodes)} expanded" in out


@pytest.mark.parametrize(
    "content, words",
    [
        ("not json", ("not valid JSON",)),
        ('{"format": "something else"}', ("not a neurosym search tree",)),
        (None, ("cannot read the search tree",)),
    ],
    ids=["not-json", "other-format", "missing"],
)
def test_tree_bad_input_exits_2(work, content, words):
    if content is not None:
        (work / "tree.json").write_text(content)
    proc = neurosym("tree", "tree.json", cwd=work)
    assert_user_error(proc, "tree", "tree.json", *words)


def test_tree_with_broken_plan_ids_exits_2(solved, tmp_path):
    data = json.loads((solved / "tree.json").read_text())
    data["plan"] = [0, 10**6]
    (tmp_path / "tree.json").write_text(json.dumps(data))
    proc = neurosym("tree", "tree.json", cwd=tmp_path)
    assert_user_error(proc, "tree", "plan")
