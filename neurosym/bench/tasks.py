"""Benchmark tasks: a scene, a goal that needs k skills, and a witness plan that achieves it.

A task is made in the simulator, never written by hand, so that its goal is
known to be reachable in physics: a fresh world of the requested environment
and object split, then k random skills on k *different* objects
(:func:`neurosym.sim.proposals.random_skill`), each kept only if it completed,
respected the domain's precondition, and made some relation of its object true
that was false before.  The goal is one literal per moved object, each false
in the first state, made true by that object's step and still true at the end
(from full-geometry labels).  The last step's literal is false after steps
0..k-1, so the witness needs all k steps; placement literals (``on`` /
``inside`` an environment part) are preferred because only moving that
object can make them true.  Every object a goal names is in view in the first
observation: a planner cannot be asked about a segment it has never seen.

The witness is recorded as it would be replayed: every candidate step runs on
a world rebuilt from the saved scene plus the steps accepted so far (a failed
or useless step is undone by rebuilding), and the finished task is replayed
from its files (:func:`neurosym.sim.execute.execute_plan`) and kept only if
the goal holds again.  A rejected world seed is replaced by the next one,
boundedly.  Everything is drawn from one generator per task, seeded with
(set seed, k, index, attempt), so a task set is a pure function of its
settings.

What the worlds are drawn from can differ from what a model was trained on,
so that planning is measured on worlds it never saw: ``camera`` names a
:data:`neurosym.sim.camera.CAMERA_RANGES` preset, ``library`` a
:data:`neurosym.sim.objects.LIBRARIES` entry, and ``noise`` renders every
observation through the realistic sensor (:class:`neurosym.sim.noise.SensorNoise`,
drawn from a generator of its own, so the skills drawn do not depend on it).
The world's camera travels in the scene's ``sim`` record, so everything that
rebuilds the world from the task (replay, ``neurosym eval``) sees it from the
same pose; a noisy task's ``meta.json`` says so, and the closed loop of
``neurosym eval`` then re-observes through the same sensor.  The defaults draw
exactly the tasks they always drew.

Files per task, ordinary enough for any planner: ``scene.npz`` (the first
observation, with its ``sim`` key), ``goal.g``, ``witness.json`` (a
plan.json) and ``meta.json``; the set's ``tasks.json`` indexes them.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import tempfile
import time
from collections.abc import Callable
from contextlib import closing
from dataclasses import dataclass, fields, replace
from functools import partial
from pathlib import Path

import numpy as np

from neurosym.atomic import write_text
from neurosym.engines import Engine, Processes, ProgressBar
from neurosym.errors import NeurosymError
from neurosym.grounding import BELIEF
from neurosym.jsonfile import read_json
from neurosym.lang.domain import Domain, default_domain
from neurosym.lang.goal import Goal, compile_goal, load_goal, scene_info
from neurosym.plan import Plan, PlanStep, load_plan, save_plan
from neurosym.planner.choices import Choice, ChoiceGenerator
from neurosym.relations import RELATIONS, relation_tensor
from neurosym.scene import Scene, load_scene, save_scene, scene_arrays
from neurosym.sim.camera import CAMERA_RANGES, camera_range
from neurosym.sim.execute import execute_plan, goal_achieved
from neurosym.sim.executor import Observer
from neurosym.sim.furniture import FAMILIES
from neurosym.sim.labels import Labels
from neurosym.sim.noise import SensorNoise
from neurosym.sim.objects import LIBRARIES
from neurosym.sim.placement import free_spot
from neurosym.sim.proposals import execute_step, random_skill, skill_step
from neurosym.sim.scenes import NUM_OBJECTS, generate_world, observe, world_from_scene
from neurosym.sim.world import World

TASKS_FORMAT = "neurosym.bench-tasks/1"
TASK_FORMAT = "neurosym.bench-task/1"
#: Object libraries a task set may draw from (neurosym.sim.objects' splits).
SPLITS = ("train", "heldout")
#: Predicates goals are made of, in order of preference within a tier (see _tier).
GOAL_PREDICATES = ("on", "inside", "left", "right", "front", "behind")
#: Each step moves a different object, so k is bounded by the objects a world can hold:
#: worlds get more objects than usual (up to this many) only where k asks for them.
MAX_K = 8
#: Kinds of task a set may hold: ``mixed`` (any skill, any purposeful literal) and
#: ``one_support`` (every step puts its object on or into one and the same support, so
#: the goal asks for several objects on one shelf layer, table or tray).
TASK_FAMILIES = ("mixed", "one_support")
#: Tasks per plan length at most (four-digit task ids).
MAX_PER_K = 2000
#: World seeds tried for one task before giving up.  One support's four-step table tasks
#: took more than 60 on two seeds (27 and 28): most worlds there have no purposeful step
#: onto the shared support, or too few objects in view.
SEED_ATTEMPTS = 200
#: Skill proposals tried for one witness step before the world seed is given up.
STEP_TRIES = 24
#: Wall-clock bound on making one task (seconds); beyond it the set cannot be made.
TASK_TIME_LIMIT = 600.0
TASK_FILES = ("scene.npz", "goal.g", "witness.json", "meta.json")
#: A task id names its folder and its result file, so it is one plain path part, short
#: enough for any file system's names (255 bytes) with its result file's suffix.
TASK_ID = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_-]{0,127}\Z")


#: Observes a world: the scene and labels of :func:`neurosym.sim.scenes.observe`.
def task_observer(noise: bool, seed: list[int]) -> Observer:
    """Clean observations, or the realistic sensor's drawn from a generator seeded with
    ``seed`` (its own: the other draws do not change with the noise)."""
    if not noise:
        return observe
    return partial(observe, noise=SensorNoise(), rng=np.random.default_rng(seed))


def check_worlds(camera: object, library: object, noise: object) -> None:
    """What worlds are drawn with, read from a command line or a file: one readable error
    for each kind of mistake."""
    if not isinstance(camera, str) or camera not in CAMERA_RANGES:
        raise NeurosymError(
            f"unknown camera range {camera!r}; expected one of {', '.join(CAMERA_RANGES)}."
        )
    if not isinstance(library, str) or library not in LIBRARIES:
        raise NeurosymError(
            f"unknown object library {library!r}; expected {' or '.join(LIBRARIES)}."
        )
    if not isinstance(noise, bool):
        raise NeurosymError(
            f"noise must be true or false (the realistic sensor or clean views), got {noise!r}."
        )


@dataclass(frozen=True)
class TaskSettings:
    """What a task set is a function of: plan lengths, tasks per length, environments,
    object split, seed and task family, and what the worlds are drawn with: camera range,
    object library and sensor (see the module docstring)."""

    ks: tuple[int, ...]
    n: int
    envs: tuple[str, ...]
    split: str = "heldout"
    seed: int = 0
    family: str = "mixed"
    camera: str = "default"
    library: str = "classic"
    noise: bool = False

    def __post_init__(self) -> None:
        """Settings come from the command line: one readable error for each kind of mistake."""
        if not self.ks or any(
            isinstance(k, bool) or not isinstance(k, int) or not 1 <= k <= MAX_K for k in self.ks
        ):
            raise NeurosymError(
                f"plan lengths must be integers from 1 to {MAX_K} (each step moves a different "
                f"object and a world holds at most {MAX_K}), got {list(self.ks)!r}."
            )
        if len(set(self.ks)) != len(self.ks):
            raise NeurosymError(f"plan lengths are listed twice in {list(self.ks)!r}.")
        if isinstance(self.n, bool) or not isinstance(self.n, int) or not 1 <= self.n <= MAX_PER_K:
            raise NeurosymError(
                f"tasks per plan length must be an integer from 1 to {MAX_PER_K}, got {self.n!r}."
            )
        bad = [e for e in self.envs if e not in FAMILIES]
        if not self.envs or bad:
            raise NeurosymError(
                f"unknown environment(s) {', '.join(map(repr, bad)) or '(none given)'}; "
                f"expected a comma-separated list of {', '.join(FAMILIES)}."
            )
        if self.split not in SPLITS:
            raise NeurosymError(
                f"unknown object split {self.split!r}; expected {' or '.join(SPLITS)}."
            )
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise NeurosymError(f"the seed must be an integer >= 0, got {self.seed!r}.")
        if self.family not in TASK_FAMILIES:
            raise NeurosymError(
                f"unknown task family {self.family!r}; expected {' or '.join(TASK_FAMILIES)}."
            )
        check_worlds(self.camera, self.library, self.noise)

    def worlds(self) -> dict:
        """What the worlds are drawn with: camera range, object library, sensor noise."""
        return {"camera": self.camera, "library": self.library, "noise": self.noise}

    def as_json(self) -> dict:
        return {
            "k": list(self.ks),
            "n": self.n,
            "env": list(self.envs),
            "objects": self.split,
            "seed": self.seed,
            "family": self.family,
            **self.worlds(),
        }

    @classmethod
    def from_json(cls, data: dict, where: str) -> TaskSettings:
        try:
            return cls(
                tuple(data["k"]),
                data["n"],
                tuple(data["env"]),
                data["objects"],
                data["seed"],
                data.get("family", "mixed"),  # sets made before families were mixed
                # sets made before these settings drew the original worlds
                *(data.get(key, default) for key, default in DEFAULT_WORLDS.items()),
            )
        except (KeyError, TypeError, ValueError, OverflowError) as exc:
            raise NeurosymError(f"{where}: malformed task-set settings ({exc!r}).") from None

    def slots(self) -> list[tuple[str, int, str, int]]:
        """(task id, k, environment, index within k) of every task, in file order.

        Environments take turns within each plan length, so every k is split
        evenly between them.
        """
        out = []
        for k in self.ks:
            for i in range(self.n):
                out.append((f"task_{len(out) + 1:04d}", k, self.envs[i % len(self.envs)], i))
        return out


#: What the worlds are drawn with by default, and what those of a set made before these
#: settings existed were drawn with.
DEFAULT_WORLDS = {
    f.name: f.default for f in fields(TaskSettings) if f.name in ("camera", "library", "noise")
}


@dataclass(frozen=True)
class Task:
    """One task as it lies in its folder; ``camera``, ``library`` and ``noise`` are what its
    world was drawn and observed with (:class:`TaskSettings`)."""

    id: str
    k: int
    env: str
    seed: int
    split: str
    literals: tuple[str, ...]
    folder: Path
    camera: str = "default"
    library: str = "classic"
    noise: bool = False

    @property
    def scene_path(self) -> Path:
        return self.folder / "scene.npz"

    @property
    def goal_path(self) -> Path:
        return self.folder / "goal.g"

    @property
    def witness_path(self) -> Path:
        return self.folder / "witness.json"

    def worlds(self) -> dict:
        """What the task's world was drawn and observed with (as :meth:`TaskSettings.worlds`)."""
        return {"camera": self.camera, "library": self.library, "noise": self.noise}

    def observer(self, seed: int = 0) -> Observer:
        """How to observe the task's world again: its sensor, noisy if the task was.

        The camera is the world's own (it travels in the scene's ``sim`` record);
        a noisy sensor draws from a generator of (``seed``, the task's world seed).
        """
        return task_observer(self.noise, [seed, self.seed, 3])

    def fingerprint(self) -> str:
        """Hash of the scene's arrays and the goal text: a result belongs to exactly these.

        Arrays, not file bytes: a zip archive stamps its members with the time
        of writing, so the same task made twice differs in bytes only there.
        Worlds drawn with other than the default camera, library or sensor are
        hashed too (the sensor decides what the closed loop sees); the
        defaults add nothing, so results of older sets keep their fingerprints.
        """
        h = hashlib.sha256()
        arrays = scene_arrays(load_scene(self.scene_path))
        for key in sorted(arrays):
            a = np.ascontiguousarray(arrays[key])
            h.update(f"{key}:{a.dtype.str}:{a.shape}".encode())
            h.update(a.tobytes())
        h.update(self.goal_path.read_bytes())
        if self.worlds() != DEFAULT_WORLDS:
            h.update(json.dumps(self.worlds(), sort_keys=True).encode())
        return h.hexdigest()[:16]

    def index_entry(self) -> dict:
        return {
            "id": self.id,
            "k": self.k,
            "env": self.env,
            "seed": self.seed,
            "split": self.split,
            "literals": list(self.literals),
        }


