"""The simulator as the closed loop's robot: it observes, runs steps and knows the truth.

It satisfies :class:`neurosym.closed_loop.Executor` by shape, without importing
the closed loop (the simulator imports no planner, memory or loop).
:func:`neurosym.closed_loop.run_closed_loop` only sees the camera's view,
like a robot would; whether the goal holds is judged here on the world's
full geometry (:func:`neurosym.sim.execute.goal_achieved`), the project's
plan validator.
"""

from __future__ import annotations

from neurosym.errors import NeurosymError
from neurosym.lang.domain import Domain
from neurosym.lang.goal import Goal
from neurosym.plan import PlanStep, StepOutcome
from neurosym.scene import Scene
from neurosym.sim.errors import SkillError
from neurosym.sim.execute import goal_achieved
from neurosym.sim.labels import Labels
from neurosym.sim.proposals import execute_step
from neurosym.sim.scenes import observe, world_from_scene
from neurosym.sim.world import World


class SimExecutor:
    """Runs plan steps in one pybullet world (owned: ``close()`` or ``with``)."""

    def __init__(self, world: World) -> None:
        self.world = world
        self.labels: Labels | None = None

    @classmethod
    def from_scene(cls, scene: Scene) -> SimExecutor:
        """The world a simulator scene was taken in, rebuilt from its ``sim`` key."""
        return cls(world_from_scene(scene))

    def observe(self) -> Scene:
        scene, self.labels = observe(self.world)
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
