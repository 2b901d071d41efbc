"""PDDL problem files and PDDL spellings as goals (:mod:`neurosym.lang.pddl_problem`):
pyperplan-style files, case-insensitive keywords, ``;`` comments, hyphenated names
and the constructs neurosym refuses by name."""

from __future__ import annotations

from pathlib import Path

import pytest
from langkit import make_scene

from neurosym.errors import GoalError
from neurosym.lang.domain import default_domain
from neurosym.lang.formula import And, Atom, Const, Not
from neurosym.lang.goal import compile_goal, goal_syntax, load_goal, parse_goal
from neurosym.lang.pddl_problem import parse_problem
from neurosym.scene import load_scene

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
FAMILIES = ("shelf", "table", "drawer")
DOMAIN = default_domain()
SCENE = make_scene()

#: pyperplan's benchmarks/blocks/task01.pddl, as distributed.
BLOCKS_TASK01 = """\
(define (problem BLOCKS-4-0)
(:domain BLOCKS)
(:objects D B A C - block)
(:INIT (CLEAR C) (CLEAR A) (CLEAR B) (CLEAR D) (ONTABLE C) (ONTABLE A)
 (ONTABLE B) (ONTABLE D) (HANDEMPTY))
(:goal (AND (ON D C) (ON C B) (ON B A)))
)
"""

HEADER = "(define (problem tidy) (:domain tabletop)"


def texts(goal) -> list[list[str]]:
    return [[lit.text for lit in d] for d in goal.disjuncts]


def error_of(text: str, section: str = "goal") -> str:
    with pytest.raises(GoalError) as info:
        compile_goal(text, SCENE, DOMAIN, path="p.pddl", section=section)
    return str(info.value)


# -- reading problem files -----------------------------------------------------------


def test_pyperplan_blocks_task01_parses():
    problem = parse_problem(BLOCKS_TASK01, "task01.pddl")
    assert (problem.name, problem.domain) == ("BLOCKS-4-0", "BLOCKS")
    assert [(o.name, o.type) for o in problem.objects] == [
        ("D", "block"), ("B", "block"), ("A", "block"), ("C", "block")]
    assert len(problem.init) == 9 and problem.init[-1] == Atom("HANDEMPTY", ())
    assert problem.goal == And(tuple(Atom("ON", (Const(a), Const(b)))
                                     for a, b in [("D", "C"), ("C", "B"), ("B", "A")]))
    assert goal_syntax(BLOCKS_TASK01) == "problem"
    assert parse_goal(BLOCKS_TASK01) == problem.goal


def test_a_problem_for_another_domain_is_refused_by_name():
    message = error_of(BLOCKS_TASK01)
    assert "p.pddl:2:10: the problem is for domain 'BLOCKS'" in message
    assert "expected (:domain tabletop)" in message


@pytest.mark.parametrize("family", FAMILIES)
def test_example_problem_files_compile_like_their_dsl_twins(family):
    """examples/*/problem.pddl: :goal is goal.g, :init is expect.g, literal for literal."""
    folder = EXAMPLES / family
    scene = load_scene(folder / "scene.npz")
    problem = folder / "problem.pddl"
    goal = load_goal(problem, scene, DOMAIN)
    assert goal == load_goal(folder / "goal.g", scene, DOMAIN)
    assert goal.literals == load_goal(folder / "goal.g", scene, DOMAIN).literals
    init = load_goal(problem, scene, DOMAIN, section="init")
    assert init == load_goal(folder / "expect.g", scene, DOMAIN)


def test_sections_may_come_in_any_case_and_order_with_comments():
    text = ("; a comment line\n(DEFINE (PROBLEM Tidy-1) ; trailing\n"
            "  (:GOAL (AND (ON red_box shelf_bottom) (NOT (CONTACT can red_box))))\n"
            "  (:Objects red_box can - OBJECT shelf_bottom)\n"
            "  (:REQUIREMENTS :STRIPS :typing)\n"
            "  (:Domain TableTop))\n")
    goal = compile_goal(text, SCENE, DOMAIN)
    assert texts(goal) == [["on(red_box, shelf_bottom)", "not contact(can, red_box)"]]


def test_init_becomes_one_conjunction_of_expectations():
    text = (f"{HEADER} (:init (on red_box shelf_bottom) (not (left can table)))"
            " (:goal (on can table)))")
    assert texts(compile_goal(text, SCENE, DOMAIN, section="init")) == [
        ["on(red_box, shelf_bottom)", "not left(can, table)"]]
    assert texts(compile_goal(text, SCENE, DOMAIN)) == [["on(can, table)"]]


@pytest.mark.parametrize("text, section, fragment", [
    (f"{HEADER} (:init (on red_box table)))", "goal", "has no (:goal ...) section"),
    (f"{HEADER} (:goal (on red_box table)))", "init", "has no facts in (:init ...)"),
    (f"{HEADER} (:init) (:goal (on red_box table)))", "init", "has no facts in (:init ...)"),
])
def test_a_missing_section_is_named(text, section, fragment):
    assert fragment in error_of(text, section)


@pytest.mark.parametrize("text, fragment", [
    (f"{HEADER} (:goal (on a b)) (:goal (on b a)))",
     "second (:goal ...) section (first on line 1)"),
    (f"{HEADER} (:init (and (on can table))) (:goal (on can table)))",
     "expected a relation name after '(', but found 'and'"),
    (f"{HEADER} (:init (on ?x table)) (:goal (on can table)))", "?x is a variable"),
    (f"{HEADER} (:init (not (or (on can table)))) (:goal (on can table)))",
     "an (:init ...) entry is a fact"),
    (f"{HEADER} (:gaol (on can table)))", "expected ':domain', ':goal', ':init', ':objects' or "
     "':requirements' after '(', but found ':gaol'"),
    ("(define (domain tabletop))", "expected 'problem' after '(', but found 'domain'"),
])
def test_malformed_problems_get_one_clear_error(text, fragment):
    assert fragment in error_of(text)