@dataclass(frozen=True)
class TaskSet:
    folder: Path
    settings: TaskSettings
    tasks: tuple[Task, ...]


# -- literals ---------------------------------------------------------------


def _truth(rel: np.ndarray) -> dict[str, np.ndarray]:
    """(S, S) truth of every goal predicate from a relation tensor in RELATIONS order.

    ``on`` is derived as the domain derives it.
    """
    out = {r: rel[:, :, RELATIONS.index(r)] for r in GOAL_PREDICATES if r != "on"}
    out["on"] = rel[:, :, RELATIONS.index("above")] & rel[:, :, RELATIONS.index("contact")]
    return out


@dataclass(frozen=True)
class _Candidate:
    predicate: str
    obj: int
    other: int


def _achieved_by(draft: _Draft, step: int, obj: int, others: list[int]) -> list[_Candidate]:
    """Literals about ``obj`` that step ``step`` achieved and that still hold now.

    In full geometry: false in states 0..step-1, true in states step..now.
    In the view (the geometric grounding of the observed points): false in
    the first observation and true in the latest one, so that the goal's
    truth can be read from what a planner is given, not only from geometry
    no sensor sees.
    """
    others = [s for s in others if s != obj]
    out = []
    for pred in GOAL_PREDICATES:
        series = np.stack([t[pred][obj, others] for t in draft.tables])  # (T, len(others))
        ok = ~series[:step].any(axis=0) & series[step:].all(axis=0)
        ok &= ~draft.views[0][pred][obj, others] & draft.views[-1][pred][obj, others]
        out += [_Candidate(pred, obj, others[j]) for j in np.flatnonzero(ok)]
    return out


