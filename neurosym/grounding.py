"""Probabilities of ground goal literals from relation and movability probabilities.

The model's heads give ``rel[..., a, b, r]`` (relation r of the ordered pair,
in the domain's ``:relations`` order) and ``movable[..., a]``; the planner
needs each goal literal's probability for a whole batch of predicted states.
Derived predicates are grounded once per goal into expressions over those
heads, quantifiers expanded over the segment types the goal was compiled
with, and evaluated with product logic (docs/ARCHITECTURE.md): ``and``
multiplies, ``or`` is ``1 - prod(1 - p)``, ``not`` is ``1 - p``.  With 0/1
inputs that is Boolean logic, which is how the geometric grounding uses it.

The evaluation uses only indexing, ``*`` and ``1 - x``, so numpy arrays and
torch tensors (with gradients, on any device) both work, over any leading
batch dimensions.  Inputs are probabilities: pass 0/1 truth values as floats.
"""

from __future__ import annotations

import weakref
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from neurosym.errors import GoalError
from neurosym.lang.domain import MOVABLE, Domain
from neurosym.lang.formula import And, Atom, Formula, Not, Or, Quantified
from neurosym.lang.goal_compile import Goal, Literal
from neurosym.lang.quantify import bindings, members

#: A probability at or above this is believed true: a relation holds, a segment is movable.
BELIEF = 0.5

Array = Any  # numpy.ndarray or torch.Tensor


@dataclass(frozen=True)
class Rel:
    """``rel[..., a, b, r]``."""

    a: int
    b: int
    r: int


@dataclass(frozen=True)
class Mov:
    """``movable[..., a]``."""

    a: int


@dataclass(frozen=True)
class Neg:
    body: Expr


@dataclass(frozen=True)
class AllOf:
    """Product of the parts; 1 when there are none."""

    parts: tuple[Expr, ...]


@dataclass(frozen=True)
class AnyOf:
    """``1 - prod(1 - part)``; 0 when there are no parts."""

    parts: tuple[Expr, ...]


Expr = Rel | Mov | Neg | AllOf | AnyOf


class _Grounder:
    """Grounds atoms of one goal's scene, sharing the expression of a repeated atom."""

    def __init__(self, goal: Goal, domain: Domain) -> None:
        self.goal = goal
        self.domain = domain
        self.memo: dict[tuple[str, tuple[int, ...]], Expr] = {}

    def atom(self, predicate: str, args: tuple[int, ...]) -> Expr:
        key = (predicate, args)
        if key not in self.memo:
            self.memo[key] = self._atom(predicate, args)
        return self.memo[key]

    def _atom(self, predicate: str, args: tuple[int, ...]) -> Expr:
        if predicate == MOVABLE:
            return Mov(args[0])
        if predicate in self.domain.derived:
            d = self.domain.derived[predicate]
            return self.formula(d.body, {v: i for (v, _), i in zip(d.params, args, strict=True)})
        if predicate in self.domain.relations:
            return Rel(args[0], args[1], self.domain.relation_index(predicate))
        raise GoalError(self.goal.path, self.goal.source, None,
                        f"the goal uses '{predicate}', which domain '{self.domain.name}' "
                        f"does not define; expected the domain it was compiled with.")

    def formula(self, f: Formula, env: dict[str, int]) -> Expr:
        if isinstance(f, Atom):
            return self.atom(f.predicate, tuple(env[a.name] for a in f.args))
        if isinstance(f, Not):
            return Neg(self.formula(f.body, env))
        if isinstance(f, (And, Or)):
            parts = tuple(self.formula(p, env) for p in f.parts)
            return AllOf(parts) if isinstance(f, And) else AnyOf(parts)
        return self.quantified(f, env)

    def quantified(self, f: Quantified, env: dict[str, int]) -> Expr:
        if f.type != "segment" and self.goal.types is None:
            raise GoalError(self.goal.path, self.goal.source, f.span,
                            f"grounding needs the segments of type '{f.type}', but the goal "
                            f"was compiled without segment types.")
        candidates = members(f.type, self.goal.types, len(self.goal.names))
        chosen = bindings(f, candidates, lambda t: env.get(t.name))
        parts = tuple(self.formula(f.body, {**env, f.var: i}) for i in chosen)
        return AllOf(parts) if f.kind == "forall" else AnyOf(parts)

    def literal(self, lit: Literal) -> Expr:
        e = self.atom(lit.predicate, lit.args)
        return e if lit.positive else Neg(e)


_CACHE: weakref.WeakKeyDictionary[Goal, tuple[Domain, tuple[Expr, ...]]] = (
    weakref.WeakKeyDictionary())


