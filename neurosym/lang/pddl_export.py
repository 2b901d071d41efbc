"""A domain and a scene with its goal as standard PDDL (``neurosym export pddl``).

What is exported, and what is not (docs/pddl.md says the same for users):

* **Types**: the domain's, under ``segment`` (every segment is one), which is
  PDDL's ``object``.
* **Predicates**: the learned relations and ``movable``; the derived predicates
  as ``:derived`` axioms, or with ``inline_derived`` expanded into every formula
  that uses them, for readers without axioms (unified-planning's, pyperplan).
  neurosym skips a quantifier binding that would relate a segment to itself
  (:mod:`neurosym.lang.quantify`); the export spells that out with ``(= ...)``
  guards, so a PDDL reader evaluates each formula as neurosym does.
* **Skills** become actions with their discrete arguments as parameters and
  their precondition.  Their effects are not symbolic (a learned dynamics
  network predicts them, in continuous space), so the effect is empty,
  ``(and)``; the continuous parameters and the skill's doc are comments.  A
  classical planner can read the domain but cannot plan with these actions.
* **The problem**: the scene's segments as objects of their most specific type,
  ``:init`` = the base relations and ``movable`` facts that hold at the
  threshold (derived predicates follow from them), ``:goal`` = the compiled goal,
  i.e. the ground literals the planner scores, in disjunctive normal form.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from neurosym.errors import NeurosymError
from neurosym.lang.domain import MOVABLE, ROOT_TYPE, Domain
from neurosym.lang.formula import And, Atom, Const, Formula, Not, Or, Quantified, Term, Var
from neurosym.lang.goal_compile import Goal, SceneInfo
from neurosym.lang.quantify import companions

#: What a PDDL name looks like (PDDL 3.1 BNF): a letter, then letters, digits, '-' or '_'.
_PDDL_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_-]*\Z")
_REQUIREMENTS = (":strips", ":typing", ":negative-preconditions", ":disjunctive-preconditions",
                 ":existential-preconditions", ":universal-preconditions", ":equality")
_INDENT = "  "


class ExportError(NeurosymError):
    """Something neurosym reads that PDDL cannot say (a name PDDL does not allow)."""


@dataclass(frozen=True)
class Fact:
    """A ground fact of ``:init``: ``predicate(names...)``."""

    predicate: str
    args: tuple[str, ...]


def requirements(inline_derived: bool) -> tuple[str, ...]:
    return _REQUIREMENTS if inline_derived else (*_REQUIREMENTS, ":derived-predicates")


def holding_facts(domain: Domain, names: Sequence[str], rel: np.ndarray, movable: np.ndarray,
                  threshold: float) -> list[Fact]:
    """The base relations (``rel[a, b, r]``, domain order) and ``movable`` facts at or
    above ``threshold``, by segment then relation; never a segment with itself."""
    facts = [Fact(MOVABLE, (names[a],)) for a in range(len(names)) if movable[a] >= threshold]
    for a in range(len(names)):
        for b in range(len(names)):
            if a == b:
                continue
            facts.extend(Fact(r, (names[a], names[b])) for k, r in enumerate(domain.relations)
                         if rel[a, b, k] >= threshold)
    return facts


def specific_types(info: SceneInfo, domain: Domain) -> tuple[str, ...]:
    """Each segment's most specific type (``segment`` where the scene does not say)."""
    if info.types is None:
        return (ROOT_TYPE,) * len(info.names)
    return tuple(max(ts, key=lambda t: len(domain.ancestors(t))) for ts in info.types)


class _Printer:
    """Formulas as PDDL text, optionally with derived predicates expanded."""

    def __init__(self, domain: Domain, inline_derived: bool) -> None:
        self.domain = domain
        self.inline = inline_derived

    def formula(self, f: Formula, env: dict[str, str]) -> str:
        """``env`` maps each variable in scope to its PDDL spelling (``?x``, or an object)."""
        if isinstance(f, Atom):
            args = [self.term(a, env) for a in f.args]
            if self.inline and f.predicate in self.domain.derived:
                d = self.domain.derived[f.predicate]
                return self.formula(d.body, {v: a for (v, _), a in zip(d.params, args,
                                                                       strict=True)})
            return f"({' '.join([f.predicate, *args])})"
        if isinstance(f, Not):
            return f"(not {self.formula(f.body, env)})"
        if isinstance(f, (And, Or)):
            word = "and" if isinstance(f, And) else "or"
            return f"({' '.join([word, *(self.formula(p, env) for p in f.parts)])})"
        return self.quantified(f, env)

    def quantified(self, q: Quantified, env: dict[str, str]) -> str:
        var = _fresh(q.var, env.values())
        guards = dict.fromkeys(self.term(t, env) for t in companions(q.body, q.var))
        body = self.formula(q.body, {**env, q.var: var})
        if guards and q.kind == "exists":
            body = f"(and {' '.join(f'(not (= {var} {g}))' for g in guards)} {body})"
        elif guards:
            body = f"(or {' '.join(f'(= {var} {g})' for g in guards)} {body})"
        return f"({q.kind} ({var} - {q.type}) {body})"

    @staticmethod
    def term(t: Term, env: dict[str, str]) -> str:
        return env[t.name] if isinstance(t, Var) else t.name


def _fresh(var: str, used: Iterable[str]) -> str:
    """``?var``, numbered when an enclosing scope already spells a variable so."""
    taken = set(used)
    name, k = f"?{var}", 1
    while name in taken:
        k += 1
        name = f"?{var}{k}"
    return name


