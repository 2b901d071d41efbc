"""Actions as the planner and the successors exchange them.

One expansion produces many candidate actions of possibly different skills;
they travel as one :class:`ActionBatch` of arrays so that a successor can
evaluate all of them in a single batched call.  A plan step (``plan.json``'s
names) becomes an action on one scene's segment indices here, for every
caller that replays executed or planned steps (the object memory, a closed
loop's tried steps, a plan checked on a new view).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from neurosym.errors import NeurosymError
from neurosym.lang.domain import Domain
from neurosym.plan import PlanStep
from neurosym.scene import Scene


@dataclass(frozen=True)
class Action:
    """One skill instance: which skill, on which segment, onto which support, how."""

    skill: str
    target: int
    support: int  # -1 where the skill has no support argument
    params: tuple[float, ...]

    def describe(self, names: tuple[str, ...], param_names: tuple[str, ...]) -> str:
        shown = ", ".join(f"{n}={v:+.3f}" for n, v in zip(param_names, self.params, strict=True))
        onto = f" -> {names[self.support]}" if self.support >= 0 else ""
        return f"{self.skill}({names[self.target]}{onto}; {shown})"


@dataclass
class ActionBatch:
    """B actions of ONE skill: targets (B,), supports (B,), params (B, D)."""

    skill: str
    target: np.ndarray
    support: np.ndarray
    params: np.ndarray

    @classmethod
    def of(cls, action: Action) -> ActionBatch:
        """One action as a batch of one."""
        return cls(
            action.skill,
            np.array([action.target]),
            np.array([action.support]),
            np.array([action.params], np.float64),
        )

    def __len__(self) -> int:
        return int(len(self.target))

    def take(self, rows: np.ndarray) -> ActionBatch:
        """The actions at ``rows``, in that order."""
        return ActionBatch(self.skill, self.target[rows], self.support[rows], self.params[rows])

    def action(self, i: int) -> Action:
        return Action(
            self.skill,
            int(self.target[i]),
            int(self.support[i]),
            tuple(float(v) for v in self.params[i]),
        )

    @staticmethod
    def concat(batches: list[ActionBatch]) -> ActionBatch:
        skills = {b.skill for b in batches}
        if len(skills) != 1:
            raise ValueError(f"cannot concatenate actions of different skills {sorted(skills)}")
        return ActionBatch(
            batches[0].skill,
            np.concatenate([b.target for b in batches]),
            np.concatenate([b.support for b in batches]),
            np.concatenate([b.params for b in batches]),
        )


def step_action(step: PlanStep, scene: Scene, domain: Domain) -> ActionBatch:
    """One plan step as a batch of one action over ``scene``'s segment indices."""
    for role, name in (("object", step.object), ("support", step.support)):
        if name is not None and name not in scene.names:
            raise NeurosymError(
                f"the step {step.skill}({step.object}) names {role} '{name}', which no "
                f"observation has shown; the scene has {', '.join(scene.names) or 'nothing'}."
            )
    if step.skill not in domain.skills:
        raise NeurosymError(f"the step uses skill {step.skill!r}, unknown to the domain.")
    names = domain.skills[step.skill].param_names
    params = np.array([[step.params[n] for n in names]], np.float64)
    support = -1 if step.support is None else scene.index(step.support)
    target = np.array([scene.index(step.object)])
    return ActionBatch(step.skill, target, np.array([support]), params)


def as_action(step: PlanStep, scene: Scene, domain: Domain) -> Action | None:
    """``step`` on ``scene``'s segment indices; None where it names a segment not there."""
    if step.object not in scene.names or (
        step.support is not None and step.support not in scene.names
    ):
        return None
    return step_action(step, scene, domain).action(0)
