"""First steps a planner must not take: the ones a closed loop already tried from here.

A closed loop that replans on a view the last step did not change gets the
same plan back (same seed, same scene), so a step that failed is tried again
until the step budget runs out; and two steps that undo each other (place an
object, push it off again) alternate for ever.  The loop names the steps it
will not take again (:mod:`neurosym.tried_steps`), and the geometry layer
turns them down at the root like any proposal that cannot work, with the
reason ``tried`` in the search tree.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from neurosym.planner.actions import Action, ActionBatch

#: Parameters this close (metres, Euclidean over the skill's parameters) to a tried
#: step's are the same step: within the spread of proposals around one spot.
AVOID_DISTANCE = 0.03


@dataclass(frozen=True)
class Avoid:
    """Actions on the planning scene's segments (indices) that no plan may begin with."""

    actions: tuple[Action, ...] = ()
    near: float = AVOID_DISTANCE

    def __bool__(self) -> bool:
        return bool(self.actions)

    def matches(self, batch: ActionBatch) -> np.ndarray:
        """(B,) the batch's actions that are one of :attr:`actions`: same skill, object
        and support, parameters within :attr:`near`."""
        out = np.zeros(len(batch), bool)
        for a in self.actions:
            if a.skill != batch.skill or len(a.params) != batch.params.shape[1]:
                continue
            same = (np.asarray(batch.target) == a.target) & (np.asarray(batch.support) == a.support)
            gap = np.linalg.norm(batch.params - np.asarray(a.params), axis=1)
            out |= same & (gap <= self.near)
        return out