def _tier(c: _Candidate, kinds: tuple[str, ...]) -> int:
    """Placement on/in an environment part first: only moving the object achieves it."""
    placement = c.predicate in ("on", "inside")
    return (0 if placement else 2) + (0 if kinds[c.other] == "environment" else 1)


# -- making one task --------------------------------------------------------


class _Rejected(Exception):
    """This world seed gives no task; the reason goes to the attempt log."""


@dataclass
class _Draft:
    """A task in the making: the first scene, the steps kept and the states they lead to.

    ``tables`` hold each state's predicate truth in full geometry, ``views``
    the same from that state's observed points.
    """

    scene: Scene
    steps: list[PlanStep]
    tables: list[dict[str, np.ndarray]]
    views: list[dict[str, np.ndarray]]
    labels: list[Labels]

    def extended(self, step: PlanStep, view: Scene, labels: Labels) -> _Draft:
        return _Draft(
            self.scene,
            [*self.steps, step],
            [*self.tables, _truth(labels.relations)],
            [*self.views, _truth(relation_tensor(view.boxes()))],
            [*self.labels, labels],
        )


def _replay(scene: Scene, steps: list[PlanStep]) -> World:
    """The world of ``scene`` with ``steps`` executed: exactly what a replay will see."""
    world = world_from_scene(scene)
    for step in steps:
        if not execute_step(world, step).ok:
            world.close()
            raise _Rejected("an accepted step failed when replayed")
    return world


