"""Which segments a quantifier ranges over, the same for goals and derived predicates.

No relation relates a segment to itself, so a binding that would make an atom
name one segment twice (``on(x, a)`` with ``x = a``) is skipped rather than
kept as a literal that can never hold: ``forall x in movable: not contact(x, a)``
means every *other* movable segment.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from neurosym.lang.domain import ROOT_TYPE
from neurosym.lang.formula import And, Atom, Formula, Not, Or, Quantified, Term, Var


def members(type_name: str, types: Sequence[frozenset[str]] | None, count: int) -> list[int]:
    """Indices of the segments of ``type_name`` or a subtype (all of them for ``segment``).

    ``types`` holds each segment's type and its ancestors; callers make sure it
    is known for any type but ``segment``.
    """
    if type_name == ROOT_TYPE:
        return list(range(count))
    if types is None:
        raise ValueError(f"segment types are unknown, so '{type_name}' has no members")
    return [i for i, ts in enumerate(types) if type_name in ts]


def bindings(
    q: Quantified, candidates: Sequence[int], resolve: Callable[[Term], int | None]
) -> list[int]:
    """``candidates`` less the segments an atom of the body already names beside ``q.var``.

    ``resolve`` gives the segment of a constant or an already bound variable,
    None for one bound further in.
    """
    taken = {resolve(t) for t in companions(q.body, q.var)}
    return [i for i in candidates if i not in taken]


def companions(body: Formula, var: str) -> list[Term]:
    """The terms that share an atom with ``var`` in ``body``: a binding of ``var`` to
    any of them is skipped.  Variables bound further in are not among them."""
    found: dict[Term, None] = {}
    stack: list[tuple[Formula, frozenset[str]]] = [(body, frozenset())]
    while stack:
        f, hidden = stack.pop()  # hidden: bound further in, so not the outer meaning
        if isinstance(f, Atom):
            if not any(isinstance(a, Var) and a.name == var for a in f.args):
                continue
            for a in f.args:
                if not (isinstance(a, Var) and (a.name == var or a.name in hidden)):
                    found[a] = None
        elif isinstance(f, (And, Or)):
            stack.extend((p, hidden) for p in f.parts)
        elif isinstance(f, Not):
            stack.append((f.body, hidden))
        elif isinstance(f, Quantified) and f.var != var:  # a rebinding of var hides it
            stack.append((f.body, hidden | {f.var}))
    return list(found)
