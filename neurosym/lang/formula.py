"""The formula tree shared by goal files and domain files.

Both languages parse into these nodes; the goal compiler grounds them over a
scene's segments and the domain's derived predicates and preconditions are
evaluated from them.  Every node keeps the span it came from so that errors
found after parsing (unknown object, wrong arity) still point at the source.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from neurosym.errors import Span


@dataclass(frozen=True)
class Var:
    """A variable bound by a quantifier or a derived predicate's parameter."""

    name: str
    span: Span | None = field(default=None, compare=False)


@dataclass(frozen=True)
class Const:
    """A segment name (or a named constant resolving to one)."""

    name: str
    span: Span | None = field(default=None, compare=False)


Term = Var | Const


@dataclass(frozen=True)
class Atom:
    predicate: str
    args: tuple[Term, ...]
    span: Span | None = field(default=None, compare=False)


@dataclass(frozen=True)
class Not:
    body: Formula
    span: Span | None = field(default=None, compare=False)


@dataclass(frozen=True)
class And:
    parts: tuple[Formula, ...]
    span: Span | None = field(default=None, compare=False)


@dataclass(frozen=True)
class Or:
    parts: tuple[Formula, ...]
    span: Span | None = field(default=None, compare=False)


@dataclass(frozen=True)
class Quantified:
    """``forall``/``exists`` over the segments of a type, expanded when grounded."""

    kind: str  # "forall" | "exists"
    var: str
    type: str
    body: Formula
    span: Span | None = field(default=None, compare=False)


Formula = Atom | Not | And | Or | Quantified
