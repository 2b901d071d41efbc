"""Occlusion tasks: does the object memory let the planner reach goals about hidden objects?

A task is a world, a short *witness* (two or three executed skills, one of
which an occluding push or place from :mod:`neurosym.sim.proposals` that
hides an object) and a goal that names the hidden object: that it should end
on or inside some support, or in a relation with another object.  The
robot saw the witness happen, so a memory can know where the object went;
after it the closed loop (:func:`neurosym.closed_loop.run_closed_loop`) runs
with the memory, with a memory that does not move what it lost, or without
memory (the lost object is dropped), and the world's full geometry judges.

Tasks are a pure function of their seed: the witness is drawn once and
replayed on a freshly generated world for each condition (the engine is
deterministic, and each replay checks that the object is hidden again).
Unlike a :class:`neurosym.bench.tasks.Task` (files whose witness *achieves*
the goal), an occlusion task is a world recipe whose witness runs *before*
planning, so it stays in memory; its outcome is the benchmark's
:class:`neurosym.bench.evaluate.TaskResult`, with the condition in ``config``.
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, replace

import numpy as np

from neurosym.bench.evaluate import TaskResult
from neurosym.closed_loop import Episode, LoopConfig, execute_and_remember, run_closed_loop
from neurosym.errors import NeurosymError
from neurosym.lang.domain import Domain, default_domain
from neurosym.memory import ObjectMemory, observed_only
from neurosym.plan import PlanStep
from neurosym.planner.successor import Successor
from neurosym.sim.executor import SimExecutor
from neurosym.sim.labels import Labels
from neurosym.sim.proposals import execute_step, occluding_place, occluding_push, random_skill
from neurosym.sim.scenes import generate_world, observe
from neurosym.sim.world import World

FAMILIES = ("shelf", "table", "drawer")
CATEGORIES = ("support", "relation")
#: Objects per task world (inclusive range).
OBJECTS = (3, 4)
#: Draws of the witness per world before the world is given up.
WITNESS_TRIES = 4


@dataclass(frozen=True)
class OcclusionTask:
    """A world (family, seed, split, objects), the witness, the hidden object and the goal."""

    family: str
    world_seed: int
    split: str
    objects: int
    witness: tuple[PlanStep, ...]
    hidden: str
    goal: str
    category: str

    @property
    def id(self) -> str:
        return f"{self.family}_{self.world_seed:04d}"

    def world(self) -> World:
        return generate_world(self.family, self.world_seed, self.split, self.objects)

    def fingerprint(self) -> str:
        """Hash of the recipe: a result belongs to exactly this world, witness and goal."""
        recipe = asdict(self)
        recipe["witness"] = [step.as_json() for step in self.witness]
        text = json.dumps(recipe, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def _goal(labels: Labels, hidden: str, category: str, rng: np.random.Generator) -> str | None:
    """A goal naming ``hidden`` that does not hold yet, or None where none fits."""
    names = labels.names
    if category == "support":
        options = []
        for name, kind, type_ in zip(names, labels.kind, labels.types, strict=True):
            if kind != "environment" or type_ not in ("support", "container"):
                continue
            relation = "inside" if type_ == "container" else "on"
            if not labels.holds(relation, hidden, name):
                options.append(f"{relation}({hidden}, {name})")
    else:
        options = [
            f"{relation}({other}, {hidden})"
            for other, kind in zip(names, labels.kind, strict=True)
            if kind == "object" and other != hidden
            for relation in ("left", "right")
            if not labels.holds(relation, other, hidden)
        ]
    return options[int(rng.integers(len(options)))] if options else None


def _draw_witness(
    world: World, rng: np.random.Generator, domain: Domain
) -> tuple[list[PlanStep], str] | None:
    """Two or three skills, one of them occluding, after which an object stays hidden."""
    length = int(rng.integers(2, 4))
    occluding_at = int(rng.integers(length))
    steps: list[PlanStep] = []
    hidden = None
    for k in range(length):
        if k == occluding_at:
            first, second = (occluding_push, occluding_place)
            if rng.random() < 0.5:
                first, second = second, first
            proposal = first(world, rng) or second(world, rng)
            if proposal is None:
                return None
            hidden = proposal.object
        else:
            proposal = random_skill(world, rng)
            if proposal is None:
                return None
        if not execute_step(world, proposal).ok:
            return None
        steps.append(proposal)
    _, labels = observe(world)
    if hidden is None or labels.visible[labels.names.index(hidden)]:
        return None
    return steps, hidden


def make_occlusion_task(
    family: str, seed: int, split: str, category: str, domain: Domain
) -> OcclusionTask | None:
    """The task of ``seed``, or None where its world allows none (nothing hides, all seen)."""
    rng = np.random.default_rng([seed, 31])
    objects = int(rng.integers(OBJECTS[0], OBJECTS[1] + 1))
    for _ in range(WITNESS_TRIES):
        with generate_world(family, seed, split, objects) as world:
            scene, _ = observe(world)
            if scene.unobserved_names or not world.objects():
                return None  # the memory must have seen every object at the start
            drawn = _draw_witness(world, rng, domain)
            if drawn is None:
                continue
            steps, hidden = drawn
            _, labels = observe(world)
            goal = _goal(labels, hidden, category, rng)
            if goal is None:
                return None
            return OcclusionTask(family, seed, split, objects, tuple(steps), hidden, goal, category)
    return None


def occlusion_tasks(
    count: int,
    seed: int = 0,
    split: str = "heldout",
    families: Sequence[str] = ("shelf",),
    domain: Domain | None = None,
    max_seeds: int = 2000,
) -> list[OcclusionTask]:
    """``count`` tasks, categories alternating, drawn from world seeds ``seed``, ``seed+1``, ..."""
    domain = domain or default_domain()
    unknown = sorted(set(families) - set(FAMILIES))
    if unknown:
        raise NeurosymError(
            f"unknown environment family {', '.join(unknown)}; expected {', '.join(FAMILIES)}."
        )
    tasks: list[OcclusionTask] = []
    for world_seed in range(seed, seed + max_seeds):
        if len(tasks) >= count:
            break
        family = families[world_seed % len(families)]
        category = CATEGORIES[len(tasks) % len(CATEGORIES)]
        task = make_occlusion_task(family, world_seed, split, category, domain)
        if task is not None:
            tasks.append(task)
    return tasks


def _replay_and_run(
    task: OcclusionTask, successor: Successor, domain: Domain, config: LoopConfig
) -> tuple[Episode, float | None]:
    """Replay the witness (the memory watching, where ``config.memory``), then run the loop.

    Also returns how far (metres) the memory's belief of the hidden object's
    box centre was from the truth when the loop started (None without memory).
    """
    with SimExecutor(task.world()) as executor:
        scene = executor.observe()
        memory = ObjectMemory() if config.memory else None
        if memory is not None:
            memory.update((), {}, scene)
        for step in task.witness:
            planning = observed_only(memory.augment(scene) if memory is not None else scene)
            _, scene = execute_and_remember(
                executor, step, planning, memory, successor, domain, config.motion
            )
        if task.hidden not in scene.unobserved_names:
            raise NeurosymError(
                f"task {task.family}/{task.world_seed}: replaying the witness left "
                f"{task.hidden} in view; the simulation is not deterministic here."
            )
        error = None
        if memory is not None:
            truth = executor.labels.position[executor.labels.names.index(task.hidden)]
            error = float(np.linalg.norm(memory.entry(task.hidden).predicted_centre - truth))
        episode = run_closed_loop(executor, task.goal, domain, successor, config, memory=memory)
        return episode, error


def _category(episode: Episode) -> str:
    """The benchmark's failure category of a loop that stopped (``episode.reason`` says more).

    Without memory the hidden object is lost, so the loop cannot plan (``no_plan``);
    a loop that stopped on the planner's "the goal holds" with the goal unmet counts as
    ``goal_failed``.
    """
    if episode.reached:
        return "success"
    if any(not s.outcome.ok for s in episode.steps):
        return "skill_failed"
    if episode.stop in ("step_budget", "time_limit"):
        return "step_limit"
    if episode.stop in ("lost", "no_plan"):
        return "no_plan"
    return "goal_failed"


def run_occlusion_task(
    task: OcclusionTask, successor: Successor, domain: Domain, condition: str, config: LoopConfig
) -> TaskResult:
    """One task under one condition: the witness replayed, then the closed loop, judged."""
    start = time.perf_counter()
    episode, error = _replay_and_run(task, successor, domain, config)
    executed = [s.as_json() for s in episode.steps]
    return TaskResult(
        id=task.id,
        k=len(task.witness),
        env=task.family,
        fingerprint=task.fingerprint(),
        config={"condition": condition, **episode.as_json()["config"]},
        found=bool(episode.steps) and episode.steps[0].plan_found,
        success=bool(episode.reached),
        category=_category(episode),
        skill_failures=[s.outcome.reason for s in episode.steps if not s.outcome.ok],
        steps_executed=len(episode.steps),
        executed=executed,
        seconds=time.perf_counter() - start,
        reason=episode.reason,
        belief_error=error,
    )


def evaluate_memory(
    tasks: Sequence[OcclusionTask],
    successor: Successor,
    domain: Domain,
    conditions: dict[str, LoopConfig],
    progress: Callable[[OcclusionTask, TaskResult], None] | None = None,
) -> list[tuple[OcclusionTask, TaskResult]]:
    """Every task under every condition (same tasks, same successor, same run)."""
    out = []
    for task in tasks:
        for name, config in conditions.items():
            result = run_occlusion_task(task, successor, domain, name, config)
            out.append((task, result))
            if progress is not None:
                progress(task, result)
    return out


def memory_conditions(base: LoopConfig) -> dict[str, LoopConfig]:
    """The three conditions compared: memory, memory that does not move, no memory."""
    return {
        "memory": replace(base, memory=True, motion=True),
        "memory, no motion": replace(base, memory=True, motion=False),
        "no memory": replace(base, memory=False),
    }


def results_table(results: Sequence[tuple[OcclusionTask, TaskResult]]) -> str:
    """Success per condition, by goal category and by environment family, as Markdown."""
    conditions = list(dict.fromkeys(r.config["condition"] for _, r in results))
    families = [f for f in FAMILIES if any(t.family == f for t, _ in results)]
    groups = [*CATEGORIES, *families, "all"]
    head = " | ".join(groups)
    rows = [f"| condition | {head} | belief error cm (median) | mean steps | mean s |"]
    rows.append("|" + " --- |" * (len(groups) + 4))
    for c in conditions:
        mine = [(t, r) for t, r in results if r.config["condition"] == c]
        cells = []
        for group in groups:
            sub = [r for t, r in mine if group in ("all", t.category, t.family)]
            ok = sum(r.success for r in sub)
            cells.append(f"{ok}/{len(sub)} ({ok / max(len(sub), 1):.0%})")
        errors = [r.belief_error for _, r in mine if r.belief_error is not None]
        cells.append(f"{100 * np.median(errors):.1f}" if errors else "-")
        steps = np.mean([r.steps_executed for _, r in mine]) if mine else 0.0
        secs = np.mean([r.seconds for _, r in mine]) if mine else 0.0
        rows.append(f"| {c} | " + " | ".join(cells) + f" | {steps:.1f} | {secs:.1f} |")
    return "\n".join(rows)
