"""The simulator as the closed loop's robot: it observes, runs steps and knows the truth.

It satisfies :class:`neurosym.closed_loop.Executor` by shape, without importing
the closed loop (the simulator imports no planner, memory or loop).
:func:`neurosym.closed_loop.run_closed_loop` only sees the camera's view,
like a robot would; whether the goal holds is judged here on the world's
full geometry (:func:`neurosym.sim.execute.goal_achieved`), the project's
plan validator.  It sees through the world's own camera (a rebuilt world's is
the one its scene was taken with) and, given ``noise``, through the realistic
sensor (:mod:`neurosym.sim.noise`).
"""

from __future__ import annotations

import numpy as np

from neurosym.errors import NeurosymError
from neurosym.lang.domain import Domain
from neurosym.lang.goal import Goal
from neurosym.plan import PlanStep, StepOutcome
from neurosym.scene import Scene
from neurosym.sim.errors import SkillError
from neurosym.sim.execute import goal_achieved
from neurosym.sim.labels import Labels
from neurosym.sim.noise import SensorNoise
from neurosym.sim.proposals import execute_step
from neurosym.sim.scenes import observe, world_from_scene
from neurosym.sim.world import World


class SimExecutor:
    """Runs plan steps in one pybullet world (owned: ``close()`` or ``with``).

    With ``noise`` every observation is a realistic sensor's, drawn from ``rng``
    (a fresh generator seeded 0 when not given); without it, exact views.
    """

    def __init__(
        self,
        world: World,
        noise: SensorNoise | None = None,
        rng: np.random.Generator | None = None,
    ) -> None:
        self.world = world
        self.labels: Labels | None = None
        self.noise = noise
        self.rng = rng if rng is not None or noise is None else np.random.default_rng(0)

    @classmethod
    def from_scene(
        cls,
        scene: Scene,
        noise: SensorNoise | None = None,
        rng: np.random.Generator | None = None,
    ) -> SimExecutor:
        """The world a simulator scene was taken in (its camera too), rebuilt from its
        ``sim`` key."""
        return cls(world_from_scene(scene), noise, rng)

    def observe(self) -> Scene:
        scene, self.labels = observe(self.world, self.noise, self.rng)
        return scene

    def execute(self, step: PlanStep) -> StepOutcome:
        try:
            result = execute_step(self.world, step)
        except SkillError as exc:
            raise NeurosymError(str(exc)) from None
        return StepOutcome(result.ok, result.reason)

    def goal_holds(self, goal: Goal, domain: Domain) -> bool:
        """On the labels of the latest observation: the world as it was when last seen."""
        if self.labels is None:
            self.observe()
        holds, _ = goal_achieved(goal, domain, self.labels)
        return holds

    def close(self) -> None:
        self.world.close()

    def __enter__(self) -> SimExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
