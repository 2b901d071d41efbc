"""Running a planner configuration on a task set: plan, execute in physics, check the goal.

A task counts as solved only when the executed plan makes the goal hold on
the world's *full geometry* (:func:`neurosym.sim.execute.goal_achieved`),
whatever the planner predicted.  Open loop plans once from the first
observation and executes the whole plan, stopping at a failed skill; closed
loop is :func:`neurosym.closed_loop.run_closed_loop`: it replans from each new
observation after every step, so it can recover from a skill that went wrong
(and follows a best partial plan one step at a time), and stops when the
planner finds the goal already reached, when it has no step to try, or when its
step budget or wall clock is spent.

Each task's result is one JSON file, written when the task finishes, named
after the task and stamped with the task's fingerprint, the configuration
and the digest of the model's files: a rerun skips what is done, and a result
never silently belongs to another task set, configuration or model (a model
retrained into the same folder is another model).

The world is rebuilt from the task's scene, camera included (it travels in
the scene's ``sim`` record), so a task drawn with another camera range is
seen from its own pose.  The closed loop begins from the task's scene, the view
open loop plans on, so the two differ only after the first step; a task made
with the noisy sensor is then re-observed through it
(:meth:`neurosym.bench.tasks.Task.observer`, seeded with the configuration's
seed).  The goal itself is checked on full geometry either way.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
import time
from collections.abc import Callable
from contextlib import closing
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

from neurosym.atomic import write_text
from neurosym.bench.tasks import Task, TaskSet
from neurosym.closed_loop import LoopConfig, run_closed_loop
from neurosym.engines import Engine, Processes, ProgressBar
from neurosym.errors import NeurosymError
from neurosym.jsonfile import read_json
from neurosym.lang.domain import Domain, default_domain
from neurosym.lang.goal import load_goal
from neurosym.plan import Plan, PlanStep, StepOutcome
from neurosym.planner.budget import MIN_DEPTH, resolve_budget
from neurosym.planner.export import goal_text, to_plan
from neurosym.planner.registry import PLANNERS, make_successor, planner_class
from neurosym.planner.search import SearchConfig
from neurosym.planner.successor import Successor
from neurosym.planner.threads import use_planning_threads
from neurosym.scene import Scene, limit_points, load_scene
from neurosym.sim.execute import execute_plan, goal_achieved
from neurosym.sim.executor import SimExecutor
from neurosym.sim.labels import Labels
from neurosym.sim.scenes import world_from_scene
from neurosym.sim.skills import SkillResult

RESULT_FORMAT = "neurosym.bench-result/1"
#: Failure categories, in the order reports list them.
#: ``error`` is a planner or successor that raised: a bug to fix, counted rather than
#: allowed to end a long run (the result keeps the exception).
CATEGORIES = ("success", "no_plan", "skill_failed", "goal_failed", "step_limit", "error")
#: Seconds a closed loop allows per step for the skill in physics and the new view, on top
#: of the plan's own budget: ample for one skill and one render.
LOOP_STEP_SECONDS = 10.0


@dataclass(frozen=True)
class EvalConfig:
    """One configuration of the benchmark: successor, planner and how plans are executed.

    ``model`` is ``oracle`` or a model directory (None: the shipped model).
    ``time_limit`` and ``max_depth`` left at None follow each goal as
    ``neurosym solve``'s defaults do (:mod:`neurosym.planner.budget`), so the
    benchmark measures the default flags; :func:`evaluate` fixes the closed
    loop's step budget from the task set's longest witness.
    """

    model: str | None = None
    planner: str = "best-first"
    memory: bool = False
    closed_loop: bool = False
    time_limit: float | None = None
    max_depth: int | None = None
    max_steps: int | None = None
    seed: int = 0

    def __post_init__(self) -> None:
        if self.planner not in PLANNERS:
            raise NeurosymError(
                f"unknown planner {self.planner!r}; expected one of {', '.join(PLANNERS)}."
            )
        if self.memory and not self.closed_loop:
            raise NeurosymError(
                "--memory on needs --closed-loop: the object memory remembers segments between "
                "observations, and open loop plans from a single one."
            )
        if self.max_steps is not None and self.max_steps < 1:
            raise NeurosymError(f"max_steps must be at least 1, got {self.max_steps!r}.")
        self.search()  # SearchConfig checks the search settings

    @property
    def step_budget(self) -> int:
        """Steps a closed loop may execute: room to repair each of the plan's steps once."""
        if self.max_steps is not None:
            return self.max_steps
        return 2 * (self.max_depth if self.max_depth is not None else MIN_DEPTH)

    def search(self) -> SearchConfig:
        """The search settings: what was set, the rest following each goal (planner.budget)."""
        return SearchConfig(max_depth=self.max_depth, time_limit=self.time_limit, seed=self.seed)

    def for_tasks(self, tasks: TaskSet) -> EvalConfig:
        """This configuration with its closed-loop step budget fixed for ``tasks``.

        The budget gives every task room to repair each of its steps once; the
        planner itself is not told a task's k (its depth follows the goal).
        """
        if self.max_steps is not None or not tasks.tasks:
            return self
        longest = max(t.k for t in tasks.tasks)
        depth = self.max_depth if self.max_depth is not None else max(MIN_DEPTH, longest)
        return replace(self, max_steps=2 * depth)

    @property
    def label(self) -> str:
        """A short name for tables and file names: successor, planner, loop, memory."""
        model = "oracle" if self.model == "oracle" else Path(self.model or "default").name
        loop = "closed" if self.closed_loop else "open"
        return f"{model}.{self.planner}.{loop}" + (".memory" if self.memory else "")

    def as_json(self) -> dict:
        out = asdict(self)
        out["model"] = self.model if self.model in (None, "oracle") else os.fspath(self.model)
        out["step_budget"] = self.step_budget
        return out