def _in_bounds(step: PlanStep, domain: Domain) -> bool:
    skill = domain.skills[step.skill]
    low, high = skill.bounds
    values = np.array([step.params[n] for n in skill.param_names])
    return bool(np.all(values >= low) and np.all(values <= high))


def _witness_step(
    world: World,
    draft: _Draft,
    rng: np.random.Generator,
    domain: Domain,
    choices: ChoiceGenerator,
    eligible: set[str],
    others: list[int],
    family: str,
    look: Observer,
) -> tuple[World, _Draft | None]:
    """Try proposals until one is purposeful and keeps every earlier step purposeful.

    Returns the (possibly rebuilt) world and the draft with the step, or None.
    """
    names = draft.scene.names
    labels = draft.labels[-1]
    rel = labels.relations[:, :, [RELATIONS.index(r) for r in domain.relations]]
    movable = np.array([k == "object" for k in labels.kind], np.float64)
    for _ in range(STEP_TRIES):
        proposal = _propose(world, draft, rng, family, eligible)
        if proposal is None or proposal.object not in eligible or not _in_bounds(proposal, domain):
            continue
        support = names.index(proposal.support) if proposal.support else -1
        choice = Choice(proposal.skill, names.index(proposal.object), support)
        if (
            choices.precondition_probability(choice, rel[None].astype(float), movable[None])[0]
            < BELIEF
        ):
            continue
        if execute_step(world, proposal).ok:
            grown = draft.extended(proposal, *look(world))
            moved = [names.index(s.object) for s in grown.steps]
            if all(_achieved_by(grown, j + 1, o, others) for j, o in enumerate(moved)) and (
                family != "one_support" or _on_shared_support(grown, others)
            ):
                eligible.discard(proposal.object)
                return world, grown
        # A failed or useless step changed the world: go back to the accepted prefix.
        world.close()
        world = _replay(draft.scene, draft.steps)
    return world, None


