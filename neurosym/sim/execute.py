"""Executing plans in the simulator: the project's plan validator.

A plan counts as achieving its goal only when, after every step ran in
physics, the goal's literals hold on the *full geometry* of the world (the
same labels the model was trained on), not on what the camera happens to see.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from neurosym.errors import NeurosymError
from neurosym.grounding import BELIEF, goal_holds, literal_probabilities
from neurosym.lang.domain import Domain
from neurosym.lang.goal import Goal
from neurosym.plan import Plan, PlanStep
from neurosym.relations import RELATIONS
from neurosym.scene import Scene
from neurosym.sim.errors import SkillError
from neurosym.sim.labels import Labels
from neurosym.sim.proposals import SIM_SKILLS, execute_step
from neurosym.sim.scenes import observe, world_from_scene
from neurosym.sim.skills import SkillResult


@dataclass(frozen=True)
class Execution:
    """Per-step skill results, the labels before and after, and the final observation."""

    results: tuple[SkillResult, ...]
    before: Labels
    after: Labels
    scene: Scene

    @property
    def completed(self) -> bool:
        return all(r.ok for r in self.results)

    def changed(self) -> tuple[list[str], list[str]]:
        """Base relations that became true and that became false."""
        gained = sorted(set(self.after.true_literals()) - set(self.before.true_literals()))
        lost = sorted(set(self.before.true_literals()) - set(self.after.true_literals()))
        return gained, lost


def check_step(step: PlanStep, k: int = 1) -> None:
    """Refuse plan step ``k`` (1-based, for messages) if the simulator cannot run it.

    A step's ``params`` dict may list its keys in any order; a skill the simulator
    lacks or other parameter names are a NeurosymError naming the step.
    """
    names = SIM_SKILLS.get(step.skill)
    if names is None:
        raise NeurosymError(
            f"step {k}: the simulator cannot execute skill {step.skill!r}; "
            f"it knows {', '.join(SIM_SKILLS)}."
        )
    if set(step.params) != set(names):
        raise NeurosymError(
            f"step {k}: {step.skill} needs params {{{', '.join(names)}}}, "
            f"got {{{', '.join(step.params)}}}."
        )


def execute_plan(scene: Scene, plan: Plan, stop_on_failure: bool = True) -> Execution:
    """Rebuild the scene's world, run the plan's steps, observe the result."""
    for k, step in enumerate(plan.steps, 1):
        check_step(step, k)
    with world_from_scene(scene) as world:
        for k, step in enumerate(plan.steps, 1):  # unknown names fail before anything runs
            try:
                if step.support is not None:
                    world.body(step.support)
                body = world.body(step.object)
            except SkillError as exc:
                raise NeurosymError(f"step {k}: {exc}") from None
            if body.kind != "object":
                raise NeurosymError(
                    f"step {k}: {body.name!r} is part of the environment ({body.type}); "
                    "skills move objects only."
                )
        _, before = observe(world)
        results = []
        for k, step in enumerate(plan.steps, 1):
            try:
                result = execute_step(world, step)
            except SkillError as exc:
                raise NeurosymError(f"step {k}: {exc}") from None
            results.append(result)
            if not result.ok and stop_on_failure:
                break
        after_scene, after = observe(world)
    return Execution(tuple(results), before, after, after_scene)


def world_literals(goal: Goal, domain: Domain, labels: Labels) -> np.ndarray:
    """(L,) 0/1 truth of each goal literal on the world's full geometry."""
    order = [RELATIONS.index(r) for r in domain.relations]
    rel = labels.relations[:, :, order].astype(np.float64)
    movable = np.array([k == "object" for k in labels.kind], np.float64)
    return np.asarray(literal_probabilities(goal, domain, rel, movable))


def goal_achieved(goal: Goal, domain: Domain, labels: Labels) -> tuple[bool, np.ndarray]:
    """Whether some disjunct fully holds in the world, and each literal's truth."""
    truth = world_literals(goal, domain, labels) >= BELIEF
    holds = bool(goal_holds(goal, truth.astype(np.float64)))
    return holds, truth