@dataclass
class TaskResult:
    """What happened on one task; ``category`` is the first thing that went wrong."""

    id: str
    k: int
    env: str
    fingerprint: str
    config: dict
    found: bool
    success: bool
    category: str
    failed_literals: list[str] = field(default_factory=list)
    skill_failures: list[str] = field(default_factory=list)
    steps_planned: int = 0
    steps_executed: int = 0
    plans: int = 0
    planning_seconds: float = 0.0
    successor_evaluations: int = 0
    expanded: int = 0
    executed: list[dict] = field(default_factory=list)
    error: str = ""
    seconds: float = 0.0
    #: Why a closed loop stopped, in its own words (occlusion runs, neurosym.bench.occlusion).
    reason: str = ""
    #: Metres between the memory's belief of a hidden object's centre and the truth.
    belief_error: float | None = None
    #: For an open-loop "no plan": whether executing the best partial plan reached the goal
    #: anyway (a false "no plan"); None where a plan was found or nothing was executed.
    partial_success: bool | None = None
    #: For "no plan": which budget ran out (neurosym.planner.budget), empty otherwise.
    exhausted: str = ""
    #: SHA-256 of the model folder's files ("oracle" for the oracle): what planned it.
    model_digest: str = ""

    def as_json(self) -> dict:
        return {"format": RESULT_FORMAT, **asdict(self)}

    @classmethod
    def from_json(cls, data: dict, where: str) -> TaskResult:
        if data.get("format") != RESULT_FORMAT:
            raise NeurosymError(f"{where}: not a benchmark result (format {RESULT_FORMAT!r}).")
        fields = {k: v for k, v in data.items() if k != "format"}
        try:
            result = cls(**fields)
        except TypeError as exc:
            raise NeurosymError(f"{where}: malformed benchmark result ({exc}).") from None
        if result.category not in CATEGORIES or result.success != (result.category == "success"):
            raise NeurosymError(f"{where}: unknown or inconsistent category {result.category!r}.")
        return result


