"""PDDL problem files as goal files (``grammar/problem.lark``).

Users who come from PDDL bring problem files: ``(define (problem NAME)
(:domain NAME) (:objects ...) (:init ...) (:goal ...))``.  Anywhere a goal file
is accepted, such a file's ``:goal`` is the goal; ``neurosym check`` tests its
``:init`` facts as expectations, which is how a PDDL user unit-tests a scene.
This module reads the file into a :class:`Problem`; the goal compiler checks
its ``:domain`` and ``:objects`` against the domain and the scene.

PDDL is case-insensitive and its names may hold hyphens, while scene names are
identifiers with underscores: keywords are read in any case, and
:func:`fold_case` maps a name that matches a scene or domain name only up to
case onto that name.  A hyphenated name is kept as written, so that the
compiler can name the scene's underscore spelling in its error.

What neurosym does not support (PDDL3 constraints and preferences, numeric
fluents and equality, ``:metric``, ``either`` types, ``imply``) is refused by
:func:`reject_unsupported` with an error that names the construct, rather
than with a syntax error about a parenthesis.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass
from functools import lru_cache

from lark import Lark, Token
from lark.exceptions import UnexpectedInput
from lark.visitors import v_args

from neurosym.errors import GoalError, Span
from neurosym.lang.domain import ROOT_TYPE
from neurosym.lang.formula import And, Atom, Const, Formula, Not, Or, Quantified, Var
from neurosym.lang.sexpr import SexprBuilder
from neurosym.lang.syntax import Grammar, check_depth, meta_span, syntax_error, token_span
from neurosym.resources import grammar_path

#: PDDL's root type; in neurosym every segment is a ``segment``.
PDDL_ROOT_TYPE = "object"
#: Requirements a problem may declare: what the goal language can express.
SUPPORTED_REQUIREMENTS = frozenset({
    ":strips", ":typing", ":negative-preconditions", ":disjunctive-preconditions",
    ":existential-preconditions", ":universal-preconditions", ":quantified-preconditions",
    ":derived-predicates", ":adl",
})

#: The word after "(" that opens a construct neurosym cannot read, and what it is.
_UNSUPPORTED = {
    ":constraints": "PDDL3 state-trajectory constraints (:constraints)",
    "preference": "PDDL3 preferences (preference ...)",
    ":metric": "a plan metric (:metric)",
    "=": "numeric fluents and equality (= ...)",
    "<": "numeric fluents (< ...)",
    ">": "numeric fluents (> ...)",
    "<=": "numeric fluents (<= ...)",
    ">=": "numeric fluents (>= ...)",
    "either": "'either' types",
    "imply": "imply (write (or (not A) B) instead)",
}
#: Why a refused construct is refused.
_SUPPORTED_WORDS = ("neurosym goals and :init facts are relations between the scene's "
                    "segments, combined with and, or, not, forall and exists")

_WORDS = {
    "PREDICATE": "a relation name",
    "NAME": "an object name",
    "TYPE": "a type name",
    "VAR": "a variable like ?x",
    "PDDL_NAME": "a name",
    "REQUIREMENT": "a requirement like :typing",
}

_SCAN = re.compile(r"[;#][^\n]*|\s+|(\(|\)|[^\s()]+)")


@dataclass(frozen=True)
class DeclaredObject:
    """One name of ``:objects``; ``type`` is None when the problem gives it none."""

    name: str
    type: str | None
    span: Span | None
    type_span: Span | None = None


@dataclass(frozen=True)
class Problem:
    """A parsed problem file; ``objects``, ``init`` and ``goal`` are None when absent."""

    name: str
    domain: str | None
    domain_span: Span | None
    objects: tuple[DeclaredObject, ...] | None
    init: tuple[Formula, ...] | None  # atoms and negated atoms
    goal: Formula | None
    path: str | None = None
    source: str = ""

    def fail(self, span: Span | None, message: str) -> GoalError:
        return GoalError(self.path, self.source, span, message)

    def goal_formula(self) -> Formula:
        """The ``:goal``, or the error a file without one deserves."""
        if self.goal is None:
            raise self.fail(None, f"problem '{self.name}' has no (:goal ...) section; expected "
                            f"one, such as (:goal (on a b)).")
        return self.goal

    def init_formula(self) -> Formula:
        """The ``:init`` facts as one conjunction (what ``neurosym check`` expects)."""
        if not self.init:
            raise self.fail(None, f"problem '{self.name}' has no facts in (:init ...) to "
                            f"check; expected facts such as (:init (on a b)), or check its "
                            f"goal instead.")
        return self.init[0] if len(self.init) == 1 else And(self.init)


def reject_unsupported(text: str, path: str | None) -> None:
    """Refuse PDDL that neurosym cannot read, naming the construct and where it is."""
    previous = None
    for m in _SCAN.finditer(text):
        word = m.group(1)
        if word is None:
            continue
        if previous == "(" and word.lower() in _UNSUPPORTED:
            what = _UNSUPPORTED[word.lower()]
            line = text.count("\n", 0, m.start()) + 1
            column = m.start() - text.rfind("\n", 0, m.start())
            raise GoalError(path, text, Span(line, column, column + len(word)),
                            f"neurosym does not support {what}; {_SUPPORTED_WORDS}.")
        previous = word


@v_args(meta=True)
class _Builder(SexprBuilder):
    """Parse tree to a problem name and its sections ``(kind, value, span)``."""

    def problem(self, meta, children):
        return children[0], children[1:]

    def domain(self, meta, children):
        return "domain", children[0], meta_span(meta)

    def requirements(self, meta, tokens):
        return "requirements", tuple(tokens), meta_span(meta)

    def objects(self, meta, children):
        declared: list[DeclaredObject] = []
        for child in children:
            if child is None:
                continue
            declared.extend(child if isinstance(child[0], DeclaredObject) else
                            (DeclaredObject(t.value, None, token_span(t)) for t in child))
        return "objects", tuple(declared), meta_span(meta)

    def object_group(self, meta, children) -> list[DeclaredObject]:
        names, type_token = children
        return [DeclaredObject(t.value, type_token.value, token_span(t), token_span(type_token))
                for t in names]

    def object_names(self, meta, tokens) -> list[Token]:
        return list(tokens)

    def init(self, meta, facts):
        return "init", tuple(facts), meta_span(meta)

    def goal(self, meta, children):
        return "goal", children[0], meta_span(meta)


@lru_cache(maxsize=1)
def _grammar() -> Grammar:
    lark = Lark.open(str(grammar_path("problem.lark")), parser="lalr", start="problem",
                     propagate_positions=True, maybe_placeholders=True)
    return Grammar(lark, _WORDS, ";")


def parse_problem(text: str, path: str | None = None) -> Problem:
    """A problem file's sections, read and checked for what needs no scene."""
    reject_unsupported(text, path)
    grammar = _grammar()
    try:
        tree = grammar.lark.parse(text)
    except UnexpectedInput as exc:
        raise syntax_error(exc, grammar, text, path, GoalError) from None
    name, sections = _Builder().transform(tree)
    seen: dict[str, Span | None] = {}
    values: dict[str, object] = {}
    for kind, value, span in sections:
        if kind in seen:
            first = seen[kind]
            where = f" (first on line {first.line})" if first else ""
            raise GoalError(path, text, span, f"the problem has a second (:{kind} ...) "
                            f"section{where}; expected at most one.")
        seen[kind] = span
        values[kind] = value
    for token in values.get("requirements", ()):
        if token.value.lower() not in SUPPORTED_REQUIREMENTS:
            raise GoalError(path, text, token_span(token), f"neurosym does not support the "
                            f"requirement '{token.value}'; {_SUPPORTED_WORDS}.")
    for fact in values.get("init", ()):
        _check_fact(fact, text, path)
    goal = values.get("goal")
    if goal is not None:
        check_depth(goal, text, path, GoalError)
    domain = values.get("domain")
    return Problem(name.value, domain.value if domain else None,
                   token_span(domain) if domain else None, values.get("objects"),
                   values.get("init"), goal, path, text)


