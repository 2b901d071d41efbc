"""Goal text to formula trees (:mod:`neurosym.lang.goal_parser`): both syntaxes,
the line and precedence rules, and the syntax errors users see."""

from __future__ import annotations

import logging

import pytest
from lark import Lark

from neurosym.errors import GoalError, Span
from neurosym.lang.formula import And, Atom, Const, Not, Or, Quantified, Var
from neurosym.lang.goal_parser import goal_syntax, parse_goal
from neurosym.lang.syntax import MAX_DEPTH
from neurosym.resources import grammar_path


def A(pred: str, *args: str) -> Atom:
    """An atom; ``?x`` is a variable, anything else an object."""
    return Atom(pred, tuple(Var(a[1:]) if a.startswith("?") else Const(a) for a in args))


ON_AB, ON_CB, LEFT_AB = A("on", "a", "b"), A("on", "c", "b"), A("left", "a", "b")


def error_of(text: str) -> GoalError:
    with pytest.raises(GoalError) as info:
        parse_goal(text, "goal.g")
    return info.value


# -- the DSL -------------------------------------------------------------------------


def test_design_example_is_one_conjunction():
    text = ("# comments\n"
            "on(red_box, shelf_bottom) and on(blue_box, shelf_bottom)\n"
            "and not contact(can, red_box)\n")
    assert parse_goal(text) == And((
        A("on", "red_box", "shelf_bottom"),
        A("on", "blue_box", "shelf_bottom"),
        Not(A("contact", "can", "red_box")),
    ))


@pytest.mark.parametrize("text", [
    "on(a, b) and on(c, b) and left(a, b)",
    "on(a, b), on(c, b), left(a, b)",
    "on(a, b)\non(c, b)\nleft(a, b)",
    "on(a, b)\r\non(c, b)\r\n\r\n\tleft(a, b)\r\n",
    "on(a, b)\n\n# a comment line\n   on(c, b)   # trailing comment\nleft(a, b)\n",
    "(on(a, b) and on(c, b)) and left(a, b)",
    "on(a, b) and (on(c, b), left(a, b))",
])
def test_conjunctions_are_flat(text):
    assert parse_goal(text) == And((ON_AB, ON_CB, LEFT_AB))


def test_single_atom_and_unary():
    assert parse_goal("movable(a)") == A("movable", "a")
    assert parse_goal("  on( a ,b )  ") == ON_AB


def test_not_binds_tighter_than_and():
    assert parse_goal("not on(a, b) and on(c, b)") == And((Not(ON_AB), ON_CB))
    assert parse_goal("not (on(a, b) and on(c, b))") == Not(And((ON_AB, ON_CB)))
    assert parse_goal("not not on(a, b)") == Not(Not(ON_AB))


def test_and_and_comma_bind_tighter_than_or():
    assert parse_goal("on(a, b) or on(c, b) and left(a, b)") == Or((ON_AB, And((ON_CB, LEFT_AB))))
    assert parse_goal("on(a, b) or on(c, b), left(a, b)") == Or((ON_AB, And((ON_CB, LEFT_AB))))
    assert parse_goal("(on(a, b) or on(c, b)) and left(a, b)") == And((Or((ON_AB, ON_CB)), LEFT_AB))


def test_or_binds_tighter_than_newline():
    assert parse_goal("on(a, b) or on(c, b)\nleft(a, b)") == And((Or((ON_AB, ON_CB)), LEFT_AB))


@pytest.mark.parametrize("text", [
    "on(a, b) or\non(c, b)",
    "on(a, b)\nor on(c, b)",
    "on(a, b)\n  # why\n\n  or on(c, b)",
    "(on(a, b)\n or on(c, b))",
    "(on(a, b)\n\n  or\n\n on(c, b))",
])
def test_lines_continue_around_operators_and_inside_parentheses(text):
    assert parse_goal(text) == Or((ON_AB, ON_CB))


@pytest.mark.parametrize("comment", ["# or so", "#and", "  # , then", "# and\n# or"])
def test_a_comment_line_does_not_continue_a_line(comment):
    assert parse_goal(f"on(a, b)\n{comment}\non(c, b)") == And((ON_AB, ON_CB))
    assert parse_goal("on(a, b) # and\non(c, b)") == And((ON_AB, ON_CB))


def test_many_blank_lines_parse():  # their time: benchmarks/hostile_inputs.py
    assert parse_goal("on(a, b)" + "\n  " * 200_000 + "\n  or on(c, b)") == Or((ON_AB, ON_CB))


