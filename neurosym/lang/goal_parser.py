"""Goal text to a formula tree (``grammar/goal.lark``).

A goal file holds one of three syntaxes, told apart by its first tokens
(comments skipped) so that each gets its own, precise syntax errors:

* **a PDDL problem file** when the text starts with ``(define``
  (:mod:`neurosym.lang.pddl_problem`); its ``:goal`` is the goal;

* **s-expressions** when the text starts with ``(`` and, after any further
  ``(`` and ``not``, comes ``and``/``or``/``:goal``, or ``forall``/``exists`` followed
  by ``(``, or a name *not* followed by ``(``:
  ``(and (on a b) (not (left a b)))``, ``(not (on a b))``, ``(on a b)``;
* **the DSL** otherwise: ``on(a, b) and left(a, b)``, ``(on(a, b) or left(a, b))``,
  ``(not on(a, b))``, ``forall x in movable: on(x, shelf)``.

DSL rules (the grammar file says the same): ``not`` binds tighter than
``and`` and ``,``, which bind tighter than ``or``; each line is a conjunct.
A line continues onto the next inside parentheses, after ``and``, ``or``,
``,``, ``not`` or ``:``, and when the next line starts with ``and``, ``or`` or
``,``.  A quantifier ``forall x in T: body`` / ``exists x in T: body`` takes
everything to its right up to the end of the line or the closing parenthesis
as its body.  Inside a body the bound name is a variable, anywhere else a name
is a scene object.  Several top-level s-expressions are conjoined as well.

Comments start with ``#`` or ``;`` (PDDL's) and run to the end of the line.
In the PDDL syntaxes the keywords are case-insensitive, as in PDDL; names are
matched to the scene's and the domain's by :func:`neurosym.lang.pddl_problem.fold_case`
when the goal is compiled.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass, field
from functools import lru_cache

from lark import Lark
from lark.exceptions import UnexpectedInput
from lark.lark import PostLex
from lark.visitors import v_args

from neurosym.errors import GoalError, Span
from neurosym.lang.formula import And, Atom, Const, Formula, Not, Or, Quantified, Var
from neurosym.lang.pddl_problem import parse_problem, reject_unsupported
from neurosym.lang.sexpr import SexprBuilder, flatten, term
from neurosym.lang.syntax import Grammar, check_depth, meta_span, syntax_error, token_span
from neurosym.resources import grammar_path

#: A newline directly after one of these does not end the goal line.
_JOIN_AFTER = frozenset({"AND", "OR", "COMMA", "NOT", "COLON"})

_WORDS = {
    "PREDICATE": "a relation name",
    "NAME": "an object name",
    "VARIABLE": "a variable name",
    "TYPE": "a type name",
    "VAR": "a variable like ?x",
}


class _LineJoiner(PostLex):
    """Drops the newlines that do not end a goal line (see the module docstring).

    It only ever drops tokens, never holds one back: the contextual lexer
    lexes each token in the parser state of the tokens passed on so far.
    """

    always_accept = ("_NL",)

    def process(self, stream):
        depth = 0
        prev: str | None = None
        for tok in stream:
            if tok.type == "_NL" and (depth or prev is None or prev in _JOIN_AFTER):
                continue
            if tok.type == "LPAR":
                depth += 1
            elif tok.type == "RPAR" and depth:
                depth -= 1
            prev = tok.type
            yield tok


@dataclass
class _Chain:
    """An ``and``/``or`` chain being collected.

    The grammar is left-recursive, so ``a and b and c`` arrives as nested
    pairs; appending to one list keeps long chains linear instead of
    rebuilding a tuple per operand.
    """

    kind: type[And] | type[Or]
    parts: list[Formula] = field(default_factory=list)
    span: Span | None = None

    def add(self, item: Formula | _Chain) -> None:
        item = _final(item)
        if isinstance(item, self.kind):
            self.parts.extend(item.parts)
        else:
            self.parts.append(item)


def _final(item: Formula | _Chain) -> Formula:
    if isinstance(item, _Chain):
        return item.kind(tuple(item.parts), item.span)
    return item


@v_args(meta=True)
class _Builder(SexprBuilder):
    def dsl(self, meta, lines) -> Formula:
        if len(lines) == 1:
            return _final(lines[0])
        return And(flatten(And, [_final(x) for x in lines]), meta_span(meta))

    def sgoal(self, meta, parts) -> Formula:
        if len(parts) == 1:
            return parts[0]
        return And(flatten(And, parts), meta_span(meta))

    def _chain(self, kind, meta, children) -> _Chain:
        left, right = children
        if isinstance(left, _Chain) and left.kind is kind:
            chain = left
        else:
            chain = _Chain(kind)
            chain.add(left)
        chain.add(right)
        chain.span = meta_span(meta)
        return chain

    def and_expr(self, meta, children) -> _Chain:
        return self._chain(And, meta, children)

    def and_q(self, meta, children) -> _Chain:
        return self._chain(And, meta, children)

    def or_expr(self, meta, children) -> _Chain:
        return self._chain(Or, meta, children)

    def or_q(self, meta, children) -> _Chain:
        return self._chain(Or, meta, children)

    def neg(self, meta, children) -> Not:
        return Not(_final(children[0]), meta_span(meta))

    def quant(self, meta, children) -> Quantified:
        kind, var, type_token, body = children
        return Quantified(kind.value, var.value, type_token.value, _final(body),
                          token_span(type_token))

    def atom(self, meta, children) -> Atom:
        pred, *args = children
        return Atom(pred.value, tuple(term(a) for a in args), meta_span(meta))


@lru_cache(maxsize=1)
def _grammar() -> Grammar:
    lark = Lark.open(
        str(grammar_path("goal.lark")),
        parser="lalr",
        start=["dsl", "sgoal"],
        postlex=_LineJoiner(),
        propagate_positions=True,
    )
    return Grammar(lark, _WORDS, "#;")


_SCAN = re.compile(r"[#;][^\n]*|\s+|([?:]?[\w-]+|\S)")


def _tokens(text: str) -> Iterator[str]:
    """The goal's tokens, roughly, comments and whitespace skipped; enough to tell syntaxes."""
    return (m.group(1) for m in _SCAN.finditer(text) if m.group(1))