def domain_text(domain: Domain, *, inline_derived: bool = False) -> str:
    """The domain as a PDDL domain file (see the module docstring for what it holds)."""
    _check_domain_names(domain)
    printer = _Printer(domain, inline_derived)
    source = f" from {domain.path}" if domain.path else ""
    lines = [
        f"; Domain '{domain.name}' exported by neurosym{source}.",
        "; Relations and movable are the model's learned heads; "
        + ("derived predicates are expanded where they are used."
           if inline_derived else "derived predicates are axioms (:derived)."),
        "; Skills are actions without symbolic effects: a learned dynamics model predicts them.",
        f"(define (domain {domain.name})",
        f"{_INDENT}(:requirements {' '.join(requirements(inline_derived))})",
        f"{_INDENT}(:types",
    ]
    children: dict[str, list[str]] = {}
    for t, parent in domain.types.items():
        children.setdefault(parent or "object", []).append(t)
    lines += [f"{_INDENT * 2}{' '.join(kids)} - {parent}" for parent, kids in children.items()]
    lines[-1] += ")"
    heads = [(r, (("a", ROOT_TYPE), ("b", ROOT_TYPE))) for r in domain.relations]
    heads.append((MOVABLE, (("a", ROOT_TYPE),)))
    if not inline_derived:
        heads += [(name, d.params) for name, d in domain.derived.items()]
    lines.append(f"{_INDENT}(:predicates")
    lines += [f"{_INDENT * 2}{_head(name, ps)}" for name, ps in heads]
    lines[-1] += ")"
    if not inline_derived:
        for name, d in domain.derived.items():
            env = {v: f"?{v}" for v, _ in d.params}
            lines.append(f"{_INDENT}(:derived {_head(name, d.params)}")
            lines.append(f"{_INDENT * 2}{printer.formula(d.body, env)})")
    for skill in domain.skills.values():
        bounds = " ".join(f"({p.name} {p.low:g} {p.high:g})" for p in skill.parameters)
        lines.append(f"{_INDENT}; {skill.doc}")
        lines.append(f"{_INDENT}; Continuous parameters, chosen by neurosym's search: "
                     f"{bounds or 'none'}.")
        lines.append(f"{_INDENT}(:action {skill.name}")
        args = " ".join(f"?{a.var} - {a.type}" for a in skill.arguments)
        lines.append(f"{_INDENT * 2}:parameters ({args})")
        if skill.precondition is not None:
            env = {a.var: f"?{a.var}" for a in skill.arguments}
            lines.append(f"{_INDENT * 2}:precondition {printer.formula(skill.precondition, env)}")
        lines.append(f"{_INDENT * 2}:effect (and))")
    lines.append(")")
    return "\n".join(lines) + "\n"


def _head(name: str, params: Sequence[tuple[str, str]]) -> str:
    return f"({' '.join([name, *(f'?{v} - {t}' for v, t in params)])})"


def problem_text(
    name: str,
    domain: Domain,
    info: SceneInfo,
    facts: Sequence[Fact],
    goal: Goal | None,
    *,
    inline_derived: bool = False,
    comment: str = "",
) -> str:
    """A scene, the facts that hold in it and a compiled goal as a PDDL problem file.

    Without a goal, ``:goal`` is ``(and)``, which PDDL allows and which always holds.
    """
    _check_names("problem name", [name])
    _check_names("segment name", info.names)
    printer = _Printer(domain, inline_derived)
    lines = [f"; {line}" for line in comment.splitlines()]
    lines += [f"(define (problem {name})", f"{_INDENT}(:domain {domain.name})",
              f"{_INDENT}(:objects"]
    by_type: dict[str, list[str]] = {}
    for segment, t in zip(info.names, specific_types(info, domain), strict=True):
        by_type.setdefault(t, []).append(segment)
    lines += [f"{_INDENT * 2}{' '.join(ns)} - {t}" for t, ns in by_type.items()]
    lines[-1] += ")"
    lines.append(f"{_INDENT}(:init")
    lines += [f"{_INDENT * 2}({' '.join([f.predicate, *f.args])})" for f in facts]
    lines[-1] += ")"
    lines.append(f"{_INDENT}(:goal {_goal(goal, printer, info)}))")
    return "\n".join(lines) + "\n"


def _goal(goal: Goal | None, printer: _Printer, info: SceneInfo) -> str:
    if goal is None:
        return "(and)"
    alternatives = []
    for disjunct in goal.disjuncts:
        parts = []
        for lit in disjunct:
            atom = Atom(lit.predicate, tuple(Const(info.names[i]) for i in lit.args))
            parts.append(printer.formula(atom if lit.positive else Not(atom), {}))
        alternatives.append(f"(and {' '.join(parts)})")
    return alternatives[0] if len(alternatives) == 1 else f"(or {' '.join(alternatives)})"


def _check_domain_names(domain: Domain) -> None:
    _check_names("domain name", [domain.name])
    _check_names("type", domain.types)
    _check_names("predicate", domain.predicates())
    _check_names("skill", domain.skills)
    variables = [v for d in domain.derived.values() for v, _ in d.params]
    variables += [a.var for s in domain.skills.values() for a in s.arguments]
    _check_names("variable", variables)


def _check_names(what: str, names: Iterable[str]) -> None:
    """PDDL names start with a letter and are case-insensitive: refuse what it cannot tell."""
    seen: dict[str, str] = {}
    for name in names:
        if not _PDDL_NAME.match(name):
            raise ExportError(f"the {what} '{name}' is not a PDDL name (a letter, then "
                              f"letters, digits, '-' or '_'); rename it to export to PDDL.")
        other = seen.setdefault(name.casefold(), name)
        if other != name:
            raise ExportError(f"the {what}s '{other}' and '{name}' differ only in case, "
                              f"which PDDL does not tell apart; rename one to export to PDDL.")
