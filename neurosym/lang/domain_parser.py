"""Domain-file text to a validated :class:`~neurosym.lang.domain.Domain`.

Parsing (``grammar/domain.lark``) gives sections with their source places;
validation then checks what the grammar cannot: unique names, known types
and predicates, argument counts, bounds, acyclic derived predicates.  Every
problem is a :class:`~neurosym.errors.DomainError` at the place it is about.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from types import MappingProxyType

from lark import Lark, Token
from lark.exceptions import UnexpectedInput
from lark.visitors import v_args

from neurosym.errors import DomainError, Span
from neurosym.lang.domain import (
    BUILTIN_TYPES,
    MOVABLE,
    ROOT_TYPE,
    Argument,
    Derived,
    Domain,
    Parameter,
    Skill,
    atom_problem,
)
from neurosym.lang.formula import And, Atom, Const, Formula, Not, Or, Quantified
from neurosym.lang.sexpr import SexprBuilder, TypedVar
from neurosym.lang.syntax import (
    Grammar,
    check_depth,
    meta_span,
    suggestion,
    syntax_error,
    token_span,
    word_list,
)
from neurosym.resources import grammar_path

_WORDS = {
    "PREDICATE": "a predicate name",
    "DOMAIN": "a domain name",
    "SKILL": "a skill name",
    "PARAM": "a parameter name",
    "TYPE": "a type name",
    "VAR": "a variable like ?x",
    "NAME": "a variable like ?x",
    "NUMBER": "a number",
    "STRING": 'a "quoted" string',
}
#: A skill's discrete arguments: the keyword, the role, and the type when none is given.
_ROLES = {"object": MOVABLE, "support": ROOT_TYPE}


@dataclass(frozen=True)
class _Section:
    kind: str  # types | relations | derived | skill
    items: tuple
    span: Span | None


@v_args(meta=True)
class _Builder(SexprBuilder):
    """Parse tree to sections; names stay tokens so validation can point at them."""

    def start(self, meta, children):
        return children[0], children[1:]

    def types(self, meta, children) -> _Section:
        items: list[tuple[Token, Token | None]] = []
        for child in children:
            if child is None:
                continue
            items.extend(x if isinstance(x, tuple) else (x, None) for x in child)
        return _Section("types", tuple(items), meta_span(meta))

    def type_decl(self, meta, children) -> list[tuple[Token, Token]]:
        names, parent = children
        return [(name, parent) for name in names]

    def type_names(self, meta, tokens) -> list[Token]:
        return list(tokens)

    def relations(self, meta, tokens) -> _Section:
        return _Section("relations", tuple(tokens), meta_span(meta))

    def derived(self, meta, children) -> _Section:
        return _Section("derived", tuple(children), meta_span(meta))

    def skill(self, meta, children) -> _Section:
        return _Section("skill", tuple(children), meta_span(meta))

    def object(self, meta, children):
        return "object", tuple(children), meta_span(meta)

    def support(self, meta, children):
        return "support", tuple(children), meta_span(meta)

    def parameters(self, meta, children):
        return "parameters", tuple(children), meta_span(meta)

    def param(self, meta, children) -> tuple[Token, Token, Token]:
        return tuple(children)

    def precondition(self, meta, children):
        return "precondition", children[0], meta_span(meta)

    def doc(self, meta, children):
        text = re.sub(r"\\(.)", r"\1", children[0].value[1:-1])
        return "doc", text, meta_span(meta)


@lru_cache(maxsize=1)
def _grammar() -> Grammar:
    lark = Lark.open(str(grammar_path("domain.lark")), parser="lalr", propagate_positions=True)
    return Grammar(lark, _WORDS, ";")


class _Validator:
    """Builds the Domain section by section, failing at the first problem."""

    def __init__(self, text: str, path: str | None) -> None:
        self.text = text
        self.path = path

    def fail(self, span: Span | None, message: str) -> DomainError:
        return DomainError(self.path, self.text, span, message)

    def unique(self, seen: dict[str, Span], token: Token, what: str) -> None:
        """Record a declared name, refusing a second declaration of it."""
        if token.value in seen:
            first = seen[token.value]
            raise self.fail(token_span(token), f"{what} '{token.value}' is declared twice "
                            f"(first on line {first.line}); give each a different name.")
        seen[token.value] = token_span(token)

    def build(self, name: Token, sections: list[_Section]) -> Domain:
        by_kind: dict[str, list[_Section]] = {}
        for section in sections:
            by_kind.setdefault(section.kind, []).append(section)
        for kind in ("types", "relations"):
            if len(by_kind.get(kind, [])) > 1:
                raise self.fail(by_kind[kind][1].span, f"the domain has a second :{kind} "
                                f"section; declare all its {kind} in one.")
        types = self.types(by_kind.get("types", [None])[0])
        if "relations" not in by_kind or not by_kind["relations"][0].items:
            raise self.fail(None, "the domain declares no relations; expected a section "
                            "like (:relations left right above contact).")
        predicates: dict[str, Span] = {}
        relations = self.relations(by_kind["relations"][0], predicates)
        derived = {d.name: d for d in (self.derived(s, types, predicates)
                                       for s in by_kind.get("derived", []))}
        skills: dict[str, Skill] = {}
        skill_spans: dict[str, Span] = {}
        for section in by_kind.get("skill", []):
            self.unique(skill_spans, section.items[0], "skill")
            skill = self.skill(section, types)
            skills[skill.name] = skill
        domain = Domain(name.value, MappingProxyType(types), relations,
                        MappingProxyType(derived), MappingProxyType(skills), self.path)
        for d in derived.values():
            self.formula(d.body, domain, dict(d.params))
        for skill in skills.values():
            if skill.precondition is not None:
                self.formula(skill.precondition, domain,
                             {a.var: a.type for a in skill.arguments})
        self.acyclic(derived, predicates)
        return domain

    def types(self, section: _Section | None) -> dict[str, str | None]:
        types: dict[str, str | None] = dict(BUILTIN_TYPES)
        if section is None:
            return types
        seen: dict[str, Span] = {}
        spans: dict[str, Span] = {}
        for token, parent in section.items:
            if token.value in BUILTIN_TYPES:
                raise self.fail(token_span(token), f"type '{token.value}' is built in; "
                                f"declare only its subtypes.")
            self.unique(seen, token, "type")
            if parent is None:
                raise self.fail(token_span(token), f"type '{token.value}' needs a parent: "
                                f"expected '{token.value} - movable' or "
                                f"'{token.value} - environment'.")
            types[token.value] = parent.value
            spans[token.value] = token_span(token)
        for _, parent in section.items:
            if parent.value not in types:
                raise self.fail(token_span(parent), f"unknown type '{parent.value}'"
                                f"{suggestion(parent.value, types)}.")
        for t, span in spans.items():
            chain = [t]
            while chain[-1] not in BUILTIN_TYPES:
                parent = types[chain[-1]]
                if parent in chain:
                    cycle = " -> ".join(chain[chain.index(parent):] + [parent])
                    raise self.fail(span, f"the types form a cycle ({cycle}); expected "
                                    f"each to descend from movable or environment.")
                chain.append(parent)
            if chain[-1] == ROOT_TYPE:
                raise self.fail(span, f"type '{t}' must descend from movable or environment, "
                                f"since every segment is exactly one of the two.")
        return types

    def relations(self, section: _Section, predicates: dict[str, Span]) -> tuple[str, ...]:
        for token in section.items:
            self.not_builtin(token, "relation")
            self.unique(predicates, token, "predicate")
        return tuple(t.value for t in section.items)

    def not_builtin(self, token: Token, what: str) -> None:
        if token.value == MOVABLE:
            raise self.fail(token_span(token), f"{what} '{MOVABLE}' is built in (the model's "
                            f"movability head); expected another name.")

    def known_type(self, type_name: str, span: Span, types: Mapping[str, str | None]) -> None:
        if type_name not in types:
            raise self.fail(span, f"unknown type '{type_name}'{suggestion(type_name, types)}.")

    def derived(self, section: _Section, types: dict[str, str | None],
                predicates: dict[str, Span]) -> Derived:
        head, params, body = section.items
        self.not_builtin(head, "derived predicate")
        self.unique(predicates, head, "predicate")
        names: dict[str, Span] = {}
        for v in params:
            self.unique_var(names, v)
            self.known_type(v.type, v.type_span, types)
        check_depth(body, self.text, self.path, DomainError)
        return Derived(head.value, tuple((v.name, v.type) for v in params), body)

    def unique_var(self, names: dict[str, Span], v: TypedVar) -> None:
        if v.name in names:
            raise self.fail(v.var_span, f"variable ?{v.name} is listed twice; expected "
                            f"each parameter to have its own name.")
        names[v.name] = v.var_span

    def skill(self, section: _Section, types: dict[str, str | None]) -> Skill:
        name, *fields = section.items
        by_kind: dict[str, tuple] = {}
        for kind, value, span in fields:
            if kind in by_kind:
                raise self.fail(span, f"skill '{name.value}' has a second :{kind}; "
                                f"expected at most one.")
            by_kind[kind] = (value, span)
        for required in ("object", "doc"):
            if required not in by_kind:
                raise self.fail(token_span(name), f"skill '{name.value}' has no :{required}; "
                                f"expected {_REQUIRED[required]}.")
        arguments: list[Argument] = []
        var_names: dict[str, Span] = {}
        for role, default in _ROLES.items():
            if role not in by_kind:
                continue
            (var, type_token), _ = by_kind[role]
            type_name = type_token.value if type_token is not None else default
            type_span = token_span(type_token if type_token is not None else var)
            self.unique_var(var_names, TypedVar(var.value[1:], type_name,
                                                token_span(var), type_span))
            self.known_type(type_name, type_span, types)
            if role == "object" and not _descends(type_name, MOVABLE, types):
                raise self.fail(type_span, f"the :object of skill '{name.value}' has type "
                                f"'{type_name}'; expected movable or one of its subtypes.")
            arguments.append(Argument(var.value[1:], type_name, role))
        parameters = self.parameters(by_kind.get("parameters", ((), None))[0])
        precondition = by_kind.get("precondition", (None, None))[0]
        if precondition is not None:
            check_depth(precondition, self.text, self.path, DomainError)
        return Skill(name.value, tuple(arguments), parameters, precondition,
                     by_kind["doc"][0])

    def parameters(self, params: tuple) -> tuple[Parameter, ...]:
        out: list[Parameter] = []
        seen: dict[str, Span] = {}
        for name, low_token, high_token in params:
            self.unique(seen, name, "parameter")
            low, high = float(low_token.value), float(high_token.value)
            if not (math.isfinite(low) and math.isfinite(high)):
                raise self.fail(token_span(low_token if not math.isfinite(low) else high_token),
                                f"parameter '{name.value}' has a bound too large for a "
                                f"number; expected finite bounds.")
            if not low < high:
                raise self.fail(token_span(low_token), f"parameter '{name.value}' has bounds "
                                f"({low_token.value} {high_token.value}); expected the lower "
                                f"bound first and smaller than the upper one.")
            out.append(Parameter(name.value, low, high))
        return tuple(out)

    def formula(self, f: Formula, domain: Domain, scope: dict[str, str]) -> None:
        """Predicates, argument counts, variables and types of a derived body or precondition."""
        if isinstance(f, Atom):
            problem = atom_problem(f, domain, "predicate")
            if problem:
                raise self.fail(*problem)
            for i, arg in enumerate(f.args):
                if isinstance(arg, Const):
                    raise self.fail(arg.span, f"'{arg.name}' is a name, but a domain cannot "
                                    f"know a scene's objects; expected a variable like "
                                    f"?{arg.name}.")
                if arg.name not in scope:
                    raise self.fail(arg.span, f"variable ?{arg.name} is not bound here; "
                                    f"expected one of {_vars(scope)}.")
                if any(arg.name == b.name for b in f.args[:i]):
                    raise self.fail(f.span, f"'{f.predicate}' relates ?{arg.name} to itself, "
                                    f"which never holds; expected two different variables.")
        elif isinstance(f, (And, Or)):
            for part in f.parts:
                self.formula(part, domain, scope)
        elif isinstance(f, Not):
            self.formula(f.body, domain, scope)
        elif isinstance(f, Quantified):
            self.known_type(f.type, f.span, domain.types)
            self.formula(f.body, domain, {**scope, f.var: f.type})

    def acyclic(self, derived: dict[str, Derived], spans: dict[str, Span]) -> None:
        """Refuse derived predicates defined through themselves (they would never ground)."""
        uses = {name: _predicates_in(d.body) & derived.keys() for name, d in derived.items()}
        done: set[str] = set()
        for start in derived:
            path = [start]
            stack = [(start, iter(sorted(uses[start])))]
            while stack:
                node, children = stack[-1]
                child = next(children, None)
                if child is None:
                    done.add(node)
                    stack.pop()
                    path.pop()
                elif child in path:
                    cycle = " -> ".join(path[path.index(child):] + [child])
                    raise self.fail(spans[child], f"derived predicates "
                                    f"are defined through each other ({cycle}); expected "
                                    f"each to bottom out in relations.")
                elif child not in done:
                    stack.append((child, iter(sorted(uses[child]))))
                    path.append(child)


_REQUIRED = {
    "object": "the object it acts on, like :object (?o - movable)",
    "doc": 'a :doc "..." saying what an executor must do',
}


def _descends(type_name: str, parent: str, types: dict[str, str | None]) -> bool:
    t: str | None = type_name
    while t is not None:
        if t == parent:
            return True
        t = types.get(t)
    return False


def _vars(scope: dict[str, str]) -> str:
    return word_list([f"?{v}" for v in scope]) if scope else "no variables (none are bound)"


def _predicates_in(f: Formula) -> set[str]:
    if isinstance(f, Atom):
        return {f.predicate}
    if isinstance(f, (And, Or)):
        return set().union(*map(_predicates_in, f.parts)) if f.parts else set()
    return _predicates_in(f.body)


def build_domain(text: str, path: str | None = None) -> Domain:
    grammar = _grammar()
    try:
        tree = grammar.lark.parse(text)
    except UnexpectedInput as exc:
        raise syntax_error(exc, grammar, text, path, DomainError) from None
    name, sections = _Builder().transform(tree)
    return _Validator(text, path).build(name, list(sections))
