"""How deep, how many nodes and how long a search may go, and which limit stopped it.

A fixed depth of 4 puts every longer plan out of reach, and a fixed node and
time budget is either too small for a long goal or wasteful for a short one.
So the budget follows the goal unless the user sets it: a plan needs at
least one step per goal literal that does not hold yet (in the disjunct with
the fewest), plus slack for clearing what is in the way, and nodes and
seconds grow with that depth.  When no plan is found the search says which
limit it hit and how far it got, so that the user knows what to raise.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import numpy as np

from neurosym.lang.domain import Domain
from neurosym.lang.goal import Goal

#: Shallowest default depth (every goal gets at least this many steps).
MIN_DEPTH = 4
#: Steps beyond the unmet literals: objects in the way, a push before a placement.
DEPTH_SLACK = 2
#: Expansions per step of depth, and the fewest a default budget has.
NODES_PER_STEP, MIN_NODES = 60, 200
#: Seconds per step of depth, and the fewest a default budget has.
SECONDS_PER_STEP, MIN_SECONDS = 2.5, 10.0


@dataclass(frozen=True)
class Budget:
    """The limits one search runs under."""

    depth: int
    nodes: int
    seconds: float

    def as_json(self) -> dict:
        return {"max_depth": self.depth, "max_nodes": self.nodes, "time_limit": self.seconds}


def unmet_literals(goal: Goal, literal_probs: np.ndarray, threshold: float) -> int:
    """Fewest literals below ``threshold`` in any disjunct, for (L,) literal probabilities."""
    probs = np.asarray(literal_probs, np.float64)
    return min(int(np.sum(probs[list(d)] < threshold)) for d in goal.disjunct_indices)


def fewest_moves(
    goal: Goal,
    literal_probs: np.ndarray,
    threshold: float,
    movable: np.ndarray,
    domain: Domain,
    cap: int,
) -> int:
    """Fewest objects a plan must move for some disjunct to hold, counted up to ``cap``.

    A literal that does not hold yet and depends on its arguments only
    (:meth:`Domain.on_arguments_only`) changes only when one of its objects
    (``movable`` (S,)) moves, so the objects a plan moves must meet every such
    literal of the disjunct; any other (``clear``, say) may change when
    anything moves and asks for one move.  A plan no longer than this has no
    step to spare, and the search skips replaying it without each step.  A
    push that shoves a second object moves two with one step: that plan is
    then taken as it is.  0 when no disjunct can be met by moving objects.
    """
    probs = np.asarray(literal_probs, np.float64)
    best = None
    for cols in goal.disjunct_indices:
        unmet = [goal.literals[c] for c in cols if probs[c] < threshold]
        base = [lit for lit in unmet if domain.on_arguments_only(lit.predicate)]
        meets = [frozenset(a for a in lit.args if movable[a]) for lit in base]
        if any(not m for m in meets):
            continue
        n = _fewest_hitting(meets, len(unmet) > len(base), cap)
        best = n if best is None else min(best, n)
    return best or 0


def _fewest_hitting(sets: list[frozenset], any_move: bool, cap: int) -> int:
    """Size of the smallest set meeting every one of ``sets`` (nonempty if ``any_move``),
    or ``cap`` where none smaller than it does."""
    if not sets:
        return min(int(any_move), cap)
    objects = sorted(set().union(*sets))
    for size in range(1, cap):
        for chosen in combinations(objects, size):
            if all(m.intersection(chosen) for m in sets):
                return size
    return cap


def resolve_budget(
    depth: int | None, nodes: int | None, seconds: float | None, unmet: int
) -> Budget:
    """The budget: what the user set, the rest following the goal's ``unmet`` literals."""
    d = depth if depth is not None else max(MIN_DEPTH, unmet + DEPTH_SLACK)
    n = nodes if nodes is not None else max(MIN_NODES, NODES_PER_STEP * d)
    t = seconds if seconds is not None else max(MIN_SECONDS, SECONDS_PER_STEP * d)
    return Budget(d, n, float(t))


@dataclass(frozen=True)
class Exhausted:
    """Which limit a search that found no plan hit, with how far it got.

    ``reason`` is ``time``, ``nodes``, ``depth`` (every open node at the depth
    limit) or ``exhausted`` (no open node left at all).
    """

    reason: str
    budget: Budget
    seconds: float
    expanded: int
    at_depth_limit: int = 0

    def message(self) -> str:
        b = self.budget
        if self.reason == "time":
            return (
                f"the time limit of {b.seconds:g} s ran out ({self.seconds:.2f} s, "
                f"{self.expanded} of {b.nodes} expansions used); raise --time-limit"
            )
        if self.reason == "nodes":
            return (
                f"all {b.nodes} expansions were used (in {self.seconds:.2f} of {b.seconds:g} s); "
                "raise --max-nodes"
            )
        if self.reason == "depth":
            return (
                f"every open node reached the depth limit of {b.depth} steps "
                f"({self.at_depth_limit} nodes there, {self.expanded} expansions); "
                "raise --max-depth"
            )
        return (
            f"no open node was left after {self.expanded} expansions: every choice the "
            "domain allows was tried without reaching the goal"
        )

    def as_json(self) -> dict:
        return {
            "reason": self.reason,
            "message": self.message(),
            "seconds": round(self.seconds, 4),
            "expanded": self.expanded,
            **self.budget.as_json(),
        }
