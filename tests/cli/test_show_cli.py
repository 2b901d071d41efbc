"""``neurosym show`` as a user runs it: the format by extension, a plan's marks, the memory."""

from __future__ import annotations

import json
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
from test_cli_commands import EXAMPLES, PNG_MAGIC, assert_user_error, neurosym

from neurosym.memory import ObjectMemory, save_memory
from neurosym.plan import Plan, PlanStep, save_plan
from neurosym.scene import load_scene, save_scene

SHELF = EXAMPLES / "shelf" / "scene.npz"


def test_show_draws_each_plan_step_once_per_view_in_an_svg(tmp_path: Path) -> None:
    steps = (
        PlanStep("pick_place", "cyan_chips", {"x": 0.1, "y": 0.74, "z": 0.145}, "shelf_bottom"),
        PlanStep("push", "purple_box", {"dx": 0.05, "dy": 0.0}),
    )
    save_plan(Plan("on(cyan_chips, shelf_bottom)", True, steps), tmp_path / "plan.json")
    shown = neurosym("show", SHELF, "--plan", "plan.json", "--out", "plan.svg", cwd=tmp_path)
    assert shown.returncode == 0, shown.stderr
    svg = (tmp_path / "plan.svg").read_text()
    assert svg.lstrip().startswith("<?xml") and "<svg" in svg[:2000]
    marks = re.findall(r'id="plan-step-(\d+)-(front|top)"', svg)
    assert sorted(marks) == sorted((str(k), v) for k in (1, 2) for v in ("front", "top"))


def test_show_writes_a_pdf_and_refuses_an_unknown_extension(tmp_path: Path) -> None:
    made = neurosym("show", SHELF, "--out", "s.pdf", cwd=tmp_path)
    assert made.returncode == 0, made.stderr
    assert (tmp_path / "s.pdf").read_bytes().startswith(b"%PDF")
    bad = neurosym("show", SHELF, "--out", "s.jpg", cwd=tmp_path)
    assert_user_error(bad, "show", "s.jpg", ".png, .svg, .pdf")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.pdf"]


def test_show_refuses_a_plan_for_another_scene(tmp_path: Path) -> None:
    steps = (PlanStep("push", "ghost", {"dx": 0.0, "dy": 0.0}),)
    save_plan(Plan("g", True, steps), tmp_path / "plan.json")
    bad = neurosym("show", SHELF, "--plan", "plan.json", "--out", "s.png", cwd=tmp_path)
    assert_user_error(bad, "show", "plan.json", "ghost")
    assert not (tmp_path / "s.png").exists()


def test_show_fills_in_what_the_memory_remembers(tmp_path: Path) -> None:
    scene = load_scene(EXAMPLES / "occlusion" / "scene.npz")
    memory = ObjectMemory()
    memory.update((), {}, scene)
    keep = scene.segment != scene.index("red_box")
    view = replace(scene, points=scene.points[keep], segment=scene.segment[keep],
                   rgb=scene.rgb[keep])
    memory.update((), {"red_box": np.array([0.05, 0.0, 0.0])}, view)
    save_scene(view, tmp_path / "view.npz")
    save_memory(memory, tmp_path / "memory.npz")
    shown = neurosym("show", "view.npz", "--memory", "memory.npz", "--out", "m.svg",
                     cwd=tmp_path)
    assert shown.returncode == 0, shown.stderr
    assert "red_box (remembered)" in (tmp_path / "m.svg").read_text()
    png = neurosym("show", "view.npz", "--out", "v.png", cwd=tmp_path)
    assert png.returncode == 0 and (tmp_path / "v.png").read_bytes().startswith(PNG_MAGIC)


def test_json_outputs_are_one_object_with_a_format(tmp_path: Path) -> None:
    goal = tmp_path / "g.g"
    goal.write_text("on(pink_can, bin) or on(yellow_can, table)\n")
    table = EXAMPLES / "table" / "scene.npz"
    parsed = neurosym("parse", goal, "--scene", table, "--json", cwd=tmp_path)
    assert parsed.returncode == 0, parsed.stderr
    record = json.loads(parsed.stdout)
    assert record["format"] == "neurosym.parse/1"
    assert [[lit["literal"] for lit in alt] for alt in record["alternatives"]] == [
        ["on(pink_can, bin)"],
        ["on(yellow_can, table)"],
    ]
    checked = json.loads(neurosym("check", table, goal, "--json", cwd=tmp_path).stdout)
    assert checked["holds"] is True
    assert [(a["holds"], a["chosen"]) for a in checked["alternatives"]] == [
        (False, False),
        (True, True),
    ]


def test_check_reports_alternatives_and_the_truth_under_a_not(tmp_path: Path) -> None:
    goal = tmp_path / "g.g"
    goal.write_text("on(pink_can, bin) or on(yellow_can, table) and not on(pink_can, bin)\n")
    out = neurosym("check", EXAMPLES / "table" / "scene.npz", goal, cwd=tmp_path)
    assert out.returncode == 0, out.stdout + out.stderr
    lines = out.stdout.splitlines()
    assert "FAIL" not in out.stdout  # the unchosen alternative is not a failure
    assert "alternative 2 of 2: holds  <- chosen" in lines
    assert lines[-1] == "goal holds (alternative 2)"
    negated = [ln for ln in lines if "not on(pink_can, bin)" in ln]
    assert len(negated) == 1 and "false → not: true" in negated[0]


def test_help_shows_defaults() -> None:
    out = neurosym("solve", "--help", cwd=EXAMPLES)
    text = " ".join(out.stdout.split())
    assert "(default: best-first)" in text and "(default: 0)" in text  # planner, seed
    assert "(default: None)" not in text and "(default: False)" not in text


def test_solve_and_tree_json_print_only_json(tmp_path: Path) -> None:
    folder = EXAMPLES / "shelf"
    solved = neurosym("solve", folder / "scene.npz", folder / "goal.g", "--model", "oracle",
                      "--json", "--tree", "tree.json", "--out", "plan.json", cwd=tmp_path)
    assert solved.returncode == 0, solved.stderr
    record = json.loads(solved.stdout)
    assert record["format"] == "neurosym.solve/1" and record["found"] is True
    plan = json.loads((tmp_path / "plan.json").read_text())
    assert {k: record[k] for k in ("goal", "found", "steps")} == {
        k: plan[k] for k in ("goal", "found", "steps")
    }
    tree = json.loads(neurosym("tree", "tree.json", "--json", "--top", "2", cwd=tmp_path).stdout)
    assert tree["format"] == "neurosym.tree-summary/1"
    assert len(tree["frontier"]) == min(2, tree["unexpanded"])
    assert [n["action"]["object"] for n in tree["plan"][1:]] == [
        s["object"] for s in record["steps"]
    ]
