"""Domain files (:mod:`neurosym.lang.domain`): the shipped tabletop domain, the
dataclasses' queries, and one test per validation error."""

from __future__ import annotations

import numpy as np
import pytest

from neurosym.errors import DomainError, Span
from neurosym.lang.domain import (
    Argument,
    Parameter,
    default_domain,
    load_domain,
    parse_domain,
)
from neurosym.lang.formula import And, Atom, Not, Quantified, Var
from neurosym.relations import RELATIONS
from neurosym.resources import domain_path

DOMAIN = default_domain()

MINIMAL = """\
(define (domain mini)
  (:relations above contact)
  (:skill push :object (?o) :parameters ((dx -0.1 0.1)) :doc "push it"))
"""


def domain_error(text: str) -> DomainError:
    with pytest.raises(DomainError) as info:
        parse_domain(text, "d.pddl")
    return info.value


def domain_with(*sections: str) -> str:
    """A small valid domain plus ``sections``, each starting on its own line (line 3 on)."""
    return "(define (domain t)\n  (:relations above contact left)\n" + "\n".join(sections) + ")"


# -- the tabletop domain -------------------------------------------------------------


def test_tabletop_relations_are_the_head_order():
    assert DOMAIN.name == "tabletop"
    assert DOMAIN.relations == RELATIONS
    assert [DOMAIN.relation_index(r) for r in ("left", "inside")] == [0, 7]


def test_tabletop_types():
    # The types neurosym.sim writes into scenes.
    assert {t: DOMAIN.types[t] for t in ("support", "container", "frame", "box", "chip")} == {
        "support": "environment", "container": "environment", "frame": "environment",
        "box": "movable", "chip": "movable"}
    assert DOMAIN.ancestors("container") == ("container", "environment", "segment")
    assert DOMAIN.is_subtype("container", "environment")
    assert not DOMAIN.is_subtype("container", "movable")
    assert not DOMAIN.is_subtype("unknown", "segment")


def test_tabletop_derived_predicates():
    on = DOMAIN.derived["on"]
    assert on.params == (("a", "segment"), ("b", "segment"))
    assert on.body == And((Atom("above", (Var("a"), Var("b"))),
                           Atom("contact", (Var("a"), Var("b")))))
    assert DOMAIN.derived["clear"].body == Not(Quantified(
        "exists", "x", "movable", Atom("on", (Var("x"), Var("a")))))
    assert set(DOMAIN.derived) == {"on", "supported", "clear", "empty"}
    assert DOMAIN.arity("on") == 2 and DOMAIN.arity("clear") == 1 and DOMAIN.arity("movable") == 1
    assert DOMAIN.arity("nothing") is None
    assert DOMAIN.predicates() == (*RELATIONS, "movable", "on", "supported", "clear", "empty")
    assert DOMAIN.quantified_types("clear") == {"movable"}
    assert DOMAIN.quantified_types("on") == frozenset()


def test_tabletop_skills():
    pick = DOMAIN.skill("pick_place")
    assert pick.arguments == (Argument("o", "movable", "object"),
                              Argument("s", "segment", "support"))
    assert pick.object.var == "o" and pick.support.var == "s"
    assert pick.param_names == ("x", "y", "z")
    assert pick.precondition == Atom("clear", (Var("o"),))
    assert "bottom-centre" in pick.doc and "upright" in pick.doc
    push = DOMAIN.skill("push")
    assert push.support is None
    assert push.parameters == (Parameter("dx", -0.2, 0.2), Parameter("dy", -0.2, 0.2))
    assert "opposite to (dx, dy)" in push.doc


def test_pick_place_bounds_cover_the_workspace():
    low, high = DOMAIN.skill("pick_place").bounds
    assert low.dtype == np.float64 and low.shape == (3,)
    # Furniture 0.3-0.9 m in front of the robot, up to 1 m wide and 1.3 m high.
    assert np.all(low <= [-0.5, 0.3, 0.0]) and np.all(high >= [0.5, 0.9, 1.3])
    assert np.all(low < high)


def test_unknown_skill_and_relation_suggest_the_closest():
    with pytest.raises(DomainError,
                       match=r"unknown skill 'pick_plac' \(did you mean 'pick_place'\?\)"):
        DOMAIN.skill("pick_plac")
    with pytest.raises(DomainError, match=r"unknown relation 'abov' \(did you mean 'above'\?\)"):
        DOMAIN.relation_index("abov")


def test_default_domain_is_the_shipped_file_and_cached():
    assert default_domain() is DOMAIN
    assert load_domain(domain_path("tabletop")) == DOMAIN
    with pytest.raises(TypeError):
        DOMAIN.derived["on"] = None  # read-only: the cached domain is shared


# -- small domains -------------------------------------------------------------------


