"""Simulated worlds for data collection and plan execution (the only pybullet user).

One :class:`World` owns one pybullet DIRECT client.  ``generate_world(family,
seed)`` builds a randomised shelf / table / drawer episode; ``observe`` renders
the partial view as a :class:`neurosym.scene.Scene` (with a ``sim`` key that
rebuilds the world) and computes ground-truth :class:`Labels`; ``pick_place``
and ``push`` execute the skills of docs/formats.md and report what they achieved.

Modules: ``engine`` (the quiet pybullet import), ``world`` (client, bodies,
exact boxes, settling), ``furniture`` (environment families), ``objects``
(object library and splits), ``camera`` (rendering, deprojection), ``state``
(the ``sim`` record), ``placement`` (free spots), ``labels``, ``skills``,
``proposals`` (random and occluding skill proposals, as plan steps, and
``execute_step``, which runs a plan step), ``scenes`` (episodes and scenes).
"""

from __future__ import annotations

from neurosym.sim import engine  # noqa: F401  (first: imports pybullet without its banner)
from neurosym.sim.camera import CameraSpec, Observation, render
from neurosym.sim.labels import MIN_VISIBLE_POINTS, Labels, compute_labels, newly_hidden
from neurosym.sim.placement import Spot, free_spot
from neurosym.sim.proposals import (
    execute_step,
    occluding_place,
    occluding_push,
    random_pick_place,
    random_push,
    random_skill,
)
from neurosym.sim.scenes import generate_world, observe, scene_from_world, world_from_scene
from neurosym.sim.skills import SkillResult, pick_place, push
from neurosym.sim.state import SimState
from neurosym.sim.world import World

__all__ = [
    "MIN_VISIBLE_POINTS",
    "CameraSpec",
    "Labels",
    "Observation",
    "SimState",
    "SkillResult",
    "Spot",
    "World",
    "compute_labels",
    "execute_step",
    "free_spot",
    "generate_world",
    "newly_hidden",
    "observe",
    "occluding_place",
    "occluding_push",
    "pick_place",
    "push",
    "random_pick_place",
    "random_push",
    "random_skill",
    "render",
    "scene_from_world",
    "world_from_scene",
]
