"""Printing and parsing again gives back the same thing (hypothesis): formulas in
both syntaxes, and compiled goals through :func:`format_goal`."""

from __future__ import annotations

from hypothesis import assume, given, settings
from hypothesis import strategies as st
from langkit import make_scene

from neurosym.errors import GoalError
from neurosym.lang.domain import default_domain
from neurosym.lang.formula import And, Atom, Const, Formula, Not, Or, Quantified, Var
from neurosym.lang.goal import compile_goal, format_formula, format_goal, parse_goal

DOMAIN = default_domain()
#: Four objects on two pieces of furniture, all observed.
OBJECTS = ("red_box", "blue_box", "can", "cup")
FURNITURE = ("shelf", "table")
SCENE = make_scene(OBJECTS + FURNITURE, ("object",) * 4 + ("environment",) * 2, unobserved=())
PREDICATES = ("left", "front", "above", "contact", "inside", "on", "supported", "clear",
              "movable")
TYPES = ("segment", "movable", "environment")
VARIABLES = ("x", "y", "z")


@st.composite
def formulas(draw, depth: int = 3, scope: tuple[str, ...] = ()) -> Formula:
    """Formulas in the parser's normal form: n-ary and/or of 2+ parts, never nested in
    their own kind (the parser flattens those), atoms with distinct arguments."""
    kind = draw(st.sampled_from(["atom"] * 3 + (["not", "and", "or", "forall"] if depth else [])))
    if kind == "atom":
        predicate = draw(st.sampled_from(PREDICATES))
        terms = [Var(v) for v in scope] + [Const(n) for n in OBJECTS + FURNITURE]
        args = draw(st.lists(st.sampled_from(terms), min_size=DOMAIN.arity(predicate),
                             max_size=DOMAIN.arity(predicate), unique=True))
        return Atom(predicate, tuple(args))
    if kind == "not":
        return Not(draw(formulas(depth - 1, scope)))
    if kind == "forall":
        var = draw(st.sampled_from(VARIABLES))
        return Quantified(draw(st.sampled_from(["forall", "exists"])), var,
                          draw(st.sampled_from(TYPES)),
                          draw(formulas(depth - 1, tuple(dict.fromkeys(scope + (var,))))))
    node = And if kind == "and" else Or
    parts = draw(st.lists(formulas(depth - 1, scope).filter(lambda f: not isinstance(f, node)),
                          min_size=2, max_size=3))
    return node(tuple(parts))


@settings(max_examples=200, deadline=None)
@given(formulas())
def test_dsl_text_parses_back_to_the_formula(formula):
    assert parse_goal(format_formula(formula)) == formula


@settings(max_examples=150, deadline=None)
@given(formulas())
def test_sexpr_text_parses_back_to_the_formula(formula):
    assert parse_goal(format_formula(formula, sexpr=True)) == formula


@settings(max_examples=150, deadline=None)
@given(formulas())
def test_dsl_and_sexpr_compile_alike(formula):
    try:
        goal = compile_goal(format_formula(formula), SCENE, DOMAIN)
    except GoalError:
        assume(False)
    assert compile_goal(format_formula(formula, sexpr=True), SCENE, DOMAIN) == goal


@settings(max_examples=200, deadline=None)
@given(formulas())
def test_compiled_goal_prints_and_compiles_back_to_itself(formula):
    try:
        goal = compile_goal(formula, SCENE, DOMAIN)
    except GoalError:
        assume(False)  # a goal that never or always holds has no text to print
    again = compile_goal(format_goal(goal), SCENE, DOMAIN)
    assert again == goal
    assert [lit.text for lit in again.literals] == [lit.text for lit in goal.literals]


def test_format_goal_layout():
    goal = compile_goal("(on(can, table) or on(can, shelf)) and not left(can, cup)", SCENE, DOMAIN)
    assert format_goal(goal) == ("on(can, table) and not left(can, cup)\n"
                                 "or on(can, shelf) and not left(can, cup)\n")
    goal = compile_goal("forall x in environment: not inside(cup, x)", SCENE, DOMAIN)
    assert format_goal(goal) == "not inside(cup, shelf)\nnot inside(cup, table)\n"


def test_format_formula_parenthesises_only_where_needed():
    f = parse_goal("not (on(a, b) or left(a, b)) and (exists x in movable: on(x, b)) or clear(a)")
    assert format_formula(f) == ("not (on(a, b) or left(a, b)) and (exists x in movable: "
                                 "on(x, b)) or clear(a)")
    assert format_formula(f, sexpr=True) == ("(or (and (not (or (on a b) (left a b))) (exists "
                                             "(?x - movable) (on ?x b))) (clear a))")
