"""Known steps replayed through the successor: do they still reach the goal?

A plan is a path the search found once, on one view.  Two callers ask again
whether a given list of steps works: the search, when it shortens a plan by
leaving a step out (:meth:`neurosym.planner.search.BestFirstSearch._shorten`),
and a closed loop, which keeps the rest of its plan after a step that worked as
long as the new view still predicts that rest to reach the goal
(:func:`still_reaches`).  A replayed step must be allowed (its precondition
predicted to hold, at the goal threshold) and workable (the geometry layer's
verdict); the last state must reach the goal.  Every plan of a batch goes
through the successor together, one batched call per skill and depth.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from neurosym.lang.domain import Domain
from neurosym.lang.goal import Goal
from neurosym.plan import PlanStep
from neurosym.planner.actions import Action, ActionBatch, as_action
from neurosym.planner.avoid import Avoid
from neurosym.planner.choices import Choice, ChoiceGenerator
from neurosym.planner.scoring import score_prediction
from neurosym.planner.successor import Prediction, Successor
from neurosym.scene import Scene


def reaching(
    successor: Successor,
    choices: ChoiceGenerator,
    root: Prediction,
    plans: Sequence[Sequence[Action]],
    threshold: float,
) -> np.ndarray:
    """(P,) which plans, all of one length, replayed from ``root`` reach the goal."""
    lengths = {len(p) for p in plans}
    if len(lengths) != 1:
        raise ValueError(f"plans of one length are replayed together, got lengths {lengths}")
    depth_count = lengths.pop()
    goal, domain = choices.goal, choices.domain
    pred, rows = root, np.zeros(len(plans), int)
    alive = np.ones(len(plans), bool)
    for depth in range(depth_count):
        for c in np.flatnonzero(alive):
            a = plans[c][depth]
            allowed = choices.precondition_probability(
                Choice(a.skill, a.target, a.support),
                pred.relations[rows[c]][None],
                pred.movable[rows[c]][None],
            )
            alive[c] = allowed[0] >= threshold
        children, offset = [], 0
        for skill in sorted({plans[c][depth].skill for c in np.flatnonzero(alive)}):
            group = [c for c in np.flatnonzero(alive) if plans[c][depth].skill == skill]
            batch = ActionBatch.concat([ActionBatch.of(plans[c][depth]) for c in group])
            children.append(successor.successors(pred, rows[group], batch))
            rows[group] = offset + np.arange(len(group))
            offset += len(group)
        if not children:
            return alive
        pred = Prediction.concat(children)
        alive &= pred.valid[np.minimum(rows, len(pred) - 1)]
    reached = score_prediction(goal, domain, pred, threshold).reached
    return alive & reached[np.minimum(rows, len(pred) - 1)]


def still_reaches(
    successor: Successor,
    scene: Scene,
    goal: Goal,
    domain: Domain,
    steps: Sequence[PlanStep],
    threshold: float,
    avoid: Avoid | None = None,
    root: Prediction | None = None,
) -> bool:
    """Whether ``steps``, replayed on ``scene`` (a new view), are predicted to reach ``goal``.

    A step naming a segment the scene lacks cannot be replayed, and a first
    step of ``avoid`` (one a closed loop tried from here before) is turned
    down at the root as the search turns it down.  ``root`` is the
    successor's reading of ``scene`` where the caller has one.
    """
    actions = [as_action(s, scene, domain) for s in steps]
    if not actions or any(a is None for a in actions):
        return False
    root = replace(root if root is not None else successor.initial(scene), avoid=avoid)
    choices = ChoiceGenerator(scene, domain, goal)
    return bool(reaching(successor, choices, root, [actions], threshold)[0])