def test_a_line_continues_after_not_comma_and_colon():
    assert parse_goal("not\non(a, b)") == Not(ON_AB)
    assert parse_goal("on(a, b),\non(c, b)") == And((ON_AB, ON_CB))
    assert parse_goal("forall x in movable:\n  on(x, b)") == Quantified(
        "forall", "x", "movable", A("on", "?x", "b"))


def test_a_leading_and_continues_the_expression_textually():
    # The newline before "and" is dropped, so "and" binds as it would on one line.
    assert parse_goal("on(a, b) or on(c, b)\nand left(a, b)") == Or((ON_AB, And((ON_CB, LEFT_AB))))


def test_a_name_like_a_keyword_prefix_is_a_relation():
    assert parse_goal("notable(a, b) and order(a, b) and inside(a, b)") == And((
        A("notable", "a", "b"), A("order", "a", "b"), A("inside", "a", "b")))


# -- quantifiers ---------------------------------------------------------------------


def test_quantifier_body_runs_to_the_end_of_the_line():
    f = parse_goal("forall x in movable: on(x, b) and left(x, b) or on(c, b)\non(a, b)")
    body = Or((And((A("on", "?x", "b"), A("left", "?x", "b"))), ON_CB))
    assert f == And((Quantified("forall", "x", "movable", body), ON_AB))


def test_quantifier_body_stops_at_the_closing_parenthesis():
    f = parse_goal("(exists x in movable: on(x, b)) and left(x, b)")
    # Outside the parentheses x is an object name again.
    assert f == And((Quantified("exists", "x", "movable", A("on", "?x", "b")), A("left", "x", "b")))


def test_quantifier_after_and_takes_the_rest():
    f = parse_goal("on(a, b) and forall y in segment: not contact(a, y) or on(c, b)")
    body = Or((Not(A("contact", "a", "?y")), ON_CB))
    assert f == And((ON_AB, Quantified("forall", "y", "segment", body)))


def test_nested_quantifiers_and_not():
    f = parse_goal("not exists x in movable: forall y in support: on(x, y)")
    inner = Quantified("forall", "y", "support", A("on", "?x", "?y"))
    assert f == Not(Quantified("exists", "x", "movable", inner))


def test_inner_quantifier_shadows_the_outer_variable():
    f = parse_goal("forall x in movable: on(x, b) and (exists x in support: on(a, x))")
    inner = Quantified("exists", "x", "support", A("on", "a", "?x"))
    assert f == Quantified("forall", "x", "movable", And((A("on", "?x", "b"), inner)))


def test_quantifier_span_marks_its_type():
    f = parse_goal("on(a, b) and\n  forall x in movable: on(x, b)")
    assert f.parts[1].span == Span(2, 15, 22)


# -- s-expressions -------------------------------------------------------------------


def test_sexpr_goal():
    f = parse_goal("(and (on a b) (not (left a b)) (or (on c b) (movable a)))")
    assert f == And((ON_AB, Not(LEFT_AB), Or((ON_CB, A("movable", "a")))))


def test_sexpr_quantifiers_and_typed_variable_lists():
    f = parse_goal("(forall (?x ?y - movable ?z) (exists (?w - support) (on ?x ?w)))")
    body = Quantified("exists", "w", "support", A("on", "?x", "?w"))
    assert f == Quantified("forall", "x", "movable", Quantified(
        "forall", "y", "movable", Quantified("forall", "z", "segment", body)))


def test_sexpr_top_level_forms_are_conjoined_and_names_stay_objects():
    f = parse_goal("# PDDL-style\n(on a b)\n(forall (?x) (on ?x x))\n")
    assert f == And((ON_AB, Quantified("forall", "x", "segment", A("on", "?x", "x"))))


def test_sexpr_spans():
    f = parse_goal("(and\n  (on a b))")
    assert f.parts[0].span == Span(2, 4, 11)  # from the predicate, which errors are about
    assert f.parts[0].args[1].span == Span(2, 9, 10)


@pytest.mark.parametrize("text, syntax", [
    ("on(a, b)", "dsl"),
    ("(on(a, b) and left(a, b))", "dsl"),
    ("(not on(a, b))", "dsl"),
    ("((not (on(a, b))))", "dsl"),
    ("(forall x in movable: on(x, b))", "dsl"),
    ("# (and (on a b))\non(a, b)", "dsl"),
    ("(on a b)", "sexpr"),
    ("(and (on a b) (not (left a b)))", "sexpr"),
    ("(or (on a b))", "sexpr"),
    ("(not (on a b))", "sexpr"),
    ("(not (not (on a b)))", "sexpr"),
    ("(forall (?x - movable) (on ?x b))", "sexpr"),
    ("(exists (?x) (on ?x b))", "sexpr"),
    ("(clear ?x)", "sexpr"),
    ("(clear)", "sexpr"),
    ("# comment\n\n  (and)", "sexpr"),
    ("(", "dsl"),
    ("", "dsl"),
])
def test_syntax_is_chosen_by_the_first_tokens(text, syntax):
    assert goal_syntax(text) == syntax