def _check_fact(fact: Formula, text: str, path: str | None) -> None:
    """An ``:init`` entry is a ground atom or a negated one."""
    atom = fact.body if isinstance(fact, Not) else fact
    if not isinstance(atom, Atom):
        raise GoalError(path, text, fact.span, "an (:init ...) entry is a fact such as "
                        "(on a b) or (not (on a b)); expected no and, or or quantifier there.")
    for arg in atom.args:
        if isinstance(arg, Var):
            raise GoalError(path, text, arg.span, f"?{arg.name} is a variable, but :init facts "
                            f"name objects; expected an object name.")


def fold_case(formula: Formula, names: Iterable[str], predicates: Iterable[str],
              types: Iterable[str]) -> Formula:
    """``formula`` with each PDDL name spelled as the scene or domain spells it.

    A name that is not exactly a known one but matches exactly one of them up to
    case becomes that one; PDDL's root type ``object`` becomes ``segment``.
    Anything else is kept, for the compiler to report.
    """
    fold_name = _folder(names)
    fold_predicate = _folder(predicates)
    fold_type = _type_folder(types)

    def walk(f: Formula) -> Formula:
        if isinstance(f, Atom):
            args = tuple(Const(fold_name(a.name), a.span) if isinstance(a, Const) else a
                         for a in f.args)
            return Atom(fold_predicate(f.predicate), args, f.span)
        if isinstance(f, Not):
            return Not(walk(f.body), f.span)
        if isinstance(f, (And, Or)):
            return type(f)(tuple(walk(p) for p in f.parts), f.span)
        return Quantified(f.kind, f.var, fold_type(f.type), walk(f.body), f.span)

    return walk(formula)


def fold_name(name: str, known: Iterable[str]) -> str:
    """``name`` as the one ``known`` name it matches up to case, else as written."""
    return _folder(known)(name)


def fold_type_name(name: str, types: Iterable[str]) -> str:
    """A declared object's type as the domain spells it (``object`` is ``segment``)."""
    return _type_folder(types)(name)


def _type_folder(types: Iterable[str]):
    type_list = list(types)
    fold = _folder(type_list)

    def fold_type(name: str) -> str:
        if name.lower() == PDDL_ROOT_TYPE and PDDL_ROOT_TYPE not in type_list:
            return ROOT_TYPE
        return fold(name)

    return fold_type


def _folder(known: Iterable[str]):
    """A function from a name to the one known name it matches up to case, else itself."""
    exact = set(known)
    by_fold: dict[str, list[str]] = {}
    for name in exact:
        by_fold.setdefault(name.casefold(), []).append(name)

    def fold(name: str) -> str:
        if name in exact:
            return name
        matches = by_fold.get(name.casefold(), [])
        return matches[0] if len(matches) == 1 else name

    return fold
