"""``neurosym export pddl`` and PDDL problem files given to ``check`` and ``parse``, run
through the command's entry point (exit status, files written, messages)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from neurosym.cli import main

pddl_domain = pytest.importorskip("pddl.parser.domain")
pddl_problem = pytest.importorskip("pddl.parser.problem")

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SHELF = EXAMPLES / "shelf"


def run(capsys, *args: object) -> tuple[int, str, str]:
    status = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return status, out, err


def assert_user_error(status: int, err: str, command: str, *fragments: str) -> None:
    assert status == 2, err
    text = err.strip()
    assert text.startswith(f"neurosym {command}: error: "), text
    assert "Traceback" not in text and "\n\n" not in text
    for fragment in fragments:
        assert fragment in text, (fragment, text)


@pytest.mark.parametrize("goal", ["goal.g", "problem.pddl"])
def test_export_writes_a_domain_and_a_problem_both_readable(capsys, tmp_path, goal):
    out = tmp_path / "pddl"
    status, stdout, _ = run(capsys, "export", "pddl", SHELF / "scene.npz", SHELF / goal,
                            "--out", out)
    assert status == 0
    assert stdout.strip() == f"wrote {out / 'domain.pddl'} and {out / 'problem.pddl'}"
    assert sorted(p.name for p in out.iterdir()) == ["domain.pddl", "problem.pddl"]
    domain = pddl_domain.DomainParser()((out / "domain.pddl").read_text())
    problem = pddl_problem.ProblemParser()((out / "problem.pddl").read_text())
    assert (domain.name, problem.name, problem.domain_name) == (
        "tabletop", "shelf-scene", "tabletop")
    assert str(problem.goal) == "(on cyan_chips shelf_bottom)"


def test_export_without_a_goal_and_with_inlined_derived_predicates(capsys, tmp_path):
    status, _, _ = run(capsys, "export", "pddl", SHELF / "scene.npz", "--out", tmp_path,
                       "--inline-derived", "--name", "shelf-now")
    assert status == 0
    domain = (tmp_path / "domain.pddl").read_text()
    assert ":derived" not in domain and "(clear ?o)" not in domain
    problem = (tmp_path / "problem.pddl").read_text()
    assert "(define (problem shelf-now)" in problem and "(:goal (and))" in problem


def test_export_refuses_to_write_over_its_input(capsys, tmp_path):
    goal = tmp_path / "problem.pddl"
    shutil.copy(SHELF / "problem.pddl", goal)
    before = goal.read_bytes()
    status, _, err = run(capsys, "export", "pddl", SHELF / "scene.npz", goal, "--out", tmp_path)
    assert_user_error(status, err, "export", "would overwrite the input", str(goal))
    assert goal.read_bytes() == before
    assert not (tmp_path / "domain.pddl").exists()


def test_a_bad_goal_writes_nothing(capsys, tmp_path):
    goal = tmp_path / "bad.pddl"
    goal.write_text("(define (problem p) (:domain tabletop) (:goal (on cyan_chips shelf-top)))")
    out = tmp_path / "out"
    status, _, err = run(capsys, "export", "pddl", SHELF / "scene.npz", goal, "--out", out)
    assert_user_error(status, err, "export", f"{goal}:1:62: unknown object 'shelf-top' "
                      "(did you mean 'shelf_top'?")
    assert not out.exists() or not any(out.iterdir())


def test_check_tests_a_problem_files_init_and_optionally_its_goal(capsys):
    status, out, _ = run(capsys, "check", SHELF / "scene.npz", SHELF / "problem.pddl")
    assert status == 0
    assert "on(purple_box, shelf_middle)" in out and "4 passed, 0 failed" in out
    status, out, _ = run(capsys, "check", SHELF / "scene.npz", SHELF / "problem.pddl",
                         "--section", "goal")
    assert status == 1
    assert "on(cyan_chips, shelf_bottom)" in out and "0 passed, 1 failed" in out


def test_check_reports_unsupported_pddl_by_name(capsys, tmp_path):
    problem = tmp_path / "metric.pddl"
    problem.write_text("(define (problem p) (:domain tabletop)\n"
                       "  (:init (on pink_box shelf_bottom))\n  (:metric minimize (total-cost)))\n")
    status, _, err = run(capsys, "check", SHELF / "scene.npz", problem)
    assert_user_error(status, err, "check", f"{problem}:3:4:", "does not support a plan metric")


def test_parse_prints_a_problem_files_goal(capsys):
    status, out, _ = run(capsys, "parse", SHELF / "problem.pddl", "--scene", SHELF / "scene.npz")
    assert status == 0
    assert out.strip() == "on(cyan_chips#4, shelf_bottom#0)"
