"""Formulas and compiled goals back to goal-file text.

The output parses back to the same thing (a property test checks it), so a
goal can be shown to the user, stored in a plan file and read again.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from neurosym.lang.formula import And, Atom, Formula, Not, Or, Var

if TYPE_CHECKING:
    from neurosym.lang.goal_compile import Goal

# DSL binding strength, loosest first; an operand looser than its context gets parentheses.
_TOP, _OR, _AND, _NOT = range(4)


def format_formula(formula: Formula, sexpr: bool = False) -> str:
    """One line of goal text: the DSL, or PDDL-style s-expressions with ``sexpr``.

    An ``and``/``or`` without parts has only the s-expression spelling.
    """
    return _sexpr(formula) if sexpr else _dsl(formula, _TOP)


def format_goal(goal: Goal) -> str:
    """The compiled goal as DSL text, one literal per line when it has no alternatives.

    Quantifiers are already expanded, so this lists exactly the literals the
    planner scores; several disjuncts come out as ``... or ...`` lines.
    """
    if len(goal.disjuncts) == 1:
        return "\n".join(lit.text for lit in goal.disjuncts[0]) + "\n"
    lines = [" and ".join(lit.text for lit in d) for d in goal.disjuncts]
    return "\n".join([lines[0]] + [f"or {line}" for line in lines[1:]]) + "\n"


def _args(atom: Atom, sigil: str) -> list[str]:
    return [(sigil if isinstance(a, Var) else "") + a.name for a in atom.args]


def _dsl(f: Formula, context: int) -> str:
    if isinstance(f, Atom):
        return f"{f.predicate}({', '.join(_args(f, ''))})"
    if isinstance(f, Not):
        return f"not {_dsl(f.body, _NOT)}"
    if isinstance(f, (And, Or)):
        if not f.parts:
            raise ValueError("an empty and/or has no DSL spelling; use sexpr=True")
        level, word = (_AND, " and ") if isinstance(f, And) else (_OR, " or ")
        text = word.join(_dsl(p, level) for p in f.parts)
        return f"({text})" if context > level else text
    text = f"{f.kind} {f.var} in {f.type}: {_dsl(f.body, _TOP)}"
    # The body runs to the end of the line, so anywhere but the top it needs closing.
    return text if context == _TOP else f"({text})"


def _sexpr(f: Formula) -> str:
    if isinstance(f, Atom):
        return f"({' '.join([f.predicate, *_args(f, '?')])})"
    if isinstance(f, Not):
        return f"(not {_sexpr(f.body)})"
    if isinstance(f, (And, Or)):
        word = "and" if isinstance(f, And) else "or"
        return f"({' '.join([word, *map(_sexpr, f.parts)])})"
    return f"({f.kind} (?{f.var} - {f.type}) {_sexpr(f.body)})"
