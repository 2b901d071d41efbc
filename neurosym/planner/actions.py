"""Actions as the planner and the successors exchange them.

One expansion produces many candidate actions of possibly different skills;
they travel as one :class:`ActionBatch` of arrays so that a successor can
evaluate all of them in a single batched call.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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