def _shared_literals(draft: _Draft, step: int, others: list[int]) -> list[_Candidate]:
    """What step ``step`` (from 1) achieved about the first step's support: on or inside it."""
    names = draft.scene.names
    support = names.index(draft.steps[0].support)
    found = _achieved_by(draft, step, names.index(draft.steps[step - 1].object), others)
    return [c for c in found if c.other == support and c.predicate in ("on", "inside")]


def _on_shared_support(draft: _Draft, others: list[int]) -> bool:
    """Every step so far put its object on or into the first step's support, and it stays."""
    return all(_shared_literals(draft, j + 1, others) for j in range(len(draft.steps)))


def _propose(
    world: World, draft: _Draft, rng: np.random.Generator, family: str, eligible: set[str]
) -> PlanStep | None:
    """A random skill; for ``one_support``, a placement onto the first step's support."""
    if family == "mixed":
        return random_skill(world, rng)
    support = draft.steps[0].support if draft.steps else None
    pool = sorted(eligible)
    name = pool[int(rng.integers(len(pool)))]
    spot = free_spot(world, name, rng, on=support)
    return None if spot is None else skill_step("pick_place", name, spot.xyz, spot.support)


def _goal_text(task_id: str, k: int, env: str, literals: list[str]) -> str:
    header = f"# {task_id}: {k}-step task in a {env} world (made by 'neurosym tasks')\n"
    return header + "\n".join(literals) + "\n"


def _attempt(
    k: int,
    env: str,
    settings: TaskSettings,
    rng: np.random.Generator,
    domain: Domain,
    look: Observer,
) -> tuple[Scene, list[PlanStep], list[_Candidate], list[Labels], int]:
    """One world seed: the scene, witness, chosen literals, states and seed, or _Rejected.

    ``look`` observes (the set's sensor); the world is drawn with the set's camera
    range and object library.
    """
    world_seed = int(rng.integers(2**31 - 1))
    count = int(rng.integers(max(k, NUM_OBJECTS[0]), max(k, NUM_OBJECTS[1]) + 1))
    span = camera_range(settings.camera)
    with generate_world(env, world_seed, settings.split, count, span, settings.library) as world:
        scene, first = look(world)
    names = scene.names
    observed = scene.observed
    eligible = {
        n for n, kind, o in zip(names, scene.kind, observed, strict=True) if o and kind == "object"
    }
    if len(eligible) < k:
        raise _Rejected(f"only {len(eligible)} objects in view, {k} needed")
    # Frames (a shelf's walls and back) enclose the whole shelf: relations to them say nothing.
    others = [i for i in range(len(names)) if observed[i] and first.types[i] != "frame"]
    info = scene_info(scene, domain)
    choices = ChoiceGenerator(scene, domain, Goal((), names, info.types))
    draft = _Draft(
        scene, [], [_truth(first.relations)], [_truth(relation_tensor(scene.boxes()))], [first]
    )
    world = world_from_scene(scene)
    try:
        for j in range(k):
            world, grown = _witness_step(
                world, draft, rng, domain, choices, eligible, others, settings.family, look
            )
            if grown is None:
                raise _Rejected(f"no purposeful step {j + 1} in {STEP_TRIES} tries")
            draft = grown
    finally:
        world.close()
    chosen = []
    for j, step in enumerate(draft.steps):
        found = _achieved_by(draft, j + 1, names.index(step.object), others)
        if settings.family == "one_support":
            found = _shared_literals(draft, j + 1, others)
        best = min(_tier(c, scene.kind) for c in found)
        pool = [c for c in found if _tier(c, scene.kind) == best]
        chosen.append(pool[int(rng.integers(len(pool)))])
    return scene, draft.steps, chosen, draft.labels, world_seed


