"""The simulator as the closed loop's robot: it observes, runs steps and knows the truth.

It satisfies :class:`neurosym.closed_loop.Executor` by shape, without importing
the closed loop (the simulator imports no planner, memory or loop).
:func:`neurosym.closed_loop.run_closed_loop` only sees the camera's view,
like a robot would; whether the goal holds is judged here on the world's
full geometry (:func:`neurosym.sim.execute.goal_achieved`), the project's
plan validator, unless told not to judge (a benchmark's loop that must stop on
the planner's own verdict, as a robot without a goal detector would).  It sees
through the world's own camera (a rebuilt world's is the one its scene was
taken with) and through the ``observer`` it is given: exact views by default,
or a realistic sensor's (:mod:`neurosym.sim.noise`).
"""

from __future__ import annotations

from collections.abc import Callable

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

#: How a world is looked at: the scene a sensor gives and the labels of the world then.
Observer = Callable[[World], tuple[Scene, Labels]]


class SimExecutor:
    """Runs plan steps in one pybullet world (owned: ``close()`` or ``with``).

    ``observer`` renders each observation (:func:`neurosym.sim.scenes.observe`,
    exact views, unless given a noisy one); ``judge`` false makes
    :meth:`goal_holds` answer None, so a loop runs on its planner's verdict.
    """

    def __init__(self, world: World, observer: Observer = observe, judge: bool = True) -> None:
        self.world = world
        self.labels: Labels | None = None
        self.observer = observer
        self.judge = judge

    @classmethod
    def from_scene(
        cls, scene: Scene, observer: Observer = observe, judge: bool = True
    ) -> SimExecutor:
        """The world a simulator scene was taken in (its camera too), rebuilt from its
        ``sim`` key."""
        return cls(world_from_scene(scene), observer, judge)

    def observe(self) -> Scene:
        scene, self.labels = self.observer(self.world)
        return scene

    def execute(self, step: PlanStep) -> StepOutcome:
        try:
            result = execute_step(self.world, step)
        except SkillError as exc:
            raise NeurosymError(str(exc)) from None
        return StepOutcome(result.ok, result.reason)

    def goal_holds(self, goal: Goal, domain: Domain) -> bool | None:
        """On the labels of the latest observation: the world as it was when last seen."""
        if not self.judge:
            return None
        if self.labels is None:
            self.observe()
        holds, _ = goal_achieved(goal, domain, self.labels)
        return bool(holds)

    def close(self) -> None:
        self.world.close()

    def __enter__(self) -> SimExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
