"""Domains: the learned relations, derived predicates, segment types and skills.

A domain file (``domains/*.pddl``, syntax at the top of ``domains/tabletop.pddl``)
is the model's and the planner's shared vocabulary: the relation heads in
head order, predicates defined from them, and for each skill its discrete
arguments and continuous parameter bounds.  Parsing and validation live in
:mod:`neurosym.lang.domain_parser`; this module is the data and its queries.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from neurosym.errors import DomainError, Span
from neurosym.lang.formula import And, Atom, Formula, Not, Or, Quantified, Var
from neurosym.lang.syntax import read_source, suggestion, word_list
from neurosym.resources import domain_path

#: The type of every segment, and of a variable declared without one.
ROOT_TYPE = "segment"
#: Types every domain has.  Each segment is a ``segment`` and exactly one of
#: ``movable`` (kind object) or ``environment``; declared types refine the two.
BUILTIN_TYPES: Mapping[str, str | None] = {
    ROOT_TYPE: None,
    "movable": ROOT_TYPE,
    "environment": ROOT_TYPE,
}
#: The unary head every model has besides the domain's relations.
MOVABLE = "movable"


@dataclass(frozen=True)
class Parameter:
    """A continuous skill parameter, sampled uniformly from ``[low, high]``."""

    name: str
    low: float
    high: float


@dataclass(frozen=True)
class Argument:
    """A discrete skill argument: the segment the skill acts on or puts it on."""

    var: str
    type: str
    role: str  # "object" | "support"


@dataclass(frozen=True)
class Skill:
    name: str
    arguments: tuple[Argument, ...]
    parameters: tuple[Parameter, ...]
    precondition: Formula | None
    doc: str

    @property
    def param_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of the parameter vector, in ``param_names`` order."""
        return (np.array([p.low for p in self.parameters], dtype=np.float64),
                np.array([p.high for p in self.parameters], dtype=np.float64))

    @property
    def object(self) -> Argument:
        return next(a for a in self.arguments if a.role == "object")

    @property
    def support(self) -> Argument | None:
        return next((a for a in self.arguments if a.role == "support"), None)


@dataclass(frozen=True)
class Derived:
    """A predicate defined by a formula over its parameters ``((var, type), ...)``."""

    name: str
    params: tuple[tuple[str, str], ...]
    body: Formula