def test_minimal_domain_defaults():
    d = parse_domain(MINIMAL)
    assert d.types == {"segment": None, "movable": "segment", "environment": "segment"}
    push = d.skill("push")
    assert push.arguments == (Argument("o", "movable", "object"),)
    assert push.precondition is None
    assert push.doc == "push it"


def test_typed_parameters_follow_pddl():
    d = parse_domain(domain_with(
        "(:types box - movable)",
        "(:derived (stacked ?a ?b - box ?c) (and (above ?a ?b) (above ?b ?c)))",
        '(:skill lift :object (?o - box) :support (?s - environment) :parameters () '
        ':doc "a \\"quoted\\" word")'))
    assert d.derived["stacked"].params == (("a", "box"), ("b", "box"), ("c", "segment"))
    lift = d.skill("lift")
    assert lift.arguments[1] == Argument("s", "environment", "support")
    assert lift.parameters == () and lift.bounds[0].shape == (0,)
    assert lift.doc == 'a "quoted" word'


def test_derived_may_use_later_derived_movable_and_quantifiers():
    d = parse_domain(domain_with(
        "(:derived (top ?a) (and (movable ?a) (free ?a)))",
        "(:derived (free ?a) (forall (?x) (not (above ?x ?a))))"))
    assert d.quantified_types("top") == {"segment"}


# -- validation errors ---------------------------------------------------------------


@pytest.mark.parametrize("text, span, message", [
    ("(define (domain t)\n  (:relations above contact\n", Span(2, 28, 29),
     "expected a predicate name or ')' after 'contact', but found the end of the file."),
    ("(define (domain t) (:relation above))", Span(1, 21, 30),
     "expected ':derived', ':relations', ':skill' or ':types' after '(', but found ':relation'."),
    ("(define (domain t) (:relations and))", Span(1, 32, 35),
     "expected a predicate name or ')' after ':relations', but found 'and'."),
    (domain_with("(:skill s :object (?o) :parameters ((x 0 one)) :doc \"\")"), Span(3, 42, 45),
     "expected a number after '0', but found 'one'."),
])
def test_syntax_errors(text, span, message):
    err = domain_error(text)
    assert (err.span, err.message) == (span, message)


@pytest.mark.parametrize("section, span, message", [
    ("(:derived (on ?a ?b) (and (abve ?a ?b) (contact ?a ?b)))", Span(3, 28, 32),
     "unknown predicate 'abve' (did you mean 'above'?)."),
    ("(:derived (on ?a ?b) (contact ?a))", Span(3, 23, 34),
     "'contact' takes 2 arguments, but 1 was given."),
    ("(:derived (p ?a) (not (q ?a)))\n(:derived (q ?a) (r ?a))\n(:derived (r ?a) (p ?a))",
     Span(3, 12, 13),
     "derived predicates are defined through each other (p -> q -> r -> p); expected each "
     "to bottom out in relations."),
    ("(:derived (p ?a) (or (above ?a ?a)))", Span(3, 23, 35),
     "'above' relates ?a to itself, which never holds; expected two different variables."),
    ("(:derived (p ?a) (above ?a ?b))", Span(3, 28, 30),
     "variable ?b is not bound here; expected one of ?a."),
    ("(:derived (p ?a) (above ?a table))", Span(3, 28, 33),
     "'table' is a name, but a domain cannot know a scene's objects; expected a variable "
     "like ?table."),
    ("(:derived (p ?a ?a) (above ?a ?a))", Span(3, 17, 19),
     "variable ?a is listed twice; expected each parameter to have its own name."),
    ("(:derived (p ?a - moveable) (movable ?a))", Span(3, 19, 27),
     "unknown type 'moveable' (did you mean 'movable'?)."),
    ("(:derived (p ?a) (exists (?x - environmnt) (above ?x ?a)))", Span(3, 32, 42),
     "unknown type 'environmnt' (did you mean 'environment'?)."),
    ("(:derived (left ?a ?b) (above ?a ?b))", Span(3, 12, 16),
     "predicate 'left' is declared twice (first on line 2); give each a different name."),
    ("(:derived (movable ?a) (above ?a ?a))", Span(3, 12, 19),
     "derived predicate 'movable' is built in (the model's movability head); expected "
     "another name."),
])
def test_formula_and_derived_errors(section, span, message):
    err = domain_error(domain_with(section))
    assert (err.span, err.message) == (span, message)
    assert str(err).startswith(f"d.pddl:{span.line}:{span.column}: ")