def _literal_text(c: _Candidate, names: tuple[str, ...]) -> str:
    return f"{c.predicate}({names[c.obj]}, {names[c.other]})"


def _witness_plan(goal: str, steps: list[PlanStep]) -> Plan:
    return Plan(goal, True, tuple(steps), {"source": "witness"})


def _check_states(goal: Goal, domain: Domain, labels: list[Labels]) -> None:
    """The goal must fail before the last step and hold after it, by the evaluator's own test."""
    held = [goal_achieved(goal, domain, lab)[0] for lab in labels]
    if any(held[:-1]) or not held[-1]:
        raise RuntimeError(
            f"task literals disagree with goal_achieved: goal holds in states {held}; "
            "the benchmark's literal table and the evaluator must use the same relations."
        )


def _replays(folder: Path, domain: Domain) -> bool:
    """Replay the witness from the written files, as any evaluator would."""
    scene = load_scene(folder / "scene.npz")
    goal = load_goal(folder / "goal.g", scene, domain)
    plan = load_plan(str(folder / "witness.json"), domain, scene.names)
    execution = execute_plan(scene, plan)
    return execution.completed and goal_achieved(goal, domain, execution.after)[0]


#: One task to make, as :meth:`TaskSettings.slots` lists it: (task id, k, environment, index).
Slot = tuple[str, int, str, int]


def make_task(settings: TaskSettings, slot: Slot) -> tuple[Task, dict[str, bytes]]:
    """Make one task, trying world seeds until one works: its record and its files' bytes.

    A pure function of the settings and the slot, so that any engine
    (``neurosym.engines``) may run it on any machine: the witness is replayed from
    real files in a private temporary folder, and :func:`write_task` puts them in
    the set's folder.  The record's ``folder`` is the task id until then.
    """
    task_id, k, env, index = slot
    domain = default_domain()
    deadline = time.perf_counter() + TASK_TIME_LIMIT
    reasons: dict[str, int] = {}
    with tempfile.TemporaryDirectory(prefix="neurosym-task-") as work:
        tmp = Path(work)
        for attempt in range(SEED_ATTEMPTS):
            if time.perf_counter() > deadline:
                break
            rng = np.random.default_rng(np.random.SeedSequence([settings.seed, k, index, attempt]))
            look = task_observer(settings.noise, [settings.seed, k, index, attempt, 1])
            try:
                scene, steps, chosen, labels, world_seed = _attempt(
                    k, env, settings, rng, domain, look
                )
            except _Rejected as why:
                reasons[str(why)] = reasons.get(str(why), 0) + 1
                continue
            literals = [_literal_text(c, scene.names) for c in chosen]
            text = _goal_text(task_id, k, env, literals)
            goal = compile_goal(text, scene, domain)
            _check_states(goal, domain, labels)
            save_scene(scene, tmp / "scene.npz")
            write_text(tmp / "goal.g", text)
            save_plan(_witness_plan(" and ".join(literals), steps), tmp / "witness.json")
            if not _replays(tmp, domain):
                why = "the witness did not replay"
                reasons[why] = reasons.get(why, 0) + 1
                continue
            meta = {
                "format": TASK_FORMAT,
                "id": task_id,
                "k": k,
                "env": env,
                "seed": world_seed,
                "split": settings.split,
                **settings.worlds(),
                "index": index,
                "attempt": attempt,
                "literals": literals,
                "moved": [s.object for s in steps],
                "objects": sum(kd == "object" for kd in scene.kind),
                "hidden_at_end": [
                    n
                    for n in labels[-1].hidden()
                    if labels[-1].kind[labels[-1].names.index(n)] == "object"
                ],
                "settings": settings.as_json(),
            }
            write_text(tmp / "meta.json", json.dumps(meta, indent=1) + "\n")
            files = {name: (tmp / name).read_bytes() for name in TASK_FILES}
            task = Task(
                task_id,
                k,
                env,
                world_seed,
                settings.split,
                tuple(literals),
                Path(task_id),
                **settings.worlds(),
            )
            return task, files
    summary = "; ".join(f"{why} ({n}x)" for why, n in sorted(reasons.items())) or "out of time"
    worlds = "" if settings.worlds() == DEFAULT_WORLDS else f", {_worlds_text(settings)}"
    tried = sum(reasons.values())
    if tried >= SEED_ATTEMPTS:
        spent = f"all {tried} world seeds it may try"
    else:
        spent = f"{tried} world seeds in the {TASK_TIME_LIMIT:.0f} s it may take"
    raise NeurosymError(
        f"could not make {task_id} ({k} steps, {env}, {settings.split} objects{worlds}) from "
        f"{spent}: {summary}. Ask for shorter plans or another environment."
    )


