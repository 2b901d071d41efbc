"""The discrete half of an action: which skill, on which object, onto which support.

Choices come from the domain (a skill's arguments and their types) and the
predicted state (only segments predicted movable are acted on); a skill's
symbolic precondition, grounded for the choice and evaluated on the
predicted relations, prunes the rest before any parameter is sampled.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from neurosym.grounding import literal_probabilities
from neurosym.lang.domain import Domain, Skill
from neurosym.lang.formula import Atom, Const, Formula, Not, Quantified, Term, Var
from neurosym.lang.goal import Goal, compile_goal
from neurosym.scene import Scene


@dataclass(frozen=True)
class Choice:
    skill: str
    target: int
    support: int  # -1 for skills without a support argument


def _substitute(formula: Formula, binding: dict[str, str]) -> Formula:
    """The formula with the skill's argument variables replaced by segment names."""

    def term(t: Term) -> Term:
        if isinstance(t, Var) and t.name in binding:
            return Const(binding[t.name], t.span)
        return t

    if isinstance(formula, Atom):
        return Atom(formula.predicate, tuple(term(a) for a in formula.args), formula.span)
    if isinstance(formula, Not):
        return Not(_substitute(formula.body, binding), formula.span)
    if isinstance(formula, Quantified):
        inner = {k: v for k, v in binding.items() if k != formula.var}
        return Quantified(
            formula.kind, formula.var, formula.type, _substitute(formula.body, inner), formula.span
        )
    parts = tuple(_substitute(p, binding) for p in formula.parts)
    return type(formula)(parts, formula.span)


class ChoiceGenerator:
    """Enumerates the allowed choices at a predicted state, caching grounded preconditions."""

    def __init__(self, scene: Scene, domain: Domain, movable: np.ndarray | None) -> None:
        self.scene, self.domain = scene, domain
        self.movable = movable
        self._preconditions: dict[Choice, Goal | None] = {}

    def _role(self, skill: Skill, role: str):
        return next((a for a in skill.arguments if a.role == role), None)

    def candidates(self, movable_probs: np.ndarray) -> list[Choice]:
        """All type-correct choices for predicted movability (precondition not applied)."""
        names = self.scene.names
        targets = [i for i in range(len(names)) if movable_probs[i] >= 0.5]
        out = []
        for skill_name in sorted(self.domain.skills):
            skill = self.domain.skills[skill_name]
            if self._role(skill, "support") is None:
                out += [Choice(skill_name, t, -1) for t in targets]
            else:
                out += [
                    Choice(skill_name, t, s) for t in targets for s in range(len(names)) if s != t
                ]
        return out

    def precondition(self, choice: Choice) -> Goal | None:
        if choice not in self._preconditions:
            skill = self.domain.skills[choice.skill]
            goal = None
            if skill.precondition is not None:
                binding = {}
                for arg in skill.arguments:
                    index = choice.target if arg.role == "object" else choice.support
                    binding[arg.var] = self.scene.names[index]
                formula = _substitute(skill.precondition, binding)
                goal = compile_goal(formula, self.scene, self.domain, movable=self.movable)
            self._preconditions[choice] = goal
        return self._preconditions[choice]

    def allowed(
        self, relations: np.ndarray, movable_probs: np.ndarray, threshold: float
    ) -> list[Choice]:
        """Choices whose grounded precondition holds with probability >= threshold."""
        kept = []
        for choice in self.candidates(movable_probs):
            goal = self.precondition(choice)
            if goal is not None:
                probs = np.asarray(
                    literal_probabilities(goal, self.domain, relations[None], movable_probs[None])
                )[0]
                best = max(
                    np.prod([probs[goal.literals.index(lit)] for lit in d]) for d in goal.disjuncts
                )
                if best < threshold:
                    continue
            kept.append(choice)
        return kept