@pytest.mark.parametrize("section, span, message", [
    ('(:skill s :object (?o) :parameters ((x 0.5 -0.5)) :doc "")', Span(3, 40, 43),
     "parameter 'x' has bounds (0.5 -0.5); expected the lower bound first and smaller than "
     "the upper one."),
    ('(:skill s :object (?o) :parameters ((x 0.5 0.5)) :doc "")', Span(3, 40, 43),
     "parameter 'x' has bounds (0.5 0.5); expected the lower bound first and smaller than "
     "the upper one."),
    ('(:skill s :object (?o) :parameters ((x 0 1e999)) :doc "")', Span(3, 42, 47),
     "parameter 'x' has a bound too large for a number; expected finite bounds."),
    ('(:skill s :object (?o) :parameters ((x 0 1) (x 0 2)) :doc "")', Span(3, 46, 47),
     "parameter 'x' is declared twice (first on line 3); give each a different name."),
    ('(:skill s :object (?o) :doc "")\n(:skill s :object (?o) :doc "")', Span(4, 9, 10),
     "skill 's' is declared twice (first on line 3); give each a different name."),
    ('(:skill s :doc "")', Span(3, 9, 10),
     "skill 's' has no :object; expected the object it acts on, like :object (?o - movable)."),
    ('(:skill s :object (?o))', Span(3, 9, 10),
     "skill 's' has no :doc; expected a :doc \"...\" saying what an executor must do."),
    ('(:skill s :object (?o) :doc "" :object (?p))', Span(3, 32, 44),
     "skill 's' has a second :object; expected at most one."),
    ('(:skill s :object (?o - environment) :doc "")', Span(3, 25, 36),
     "the :object of skill 's' has type 'environment'; expected movable or one of its subtypes."),
    ('(:skill s :object (?o) :support (?o) :doc "")', Span(3, 34, 36),
     "variable ?o is listed twice; expected each parameter to have its own name."),
    ('(:skill s :object (?o) :precondition (clear ?o) :doc "")', Span(3, 39, 44),
     "unknown predicate 'clear'; the domain has above, contact, left and movable."),
    ('(:skill s :object (?o) :precondition (above ?o ?s) :doc "")', Span(3, 48, 50),
     "variable ?s is not bound here; expected one of ?o."),
])
def test_skill_errors(section, span, message):
    err = domain_error(domain_with(section))
    assert (err.span, err.message) == (span, message)


@pytest.mark.parametrize("text, span, message", [
    (domain_with("(:types box - movable box - movable)"), Span(3, 23, 26),
     "type 'box' is declared twice (first on line 3); give each a different name."),
    (domain_with("(:types box - moveable)"), Span(3, 15, 23),
     "unknown type 'moveable' (did you mean 'movable'?)."),
    (domain_with("(:types box)"), Span(3, 9, 12),
     "type 'box' needs a parent: expected 'box - movable' or 'box - environment'."),
    (domain_with("(:types a - b b - a)"), Span(3, 9, 10),
     "the types form a cycle (a -> b -> a); expected each to descend from movable or "
     "environment."),
    (domain_with("(:types thing - segment)"), Span(3, 9, 14),
     "type 'thing' must descend from movable or environment, since every segment is "
     "exactly one of the two."),
    (domain_with("(:types movable - segment)"), Span(3, 9, 16),
     "type 'movable' is built in; declare only its subtypes."),
    (domain_with("(:types a - movable)", "(:types b - movable)"), Span(4, 1, 21),
     "the domain has a second :types section; declare all its types in one."),
    ("(define (domain t)\n  (:relations left movable))", Span(2, 20, 27),
     "relation 'movable' is built in (the model's movability head); expected another name."),
    ("(define (domain t)\n  (:relations left right left))", Span(2, 26, 30),
     "predicate 'left' is declared twice (first on line 2); give each a different name."),
    ("(define (domain t)\n  (:relations left) (:relations right))", Span(2, 21, 39),
     "the domain has a second :relations section; declare all its relations in one."),
    ("(define (domain t) (:relations))", None,
     "the domain declares no relations; expected a section like (:relations left right "
     "above contact)."),
])
def test_declaration_errors(text, span, message):
    err = domain_error(text)
    assert (err.span, err.message) == (span, message)


def test_load_domain_errors(tmp_path):
    with pytest.raises(DomainError, match="cannot read the domain file"):
        load_domain(tmp_path / "missing.pddl")
    path = tmp_path / "big.pddl"
    path.write_bytes(b" " * 1_000_001)
    with pytest.raises(DomainError, match="over the 1000000-byte cap"):
        load_domain(path)
    path = tmp_path / "bad.pddl"
    path.write_text("(define (domain t)\n  (:relations left)\n  (:derived (p ?a) (lft ?a ?a)))")
    with pytest.raises(DomainError) as info:
        load_domain(path)
    assert str(info.value).startswith(f"{path}:3:21: unknown predicate 'lft' (did you mean "
                                      f"'left'?).")


def test_which_predicates_depend_on_their_arguments_only():
    d = default_domain()
    assert d.on_arguments_only("left") and d.on_arguments_only("movable")
    assert d.on_arguments_only("on") and d.on_arguments_only("supported")  # relations of a, b
    assert not d.on_arguments_only("clear")  # nothing on it: every other object counts
    assert not d.on_arguments_only("empty")
    assert not d.on_arguments_only("no_such_predicate")
