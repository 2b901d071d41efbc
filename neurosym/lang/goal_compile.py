"""Goal formulas to ground goals: literals over one scene's segments, in DNF.

The planner scores a state against a fixed list of literals, so the compiler
checks every name against the scene and the domain, expands quantifiers over
the scene's segments and brings the formula into disjunctive normal form.  A
goal then holds when all literals of some disjunct hold.

What counts as a problem: an unknown relation, object or type, a wrong
argument count, a relation of an object with itself and a goal that can
never or always holds are errors; a quantifier over no segments and an
alternative that contradicts itself (dropped) are warnings; naming a segment
that is remembered but not visible in this view is a note.

A PDDL problem file (:mod:`neurosym.lang.pddl_problem`) compiles to its
``:goal``, or with ``section="init"`` to its ``:init`` facts; its ``:domain``
must be the domain's name and its ``:objects`` must be scene segments of the
types they are declared with.  Names in PDDL syntax match the scene's and the
domain's up to case, as PDDL is case-insensitive.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from neurosym.errors import Diagnostic, GoalError, SceneError, Span
from neurosym.lang.domain import (
    BUILTIN_TYPES,
    ROOT_TYPE,
    Domain,
    atom_problem,
    default_domain,
)
from neurosym.lang.formula import And, Atom, Const, Formula, Not, Or, Quantified, Term, Var
from neurosym.lang.goal_parser import goal_syntax, parse_goal
from neurosym.lang.pddl_problem import (
    DeclaredObject,
    Problem,
    fold_case,
    fold_name,
    fold_type_name,
    parse_problem,
)
from neurosym.lang.quantify import bindings, members
from neurosym.lang.syntax import read_source, suggestion, word_list
from neurosym.scene import Scene

#: Most alternatives a goal may expand to; DNF grows exponentially with
#: ``forall ... : (a or b)``, and the planner scores every alternative.
MAX_DISJUNCTS = 4096
#: Most literals a goal may expand to before deduplication.
MAX_ATOMS = 100_000
#: Names listed in an unknown-object message before it says "and N more".
_LISTED_NAMES = 20
#: What a PDDL problem file compiles to: its goal, or its initial facts.
SECTIONS = ("goal", "init")


@dataclass(frozen=True)
class Literal:
    """A ground relation, possibly negated, e.g. ``not contact(can, red_box)``.

    Equality is the predicate, the segment indices and the sign; ``text`` is
    the canonical spelling with the scene's names.
    """

    predicate: str  # a base relation, a derived predicate or "movable"
    args: tuple[int, ...]
    positive: bool
    text: str = field(compare=False)
    span: Span | None = field(default=None, compare=False)


@dataclass(frozen=True)
class SceneInfo:
    """What a goal needs from a scene: names, visibility and segment types.

    ``types[i]`` holds segment i's type with all its ancestors, or ``types`` is
    None when it is unknown which segments are movable.  ``specific`` says the
    scene named declared subtypes (its ``types`` key), not only the roots.
    """

    names: tuple[str, ...]
    observed: tuple[bool, ...]
    types: tuple[frozenset[str], ...] | None = None
    specific: bool = False
    path: str | None = None


@dataclass(frozen=True)
class Goal:
    """A compiled goal: it holds when every literal of some disjunct holds.

    Two goals are equal when they ask the same of the same scene, wherever
    they were written and whatever was said about them.
    """

    disjuncts: tuple[tuple[Literal, ...], ...]
    names: tuple[str, ...]
    types: tuple[frozenset[str], ...] | None = None
    path: str | None = field(default=None, compare=False)
    source: str = field(default="", compare=False, repr=False)
    diagnostics: tuple[Diagnostic, ...] = field(default=(), compare=False)

    @cached_property
    def literals(self) -> tuple[Literal, ...]:
        """Every distinct literal, in order of first appearance (the planner's column order)."""
        return tuple(dict.fromkeys(lit for d in self.disjuncts for lit in d))

    @cached_property
    def disjunct_indices(self) -> tuple[tuple[int, ...], ...]:
        """Each disjunct as positions in :attr:`literals`."""
        where = {lit: i for i, lit in enumerate(self.literals)}
        return tuple(tuple(where[lit] for lit in d) for d in self.disjuncts)

    @property
    def warnings(self) -> tuple[Diagnostic, ...]:
        return tuple(d for d in self.diagnostics if d.severity == "warning")

    @property
    def notes(self) -> tuple[Diagnostic, ...]:
        return tuple(d for d in self.diagnostics if d.severity == "note")


def scene_info(scene: Scene, domain: Domain, movable: np.ndarray | None = None) -> SceneInfo:
    """The goal-relevant facts of a scene.

    Whether a segment is movable comes from the scene's ``kind`` key, else from
    its ``types`` key, else from ``movable`` (the model's prediction, thresholded
    at 0.5); without any of them the segment types stay unknown.
    """
    n = scene.num_segments
    roots: list[str | None] = [None] * n
    if scene.kind is not None:
        roots = ["movable" if k == "object" else "environment" for k in scene.kind]
    elif movable is not None:
        pred = np.asarray(movable, dtype=float)
        if pred.shape != (n,):
            raise ValueError(f"movable has shape {pred.shape}; the scene has {n} segments")
        roots = ["movable" if p >= 0.5 else "environment" for p in pred]
    specific: list[tuple[str, ...]] = [()] * n
    for i, t in enumerate(scene.types or ()):
        if not t:
            continue
        if t not in domain.types:
            raise SceneError(f"{scene.path}: segment '{scene.names[i]}' has type '{t}', which "
                             f"domain '{domain.name}' does not declare"
                             f"{suggestion(t, domain.types)}.")
        specific[i] = domain.ancestors(t)
        root = next((r for r in ("movable", "environment") if r in specific[i]), None)
        if root is None:
            continue
        if scene.kind is not None and root != roots[i]:
            raise SceneError(f"{scene.path}: segment '{scene.names[i]}' has kind "
                             f"'{scene.kind[i]}' but type '{t}', a {root} type.")
        roots[i] = root
    types = None
    if all(r is not None for r in roots):
        types = tuple(frozenset({ROOT_TYPE, r, *s}) for r, s in zip(roots, specific, strict=True))
    observed = tuple(bool(x) for x in scene.observed)
    return SceneInfo(scene.names, observed, types, scene.types is not None, scene.path)


def _key(lit: Literal) -> tuple[str, tuple[int, ...], bool]:
    return lit.predicate, lit.args, lit.positive


class _Conj:
    """A conjunction of literals under construction: ordered, without repeats."""

    __slots__ = ("lits", "keys")

    def __init__(self) -> None:
        self.lits: list[Literal] = []
        self.keys: dict[tuple, Literal] = {}

    def copy(self) -> _Conj:
        c = _Conj()
        c.lits = list(self.lits)
        c.keys = dict(self.keys)
        return c

    def merge(self, other: _Conj) -> tuple[Literal, Literal] | None:
        """Add ``other``'s literals; a literal whose negation is here comes back as a clash."""
        for lit in other.lits:
            key = _key(lit)
            if key in self.keys:
                continue
            negation = (lit.predicate, lit.args, not lit.positive)
            if negation in self.keys:
                return self.keys[negation], lit
            self.lits.append(lit)
            self.keys[key] = lit
        return None


_Dnf = list[_Conj]


def _distinct(alternatives: _Dnf) -> _Dnf:
    """The alternatives without repeats (the same literals in another order are a repeat)."""
    seen: set[frozenset] = set()
    out: _Dnf = []
    for conj in alternatives:
        key = frozenset(conj.keys)
        if key not in seen:
            seen.add(key)
            out.append(conj)
    return out


class _Compiler:
    def __init__(self, info: SceneInfo, domain: Domain, path: str | None, source: str) -> None:
        self.info = info
        self.domain = domain
        self.path = path
        self.source = source
        self.index = {name: i for i, name in enumerate(info.names)}
        self.diagnostics: list[Diagnostic] = []
        self.noted: set[str] = set()
        self.contradictions: list[tuple[Literal, Literal]] = []
        self.empty: list[Quantified] = []
        self.atoms = 0

    def fail(self, span: Span | None, message: str) -> GoalError:
        return GoalError(self.path, self.source, span, message)

    def tell(self, span: Span | None, message: str, severity: str = "warning") -> None:
        self.diagnostics.append(
            Diagnostic(self.path or "<string>", span, message, self.source, severity))

    # -- names, types and argument counts, before anything is expanded ----------------

    def check(self, f: Formula, scope: dict[str, str]) -> None:
        if isinstance(f, Atom):
            self.check_atom(f, scope)
        elif isinstance(f, (And, Or)):
            for part in f.parts:
                self.check(part, scope)
        elif isinstance(f, Not):
            self.check(f.body, scope)
        else:
            self.check_type(f)
            self.check(f.body, {**scope, f.var: f.type})

    def check_atom(self, atom: Atom, scope: dict[str, str]) -> None:
        problem = atom_problem(atom, self.domain, "relation")
        if problem:
            raise self.fail(*problem)
        for arg in atom.args:
            if isinstance(arg, Var) and arg.name not in scope:
                raise self.fail(arg.span, f"variable ?{arg.name} is not bound here; expected "
                                f"it inside a forall or exists over ?{arg.name}.")
            if isinstance(arg, Const):
                self.check_name(arg)
        for i, arg in enumerate(atom.args):
            if any(type(arg) is type(b) and arg.name == b.name for b in atom.args[:i]):
                what = "the variable " if isinstance(arg, Var) else ""
                raise self.fail(atom.span, f"'{_spell(atom)}' relates {what}{arg.name} to "
                                f"itself; expected two different objects.")
        needs = self.domain.quantified_types(atom.predicate) - {ROOT_TYPE}
        if needs and self.info.types is None:
            raise self.fail(atom.span, f"'{atom.predicate}' ranges over {word_list(sorted(needs))} "
                            f"segments, but the scene has no 'kind' key to tell which those "
                            f"are; pass the predicted movability (movable=...).")

    def check_name(self, arg: Const) -> None:
        if arg.name not in self.index:
            names = list(self.info.names)
            listed = ", ".join(names[:_LISTED_NAMES])
            if len(names) > _LISTED_NAMES:
                listed += f" and {len(names) - _LISTED_NAMES} more"
            hint = _underscore_hint(arg.name, names) or suggestion(arg.name, names)
            raise self.fail(arg.span, f"unknown object '{arg.name}'{hint}; the scene has "
                            f"{listed}.")
        if not self.info.observed[self.index[arg.name]] and arg.name not in self.noted:
            self.noted.add(arg.name)
            self.tell(arg.span, f"'{arg.name}' is in the scene but not observed in this view; "
                      f"the goal uses what is remembered of it.", "note")

    def check_type(self, q: Quantified) -> None:
        if q.type not in self.domain.types:
            known = list(self.domain.types)
            hint = suggestion(q.type, known) or f"; the domain has {word_list(known)}"
            raise self.fail(q.span, f"unknown type '{q.type}'{hint}.")
        if q.type != ROOT_TYPE and self.info.types is None:
            raise self.fail(q.span, f"'{_header(q)}' needs to know which segments are "
                            f"{q.type}, but the scene has no 'kind' key; pass the "
                            f"predicted movability (movable=...).")

    # -- PDDL problem files and case-insensitive names ----------------------------------

    def fold(self, f: Formula) -> Formula:
        return fold_case(f, self.info.names, self.domain.predicates(), self.domain.types)

    def problem_formula(self, problem: Problem, section: str) -> Formula:
        """The problem's goal or initial facts, once its domain and objects check out."""
        if problem.domain is not None and problem.domain.casefold() != self.domain.name.casefold():
            where = f" ({self.domain.path})" if self.domain.path else ""
            raise self.fail(problem.domain_span, f"the problem is for domain "
                            f"'{problem.domain}', but the goal is read with domain "
                            f"'{self.domain.name}'{where}; expected (:domain "
                            f"{self.domain.name}) or that domain's own file.")
        formula = self.fold(problem.init_formula() if section == "init"
                            else problem.goal_formula())
        if problem.objects is not None:
            declared = self.check_objects(problem.objects)
            self.check_declared(formula, declared)
        return formula

    def check_objects(self, objects: tuple[DeclaredObject, ...]) -> set[str]:
        """Each ``:objects`` entry is a scene segment of the type it is declared with."""
        declared: dict[str, Span | None] = {}
        for obj in objects:
            name = fold_name(obj.name, self.info.names)
            self.check_name(Const(name, obj.span))
            if name in declared:
                first = declared[name]
                where = f" (first on line {first.line})" if first else ""
                raise self.fail(obj.span, f"'{obj.name}' is declared twice in :objects{where}; "
                                f"expected each object once.")
            declared[name] = obj.span
            if obj.type is not None:
                self.check_declared_type(obj, name)
        return set(declared)

    def check_declared_type(self, obj: DeclaredObject, name: str) -> None:
        t = fold_type_name(obj.type, self.domain.types)
        if t not in self.domain.types:
            known = list(self.domain.types)
            hint = suggestion(t, known) or f"; the domain has {word_list(known)}"
            raise self.fail(obj.type_span, f"unknown type '{obj.type}'{hint}.")
        types = self.info.types
        if types is None or not (t in BUILTIN_TYPES or self.info.specific):
            return  # the scene does not say; the goal's own checks still apply
        segment_types = types[self.index[name]]
        if t not in segment_types:
            actual = max(segment_types, key=lambda x: len(self.domain.ancestors(x)))
            raise self.fail(obj.type_span, f"the problem declares {name} a {t}, but in the "
                            f"scene it is {actual}; expected '{name} - {actual}'.")

    def check_declared(self, f: Formula, declared: set[str]) -> None:
        """With an ``:objects`` section, the problem names only the objects it declares."""
        stack = [f]
        while stack:
            node = stack.pop()
            if isinstance(node, Atom):
                for arg in node.args:
                    if isinstance(arg, Const) and arg.name in self.index \
                            and arg.name not in declared:
                        raise self.fail(arg.span, f"'{arg.name}' is not declared in the "
                                        f"problem's (:objects ...); expected it listed there.")
            elif isinstance(node, (And, Or)):
                stack.extend(node.parts)
            else:
                stack.append(node.body)

    # -- expansion into disjunctive normal form ---------------------------------------

    def dnf(self, f: Formula, env: dict[str, int], positive: bool) -> _Dnf:
        """``f`` (negated unless ``positive``) as alternatives of literal conjunctions."""
        if isinstance(f, Atom):
            return [self.literal(f, env, positive)]
        if isinstance(f, Not):
            return self.dnf(f.body, env, not positive)
        if isinstance(f, Quantified):
            return self.quantified(f, env, positive)
        parts = (self.dnf(p, env, positive) for p in f.parts)
        return self.product(parts) if isinstance(f, And) == positive else self.union(parts)

    def literal(self, atom: Atom, env: dict[str, int], positive: bool) -> _Conj:
        self.atoms += 1
        if self.atoms > MAX_ATOMS:
            raise self.fail(atom.span, f"the goal expands to more than {MAX_ATOMS} literals; "
                            f"expected quantifiers over fewer segments.")
        args = tuple(self.resolve(a, env) for a in atom.args)
        self.check_arg_types(atom, args)
        names = ", ".join(self.info.names[i] for i in args)
        text = f"{'' if positive else 'not '}{atom.predicate}({names})"
        lit = Literal(atom.predicate, args, positive, text, atom.span)
        conj = _Conj()
        conj.lits.append(lit)
        conj.keys[_key(lit)] = lit
        return conj

    def resolve(self, term: Term, env: dict[str, int]) -> int:
        return self.index[term.name] if isinstance(term, Const) else env[term.name]

    def check_arg_types(self, atom: Atom, args: tuple[int, ...]) -> None:
        """A derived predicate's typed parameters, where the scene says the types."""
        types = self.info.types
        if types is None:
            return
        for k, (t, i) in enumerate(zip(self.domain.param_types(atom.predicate), args, strict=True)):
            if t == ROOT_TYPE or (t not in BUILTIN_TYPES and not self.info.specific):
                continue
            if t not in types[i]:
                actual = max(types[i], key=lambda x: len(self.domain.ancestors(x)))
                raise self.fail(atom.span, f"'{atom.predicate}' expects a {t} as argument "
                                f"{k + 1}, but {self.info.names[i]} is {actual}.")

    def quantified(self, q: Quantified, env: dict[str, int], positive: bool) -> _Dnf:
        candidates = members(q.type, self.info.types, len(self.info.names))
        if not candidates and all(q is not e for e in self.empty):
            self.empty.append(q)
            why = "" if self.info.specific or q.type in BUILTIN_TYPES else \
                " (the scene has no 'types' key)"
            outcome = "always holds" if q.kind == "forall" else "never holds"
            self.tell(q.span, f"'{_header(q)}' ranges over no segment of this scene{why}, "
                      f"so it {outcome}.")
        chosen = bindings(q, candidates, lambda t: self.index[t.name] if isinstance(t, Const)
                          else env.get(t.name))
        parts = (self.dnf(q.body, {**env, q.var: i}, positive) for i in chosen)
        return self.product(parts) if (q.kind == "forall") == positive else self.union(parts)

    def product(self, parts) -> _Dnf:
        acc = [_Conj()]
        for part in parts:
            if len(part) == 1:  # the common case: extend every alternative in place
                acc = [a for a in acc if not self.clash(a.merge(part[0]))]
                acc = _distinct(acc) if len(acc) > 1 else acc
                continue
            step = []
            for a in acc:
                for b in part:
                    c = a.copy()
                    if not self.clash(c.merge(b)):
                        step.append(c)
                self.check_size(len(step))
            acc = _distinct(step)
        return acc

    def union(self, parts) -> _Dnf:
        out: _Dnf = []
        for part in parts:
            out.extend(part)
            self.check_size(len(out))
        return _distinct(out)

    def clash(self, pair: tuple[Literal, Literal] | None) -> bool:
        if pair is None:
            return False
        self.contradictions.append(pair)
        return True

    def check_size(self, count: int) -> None:
        if count > MAX_DISJUNCTS:
            raise self.fail(None, f"the goal expands to more than {MAX_DISJUNCTS} alternatives; "
                            f"expected fewer 'or's under quantifiers.")

    # -- the whole goal ---------------------------------------------------------------

    def compile(self, formula: Formula) -> Goal:
        self.check(formula, {})
        alternatives = self.dnf(formula, {}, True)
        if any(not conj.lits for conj in alternatives):
            span = self.empty[0].span if self.empty else formula.span
            why = (f"'{_header(self.empty[0])}' ranges over no segment" if self.empty
                   else "no literal is left once its quantifiers are expanded")
            raise self.fail(span, f"the goal always holds in this scene ({why}); expected "
                            f"something for the planner to achieve.")
        if not alternatives:
            if self.contradictions:
                first, second = self.contradictions[0]
                where = f" (line {first.span.line})" if first.span else ""
                raise self.fail(second.span, f"the goal can never hold: it requires both "
                                f"'{first.text}'{where} and '{second.text}'.")
            span = self.empty[0].span if self.empty else formula.span
            why = (f"'{_header(self.empty[0])}' ranges over no segment" if self.empty
                   else "it has no alternative left")
            raise self.fail(span, f"the goal can never hold in this scene ({why}).")
        for first, second in dict.fromkeys(self.contradictions):
            self.tell(second.span, f"an alternative that requires both '{first.text}' and "
                      f"'{second.text}' can never hold; it was dropped.")
        return Goal(tuple(tuple(c.lits) for c in alternatives), self.info.names,
                    self.info.types, self.path, self.source, tuple(self.diagnostics))


def _spell(atom: Atom) -> str:
    return f"{atom.predicate}({', '.join(a.name for a in atom.args)})"


def _header(q: Quantified) -> str:
    return f"{q.kind} {q.var} in {q.type}"


def _underscore_hint(name: str, names: list[str]) -> str:
    """For PDDL's ``shelf-top``: the scene's ``shelf_top``, which no suggestion may rank first."""
    if "-" not in name:
        return ""
    spelled = name.replace("-", "_")
    match = next((n for n in names if n == spelled), None) or next(
        (n for n in names if n.casefold() == spelled.casefold()), None)
    if match is None:
        return ""
    return f" (did you mean '{match}'? scene names have '_' where PDDL names often have '-')"


def compile_goal(
    goal: str | Formula,
    scene: Scene | SceneInfo,
    domain: Domain | None = None,
    *,
    movable: np.ndarray | None = None,
    path: str | None = None,
    section: str = "goal",
) -> Goal:
    """The ground goal that ``goal`` (text or a parsed formula) states about ``scene``.

    ``movable`` is the model's movability prediction, used only when the scene
    has no ``kind`` key (see :func:`scene_info`).  ``section`` picks what a PDDL
    problem file compiles to: its ``:goal`` or its ``:init`` facts (one
    conjunction); it does not apply to other goal text.
    """
    if section not in SECTIONS:
        raise ValueError(f"section must be one of {SECTIONS}, not {section!r}")
    domain = domain or default_domain()
    if isinstance(scene, SceneInfo):
        if movable is not None:
            raise ValueError("movable applies to a Scene; a SceneInfo already has its types")
        info = scene
    else:
        info = scene_info(scene, domain, movable)
    source = goal if isinstance(goal, str) else ""
    compiler = _Compiler(info, domain, path, source)
    if not isinstance(goal, str):
        return compiler.compile(goal)
    syntax = goal_syntax(goal)
    if syntax == "problem":
        return compiler.compile(compiler.problem_formula(parse_problem(goal, path), section))
    formula = parse_goal(goal, path)
    return compiler.compile(compiler.fold(formula) if syntax == "sexpr" else formula)


def load_goal(
    path: str | os.PathLike,
    scene: Scene | SceneInfo,
    domain: Domain | None = None,
    *,
    movable: np.ndarray | None = None,
    section: str = "goal",
) -> Goal:
    """Read a goal file and compile it against ``scene`` (``section``: see :func:`compile_goal`)."""
    text = read_source(path, GoalError, "goal")
    return compile_goal(text, scene, domain, movable=movable, path=str(path), section=section)