# -- :objects against the scene --------------------------------------------------------


def test_objects_are_checked_against_the_scene_names_and_types():
    scene = make_scene(types=("box", "box", "cylinder", "support", "support", "box"))
    ok = f"{HEADER} (:objects red_box - box can - movable table - support) (:goal (on can table)))"
    assert texts(compile_goal(ok, scene, DOMAIN)) == [["on(can, table)"]]
    with pytest.raises(GoalError, match="declares can a box, but in the scene it is cylinder; "
                       "expected 'can - cylinder'"):
        compile_goal(f"{HEADER} (:objects can - box table) (:goal (on can table)))", scene, DOMAIN)


@pytest.mark.parametrize("objects, fragment", [
    ("can table - blok", "unknown type 'blok'"),
    ("can can table", "'can' is declared twice in :objects"),
    ("can tabel", "unknown object 'tabel' (did you mean 'table'?)"),
    ("can", "'table' is not declared in the problem's (:objects ...)"),
    ("can - environment table", "declares can a environment, but in the scene it is movable"),
])
def test_object_declarations_that_do_not_fit_the_scene(objects, fragment):
    assert fragment in error_of(f"{HEADER} (:objects {objects}) (:goal (on can table)))")


# -- PDDL spellings in goal files --------------------------------------------------------


def test_upper_case_pddl_goal_is_its_dsl_twin():
    dsl = compile_goal("on(can, shelf_bottom)", SCENE, DOMAIN)
    assert compile_goal("(AND (ON can shelf_bottom))", SCENE, DOMAIN) == dsl
    assert compile_goal("(:goal (and (on can shelf_bottom)))", SCENE, DOMAIN) == dsl
    assert compile_goal("(On CAN Shelf_Bottom)", SCENE, DOMAIN) == dsl
    quantified = compile_goal("(FORALL (?x - MOVABLE) (NOT (ON ?x table)))", SCENE, DOMAIN)
    assert quantified == compile_goal("forall x in movable: not on(x, table)", SCENE, DOMAIN)


def test_case_is_folded_only_onto_a_single_match():
    scene = make_scene(names=("Box", "box", "table"), kinds=("object", "object", "environment"),
                       unobserved=())
    assert texts(compile_goal("(on Box table)", scene, DOMAIN)) == [["on(Box, table)"]]
    with pytest.raises(GoalError, match="unknown object 'BOX'"):
        compile_goal("(on BOX table)", scene, DOMAIN)


def test_the_dsl_stays_case_sensitive():
    with pytest.raises(GoalError, match="unknown relation 'ON'"):
        compile_goal("ON(can, table)", SCENE, DOMAIN)


@pytest.mark.parametrize("text", [
    "; a PDDL comment\non(can, table) ; and another\n",
    "(and (on can table) ; comment\n; line\n)",
    "# hash comment\n(on can table)",
])
def test_semicolon_comments_in_every_goal_syntax(text):
    assert texts(compile_goal(text, SCENE, DOMAIN)) == [["on(can, table)"]]


@pytest.mark.parametrize("text", [
    "(on can shelf-bottom)",
    "on(can, shelf-bottom)",
    f"{HEADER} (:goal (on can SHELF-BOTTOM)))",
])
def test_hyphenated_names_suggest_the_scene_spelling(text):
    message = error_of(text)
    assert "unknown object '" in message
    assert "(did you mean 'shelf_bottom'? scene names have '_' where PDDL names often have '-')" \
        in message


@pytest.mark.parametrize("construct, named", [
    ("(:constraints (always (on can table)))", "PDDL3 state-trajectory constraints (:constraints)"),
    ("(:metric minimize (total-cost))", "a plan metric (:metric)"),
    ("(:goal (preference p1 (on can table)))", "PDDL3 preferences (preference ...)"),
    ("(:init (= (total-cost) 0)) (:goal (on can table))", "numeric fluents and equality (= ...)"),
    ("(:goal (> (fuel can) 3))", "numeric fluents (> ...)"),
    ("(:objects can - (either movable support)) (:goal (on can table))", "'either' types"),
    ("(:goal (imply (on can table) (on red_box table)))", "imply (write (or (not A) B) instead)"),
    ("(:requirements :typing :numeric-fluents) (:goal (on can table))",
     "the requirement ':numeric-fluents'"),
])
def test_unsupported_pddl_is_refused_by_name(construct, named):
    message = error_of(f"{HEADER} {construct})")
    assert f"neurosym does not support {named}" in message
    assert "relations between the scene's segments" in message


def test_unsupported_pddl_in_a_bare_goal_is_refused_by_name():
    assert "PDDL3 preferences" in error_of("(and (preference p (on can table)))")


def test_a_parsed_problem_is_kept_apart_from_the_dsl():
    assert goal_syntax("(define (problem p) (:goal (on a b)))") == "problem"
    assert goal_syntax("(DEFINE (PROBLEM p))") == "problem"
    assert goal_syntax("(NOT (ON a b))") == "sexpr"
    assert parse_goal("(NOT (ON a b))") == Not(Atom("ON", (Const("a"), Const("b"))))
