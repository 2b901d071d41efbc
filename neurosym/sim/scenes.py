"""Randomised episodes and their observations as neurosym scenes.

``generate_world(family, seed)`` is a pure function of its arguments: one
``numpy`` generator seeded with ``seed`` draws the furniture, the camera and
the objects in a fixed order, and the engine is deterministic, so the same
seed gives the same scene bytes.  Every scene carries its world's ``sim``
record, from which :func:`world_from_scene` rebuilds the world.
"""

from __future__ import annotations

import numpy as np

from neurosym.scene import Scene
from neurosym.sim.camera import (
    DEFAULT_CAMERA,
    CameraRange,
    Observation,
    pinhole,
    render,
    sample_camera,
)
from neurosym.sim.errors import SimStateError
from neurosym.sim.furniture import sample_furniture
from neurosym.sim.labels import MIN_VISIBLE_POINTS, Labels, compute_labels
from neurosym.sim.noise import SensorNoise
from neurosym.sim.objects import sample_object
from neurosym.sim.placement import place_new_object
from neurosym.sim.world import World

#: Objects per episode when the caller does not say (inclusive range).
NUM_OBJECTS = (2, 6)
#: Settling bound after the objects are dropped in (three simulated seconds).
INITIAL_SETTLE_STEPS = 720


def generate_world(
    family: str,
    seed: int,
    split: str = "train",
    num_objects: int | None = None,
    camera_range: CameraRange = DEFAULT_CAMERA,
    library: str = "classic",
) -> World:
    """A settled random world of ``family`` with objects from ``split`` of ``library``.

    The camera is drawn from ``camera_range`` (:mod:`neurosym.sim.camera`'s
    presets); the defaults draw exactly what they always drew.
    """
    rng = np.random.default_rng(seed)
    parts = sample_furniture(family, rng)
    bounds = [pt.bounds() for pt in parts]
    lo = np.min([b[0] for b in bounds], axis=0)
    hi = np.max([b[1] for b in bounds], axis=0)
    look_at = np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, 0.6 * hi[2]])
    camera = sample_camera(rng, look_at, camera_range)
    count = (
        int(rng.integers(NUM_OBJECTS[0], NUM_OBJECTS[1] + 1))
        if num_objects is None
        else num_objects
    )
    world = World(family, seed, split, camera)
    try:
        for part in parts:
            world.add_part(part)
        for _ in range(count):
            place_new_object(world, sample_object(rng, split, library), rng)
        world.settle(INITIAL_SETTLE_STEPS)
    except BaseException:
        world.close()
        raise
    return world


def scene_from_world(world: World, observation: Observation | None = None) -> Scene:
    """The world's view as a Scene: points of segments seen well enough, plus the ``sim`` record.

    Segments with fewer than MIN_VISIBLE_POINTS pixels keep their name and
    get no points, which is how a scene says "unobserved".
    """
    obs = observation if observation is not None else render(world)
    bodies = world.bodies
    index = np.full(max(world.segment_ids()) + 1, -1, np.int32)
    for i, b in enumerate(bodies):
        if obs.pixels.get(b.id, 0) >= MIN_VISIBLE_POINTS:
            index[b.id] = i
    segment = index[obs.body]
    keep = segment >= 0
    return Scene(
        points=np.ascontiguousarray(obs.points[keep], np.float32),
        segment=np.ascontiguousarray(segment[keep], np.int32),
        names=tuple(b.name for b in bodies),
        rgb=np.ascontiguousarray(obs.rgb[keep], np.uint8),
        kind=tuple(b.kind for b in bodies),
        types=tuple(b.type for b in bodies),
        extra={
            "sim": np.array(world.sim_state().to_json(), dtype=np.str_),
            # Where the camera was, as a robot's calibration says it (the planner tells
            # hidden surface from missing surface by it).
            "camera_to_world": pinhole(obs.camera)[1],
        },
    )


def observe(
    world: World, noise: SensorNoise | None = None, rng: np.random.Generator | None = None
) -> tuple[Scene, Labels]:
    """One render, turned into both the scene and the labels of the world now.

    With ``noise`` (and its generator ``rng``) the view is a realistic
    sensor's (:func:`neurosym.sim.camera.render`); the labels' relations
    still come from full geometry, their visibility from the noisy view.
    """
    obs = render(world, noise=noise, rng=rng)
    return scene_from_world(world, obs), compute_labels(world, obs)


def world_from_scene(scene: Scene) -> World:
    """Rebuild the world a simulator scene was taken in, from its ``sim`` key."""
    state = scene.sim_state()
    if state is None:
        where = scene.path or "the scene"
        raise SimStateError(
            f"{where} has no 'sim' key, so it does not say how to rebuild its world; "
            "only scenes written by neurosym.sim carry one."
        )
    return World.from_sim_state(state)
