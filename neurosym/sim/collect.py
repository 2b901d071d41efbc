"""Transition datasets for training: episodes of consecutive skills in physics.

Each episode is a fresh random world; K skills run one after another and the
world is observed before and after each, with labels from full geometry and
the commanded and achieved parameters (docs/ARCHITECTURE.md has the format).
Skills mix purposeful proposals (a free spot on another support, pushes
where the pusher has room), occluding ones at a controlled rate, and uniform
samples inside the domain's bounds, so that relation changes and no-changes
are both common.

Shards are the unit of work, resumption and determinism: shard k's episodes
depend only on (seed, k), a finished shard is written atomically and listed
in the manifest, and a restarted collection skips what is listed.
"""

from __future__ import annotations

import json
import math
import os
import time
from contextlib import closing
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from neurosym.atomic import write_text
from neurosym.engines import Engine, Processes
from neurosym.errors import NeurosymError
from neurosym.lang.domain import Domain, default_domain
from neurosym.plan import PlanStep
from neurosym.relations import RELATIONS, support_under
from neurosym.scene import atomic_savez, sample_points
from neurosym.sim.camera import camera_range
from neurosym.sim.furniture import FAMILIES, ORIGINAL_FAMILIES
from neurosym.sim.labels import Labels, newly_hidden
from neurosym.sim.noise import SensorNoise
from neurosym.sim.objects import LIBRARIES
from neurosym.sim.proposals import (
    execute_step,
    occluding_place,
    occluding_push,
    random_skill,
)
from neurosym.sim.scenes import generate_world, observe
from neurosym.sim.world import World

MANIFEST_FORMAT = "neurosym-transitions/1"
#: Segments an episode is padded to (furniture parts plus objects never exceed it).
MAX_SEGMENTS = 12


@dataclass(frozen=True)
class CollectSettings:
    """What to collect, and how.

    ``noise`` renders every observation through the realistic sensor
    (``neurosym.sim.noise.SensorNoise()``, drawn from a generator of its own,
    so a noisy and a clean collection with one seed run the same skills).  It
    is off here so that library callers keep the exact views they always had;
    the ``neurosym collect`` command turns it on unless given ``--no-noise``.

    What the worlds are drawn from, for an honest held-out protocol:
    ``camera`` names a :data:`neurosym.sim.camera.CAMERA_RANGES` preset;
    ``object_split`` is ``mixed`` (a ``heldout_fraction`` of the episodes
    draws held-out objects), ``train`` or ``heldout`` (every episode), and
    ``object_library`` a :data:`neurosym.sim.objects.LIBRARIES` entry;
    ``heldout_family`` names a furniture family held out of training, whose
    episodes (if ``envs`` has it) the evaluation reports apart.  The defaults
    draw exactly the worlds they always drew; ``train`` and ``heldout`` keep
    every episode's world seed, so two collections differing only there
    share their furniture and cameras.
    """

    envs: tuple[str, ...] = ORIGINAL_FAMILIES
    episodes: int = 100
    steps: int = 3
    seed: int = 0
    points: int = 128
    episodes_per_shard: int = 10
    heldout_fraction: float = 0.2
    occlusion_rate: float = 0.15
    uniform_rate: float = 0.15
    push_rate: float = 0.45
    objects: tuple[int, int] = (2, 6)
    noise: bool = False
    camera: str = "default"
    object_split: str = "mixed"
    object_library: str = "classic"
    heldout_family: str | None = None

    @property
    def shards(self) -> int:
        return math.ceil(self.episodes / self.episodes_per_shard)


def _uniform_proposal(
    world: World, domain: Domain, rng: np.random.Generator, push_rate: float
) -> PlanStep:
    objects = world.objects()
    name = objects[int(rng.integers(len(objects)))].name
    skill = domain.skills["push" if rng.random() < push_rate else "pick_place"]
    low, high = skill.bounds
    values = (float(v) for v in rng.uniform(low, high))
    return PlanStep(skill.name, name, dict(zip(skill.param_names, values, strict=True)))


