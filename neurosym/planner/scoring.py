"""From predicted relations to goal scores and heuristics.

Kept apart from the search so that every planner (best-first, CEM, random
shooting) scores states the same way.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from neurosym.grounding import goal_holds, literal_probabilities
from neurosym.lang.domain import Domain
from neurosym.lang.goal import Goal
from neurosym.planner.successor import Prediction

#: Probabilities are clipped here before taking logs (the score stays positive).
PROBABILITY_FLOOR = 1e-4
#: Most a single literal adds to the heuristic, in steps.
LITERAL_COST_CAP = 1.5


@dataclass(frozen=True)
class Scores:
    """Per state: literal probabilities (B, L), goal score, heuristic, goal reached."""

    literals: np.ndarray
    score: np.ndarray
    heuristic: np.ndarray
    reached: np.ndarray


def score_prediction(goal: Goal, domain: Domain, pred: Prediction, threshold: float) -> Scores:
    probs = np.asarray(
        literal_probabilities(goal, domain, pred.relations, pred.movable), dtype=np.float64
    )
    return score_literals(goal, probs, threshold)


def score_literals(goal: Goal, probs: np.ndarray, threshold: float) -> Scores:
    """Score (B, L) literal probabilities by the goal's best disjunct.

    The score is the best disjunct's product of probabilities.  The heuristic
    estimates remaining steps: a literal costs ``-log2 p`` capped at
    :data:`LITERAL_COST_CAP` (1 at p = 0.5, near 0 when it surely holds), so it
    is on the scale of the step cost and still ranks partial progress; the
    smallest sum over a disjunct counts.  A state reaches the goal when every
    literal of some disjunct is at least ``threshold``.
    """
    clipped = np.clip(probs, PROBABILITY_FLOOR, 1.0)
    logp = np.log(clipped)
    cost = np.minimum(-np.log2(clipped), LITERAL_COST_CAP)
    sums, costs = [], []
    for cols in goal.disjunct_indices:
        cols = list(cols)
        sums.append(logp[:, cols].sum(axis=1))
        costs.append(cost[:, cols].sum(axis=1))
    best = np.max(np.stack(sums, axis=1), axis=1)
    h = np.min(np.stack(costs, axis=1), axis=1)
    return Scores(probs, np.exp(best), h, np.asarray(goal_holds(goal, probs, threshold)))
