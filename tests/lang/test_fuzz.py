"""Whatever bytes a goal or domain file holds, the loaders answer with a result or a
:class:`~neurosym.errors.NeurosymError`, never with any other exception."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from langkit import make_scene

from neurosym.errors import NeurosymError
from neurosym.lang.domain import default_domain, load_domain, parse_domain
from neurosym.lang.goal import compile_goal, format_goal, load_goal
from neurosym.resources import domain_path

SCENE = make_scene()
DOMAIN = default_domain()
TABLETOP = domain_path("tabletop").read_text()
GOALS = (
    "on(red_box, shelf_bottom) and on(blue_box, shelf_bottom)\nand not contact(can, red_box)\n",
    "# tidy up\nforall x in movable: exists s in environment: supported(x, s)\n",
    "(on(can, table) or on(can, shelf_bottom)), not left(can, red_box)\nclear(ghost)\n",
    "(and (on can table) (not (left can red_box)) (forall (?x - movable) (not (inside ?x can))))",
    "not exists x in segment: on(x, can) or (movable(table) and empty(table))",
)
#: Pieces that make mutations interesting: the languages' own tokens and some hostile bytes.
PIECES = ("(", ")", ",", ":", " and ", " or ", "not ", "\n", "#", ";", "?x", "x", " - ",
          "forall x in movable: ", "exists (?y) ", "(and ", "(or ", "(not ", "on", "can",
          "movable", "segment", '"', "\\", "-0.5", "1e999", ":skill", ":derived", ":types",
          ":object", ":parameters", "(define", "\x00", "\r", "\t", "\ufeff", "é", "\u2028")


@st.composite
def mutated(draw, texts: tuple[str, ...]) -> str:
    """A valid text with a few pieces inserted, characters deleted or runs repeated."""
    text = draw(st.sampled_from(texts))
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(text)))
        j = draw(st.integers(i, min(len(text), i + 12)))
        op = draw(st.sampled_from(["insert", "delete", "replace", "repeat"]))
        piece = draw(st.sampled_from(PIECES))
        if op == "insert":
            text = text[:i] + piece + text[i:]
        elif op == "delete":
            text = text[:i] + text[j:]
        elif op == "replace":
            text = text[:i] + piece + text[j:]
        else:
            text = text[:i] + text[i:j] * draw(st.integers(2, 30)) + text[j:]
    return text


def compile_or_refuse(text: str) -> None:
    try:
        goal = compile_goal(text, SCENE, DOMAIN)
    except NeurosymError:
        return
    # Whatever compiled must print and compile back.
    assert compile_goal(format_goal(goal), SCENE, DOMAIN) == goal


def parse_domain_or_refuse(text: str) -> None:
    try:
        parse_domain(text)
    except NeurosymError:
        pass


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz")


FUZZ = settings(max_examples=150, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture])


@FUZZ
@given(data=st.binary(max_size=400))
def test_random_bytes_to_the_goal_loader(folder, data):
    path = folder / "goal.g"
    path.write_bytes(data)
    try:
        load_goal(path, SCENE, DOMAIN)
    except NeurosymError:
        pass


@FUZZ
@given(data=st.binary(max_size=400))
def test_random_bytes_to_the_domain_loader(folder, data):
    path = folder / "domain.pddl"
    path.write_bytes(data)
    try:
        load_domain(path)
    except NeurosymError:
        pass


@settings(max_examples=200, deadline=None)
@given(mutated(GOALS))
def test_mutated_goals(text):
    compile_or_refuse(text)


@settings(max_examples=150, deadline=None)
@given(st.lists(st.sampled_from(PIECES), max_size=30).map("".join))
def test_goals_made_of_language_pieces(text):
    compile_or_refuse(text)


@settings(max_examples=150, deadline=None)
@given(mutated((TABLETOP,)))
def test_mutated_domains(text):
    parse_domain_or_refuse(text)


@pytest.mark.parametrize("text", [
    "(" * 100_000,
    ")" * 100_000,
    "not " * 50_000 + "on(can, table)",
    "forall x in movable: " * 3000 + "on(x, table)",
    "(and " * 20_000,
    "on(can, table)\n" * 3000,
    "on(can, table) or " * 5000 + "on(can, shelf_bottom)",
    "\x00\x01\x02",
    "on(can, table)" + "\n" * 100_000,
])
def test_pathological_goals_are_refused_or_compiled(text):
    compile_or_refuse(text)


@pytest.mark.parametrize("text", [
    "(define (domain t) (:relations a) " + "(:derived (p ?a) " + "(not " * 20_000,
    "(define (domain t) (:relations a) (:derived (p ?a) " + "(not " * 5000 + "(a ?a ?a" +
    ")" * 5003,
    "(" * 100_000,
    '(define (domain t) (:relations a) (:skill s :object (?o) :doc "' + "x" * 100_000 + '"))',
])
def test_pathological_domains_are_refused_or_parsed(text):
    parse_domain_or_refuse(text)
