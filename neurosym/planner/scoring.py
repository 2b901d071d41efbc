"""From predicted relations to goal scores and heuristics.

Kept apart from the search so that every planner (best-first, CEM, random
shooting) scores states the same way.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from neurosym.grounding import literal_probabilities
from neurosym.lang.domain import Domain
from neurosym.lang.goal import Goal
from neurosym.planner.successor import Prediction

#: Probabilities are clipped here before taking logs, so one impossible literal
#: costs a finite amount and the heuristic still ranks partial progress.
PROBABILITY_FLOOR = 1e-4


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

    The score is the best disjunct's product of probabilities; the heuristic
    is the smallest sum of -log p over a disjunct's literals (the planner's
    estimate of remaining effort), and a state reaches the goal when every
    literal of some disjunct is at least ``threshold``.
    """
    order = {lit: i for i, lit in enumerate(goal.literals)}
    logp = np.log(np.clip(probs, PROBABILITY_FLOOR, 1.0))
    sums, reached = [], []
    for disjunct in goal.disjuncts:
        cols = [order[lit] for lit in disjunct]
        sums.append(logp[:, cols].sum(axis=1))
        reached.append(np.all(probs[:, cols] >= threshold, axis=1))
    best = np.max(np.stack(sums, axis=1), axis=1)
    return Scores(probs, np.exp(best), -best, np.any(np.stack(reached, axis=1), axis=1))