def goal_syntax(text: str) -> str:
    """``"problem"``, ``"sexpr"`` or ``"dsl"``: which goal syntax ``text`` is written in."""
    tokens = _tokens(text)
    if next(tokens, "") != "(":
        return "dsl"
    head = next(tokens, "")
    if head.lower() == "define":
        return "problem"
    while head == "(" or head.lower() == "not":
        head = next(tokens, "")
    after = next(tokens, "")
    if head.lower() in ("and", "or", ":goal"):
        return "sexpr"
    if head.lower() in ("forall", "exists"):
        return "sexpr" if after == "(" else "dsl"
    if re.fullmatch(r"[A-Za-z_][\w-]*", head):
        return "dsl" if after == "(" else "sexpr"
    return "dsl"


def parse_goal(text: str, path: str | None = None) -> Formula:
    """The formula a goal text states, names not yet checked against any scene."""
    if next(_tokens(text), None) is None:
        raise GoalError(path, text, Span(1, 1),
                        "the goal is empty: expected at least one relation, "
                        "but the file holds only comments or blank lines.")
    syntax = goal_syntax(text)
    if syntax == "problem":
        return parse_problem(text, path).goal_formula()
    if syntax == "sexpr":
        reject_unsupported(text, path)
    grammar = _grammar()
    start = "sgoal" if syntax == "sexpr" else "dsl"
    try:
        tree = grammar.lark.parse(text, start=start)
    except UnexpectedInput as exc:
        raise syntax_error(exc, grammar, text, path, GoalError) from None
    formula = _final(_Builder().transform(tree))
    check_depth(formula, text, path, GoalError)
    return _bind(formula, frozenset()) if start == "dsl" else formula


def _bind(f: Formula, bound: frozenset[str]) -> Formula:
    """Names bound by an enclosing DSL quantifier become variables."""
    if isinstance(f, Atom):
        args = tuple(Var(a.name, a.span) if isinstance(a, Const) and a.name in bound else a
                     for a in f.args)
        return Atom(f.predicate, args, f.span)
    if isinstance(f, Not):
        return Not(_bind(f.body, bound), f.span)
    if isinstance(f, (And, Or)):
        return type(f)(tuple(_bind(p, bound) for p in f.parts), f.span)
    return Quantified(f.kind, f.var, f.type, _bind(f.body, bound | {f.var}), f.span)
