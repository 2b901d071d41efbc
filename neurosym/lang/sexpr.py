"""Formula trees from ``grammar/sexpr.lark``'s rules.

Goal files and domain files import the same s-expression rules, and their
builders inherit these methods, so a formula means the same in both.  The
builders are non-recursive Lark transformers: a long ``and`` chain or deep
nesting must come back as an error about the goal, not a RecursionError.
"""

from __future__ import annotations

from dataclasses import dataclass

from lark import Token
from lark.visitors import Transformer_NonRecursive, v_args

from neurosym.errors import Span
from neurosym.lang.domain import ROOT_TYPE
from neurosym.lang.formula import And, Atom, Const, Formula, Not, Or, Quantified, Term, Var
from neurosym.lang.syntax import meta_span, token_span


@dataclass(frozen=True)
class TypedVar:
    """One entry of a ``(?x ?y - T)`` list: where the variable is, and where its type is
    (the variable again when it has no ``- T``)."""

    name: str
    type: str
    var_span: Span
    type_span: Span


def flatten(kind: type[And] | type[Or], parts: list) -> tuple[Formula, ...]:
    """Parts of an n-ary node with same-kind children spliced in (``and`` is associative)."""
    out: list[Formula] = []
    for part in parts:
        if isinstance(part, kind):
            out.extend(part.parts)
        else:
            out.append(part)
    return tuple(out)


def term(token: Token) -> Term:
    if token.type == "VAR":
        return Var(token.value[1:], token_span(token))
    return Const(token.value, token_span(token))


def quantify(kind: str, variables: list[TypedVar], body: Formula) -> Formula:
    """``(forall (?x ?y - T) F)`` as nested single-variable quantifiers."""
    for v in reversed(variables):
        body = Quantified(kind, v.name, v.type, body, v.type_span)
    return body


@v_args(meta=True)
class SexprBuilder(Transformer_NonRecursive):
    def satom(self, meta, children) -> Atom:
        # The span starts at the predicate, not the parenthesis, so that errors
        # about the predicate point at it (as they do for a DSL atom).
        pred, *terms = children
        span = Span(pred.line, pred.column, meta.end_column if meta.end_line == pred.line else None)
        return Atom(pred.value, tuple(term(t) for t in terms), span)

    def sand(self, meta, parts) -> Formula:
        return And(flatten(And, parts), meta_span(meta))

    def sor(self, meta, parts) -> Formula:
        return Or(flatten(Or, parts), meta_span(meta))

    def snot(self, meta, children) -> Not:
        return Not(children[0], meta_span(meta))

    def squant(self, meta, children) -> Formula:
        kind, variables, body = children
        return quantify(kind.value.lower(), variables, body)  # FORALL is forall, as in PDDL

    def typed_vars(self, meta, groups) -> list[TypedVar]:
        return [v for group in groups for v in group]

    def typed_group(self, meta, children) -> list[TypedVar]:
        variables, type_token = children
        span = token_span(type_token)
        return [TypedVar(v.name, type_token.value, v.var_span, span) for v in variables]

    def var_list(self, meta, tokens) -> list[TypedVar]:
        return [TypedVar(t.value[1:], ROOT_TYPE, token_span(t), token_span(t)) for t in tokens]