@dataclass(frozen=True)
class Domain:
    name: str
    types: Mapping[str, str | None]  # type -> parent; the built-in roots included
    relations: tuple[str, ...]
    derived: Mapping[str, Derived]
    skills: Mapping[str, Skill]
    path: str | None = field(default=None, compare=False)

    def arity(self, predicate: str) -> int | None:
        """How many arguments ``predicate`` takes, or None when the domain has no such thing."""
        if predicate in self.relations:
            return 2
        if predicate == MOVABLE:
            return 1
        if predicate in self.derived:
            return len(self.derived[predicate].params)
        return None

    def predicates(self) -> tuple[str, ...]:
        """Every name a formula may use: relations, ``movable``, derived predicates."""
        return (*self.relations, MOVABLE, *self.derived)

    def on_arguments_only(self, predicate: str, _seen: frozenset[str] = frozenset()) -> bool:
        """Whether ``predicate``'s truth depends only on its arguments' relations.

        Base relations and ``movable`` do; a derived predicate does unless it
        quantifies over other segments (``clear``: nothing is on it) or names
        one.  A planner counts the objects a goal needs moved by it.
        """
        if predicate in self.relations or predicate == MOVABLE:
            return True
        if predicate not in self.derived or predicate in _seen:
            return False
        seen = _seen | {predicate}

        def local(f: Formula) -> bool:
            if isinstance(f, Atom):
                vars_only = all(isinstance(a, Var) for a in f.args)
                return vars_only and self.on_arguments_only(f.predicate, seen)
            if isinstance(f, Not):
                return local(f.body)
            if isinstance(f, And | Or):
                return all(local(p) for p in f.parts)
            return False  # a quantifier ranges over other segments

        return local(self.derived[predicate].body)

    def param_types(self, predicate: str) -> tuple[str, ...]:
        """The type of each argument of a known predicate (``segment`` where untyped)."""
        if predicate in self.derived:
            return tuple(t for _, t in self.derived[predicate].params)
        return (ROOT_TYPE,) * (self.arity(predicate) or 0)

    def ancestors(self, type_name: str) -> tuple[str, ...]:
        """``type_name`` and its parents up to ``segment``; empty for an unknown type."""
        chain: list[str] = []
        t: str | None = type_name
        while t is not None and t in self.types and t not in chain:
            chain.append(t)
            t = self.types[t]
        return tuple(chain)

    def is_subtype(self, type_name: str, parent: str) -> bool:
        return parent in self.ancestors(type_name)

    def quantified_types(self, predicate: str) -> frozenset[str]:
        """Types that evaluating ``predicate`` quantifies over, through derived predicates.

        A goal compiler needs to know whether a literal can be grounded in a
        scene whose segment types are unknown.
        """
        seen: set[str] = set()
        found: set[str] = set()
        todo = [predicate]
        while todo:
            name = todo.pop()
            if name in seen or name not in self.derived:
                continue
            seen.add(name)
            stack: list[Formula] = [self.derived[name].body]
            while stack:
                f = stack.pop()
                if isinstance(f, Atom):
                    todo.append(f.predicate)
                elif isinstance(f, (And, Or)):
                    stack.extend(f.parts)
                elif isinstance(f, Not):
                    stack.append(f.body)
                elif isinstance(f, Quantified):
                    found.add(f.type)
                    stack.append(f.body)
        return frozenset(found)

    def skill(self, name: str) -> Skill:
        if name not in self.skills:
            raise DomainError(self.path, "", None, f"unknown skill '{name}'"
                              f"{suggestion(name, self.skills)}; the domain has "
                              f"{word_list(self.skills, 'and')}.")
        return self.skills[name]

    def relation_index(self, name: str) -> int:
        """Which classifier head predicts relation ``name``."""
        if name not in self.relations:
            raise DomainError(self.path, "", None, f"unknown relation '{name}'"
                              f"{suggestion(name, self.relations)}; the domain has "
                              f"{word_list(self.relations, 'and')}.")
        return self.relations.index(name)


def atom_problem(atom: Atom, domain: Domain, word: str) -> tuple[Span | None, str] | None:
    """Where and what is wrong with an atom's predicate or argument count, if anything.

    Goals and domains check atoms alike; ``word`` names the kind of thing
    (``relation`` in goals, ``predicate`` in domain files).
    """
    n = domain.arity(atom.predicate)
    if n is None:
        known = domain.predicates()
        hint = suggestion(atom.predicate, known)
        if not hint:
            hint = f"; the domain has {word_list(known, 'and')}"
        span = atom.span
        if span is not None:  # the predicate name opens the atom
            span = Span(span.line, span.column, span.column + len(atom.predicate))
        return span, f"unknown {word} '{atom.predicate}'{hint}."
    if n != len(atom.args):
        given = len(atom.args)
        return atom.span, (f"'{atom.predicate}' takes {n} argument{'s' if n != 1 else ''}, "
                           f"but {given} {'was' if given == 1 else 'were'} given.")
    return None


def parse_domain(text: str, path: str | None = None) -> Domain:
    """A validated domain from domain-file text."""
    # The parser builds these dataclasses, so it is imported late to avoid a cycle.
    from neurosym.lang.domain_parser import build_domain

    return build_domain(text, path)


def load_domain(path: str | os.PathLike) -> Domain:
    """Read and validate a domain file."""
    return parse_domain(read_source(path, DomainError, "domain"), str(path))


@lru_cache(maxsize=1)
def default_domain() -> Domain:
    """The shipped tabletop domain (shelves, tables, drawers; pick_place and push)."""
    return load_domain(domain_path("tabletop"))