def _propose(
    world: World, domain: Domain, rng: np.random.Generator, s: CollectSettings
) -> tuple[PlanStep, bool]:
    """The next skill, and whether it was meant to hide an object."""
    u = rng.random()
    if u < s.occlusion_rate:
        first, second = (occluding_push, occluding_place)
        if rng.random() < 0.5:
            first, second = second, first
        found = first(world, rng) or second(world, rng)
        if found is not None:
            return found, True
    if u < s.occlusion_rate + s.uniform_rate:
        return _uniform_proposal(world, domain, rng, s.push_rate), False
    found = random_skill(world, rng, p_push=s.push_rate)
    if found is None:
        return _uniform_proposal(world, domain, rng, s.push_rate), False
    return found, False


def _sample_observation(scene, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    s = scene.num_segments
    points = np.zeros((MAX_SEGMENTS, n, 3), np.float16)
    observed = np.zeros(MAX_SEGMENTS, bool)
    for i in range(s):
        own = scene.segment_points(i)
        if len(own):
            points[i] = sample_points(own, n, rng).astype(np.float16)
            observed[i] = True
    return points, observed


#: Worlds drawn before giving up on one in which some object found a place.
WORLD_TRIES = 20


def _world_with_objects(
    env: str, seed: int, split: str, count: int, settings: CollectSettings
) -> World:
    """A generated world holding at least one object (tiny furniture can fit none)."""
    span = camera_range(settings.camera)
    for attempt in range(WORLD_TRIES):
        world = generate_world(
            env, seed + attempt * 7919, split, count, span, settings.object_library
        )
        if world.objects():
            return world
        world.close()
    raise NeurosymError(f"no {env} world with objects found from seed {seed}.")


def collect_episode(
    env: str, seed: int, heldout: bool, settings: CollectSettings, domain: Domain
) -> dict[str, np.ndarray]:
    """One episode's arrays (without the leading E axis)."""
    rng = np.random.default_rng([seed, 1])
    k, n, smax = settings.steps, settings.points, MAX_SEGMENTS
    lo_n, hi_n = settings.objects
    count = int(rng.integers(lo_n, hi_n + 1))
    skills = tuple(domain.skills)
    d = max(len(sk.parameters) for sk in domain.skills.values())
    out = {
        "points": np.zeros((k + 1, smax, n, 3), np.float16),
        "observed": np.zeros((k + 1, smax), bool),
        "valid": np.zeros(smax, bool),
        "movable": np.zeros(smax, bool),
        "relations": np.zeros((k + 1, smax, smax, len(RELATIONS)), bool),
        "centre": np.zeros((k + 1, smax, 3), np.float32),
        "skill": np.zeros(k, np.int8),
        "target": np.zeros(k, np.int16),
        "support": np.full(k, -1, np.int16),
        "params": np.zeros((k, d), np.float32),
        "achieved": np.full((k, d), np.nan, np.float32),
        "step_ok": np.zeros(k, bool),
        "occluded": np.zeros(k, bool),
        "names": np.full(smax, "", dtype="<U32"),
    }
    split = "heldout" if heldout else "train"
    noise = SensorNoise() if settings.noise else None
    noise_rng = np.random.default_rng([seed, 2])
    with _world_with_objects(env, seed, split, count, settings) as world:
        scene, labels = observe(world, noise, noise_rng)
        s = scene.num_segments
        if s > smax:
            raise NeurosymError(f"episode seed {seed}: {s} segments exceed MAX_SEGMENTS={smax}")
        out["valid"][:s] = True
        out["movable"][:s] = np.array(scene.kind) == "object"
        out["names"][:s] = scene.names

        def record(t: int, scene, labels: Labels) -> None:
            out["points"][t], out["observed"][t] = _sample_observation(scene, n, rng)
            out["relations"][t, :s, :s] = labels.relations
            out["centre"][t, :s] = labels.position

        record(0, scene, labels)
        for t in range(k):
            proposal, _ = _propose(world, domain, rng, settings)
            target = scene.names.index(proposal.object)
            values = [proposal.params[n] for n in domain.skills[proposal.skill].param_names]
            params = np.asarray(values, np.float32)
            if proposal.skill == "pick_place":
                support = (
                    scene.names.index(proposal.support)
                    if proposal.support
                    else support_under(labels.boxes.lo, labels.boxes.hi, target, *values)
                )
                out["support"][t] = support
            result = execute_step(world, proposal)
            after_scene, after = observe(world, noise, noise_rng)
            out["skill"][t] = skills.index(proposal.skill)
            out["target"][t] = target
            out["params"][t, : len(params)] = params
            out["achieved"][t, : len(result.achieved)] = result.achieved
            out["step_ok"][t] = result.ok
            hidden = set(newly_hidden(labels, after))
            out["occluded"][t] = any(after.kind[after.names.index(h)] == "object" for h in hidden)
            record(t + 1, after_scene, after)
            scene, labels = after_scene, after
    return out


def _episode_plan(settings: CollectSettings, index: int) -> tuple[str, int, bool]:
    """Environment, world seed and object split of episode ``index``: a function of the seed."""
    rng = np.random.default_rng([settings.seed, index, 7])
    env = settings.envs[index % len(settings.envs)]
    heldout = bool(rng.random() < settings.heldout_fraction)
    if settings.object_split != "mixed":
        heldout = settings.object_split == "heldout"
    world_seed = int(rng.integers(0, 2**31 - 1))
    return env, world_seed, heldout


def collect_shard(settings: CollectSettings, shard: int) -> tuple[str, dict[str, np.ndarray]]:
    """Shard ``shard``'s file name and arrays: a pure function of the settings (seed included)
    and the index, so that any engine (``neurosym.engines``) may run it on any machine and
    the driver writes what it returns."""
    domain = default_domain()
    first = shard * settings.episodes_per_shard
    last = min(settings.episodes, first + settings.episodes_per_shard)
    episodes, envs, heldouts = [], [], []
    for e in range(first, last):
        env, world_seed, heldout = _episode_plan(settings, e)
        episodes.append(collect_episode(env, world_seed, heldout, settings, domain))
        envs.append(settings.envs.index(env))
        heldouts.append(heldout)
    arrays = {key: np.stack([ep[key] for ep in episodes]) for key in episodes[0]}
    arrays["env"] = np.array([FAMILIES.index(settings.envs[i]) for i in envs], np.int8)
    arrays["heldout"] = np.array(heldouts, bool)
    return f"shard_{shard:05d}.npz", arrays


#: Settings a manifest written before they existed implies.
_ORIGINAL_WORLDS = {
    "noise": False,
    "camera": "default",
    "object_split": "mixed",
    "object_library": "classic",
    "heldout_family": None,
}
OBJECT_SPLITS = ("mixed", "train", "heldout")


def check_world_settings(settings: CollectSettings) -> None:
    """Reject world settings the simulator does not know, naming the setting and the choices."""
    camera_range(settings.camera)
    if settings.object_split not in OBJECT_SPLITS:
        raise NeurosymError(
            f"unknown object split {settings.object_split!r}; "
            f"use one of {', '.join(OBJECT_SPLITS)}."
        )
    if settings.object_library not in LIBRARIES:
        raise NeurosymError(
            f"unknown object library {settings.object_library!r}; "
            f"use one of {', '.join(LIBRARIES)}."
        )
    if settings.heldout_family is not None and settings.heldout_family not in FAMILIES:
        raise NeurosymError(
            f"unknown held-out family {settings.heldout_family!r}; "
            f"expected one of {', '.join(FAMILIES)}."
        )


def _manifest(settings: CollectSettings, domain: Domain, finished: list[str]) -> dict:
    return {
        "format": MANIFEST_FORMAT,
        "relations": list(RELATIONS),
        "skills": {name: list(sk.param_names) for name, sk in domain.skills.items()},
        "param_bounds": {
            name: {"low": sk.bounds[0].tolist(), "high": sk.bounds[1].tolist()}
            for name, sk in domain.skills.items()
        },
        "envs": list(FAMILIES),
        "S": MAX_SEGMENTS,
        "P": settings.points,
        "K": settings.steps,
        "settings": {
            k: list(v) if isinstance(v, tuple) else v for k, v in asdict(settings).items()
        },
        "camera_range": asdict(camera_range(settings.camera)),
        "shards": sorted(finished),
        "episodes": sum(_shard_size(settings, s) for s in _indices(finished)),
        "transitions": sum(_shard_size(settings, s) for s in _indices(finished)) * settings.steps,
    }


def _indices(names: list[str]) -> list[int]:
    return [int(n[len("shard_") : -len(".npz")]) for n in names]


def _shard_size(settings: CollectSettings, shard: int) -> int:
    first = shard * settings.episodes_per_shard
    return min(settings.episodes, first + settings.episodes_per_shard) - first


def _resume(out: Path, settings: CollectSettings) -> list[str]:
    """Shards already finished with the same settings; an error for other settings."""
    path = out / "manifest.json"
    if not path.exists():
        return []
    try:
        old = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise NeurosymError(f"{path}: cannot read the existing manifest ({exc}).") from None
    mine = _manifest(settings, default_domain(), [])["settings"]
    theirs = old.get("settings")
    if isinstance(theirs, dict):
        # written before the fields existed: clean views of the original worlds
        theirs = {**_ORIGINAL_WORLDS, **theirs}
    if theirs != mine:
        raise NeurosymError(
            f"{out}: holds a dataset collected with other settings ({old.get('settings')}); "
            "use another --out folder or the same settings to resume."
        )
    return [s for s in old.get("shards", []) if (out / s).exists()]


def collect(
    out_dir: str | os.PathLike,
    settings: CollectSettings,
    workers: int = 1,
    progress: bool = True,
    engine: Engine | None = None,
) -> dict:
    """Collect (or finish collecting) a dataset; returns the final manifest.

    Shards run on ``engine`` (default: ``workers`` local processes) and are written
    here, each once, as they arrive.
    """
    for env in settings.envs:
        if env not in FAMILIES:
            raise NeurosymError(f"unknown environment {env!r}; expected {', '.join(FAMILIES)}.")
    if settings.episodes < 1 or settings.steps < 1:
        raise NeurosymError("collect needs at least one episode of at least one step.")
    check_world_settings(settings)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    domain = default_domain()
    finished = _resume(out, settings)
    todo = [k for k in range(settings.shards) if f"shard_{k:05d}.npz" not in finished]
    write_text(out / "manifest.json", json.dumps(_manifest(settings, domain, finished), indent=1))
    from tqdm import tqdm

    total = settings.episodes * settings.steps
    bar = tqdm(
        total=total,
        initial=sum(_shard_size(settings, s) for s in _indices(finished)) * settings.steps,
        unit="transition",
        disable=not progress,
        desc="collect",
    )
    start = time.perf_counter()
    made = 0

    engine = engine or Processes(workers)
    try:
        shards = engine.map(collect_shard, settings, todo, name=lambda k: f"{out}/shard_{k:05d}")
        with closing(shards):  # stopped early, the engine stops its workers at once
            for _, (name, arrays) in shards:
                atomic_savez(out / name, arrays)
                finished.append(name)
                transitions = len(arrays["valid"]) * settings.steps
                made += transitions
                manifest = _manifest(settings, domain, finished)
                write_text(out / "manifest.json", json.dumps(manifest, indent=1))
                bar.update(transitions)
    finally:
        bar.close()
    manifest = _manifest(settings, domain, finished)
    manifest["last_run"] = {
        "transitions": made,
        "seconds": round(time.perf_counter() - start, 2),
        "workers": engine.workers,
        "engine": engine.label,
        "retries": engine.retries,
    }
    write_text(out / "manifest.json", json.dumps(manifest, indent=1))
    return manifest
