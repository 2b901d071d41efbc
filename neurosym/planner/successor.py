"""The successor interface: what a planner needs from a world model.

A planner never looks inside a state.  It asks a successor for the initial
prediction of a scene, then for the predictions after a batch of actions
applied to one earlier state, and reads off each prediction's relation and
movability probabilities and boxes.  The learned latent models and the
geometric oracle implement the same interface, so search can be debugged on
the oracle and then run unchanged on a model.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from neurosym.planner.actions import ActionBatch
from neurosym.scene import Scene


@dataclass
class Prediction:
    """B predicted states.

    ``states`` is the world model's own representation (latent tokens, or
    nothing for the box oracle); the arrays are what the planner reads:
    relation probabilities (B, S, S, R) in the domain's relation order,
    movable probabilities (B, S), the segments' boxes ``lo``/``hi`` (B, S, 3),
    and ``valid`` (B,), false where the geometry says the action cannot work.
    The boxes are part of the state: each step moves its parent's boxes, so a
    placed object keeps the box its skill gave it.  ``anchor`` (B, S, 3) is
    the model's own centre estimate, whose change from step to step moves
    the boxes (None: the model predicts no motion of its own), and ``scene``
    the geometry shared by every state planned from one observation
    (:class:`neurosym.planner.geometry.SceneGeometry`).  ``resting`` (B, S)
    is, per object a skill has moved along the branch, the segment the
    geometry says it came to rest on or in (-1: none known; None: no such
    object yet).  ``avoid`` is set on a search's root only: the first steps
    it may not take (:class:`neurosym.planner.avoid.Avoid`).
    """

    states: Any
    relations: np.ndarray
    movable: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    valid: np.ndarray
    anchor: np.ndarray | None = None
    scene: Any = None
    resting: np.ndarray | None = None
    avoid: Any = None

    def __len__(self) -> int:
        return int(self.relations.shape[0])

    @property
    def centre(self) -> np.ndarray:
        return (self.lo + self.hi) / 2.0

    @staticmethod
    def concat(preds: list[Prediction]) -> Prediction:
        """One batch from several of the same observation."""
        if len(preds) == 1:
            return preds[0]
        first = preds[0].states
        if hasattr(first, "concat"):
            states = type(first).concat([p.states for p in preds])
        else:
            states = np.concatenate([p.states for p in preds])
        fields = ("relations", "movable", "lo", "hi", "valid")
        arrays = [np.concatenate([getattr(p, f) for p in preds]) for f in fields]
        anchor = None
        if preds[0].anchor is not None:
            anchor = np.concatenate([p.anchor for p in preds])
        resting = None
        if any(p.resting is not None for p in preds):
            resting = np.concatenate([p.resting_known() for p in preds])
        return Prediction(states, *arrays, anchor=anchor, scene=preds[0].scene, resting=resting)

    def resting_known(self) -> np.ndarray:
        """(B, S) :attr:`resting`, all -1 (none known) where it is None."""
        if self.resting is not None:
            return self.resting
        return np.full(self.lo.shape[:2], -1, np.int64)


@dataclass
class SuccessorStats:
    """Where a successor spent its time, for plan statistics."""

    encode_seconds: float = 0.0
    step_seconds: float = 0.0
    calls: int = 0
    states: int = 0
    extra: dict[str, float] = field(default_factory=dict)

    def as_json(self) -> dict[str, float]:
        rate = self.states / self.step_seconds if self.step_seconds > 0 else 0.0
        return {
            "encoder_seconds": round(self.encode_seconds, 4),
            "successor_seconds": round(self.step_seconds, 4),
            "successor_calls": self.calls,
            "successor_states": self.states,
            "states_per_second": round(rate, 1),
        }


@dataclass
class ModelStep:
    """What a world model predicts for B states: its own states and readings of them.

    ``relations`` (B, S, S, R) or None where the model leaves relations to
    the boxes (the geometric oracle); ``movable`` (B, S); ``centre`` (B, S, 3)
    the model's own box-centre estimate, or None where it predicts no motion
    beyond what the skill's geometry gives.
    """

    states: Any
    relations: np.ndarray | None
    movable: np.ndarray
    centre: np.ndarray | None


class WorldModel(Protocol):
    """A plain model adapter: encodes an observation and predicts skills' effects.

    It knows nothing of boxes or feasibility; the planner wraps it once in
    :class:`neurosym.planner.geometric_successor.GeometricSuccessor`.
    """

    name: str

    def encode(self, scene: Scene) -> ModelStep:
        """The observed scene as a batch of one."""
        ...

    def step(self, states: Any, actions: ActionBatch) -> ModelStep:
        """After action b applied to ``states[b]`` (B states, B actions)."""
        ...


class Successor(Protocol):
    """What the object memory and the closed loop need of a successor."""

    name: str
    stats: SuccessorStats

    def initial(self, scene: Scene) -> Prediction:
        """The prediction for the observed scene (B = 1)."""
        ...

    def successors(
        self, parent: Prediction, index: int | np.ndarray, actions: ActionBatch
    ) -> Prediction:
        """Predictions after each action applied to state ``index`` of ``parent``.

        ``index`` is one state for all actions, or one state per action (B,).
        """
        ...


class Timer:
    """Adds the wall-clock time of a block to a counter of :class:`SuccessorStats`."""

    def __init__(self, stats: SuccessorStats, attribute: str, states: int = 0) -> None:
        self.stats, self.attribute, self.states = stats, attribute, states

    def __enter__(self) -> Timer:
        self.start = time.perf_counter()
        return self

    def __exit__(self, *exc: object) -> None:
        elapsed = time.perf_counter() - self.start
        setattr(self.stats, self.attribute, getattr(self.stats, self.attribute) + elapsed)
        if self.attribute == "step_seconds":
            self.stats.calls += 1
            self.stats.states += self.states