class _Planning:
    """Plans one goal on one observation and adds the cost to the task's tally."""

    def __init__(self, successor: Successor, domain: Domain, config: EvalConfig) -> None:
        self.successor, self.domain, self.config = successor, domain, config

    def plan(self, scene: Scene, task: Task, tally: TaskResult) -> Plan:
        """As ``neurosym solve`` plans: on the scene's points thinned to the planning budget."""
        scene, _ = limit_points(scene)
        goal = load_goal(task.goal_path, scene, self.domain, movable=scene.movable())
        planner = planner_class(self.config.planner)
        result = planner(self.successor, scene, goal, self.domain, self.config.search()).run()
        plan = to_plan(result.tree, result.plan, result.found, goal_text(goal), result.stats)
        self.count(plan, tally)
        return plan

    @staticmethod
    def count(plan: Plan, tally: TaskResult) -> None:
        """Add one plan's search cost to the task's tally."""
        tally.plans += 1
        tally.planning_seconds += float(plan.stats.get("seconds", 0.0))
        tally.successor_evaluations += int(plan.stats.get("successor_states", 0))
        tally.expanded += int(plan.stats.get("expanded", 0))


def _step_record(step: PlanStep, result: SkillResult | StepOutcome) -> dict:
    return {
        "skill": step.skill,
        "object": step.object,
        "support": step.support,
        "params": {k: round(float(v), 5) for k, v in step.params.items()},
        "ok": result.ok,
        "reason": result.reason,
    }


def _finish(
    tally: TaskResult, scene: Scene, task: Task, domain: Domain, labels: Labels, category: str
) -> TaskResult:
    """Check the goal on the final full-geometry labels and settle the category."""
    goal = load_goal(task.goal_path, scene, domain)
    holds, truth = goal_achieved(goal, domain, labels)
    tally.failed_literals = [
        lit.text for lit, ok in zip(goal.literals, truth, strict=True) if not ok
    ]
    tally.success = bool(holds)
    tally.category = "success" if holds else category
    return tally


def _judge_partial(plan: Plan, scene: Scene, task: Task, domain: Domain, tally: TaskResult) -> None:
    """The verdict's other direction for a first plan not found: which budget ran out, and
    would the best partial plan, executed from the task's scene, have worked anyway?"""
    tally.exhausted = plan.stats.get("exhausted", {}).get("reason", "")
    if plan.steps:
        partial = execute_plan(scene, plan)
        goal = load_goal(task.goal_path, scene, domain)
        tally.partial_success = bool(goal_achieved(goal, domain, partial.after)[0])


def _open_loop(
    planning: _Planning, task: Task, scene: Scene, tally: TaskResult, domain: Domain
) -> TaskResult:
    plan = planning.plan(scene, task, tally)
    tally.found = plan.found
    tally.steps_planned = len(plan.steps)
    if not plan.found:
        tally.category = "no_plan"
        _judge_partial(plan, scene, task, domain, tally)
        return tally
    execution = execute_plan(scene, plan)
    tally.executed = [
        _step_record(s, r) for s, r in zip(plan.steps, execution.results, strict=False)
    ]
    tally.steps_executed = len(execution.results)
    tally.skill_failures = [r.reason for r in execution.results if not r.ok]
    category = "skill_failed" if not execution.completed else "goal_failed"
    return _finish(tally, scene, task, domain, execution.after, category)


#: The closed loop's stops (neurosym.closed_loop.STOPS) as the benchmark's categories, should
#: the goal not hold on full geometry (_finish).  This loop never replans "never" and its
#: executor does not judge, so the first three do not occur; they are named all the same.
LOOP_CATEGORIES = {
    "goal_holds": "goal_failed",
    "halted": "skill_failed",
    "plan_done": "goal_failed",
    "predicted_done": "goal_failed",
    "no_plan": "no_plan",
    "lost": "no_plan",
    "step_budget": "step_limit",
    "time_limit": "step_limit",
}