def _worlds_text(settings: TaskSettings) -> str:
    sensor = "noisy" if settings.noise else "clean"
    return f"{settings.camera} camera, {settings.library} library, {sensor} sensor"


def write_task(out: Path, task: Task, files: dict[str, bytes]) -> Task:
    """Put a made task's files in ``out/<id>``, replacing the folder whole."""
    folder = out / task.id
    tmp = folder.with_name(f".{folder.name}.tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    for name, data in files.items():
        (tmp / name).write_bytes(data)
    shutil.rmtree(folder, ignore_errors=True)
    os.replace(tmp, folder)
    return replace(task, folder=folder)


# -- task sets --------------------------------------------------------------


def _read_json(path: Path) -> dict:
    data = read_json(path, "task-set file")
    if not isinstance(data, dict):
        raise NeurosymError(f"{path}: expected a JSON object.")
    return data


def _task_from_meta(folder: Path, meta: dict) -> Task:
    """The task a meta.json describes; one of a set made before the camera, library and
    sensor were settings has the original ones."""
    worlds = {key: meta.get(key, default) for key, default in DEFAULT_WORLDS.items()}
    try:
        check_worlds(**worlds)
    except NeurosymError as exc:
        raise NeurosymError(f"{folder / 'meta.json'}: malformed task record ({exc})") from None
    try:
        return Task(
            str(meta["id"]),
            int(meta["k"]),
            str(meta["env"]),
            int(meta["seed"]),
            str(meta["split"]),
            tuple(str(x) for x in meta["literals"]),
            folder,
            worlds["camera"],
            worlds["library"],
            worlds["noise"],
        )
    except (KeyError, TypeError, ValueError, OverflowError) as exc:
        raise NeurosymError(f"{folder / 'meta.json'}: malformed task record ({exc!r}).") from None


def _finished(folder: Path, settings: TaskSettings, task_id: str, k: int, env: str) -> Task | None:
    """The task already in ``folder`` if an earlier run of the same settings finished it."""
    if not all((folder / f).is_file() for f in TASK_FILES):
        return None
    meta = _read_json(folder / "meta.json")
    recorded = meta.get("settings")
    # read back, so that a task written before the newer settings existed matches their defaults
    if not isinstance(recorded, dict) or TaskSettings.from_json(recorded, str(folder)) != settings:
        raise NeurosymError(
            f"{folder} holds a task of another task set ({recorded!r}); use another "
            "--out folder, or the same settings to finish the set."
        )
    task = _task_from_meta(folder, meta)
    return task if (task.id, task.k, task.env) == (task_id, k, env) else None


def generate_tasks(
    out_dir: str | os.PathLike,
    settings: TaskSettings,
    progress: Callable[[int, int], ProgressBar] | None = None,
    workers: int = 1,
    engine: Engine | None = None,
) -> TaskSet:
    """Make (or finish making) the task set of ``settings`` in ``out_dir``.

    Tasks an interrupted run finished are kept; an index of another set is
    an error, so two sets never mix in one folder.  The missing tasks are made
    on ``engine`` (default: ``workers`` local processes) and written here as
    they arrive; ``progress(total, done)`` makes a progress bar.
    """
    out = Path(out_dir)
    index = out / "tasks.json"
    if index.exists():
        old = TaskSettings.from_json(_read_json(index).get("settings", {}), str(index))
        if old != settings:
            raise NeurosymError(
                f"{out} holds another task set ({old.as_json()}); use another --out folder, "
                "or the same settings to finish or re-check the set."
            )
    out.mkdir(parents=True, exist_ok=True)
    slots = settings.slots()
    made: dict[str, Task] = {}
    for task_id, k, env, _ in slots:
        task = _finished(out / task_id, settings, task_id, k, env)
        if task is not None:
            made[task_id] = task
    todo = [slot for slot in slots if slot[0] not in made]
    bar = progress(len(slots), len(made)) if progress else None
    engine = engine or Processes(workers)
    try:
        results = engine.map(make_task, settings, todo, name=lambda slot: str(out / slot[0]))
        with closing(results):  # stopped early, the engine stops its workers at once
            for _, (task, files) in results:
                made[task.id] = write_task(out, task, files)
                if bar is not None:
                    bar.update()
    finally:
        if bar is not None:
            bar.close()
    tasks = [made[task_id] for task_id, *_ in slots]
    data = {
        "format": TASKS_FORMAT,
        "settings": settings.as_json(),
        "tasks": [t.index_entry() for t in tasks],
    }
    write_text(index, json.dumps(data, indent=1) + "\n")
    return TaskSet(out, settings, tuple(tasks))


def load_tasks(folder: str | os.PathLike) -> TaskSet:
    """Read a task set's index and check that every task's files are there."""
    root = Path(folder)
    index = root / "tasks.json"
    if not os.path.isfile(index):  # False, not OSError, for a name the system refuses
        raise NeurosymError(
            f"{root}: no tasks.json here; make a task set with 'neurosym tasks --out {root}'."
        )
    data = _read_json(index)
    if data.get("format") != TASKS_FORMAT or not isinstance(data.get("tasks"), list):
        raise NeurosymError(f"{index}: not a task-set index (format {TASKS_FORMAT!r}).")
    settings = TaskSettings.from_json(data.get("settings", {}), str(index))
    tasks = []
    for entry in data["tasks"]:
        if not isinstance(entry, dict) or not isinstance(entry.get("id"), str):
            raise NeurosymError(f"{index}: every task entry needs an 'id'.")
        if not TASK_ID.match(entry["id"]):
            raise NeurosymError(
                f"{index}: task id {entry['id'][:80]!r} is not a folder name of the set; ids "
                "match [A-Za-z0-9_][A-Za-z0-9_-]*, at most 128 characters (no '/', '..' or "
                "other path parts)."
            )
        task_folder = root / entry["id"]
        missing = [f for f in TASK_FILES if not os.path.isfile(task_folder / f)]
        if missing:
            raise NeurosymError(f"{task_folder}: missing {', '.join(missing)}.")
        task = _task_from_meta(task_folder, _read_json(task_folder / "meta.json"))
        if task.id != entry["id"]:
            raise NeurosymError(
                f"{task_folder / 'meta.json'}: id {task.id!r} differs from the index's "
                f"{entry['id']!r}; the results of a task are named after its id."
            )
        tasks.append(task)
    return TaskSet(root, settings, tuple(tasks))