# -- errors --------------------------------------------------------------------------


@pytest.mark.parametrize("text, span, message", [
    ("on(a, b) and and left(a, b)", Span(1, 14, 17),
     "expected a relation name, 'exists', 'forall', 'not' or '(' after 'and', but found 'and'."),
    ("on(a, b) left(a, b)", Span(1, 10, 14),
     "expected 'and', 'or', ',', the end of the file or the end of the line after ')', "
     "but found 'left'."),
    ("on(a, b) & left(a, b)", Span(1, 10, 11),
     "expected 'and', 'or', ',', the end of the file or the end of the line after ')', "
     "but found '&'."),
    ("on(a b)", Span(1, 6, 7), "expected ')' or ',' after 'a', but found 'b'."),
    ("on(a, b) and\n", Span(1, 13, 14),
     "expected a relation name, 'exists', 'forall', 'not' or '(' after 'and', "
     "but found the end of the file."),
    ("on(a, b) and (left(a, b)\n", Span(1, 25, 26),
     "expected ')' after ')', but found the end of the file."),
    ("(on(a, b)\n left(a, b))", Span(2, 2, 6),
     "expected 'and', 'or', ')' or ',' after ')', but found 'left'."),
    ("forall x movable: on(x, b)", Span(1, 10, 17),
     "expected 'in' after 'x', but found 'movable'."),
    ("forall x in movable on(x, b)", Span(1, 21, 23),
     "expected ':' after 'movable', but found 'on'."),
    ("on()", Span(1, 4, 5), "expected an object name after '(', but found ')'."),
    (")", Span(1, 1, 2),
     "expected a relation name, 'exists', 'forall', 'not' or '(' at the start of the file, "
     "but found ')'."),
    ("(and (on a b) (not))", Span(1, 19, 20), "expected '(' after 'not', but found ')'."),
    ("(on a b) (forall (?x movable) (on ?x b))", Span(1, 22, 29),
     "expected a variable like ?x, ')' or '-' after '?x', but found 'movable'."),
    ("(on a b", Span(1, 8, 9),
     "expected an object name, a variable like ?x or ')' after 'b', "
     "but found the end of the file."),
])
def test_syntax_errors_say_what_was_expected_in_words(text, span, message):
    err = error_of(text)
    assert err.span == span
    assert err.message == message
    assert str(err).startswith(f"goal.g:{span.line}:{span.column}: ")


def test_syntax_error_shows_the_line_with_a_caret():
    err = error_of("on(a, b)\nand left a, b)")
    assert err.span == Span(2, 10, 11)
    assert str(err).endswith("    and left a, b)\n             ^")


@pytest.mark.parametrize("text", ["", "\n\n", "# only a comment\n   # and another\n"])
def test_an_empty_goal_is_an_error(text):
    err = error_of(text)
    assert err.span == Span(1, 1)
    assert "the goal is empty" in err.message


def test_deep_nesting_is_refused_without_a_recursion_error():
    depth = MAX_DEPTH + 50
    err = error_of("not " * depth + "on(a, b)")
    assert f"nests more than {MAX_DEPTH} levels" in err.message
    assert err.span.line == 1
    # Alternating and/or, so that flattening cannot take the levels away.
    text = "on(a, b)"
    for i in range(2000):
        text = f"(on(a, b) {'and' if i % 2 else 'or'} {text})"
    assert f"nests more than {MAX_DEPTH} levels" in error_of(text).message
    sexpr = "(not " * 3000 + "(on a b" + ")" * 3001
    assert f"nests more than {MAX_DEPTH} levels" in error_of(sexpr).message


def test_long_chains_parse_flat():  # their time: benchmarks/hostile_inputs.py
    n = 20_000
    f = parse_goal(" and ".join(f"on(a{i}, b)" for i in range(n)))
    assert isinstance(f, And) and len(f.parts) == n
    assert f.parts[-1] == A("on", f"a{n - 1}", "b")


def test_grammar_has_no_conflicts(caplog):
    # Lark resolves a shift/reduce conflict silently; the precedence rules rely on having none.
    with caplog.at_level(logging.DEBUG, logger="lark"):
        for name, start in (("goal.lark", ["dsl", "sgoal"]), ("domain.lark", ["start"])):
            Lark.open(str(grammar_path(name)), parser="lalr", start=start, debug=True)
    assert not [r for r in caplog.records if "conflict" in r.getMessage().lower()]
