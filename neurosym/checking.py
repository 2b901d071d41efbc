"""Evaluate a goal's literals on one scene: the engine of ``neurosym check`` and
:mod:`neurosym.testing`.

Grounding is either *geometric* (the definitions of docs/formats.md on the boxes of each
segment's points: exact, but blind to what the camera cannot see) or *model*
(the learned relational classifiers, which is what the planner believes).
Comparing the two on a scene is how a user unit-tests predicates.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from neurosym.errors import NeurosymError
from neurosym.grounding import goal_score, literal_probabilities
from neurosym.lang.domain import Domain
from neurosym.lang.goal import Goal
from neurosym.relations import relation_tensor
from neurosym.scene import Scene

GROUNDINGS = ("geometric", "model")
#: A literal holds when its probability is at least this.
HOLD_THRESHOLD = 0.5


@dataclass(frozen=True)
class LiteralResult:
    """One row of a check: the atom's value and whether the literal wanted it true."""

    literal: str
    value: float
    expected: bool
    passed: bool

    def as_json(self) -> dict:
        return {
            "literal": self.literal,
            "value": self.value,
            "expected": self.expected,
            "pass": self.passed,
        }


@dataclass(frozen=True)
class CheckResult:
    rows: tuple[LiteralResult, ...]
    holds: bool
    score: float


def geometric_probabilities(scene: Scene, domain: Domain) -> tuple[np.ndarray, np.ndarray]:
    """0/1 relation tensor (S, S, R) in the domain's order and movable (S,) from the scene."""
    movable = scene.movable()
    if movable is None:
        raise NeurosymError(
            f"{scene.path}: geometric grounding needs the scene's 'kind' key to know which "
            "segments are movable; add it, or use --grounding model."
        )
    rel = relation_tensor(scene.boxes(), relations=domain.relations)
    return rel.astype(np.float64), movable.astype(np.float64)


def check_goal(
    scene: Scene,
    goal: Goal,
    domain: Domain,
    grounding: str = "geometric",
    model_dir: str | None = None,
) -> CheckResult:
    """Evaluate every literal of ``goal``; the goal holds when some disjunct fully holds."""
    if grounding == "geometric":
        rel, movable = geometric_probabilities(scene, domain)
    elif grounding == "model":
        from neurosym.planner.latent import model_probabilities

        rel, movable = model_probabilities(scene, domain, model_dir)
    else:
        raise NeurosymError(f"unknown grounding {grounding!r}; expected one of {GROUNDINGS}.")
    probs = np.asarray(literal_probabilities(goal, domain, rel, movable), dtype=np.float64)
    rows = []
    for lit, p in zip(goal.literals, probs, strict=True):
        atom = float(p) if lit.positive else 1.0 - float(p)
        rows.append(LiteralResult(lit.text, atom, lit.positive, float(p) >= HOLD_THRESHOLD))
    score = float(goal_score(goal, probs))
    holds = any(
        all(rows[goal.literals.index(lit)].passed for lit in disjunct)
        for disjunct in goal.disjuncts
    )
    return CheckResult(tuple(rows), holds, score)


def format_table(result: CheckResult, probabilities: bool) -> str:
    """A plain-text table; ``probabilities`` shows values as numbers, else true/false."""
    width = max([len(r.literal) for r in result.rows] + [7])
    lines = [f"{'literal':<{width}}  {'value':>7}  {'expected':>8}  result"]
    for r in result.rows:
        value = f"{r.value:7.3f}" if probabilities else f"{str(r.value >= 0.5).lower():>7}"
        lines.append(
            f"{r.literal:<{width}}  {value}  {str(r.expected).lower():>8}  "
            f"{'pass' if r.passed else 'FAIL'}"
        )
    failed = sum(not r.passed for r in result.rows)
    verdict = "goal holds" if result.holds else "goal does not hold"
    lines.append(f"{len(result.rows) - failed} passed, {failed} failed: {verdict}")
    return "\n".join(lines)