def ground_literals(goal: Goal, domain: Domain) -> tuple[Expr, ...]:
    """One expression over the model's heads per literal of ``goal.literals``, cached."""
    cached = _CACHE.get(goal)
    if cached is not None and cached[0] is domain:
        return cached[1]
    grounder = _Grounder(goal, domain)
    exprs = tuple(grounder.literal(lit) for lit in goal.literals)
    _CACHE[goal] = (domain, exprs)
    return exprs


def ground_formula(formula: Formula, env: Mapping[str, int], goal: Goal, domain: Domain) -> Expr:
    """A domain formula with its variables bound to segments of ``goal``'s scene.

    This grounds a skill's precondition for one choice of arguments, e.g.
    ``ground_formula(skill.precondition, {"o": 2}, goal, domain)``; evaluate it
    with :func:`evaluate` on the same heads as the goal's literals.
    """
    return _Grounder(goal, domain).formula(formula, dict(env))


def evaluate(expr: Expr, rel: Array, movable: Array, memo: dict[int, Any] | None = None):
    """Product-logic value of ``expr``: an array over the batch dims, or a float constant."""
    memo = {} if memo is None else memo
    key = id(expr)
    if key in memo:
        return memo[key]
    if isinstance(expr, Rel):
        value = rel[..., expr.a, expr.b, expr.r]
    elif isinstance(expr, Mov):
        value = movable[..., expr.a]
    elif isinstance(expr, Neg):
        value = 1 - evaluate(expr.body, rel, movable, memo)
    elif isinstance(expr, AllOf):
        value = 1.0
        for part in expr.parts:
            value = value * evaluate(part, rel, movable, memo)
    else:
        miss = 1.0
        for part in expr.parts:
            miss = miss * (1 - evaluate(part, rel, movable, memo))
        value = 1 - miss
    memo[key] = value
    return value


def literal_probabilities(goal: Goal, domain: Domain, rel: Array, movable: Array) -> Array:
    """``(..., L)`` probability of each of ``goal.literals`` in each state of the batch.

    ``rel`` is ``(..., S, S, R)`` in the domain's relation order, ``movable``
    ``(..., S)``, with the same leading dimensions.
    """
    s, r = len(goal.names), len(domain.relations)
    if tuple(rel.shape[-3:]) != (s, s, r) or tuple(movable.shape[-1:]) != (s,):
        raise ValueError(f"expected rel (..., {s}, {s}, {r}) and movable (..., {s}) for this "
                         f"goal and domain, got {tuple(rel.shape)} and {tuple(movable.shape)}")
    if tuple(rel.shape[:-3]) != tuple(movable.shape[:-1]):
        raise ValueError(f"rel and movable have different batch shapes: "
                         f"{tuple(rel.shape[:-3])} and {tuple(movable.shape[:-1])}")
    memo: dict[int, Any] = {}
    zeros = movable[..., 0] * 0
    columns = []
    for expr in ground_literals(goal, domain):
        value = evaluate(expr, rel, movable, memo)
        # A literal can be constant (clear(a) with no other movables): give it the batch shape.
        columns.append(zeros + value if isinstance(value, float) else value)
    return _stack(columns)


def goal_score(goal: Goal, literal_probs: Array) -> Array:
    """``(...,)``: the best disjunct's product of literal probabilities."""
    best = None
    for indices in goal.disjunct_indices:
        p = literal_probs[..., indices[0]]
        for i in indices[1:]:
            p = p * literal_probs[..., i]
        best = p if best is None else _maximum(best, p)
    return best


def disjuncts_hold(goal: Goal, literal_probs: Array, threshold: float = BELIEF) -> Array:
    """``(..., D)`` bool: every literal of disjunct d is at least ``threshold`` likely."""
    columns = []
    for indices in goal.disjunct_indices:
        ok = literal_probs[..., indices[0]] >= threshold
        for i in indices[1:]:
            ok = ok & (literal_probs[..., i] >= threshold)
        columns.append(ok)
    return _stack(columns)


def goal_holds(goal: Goal, literal_probs: Array, threshold: float = BELIEF) -> Array:
    """``(...,)`` bool: the goal holds, i.e. some disjunct fully holds.

    This is the one definition: the planners' goal test (at their threshold),
    ``neurosym check`` and the simulator's verdict on full geometry (0/1
    literal truths) all ask it.
    """
    return disjuncts_hold(goal, literal_probs, threshold).any(-1)


def _maximum(a: Array, b: Array) -> Array:
    """Element-wise maximum by arithmetic, exact, for numpy and torch alike."""
    return a * (a >= b) + b * (b > a)


def _stack(columns: list[Array]) -> Array:
    """Columns side by side on a new last axis, with the library they came from.

    Stacking is the one step that needs a library function; torch's keeps the
    device and the gradients.
    """
    if type(columns[0]).__module__.startswith("torch"):
        import torch

        return torch.stack(columns, dim=-1)
    import numpy as np

    return np.stack(columns, axis=-1)
