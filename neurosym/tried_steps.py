"""What a closed loop has tried, so that it does not try the same thing from the same place.

The planner is deterministic: replanned on a view that the last step left
unchanged, it returns the step that just failed, and a loop can alternate
between two steps that undo each other.  The loop records every executed
step with where the objects were when it was chosen, and before each replan
names the steps not to begin with (:class:`neurosym.planner.avoid.Avoid`):

- any step taken before from (nearly) this state: the objects' box centres
  all within :data:`STATE_DISTANCE` of where they were then, so the step
  failed or what followed it led back here;
- a placement that failed, from any state: its parameters are where the
  object goes, and that spot did not take it (a push's parameters are a
  displacement, whose outcome depends on where the object starts).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from neurosym.lang.domain import Domain
from neurosym.plan import PlanStep
from neurosym.planner.actions import as_action
from neurosym.planner.avoid import Avoid
from neurosym.scene import Scene

#: Objects whose box centres moved less than this (metres) left the state as it was:
#: above a partial view's jitter between observations, below a skill's smallest effect.
STATE_DISTANCE = 0.03


@dataclass(frozen=True)
class TriedStep:
    """A step the loop executed, whether it worked, and the objects' centres before it."""

    step: PlanStep
    ok: bool
    before: dict[str, np.ndarray]


def object_centres(scene: Scene, movable: np.ndarray) -> dict[str, np.ndarray]:
    """The movable segments' box centres by name."""
    boxes = scene.boxes()
    centre = (boxes.lo + boxes.hi) / 2.0
    return {n: centre[i] for i, n in enumerate(scene.names) if movable[i]}


def same_state(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> bool:
    """The same objects, none moved by :data:`STATE_DISTANCE` or more."""
    if a.keys() != b.keys():
        return False
    return all(np.linalg.norm(a[n] - b[n]) < STATE_DISTANCE for n in a)


class TriedSteps:
    """The steps of one episode, in order; see the module docstring."""

    def __init__(self) -> None:
        self.steps: list[TriedStep] = []

    def add(self, step: PlanStep, ok: bool, scene: Scene, movable: np.ndarray) -> None:
        """Record ``step``, chosen on ``scene`` (``movable`` (S,) its objects)."""
        self.steps.append(TriedStep(step, ok, object_centres(scene, movable)))

    def avoid(self, scene: Scene, movable: np.ndarray, domain: Domain) -> Avoid:
        """The first steps a plan on ``scene`` may not take."""
        now = object_centres(scene, movable)
        actions = []
        for tried in self.steps:
            failed_placement = not tried.ok and tried.step.support is not None
            if failed_placement or same_state(tried.before, now):
                action = as_action(tried.step, scene, domain)
                if action is not None:
                    actions.append(action)
        return Avoid(tuple(dict.fromkeys(actions)))
