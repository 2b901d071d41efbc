"""The discrete half of an action: which skill, on which object, onto which support.

Choices come from the domain (a skill's arguments and their types) and the
predicted state (only segments predicted movable are acted on); a skill's
symbolic precondition, grounded for the choice and evaluated on the
predicted relations, prunes the rest before any parameter is sampled.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from neurosym.grounding import BELIEF, Expr, evaluate, ground_formula
from neurosym.lang.domain import Domain, Skill
from neurosym.lang.formula import Atom, Formula, Not, Quantified, Var
from neurosym.lang.goal import Goal
from neurosym.planner.containers import frames
from neurosym.relations import RELATIONS, relation_tensor
from neurosym.scene import Scene


@dataclass(frozen=True)
class Choice:
    skill: str
    target: int
    support: int  # -1 for skills without a support argument


def _variables(formula: Formula) -> set[str]:
    if isinstance(formula, Atom):
        return {a.name for a in formula.args if isinstance(a, Var)}
    if isinstance(formula, Not | Quantified):
        return _variables(formula.body)
    return set().union(*(_variables(p) for p in formula.parts))


#: Predicates that say where an object goes: placing it elsewhere does not serve them.
PLACEMENTS = ("on", "inside")


def _stacked(scene: Scene) -> set[int]:
    """Objects that rest on another object in the observation: they may have to make way."""
    movable = scene.movable()
    if movable is None:
        return set(range(scene.num_segments))  # unknown: restrict nothing
    rel = relation_tensor(scene.boxes())
    on = rel[:, :, RELATIONS.index("above")] & rel[:, :, RELATIONS.index("contact")]
    return {int(o) for o in np.flatnonzero((on & movable[None, :]).any(axis=1))}


def _destinations(goal: Goal, stacked: set[int]) -> dict[int, list[int]]:
    """Objects whose only goal is where they go, with the supports the goal names.

    An object the goal mentions only as ``on(o, s)`` / ``inside(o, s)`` (in
    positive literals, as the first argument) is placed only onto those ``s``;
    every other object (a reference of a relation, one in a negated literal,
    one stacked on another object, which may have to make way first) may go
    onto any support.
    """
    named: dict[int, set[int]] = {}
    free: set[int] = set(stacked)
    for lit in goal.literals:
        for position, a in enumerate(lit.args):
            placing = lit.positive and position == 0 and lit.predicate in PLACEMENTS
            if placing and len(lit.args) == 2:
                named.setdefault(a, set()).add(lit.args[1])
            else:
                free.add(a)
    return {o: sorted(s) for o, s in named.items() if o not in free}


class ChoiceGenerator:
    """Enumerates the allowed choices at a predicted state, caching grounded preconditions."""

    def __init__(self, scene: Scene, domain: Domain, goal: Goal) -> None:
        self.scene, self.domain, self.goal = scene, domain, goal
        self._preconditions: dict[Choice, Expr | None] = {}
        # A segment without points has no extent to aim at or to move: acting on it
        # needs the object memory to put its remembered points back into the scene.
        self.present = scene.observed
        # Nothing is put on a frame: its box top is the top of its side walls.
        self.topless = frames(scene, domain)
        # An object carries another only where the goal relates the two: a stack on
        # a can the goal does not ask for is a fragile detour, not a plan.
        self.goal_pairs = {lit.args for lit in goal.literals if len(lit.args) == 2}
        self.destinations = _destinations(goal, _stacked(scene))

    def _role(self, skill: Skill, role: str):
        return next((a for a in skill.arguments if a.role == role), None)

    def candidates(self, movable_probs: np.ndarray, focus: set[int] | None = None) -> list[Choice]:
        """All type-correct choices for predicted movability (precondition not applied).

        ``focus`` restricts the objects acted on (the planner passes the goal's
        objects and what rests on or against them).
        """
        names = self.scene.names
        targets = [i for i in range(len(names)) if movable_probs[i] >= BELIEF and self.present[i]]
        supports = [s for s in range(len(names)) if self.present[s] and not self.topless[s]]
        if focus is not None:
            targets = [i for i in targets if i in focus]
        out = []
        for skill_name in sorted(self.domain.skills):
            skill = self.domain.skills[skill_name]
            if self._role(skill, "support") is None:
                out += [Choice(skill_name, t, -1) for t in targets]
            else:
                out += [
                    Choice(skill_name, t, s)
                    for t in targets
                    for s in self.destinations.get(t, supports)
                    if s in supports
                    and s != t
                    and (movable_probs[s] < BELIEF or (t, s) in self.goal_pairs)
                ]
        return out

    def precondition(self, choice: Choice) -> Expr | None:
        """The skill's precondition grounded for the choice's segments (cached)."""
        if choice not in self._preconditions:
            skill = self.domain.skills[choice.skill]
            expr = None
            if skill.precondition is not None:
                env = {}
                for arg in skill.arguments:
                    index = choice.target if arg.role == "object" else choice.support
                    if index >= 0:
                        env[arg.var] = index
                expr = ground_formula(skill.precondition, env, self.goal, self.domain)
            self._preconditions[choice] = expr
        return self._preconditions[choice]

    def precondition_probability(
        self, choice: Choice, relations: np.ndarray, movable_probs: np.ndarray
    ) -> np.ndarray:
        """(B,) probability that the choice's precondition holds in each of B states."""
        expr = self.precondition(choice)
        if expr is None:
            return np.ones(len(relations))
        value = evaluate(expr, relations, movable_probs)
        return np.broadcast_to(np.asarray(value, dtype=np.float64), (len(relations),))

    def allowed(
        self,
        relations: np.ndarray,
        movable_probs: np.ndarray,
        threshold: float,
        focus: set[int] | None = None,
    ) -> list[Choice]:
        """Choices whose grounded precondition holds with probability >= threshold."""
        return [
            c
            for c in self.candidates(movable_probs, focus)
            if self.precondition_probability(c, relations[None], movable_probs[None])[0]
            >= threshold
        ]

    def ready(self, target: int, relations: np.ndarray, movable_probs: np.ndarray) -> np.ndarray:
        """(B,) probability that some skill may act on ``target`` now.

        Skills whose precondition depends on their support are left out: this
        is the planner's cheap test of whether an object must first be cleared.
        """
        best = np.zeros(len(relations))
        for name in sorted(self.domain.skills):
            skill = self.domain.skills[name]
            support = skill.support
            if support is not None and skill.precondition is not None:
                if support.var in _variables(skill.precondition):
                    continue
            p = self.precondition_probability(Choice(name, target, -1), relations, movable_probs)
            best = np.maximum(best, p)
        return best