def _closed_loop(
    planning: _Planning, task: Task, scene: Scene, tally: TaskResult, domain: Domain
) -> TaskResult:
    """neurosym.closed_loop's loop on the task's world, from the task's scene and then
    through the task's own sensor.

    The simulator does not judge the goal along the way (a robot could not): the loop
    runs until the planner predicts the goal holds, finds no step, or spends its
    budgets, and the goal is then checked on the last observation's full geometry.
    """
    config = planning.config
    search = config.search()
    # each plan's budget for the deepest goal the step budget allows: a bound, not a target
    bound = resolve_budget(
        search.max_depth, search.max_nodes, search.time_limit, config.step_budget
    )
    loop = LoopConfig(
        max_steps=config.step_budget,
        time_limit=(config.step_budget + 1) * (bound.seconds + LOOP_STEP_SECONDS),
        memory=config.memory,
        planner=config.planner,
        search=search,
    )

    first: list[Plan] = []

    def count(plan: Plan) -> None:
        if not first:
            first.append(plan)
            tally.found, tally.steps_planned = plan.found, len(plan.steps)
        planning.count(plan, tally)

    observer = task.observer(config.seed)  # the task's sensor; the camera is the world's
    with SimExecutor(world_from_scene(scene), observer, judge=False) as executor:
        episode = run_closed_loop(
            executor,
            task.goal_path.read_text(encoding="utf-8"),
            domain,
            planning.successor,
            loop,
            goal_path=str(task.goal_path),
            on_plan=count,
            first=scene,
        )
        if executor.labels is None:  # the loop began from the task's scene and did nothing
            executor.observe()
        labels = executor.labels
    for s in episode.steps:
        tally.executed.append(_step_record(s.step, s.outcome))
        if not s.outcome.ok:
            tally.skill_failures.append(s.outcome.reason)
    tally.steps_executed = len(episode.steps)
    tally.reason = episode.reason
    if first and not first[0].found:  # its partial plan was followed, replanned step by step
        tally.exhausted = first[0].stats.get("exhausted", {}).get("reason", "")
    return _finish(tally, scene, task, domain, labels, LOOP_CATEGORIES[episode.stop])


def run_task(task: Task, config: EvalConfig, successor: Successor, domain: Domain) -> TaskResult:
    """Plan and execute one task under ``config``; see the module docstring."""
    start = time.perf_counter()
    tally = TaskResult(
        task.id, task.k, task.env, task.fingerprint(), config.as_json(), False, False, "no_plan"
    )
    scene = load_scene(task.scene_path)
    planning = _Planning(successor, domain, config)
    run = _closed_loop if config.closed_loop else _open_loop
    try:
        result = run(planning, task, scene, tally, domain)
    except NeurosymError:
        raise  # bad input: the whole run stops with the message
    except Exception as exc:  # recorded as the task's outcome, see CATEGORIES
        result = tally
        result.success, result.category = False, "error"
        result.error = f"{type(exc).__name__}: {exc}"
    result.planning_seconds = round(result.planning_seconds, 4)
    result.seconds = round(time.perf_counter() - start, 3)
    return result


# -- many tasks, resumably --------------------------------------------------


@dataclass(frozen=True)
class _Shared:
    """What every task of one evaluation shares: the configuration and the model's files.

    The model travels as bytes (None: the oracle), so that a worker on another
    machine needs neither a copy of it nor a shared file system; ``digest`` names
    them for the once-per-process load and is stamped on every result, so that a
    rerun knows which model planned what it finds.
    """

    config: EvalConfig
    model: dict[str, bytes] | None
    digest: str
    threads: int | None


@dataclass(frozen=True)
class _Job:
    """One task and the bytes of the files a run reads (scene and goal)."""

    task: Task
    files: dict[str, bytes]


def _shared(config: EvalConfig, threads: int | None) -> _Shared:
    if config.model == "oracle":
        return _Shared(config, None, "oracle", threads)
    from neurosym.planner.latent import resolve_model_dir

    folder = Path(resolve_model_dir(config.model))  # a missing model fails here, not in workers
    files = {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file()}
    h = hashlib.sha256()
    for name, data in files.items():
        h.update(name.encode() + b"\0" + data)
    return _Shared(config, files, h.hexdigest(), threads)


_WORKER: dict = {}


