"""Closed-loop execution: observe, plan, execute one step, remember, observe again.

An open-loop plan is only as good as its first observation.  A robot
instead executes one step, looks again and replans where the new view needs
it (the step failed, or the rest of the plan no longer reaches the goal from
there), and the object memory carries what the camera lost: an object pushed
behind another is still in the planner's scene, at the place the successor
predicts.  This module
runs that loop against any :class:`Executor` (the simulator in
:mod:`neurosym.sim.executor`, a robot elsewhere); it never imports the
simulator.  Every loop is bounded by a number of steps and a wall clock.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Collection
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Protocol

import numpy as np

from neurosym.atomic import write_text
from neurosym.errors import NeurosymError
from neurosym.grounding import BELIEF
from neurosym.lang.domain import Domain
from neurosym.lang.goal import Goal, compile_goal
from neurosym.memory import (
    ObjectMemory,
    describe_step,
    observed_only,
    predicted_motion,
    save_memory,
)
from neurosym.plan import Plan, PlanStep, StepOutcome, save_plan
from neurosym.planner.avoid import Avoid
from neurosym.planner.export import edge_on_note, goal_text, to_plan
from neurosym.planner.registry import planner_class
from neurosym.planner.replay import still_reaches
from neurosym.planner.search import SearchConfig
from neurosym.planner.successor import Prediction, Successor
from neurosym.scene import Scene, limit_points, save_scene
from neurosym.tried_steps import TriedSteps

REPLAN_MODES = ("needed", "each", "never")
#: A placement whose target lies this close (metres) to that of the placement just done,
#: same object and support, repeats it (:func:`repeats`).
REPEAT_DISTANCE = 0.03
#: Why an episode stopped, for programs (``Episode.reason`` says it in words): the goal
#: holds; a failed step with replanning off; the step budget or the wall clock used up;
#: the goal names a segment out of view and not remembered; the planner found no step;
#: the plan's steps are done (replanning off); the planner predicts the goal holds.
STOPS = (
    "goal_holds",
    "halted",
    "step_budget",
    "time_limit",
    "lost",
    "no_plan",
    "plan_done",
    "predicted_done",
)


class Executor(Protocol):
    """Where plan steps run: observations come from it, steps go to it."""

    def observe(self) -> Scene:
        """The current view, names stable across calls (a tracker's job)."""
        ...

    def execute(self, step: PlanStep) -> StepOutcome:
        """Run one plan step to completion or failure."""
        ...

    def goal_holds(self, goal: Goal, domain: Domain) -> bool | None:
        """Whether the goal holds in the world now; None where the executor cannot tell."""
        ...


@dataclass(frozen=True)
class LoopConfig:
    """Budgets and policies of one closed-loop episode.

    ``replan`` is ``needed`` (plan again on the new view when the last step
    failed, or when the rest of the plan, replayed there, no longer reaches the
    goal), ``each`` (plan again after every step) or ``never`` (plan once and
    run that plan's steps); ``memory`` switches the object memory on, else a
    segment out of view is dropped from planning;
    ``motion`` false keeps remembered segments where they were last seen
    instead of moving them by the predicted motion (an ablation).
    ``time_limit`` bounds the whole episode; each planning call gets at most
    ``search``'s time limit of what is left (its ``time_cap``).
    """

    max_steps: int = 6
    time_limit: float = 300.0
    replan: str = "needed"
    memory: bool = True
    motion: bool = True
    planner: str = "best-first"
    search: SearchConfig = field(default_factory=SearchConfig)

    def __post_init__(self) -> None:
        if isinstance(self.max_steps, bool) or not isinstance(self.max_steps, int):
            raise NeurosymError(f"max_steps must be an integer, got {self.max_steps!r}.")
        if not 0 <= self.max_steps <= 1000:
            raise NeurosymError(f"max_steps must be in [0, 1000], got {self.max_steps}.")
        if not self.time_limit > 0:  # also rejects NaN
            raise NeurosymError(f"the episode time limit must be > 0 s, got {self.time_limit!r}.")
        if self.replan not in REPLAN_MODES:
            raise NeurosymError(
                f"replan must be one of {', '.join(REPLAN_MODES)}, got {self.replan!r}."
            )
        planner_class(self.planner)


@dataclass(frozen=True)
class LoopStep:
    """One executed step: where it came from, how it went, what the memory holds after it."""

    index: int
    step: PlanStep
    outcome: StepOutcome
    replanned: bool
    plan_found: bool
    unobserved: tuple[str, ...]
    remembered: dict[str, tuple[float, float, float]]
    seconds: float

    def as_json(self) -> dict:
        return {
            "index": self.index,
            "step": self.step.as_json(),
            "ok": self.outcome.ok,
            "reason": self.outcome.reason,
            "replanned": self.replanned,
            "plan_found": self.plan_found,
            "unobserved": list(self.unobserved),
            "remembered": {k: [round(v, 4) for v in c] for k, c in self.remembered.items()},
            "seconds": round(self.seconds, 3),
        }


@dataclass
class Episode:
    """The outcome of a closed-loop run: did the goal hold, why it stopped, every step."""

    goal: str
    reached: bool | None
    stop: str  # one of STOPS
    reason: str
    steps: list[LoopStep]
    seconds: float
    config: LoopConfig

    def as_json(self) -> dict:
        return {
            "goal": self.goal,
            "reached": self.reached,
            "stop": self.stop,
            "reason": self.reason,
            "seconds": round(self.seconds, 3),
            "config": {
                "max_steps": self.config.max_steps,
                "time_limit": self.config.time_limit,
                "replan": self.config.replan,
                "memory": self.config.memory,
                "motion": self.config.motion,
                "planner": self.config.planner,
            },
            "steps": [s.as_json() for s in self.steps],
        }


class EpisodeLog:
    """An episode folder: per step ``step_NN/`` with the observation, the scene planned on
    (``belief.npz``), the memory, and where a plan was made the plan and its search
    tree, plus ``episode.json``.

    Every file is a format another command reads: ``neurosym show`` the scenes,
    ``neurosym tree`` the trees, ``neurosym execute`` the plans.
    """

    def __init__(self, folder: str | os.PathLike) -> None:
        self.folder = Path(folder)
        if self.folder.exists() and not self.folder.is_dir():
            raise NeurosymError(f"{self.folder}: the episode log must be a folder, not a file.")
        self.folder.mkdir(parents=True, exist_ok=True)

    def step(self, k: int) -> Path:
        return self.folder / f"step_{k:02d}"

    def observation(self, k: int, scene: Scene, belief: Scene | None) -> None:
        save_scene(scene, self.step(k) / "observation.npz")
        if belief is not None:
            save_scene(belief, self.step(k) / "belief.npz")

    def memory(self, k: int, memory: ObjectMemory) -> None:
        save_memory(memory, self.step(k) / "memory.npz")

    def plan(self, k: int, plan: Plan, tree: dict) -> None:
        save_plan(plan, self.step(k) / "plan.json")
        write_text(self.step(k) / "tree.json", json.dumps(tree) + "\n")

    def episode(self, episode: Episode) -> None:
        write_text(self.folder / "episode.json", json.dumps(episode.as_json(), indent=2) + "\n")


def movability(scene: Scene, successor: Successor, root: Prediction | None = None) -> np.ndarray:
    """(S,) movable flags: the scene's ``kind`` key, else the successor's prediction
    (``root``, its reading of ``scene``, where the caller has one)."""
    movable = scene.movable()
    if movable is not None:
        return movable
    return (root if root is not None else successor.initial(scene)).movable[0] >= BELIEF


def named_segments(goal: Goal) -> tuple[str, ...]:
    """The segments a goal's literals name, in scene order."""
    used = sorted({a for lit in goal.literals for a in lit.args})
    return tuple(goal.names[i] for i in used)


def require_seen(goal: Goal, memory: ObjectMemory, failed: Collection[str] = ()) -> None:
    """A goal may name unobserved segments only if the memory has seen them and kept them.

    ``failed`` names the objects of executed steps that failed: one out of view
    was forgotten (:meth:`ObjectMemory.update`), and the error says so.
    """
    unknown = [n for n in named_segments(goal) if n not in memory]
    lost = [n for n in unknown if n in failed]
    if lost:
        raise NeurosymError(
            f"{goal.path or 'the goal'}: names {', '.join(lost)}, whose executed step failed "
            "and which this view does not show, so where it went is unknown; plan again from "
            "a view that shows it."
        )
    if unknown:
        raise NeurosymError(
            f"{goal.path or 'the goal'}: names {', '.join(unknown)}, which no observation has "
            "shown yet, so there are no points to plan with; a goal may name an object out of "
            "view only after the object memory has seen it."
        )


def plan_once(
    successor: Successor,
    scene: Scene,
    goal: Goal,
    domain: Domain,
    planner: str,
    search: SearchConfig,
    avoid: Avoid | None = None,
    root: Prediction | None = None,
) -> tuple[Plan, dict]:
    """Search for a plan on ``scene`` (``root``: the successor's reading of it, where
    the caller has one) that does not begin with a step of ``avoid``; returns it and its
    search tree as JSON."""
    result = planner_class(planner)(successor, scene, goal, domain, search, avoid, root).run()
    result.stats["planner"] = planner
    result.stats["successor"] = successor.name
    plan = to_plan(result.tree, result.plan, result.found, goal_text(goal), result.stats)
    return plan, result.tree.to_json()


def repeats(step: PlanStep, done: PlanStep) -> bool:
    """Whether ``step`` puts the object just placed by ``done`` back where ``done`` put it.

    Only placements (steps with a support) can repeat: their parameters are where
    the object goes, within :data:`REPEAT_DISTANCE`; a push's are a displacement,
    and pushing again moves the object further.
    """
    same = (step.skill, step.object, step.support) == (done.skill, done.object, done.support)
    if step.support is None or not same or step.params.keys() != done.params.keys():
        return False
    gap = np.array([step.params[k] - done.params[k] for k in step.params])
    return bool(np.linalg.norm(gap) <= REPEAT_DISTANCE)


def _remembered(memory: ObjectMemory | None) -> dict[str, tuple[float, float, float]]:
    if memory is None:
        return {}
    out = {}
    for name in memory.unobserved():
        c = memory.entry(name).predicted_centre
        out[name] = (float(c[0]), float(c[1]), float(c[2]))
    return out


def execute_and_remember(
    executor: Executor,
    step: PlanStep,
    planning: Scene,
    memory: ObjectMemory | None,
    successor: Successor,
    domain: Domain,
    motion: bool = True,
    root: Prediction | None = None,
) -> tuple[StepOutcome, Scene]:
    """Run one step, observe, and move what the memory lost by the step's predicted motion.

    ``planning`` is the scene the step was chosen on: the successor rolls the
    step out from there (``root``, its reading of ``planning``, where the caller
    has one; ``motion`` false: remembered segments stay put).  The object of a
    step that failed is forgotten where the new view does not show it
    (:meth:`ObjectMemory.update`).
    """
    predict = memory is not None and motion
    change = predicted_motion(successor, planning, [step], domain, root) if predict else {}
    outcome = executor.execute(step)
    after = executor.observe()
    if memory is not None:
        memory.update([step], change, after, failed=() if outcome.ok else (step.object,))
    return outcome, after


def run_closed_loop(
    executor: Executor,
    goal_source: str,
    domain: Domain,
    successor: Successor,
    config: LoopConfig,
    *,
    goal_path: str | None = None,
    memory: ObjectMemory | None = None,
    log: EpisodeLog | None = None,
    report: Callable[[str], None] | None = None,
    on_plan: Callable[[Plan], None] | None = None,
    first: Scene | None = None,
) -> Episode:
    """Observe, plan, execute one step, update the memory, and again, until the goal holds.

    Stops when the executor says the goal holds, when the planner finds nothing
    to do, when the goal names a segment that is neither in view nor remembered
    (without memory, or never seen), after ``config.max_steps`` steps or when the wall
    clock runs out.  ``memory`` continues a memory of earlier observations
    (with ``config.memory``; a new one otherwise).  ``report`` receives one
    line per event, ``on_plan`` every plan the planner returns.  ``first`` is a view
    the caller has already taken of the executor's world (a benchmark task's own
    scene, which its open loop plans on): the loop begins from it instead of
    observing, so a noisy sensor's next draw does not make a different first plan.
    """
    say = report or (lambda _line: None)
    start = time.perf_counter()
    scene = executor.observe() if first is None else first
    full_goal = compile_goal(
        goal_source, scene, domain, movable=movability(scene, successor), path=goal_path
    )
    if not config.memory:
        memory = None
    elif memory is None:
        memory = ObjectMemory()
    if memory is not None:
        memory.update((), {}, scene)
    text = goal_text(full_goal)
    tried = TriedSteps()
    steps: list[LoopStep] = []
    pending: list[PlanStep] = []
    planned = False
    plan_found = False
    reached: bool | None = None
    stop = reason = halt = ""
    for k in range(config.max_steps + 1):
        reached = executor.goal_holds(full_goal, domain)
        belief = memory.augment(scene) if memory is not None else scene
        if log is not None:
            log.observation(k, scene, belief if memory is not None else None)
            if memory is not None:
                log.memory(k, memory)
        if reached:
            stop, reason = "goal_holds", "the goal holds"
            break
        if halt:
            stop, reason = "halted", halt
            break
        if k == config.max_steps:
            stop, reason = "step_budget", f"step budget of {config.max_steps} used up"
            break
        left = config.time_limit - (time.perf_counter() - start)
        if left <= 0:
            stop, reason = "time_limit", f"time limit of {config.time_limit:g} s reached"
            break
        planning, thinned = limit_points(observed_only(belief))
        if thinned:
            say(f"  {thinned}")
        # One reading of the view serves movability, the kept plan's replay, the search
        # and the memory's predicted motion.
        root = successor.initial(planning)
        movable = movability(planning, successor, root)
        lost = [n for n in named_segments(full_goal) if n not in planning.names]
        replanned = config.replan == "each" or not planned
        goal, avoid = None, None
        if replanned or config.replan == "needed":
            # The goal and the steps to avoid are compiled on a view only where it may be
            # planned on or its kept plan replayed; a loop that never replans keeps its first.
            if not lost:
                goal = compile_goal(goal_source, planning, domain, movable=movable, path=goal_path)
            avoid = tried.avoid(planning, movable, domain)
        if config.replan == "needed" and planned:
            # The last step worked and the rest of a found plan, replayed on the new view,
            # still reaches the goal: planning again would only reshuffle the steps.
            replanned = not (
                goal is not None
                and plan_found
                and bool(pending)
                and bool(steps)
                and steps[-1].outcome.ok
                and still_reaches(
                    successor, planning, goal, domain, pending, config.search.threshold, avoid,
                    root=root,
                )
            )
            if not replanned:
                say("  the rest of the plan still reaches the goal from the new view: kept")
        if replanned:
            if goal is None:
                # Without memory, or never seen at all (a camera may miss a thin plate):
                # there are no points to plan with, and the robot cannot tell where it is.
                stop = "lost"
                if memory is None:
                    why = "not remembered"
                elif any(
                    not s.outcome.ok and s.step.object in lost and s.step.object in s.unobserved
                    for s in steps
                ):
                    why = "forgotten when a step on it failed (where it went is unknown)"
                else:
                    why = "never seen"
                reason = f"the goal names {', '.join(lost)}, out of view and {why}"
                break
            cap = left if config.search.time_cap is None else min(config.search.time_cap, left)
            search = replace(config.search, time_cap=cap)
            if avoid:
                say(f"  not beginning with {len(avoid.actions)} step(s) tried from here before")
            plan, tree = plan_once(
                successor, planning, goal, domain, config.planner, search, avoid, root
            )
            if log is not None:
                log.plan(k, plan, tree)
            if on_plan is not None:
                on_plan(plan)
            verdict = "plan" if plan.found else "partial plan (goal not predicted)"
            say(
                f"{verdict}: {len(plan.steps)} step(s), found in "
                f"{plan.stats.get('seconds', 0.0):.2f} s"
            )
            note = edge_on_note(planning, plan) if not steps else None
            if note:  # for the first plan only: a fixed camera sees those tops as low each time
                say(f"  {note}")
            # A replan that runs out of budget must not throw away a plan that was found
            # and is going well: the last step worked, so its remaining steps still apply.
            if not plan.found and plan_found and pending and (not steps or steps[-1].outcome.ok):
                say("  no new plan within the budget: keeping the previous plan's next steps")
            else:
                planned, plan_found, pending = True, plan.found, list(plan.steps)
                if (
                    pending
                    and steps
                    and steps[-1].outcome.ok
                    and repeats(pending[0], steps[-1].step)
                ):
                    # Replanned from the new view, a plan can keep its shape and begin by
                    # putting the object just placed back where it is: no step forward.
                    say("  the plan's first step repeats the step just done: taken as done")
                    pending.pop(0)
        if not pending:
            if not replanned:
                stop, reason = "plan_done", "the plan's steps are done, and the goal does not hold"
            elif not plan_found:
                stop, reason = "no_plan", "the planner found no step to try"
            elif reached is None:
                stop, reason = "predicted_done", "the planner predicts the goal holds"
            else:
                stop = "predicted_done"
                reason = "the planner predicts the goal holds, but it does not"
            break
        step = pending.pop(0)
        began = time.perf_counter()
        outcome, after = execute_and_remember(
            executor, step, planning, memory, successor, domain, config.motion, root=root
        )
        tried.add(step, outcome.ok, planning, movable)
        unobserved = after.unobserved_names
        record = LoopStep(
            index=k,
            step=step,
            outcome=outcome,
            replanned=replanned,
            plan_found=plan_found,
            unobserved=unobserved,
            remembered=_remembered(memory),
            seconds=time.perf_counter() - began,
        )
        steps.append(record)
        status = "ok" if outcome.ok else f"FAILED ({outcome.reason})"
        say(f"step {len(steps)}: {describe_step(step)}: {status}")
        for name, c in record.remembered.items():
            say(f"  out of view: {name}, remembered at ({c[0]:+.3f}, {c[1]:+.3f}, {c[2]:+.3f})")
        lost_now = [n for n in unobserved if memory is None or n not in memory]
        if lost_now:
            say(f"  out of view, not remembered: {', '.join(lost_now)}")
        if not outcome.ok and config.replan == "never":
            halt = "a step failed and replanning is off"
        scene = after
    episode = Episode(text, reached, stop, reason, steps, time.perf_counter() - start, config)
    if log is not None:
        log.episode(episode)
    return episode