def _successor(shared: _Shared) -> tuple[Successor, Domain]:
    """The successor, loaded once per process; one torch thread each when processes share
    cores.  A model is unpacked into a folder of this process, kept while it is in use."""
    if _WORKER.get("key") != (shared.config, shared.digest):
        domain = default_domain()
        model = "oracle"
        if shared.model is not None:
            if shared.threads:
                use_planning_threads(shared.threads)
            folder = tempfile.TemporaryDirectory(prefix="neurosym-model-")
            for name, data in shared.model.items():
                (Path(folder.name) / name).write_bytes(data)
            _WORKER["model_folder"], model = folder, folder.name
        _WORKER["successor"] = make_successor(model, domain)
        _WORKER.update(key=(shared.config, shared.digest), domain=domain)
    return _WORKER["successor"], _WORKER["domain"]


def _work(shared: _Shared, job: _Job) -> TaskResult:
    """One task, run from its files' bytes in a private folder: the caller writes the result."""
    successor, domain = _successor(shared)
    with tempfile.TemporaryDirectory(prefix="neurosym-eval-") as work:
        for name, data in job.files.items():
            (Path(work) / name).write_bytes(data)
        try:
            task = replace(job.task, folder=Path(work))
            result = run_task(task, shared.config, successor, domain)
        except NeurosymError as exc:  # name the task's own files, not this private copy
            raise NeurosymError(str(exc).replace(work, str(job.task.folder))) from None
    result.model_digest = shared.digest
    return result


def save_result(result: TaskResult, path: Path) -> None:
    write_text(path, json.dumps(result.as_json(), indent=1) + "\n")


def _done(path: Path, task: Task, config: EvalConfig, digest: str) -> TaskResult | None:
    """The finished result of ``task`` under ``config`` and the model ``digest`` names at
    ``path``, if there is one."""
    if not path.is_file():
        return None
    data = read_json(path, "benchmark result")
    if not isinstance(data, dict):
        raise NeurosymError(f"{path}: a benchmark result is a JSON object.")
    result = TaskResult.from_json(data, str(path))
    if result.config != config.as_json():
        raise NeurosymError(
            f"{path} was made with another configuration ({result.config}); use another --out, "
            "or delete the folder to start over."
        )
    if result.fingerprint != task.fingerprint():
        raise NeurosymError(
            f"{path} belongs to another version of {task.id} (its scene or goal changed); "
            "use another --out, or delete the folder to start over."
        )
    if result.model_digest != digest:
        raise NeurosymError(
            f"{path} was planned by another model (its files' digest is "
            f"{result.model_digest[:12] or 'not recorded'}, the model now is {digest[:12]}); "
            "use another --out, or delete the folder to start over."
        )
    return result


def evaluate(
    tasks: TaskSet,
    config: EvalConfig,
    results_dir: str | os.PathLike,
    workers: int = 1,
    progress: Callable[[int, int], ProgressBar] | None = None,
    engine: Engine | None = None,
) -> list[TaskResult]:
    """Results of every task under ``config``, running only those not finished before.

    ``progress(total, done)`` makes a progress bar (tqdm's ``update`` and
    ``close``); tasks run on ``engine`` (default: ``workers`` local processes),
    and each result is written here as it arrives.
    """
    config = config.for_tasks(tasks)
    engine = engine or Processes(workers)
    shared = _shared(config, 1 if engine.parallel else None)
    out = Path(results_dir)
    out.mkdir(parents=True, exist_ok=True)
    results: dict[str, TaskResult] = {}
    todo = []
    for task in tasks.tasks:
        done = _done(out / f"{task.id}.json", task, config, shared.digest)
        if done is None:
            files = ("scene.npz", "goal.g")
            todo.append(_Job(task, {name: (task.folder / name).read_bytes() for name in files}))
        else:
            results[task.id] = done
    bar = progress(len(tasks.tasks), len(results)) if progress else None
    try:
        running = engine.map(_work, shared, todo, name=lambda job: str(job.task.folder))
        with closing(running):  # stopped early, the engine stops its workers at once
            for _, result in running:
                save_result(result, out / f"{result.id}.json")
                results[result.id] = result
                if bar is not None:
                    bar.update()
    finally:
        if bar is not None:
            bar.close()
    return [results[t.id] for t in tasks.tasks]
