"""Rendering and deprojection: points come back where the geometry is."""

from __future__ import annotations

import math

import numpy as np
from simkit import TABLE_TOP, thing

from neurosym.sim.camera import (
    AIM_JITTER_DEG,
    CAMERA_EYE,
    CAMERA_JITTER,
    CameraSpec,
    deproject,
    render,
    sample_camera,
)
from neurosym.sim.labels import MIN_VISIBLE_POINTS
from neurosym.sim.scenes import scene_from_world
from neurosym.sim.world import World

CAMERA = CameraSpec((0.1, -0.4, 1.2), (0.0, 0.6, 0.3))


def test_box_on_the_floor_comes_back_on_its_faces_and_the_floor_is_dropped() -> None:
    with World(camera=CAMERA) as world:
        world.add_object(thing("cube", (0.1, 0.1, 0.1), (0.0, 0.6, 0.0)))
        world.settle()
        obs = render(world)
        lo, hi = world.box("cube")
        assert len(obs.points) > 200
        assert set(obs.pixels) == {world.body("cube").id}  # no floor, no background
        assert np.all(obs.points >= lo - 0.003) and np.all(obs.points <= hi + 0.003)
        # every point lies on one of the faces the camera can see
        gap = np.minimum.reduce(
            [hi[2] - obs.points[:, 2], obs.points[:, 1] - lo[1], hi[0] - obs.points[:, 0]]
        )
        assert np.all(np.abs(gap) < 0.003)


def test_known_box_top_height_on_a_table(table_world: World) -> None:
    table_world.camera = CAMERA
    table_world.add_object(thing("cube", (0.08, 0.08, 0.12), (0.1, 0.55, TABLE_TOP)))
    table_world.settle()
    lo, hi = table_world.box("cube")
    obs = render(table_world)
    cube = obs.points[obs.body == table_world.body("cube").id]
    inset = np.all((cube[:, :2] > lo[:2] + 0.01) & (cube[:, :2] < hi[:2] - 0.01), axis=1)
    top = cube[inset]
    assert len(top) > 20
    assert np.all(np.abs(top[:, 2] - hi[2]) < 0.005)
    assert abs(hi[2] - (TABLE_TOP + 0.12)) < 0.002
    table = obs.points[obs.body == table_world.body("table").id]
    inside = (table[:, 1] > 0.31) & (np.abs(table[:, 0]) < 0.39)  # off the front and side faces
    table_top = table[inside]
    assert len(table_top) > 1000
    assert np.all(np.abs(table_top[:, 2] - TABLE_TOP) < 0.005)


def test_full_image_deprojection_matches_masked() -> None:
    with World(camera=CAMERA) as world:
        world.add_object(thing("cube", (0.1, 0.1, 0.1), (0.0, 0.6, 0.0)))
        depth = np.random.default_rng(0).uniform(0.9, 0.99, size=(24, 32))
        cam = CameraSpec(CAMERA.eye, CAMERA.target, width=32, height=24)
        full = deproject(depth, cam)
        mask = depth > 0.95
        np.testing.assert_allclose(deproject(depth, cam, mask), full[mask])


def test_hidden_object_keeps_its_name_with_no_points(table_world: World) -> None:
    table_world.camera = CAMERA
    table_world.add_object(thing("wall", (0.4, 0.05, 0.3), (0.0, 0.5, TABLE_TOP), mass=2.0))
    table_world.add_object(thing("pebble", (0.04, 0.04, 0.04), (0.0, 0.58, TABLE_TOP)))
    table_world.settle()
    scene = scene_from_world(table_world)
    i = scene.index("pebble")
    assert scene.point_counts[i] == 0 and "pebble" in scene.unobserved_names
    assert scene.point_counts[scene.index("wall")] >= MIN_VISIBLE_POINTS


def test_sampled_cameras_stay_within_the_documented_jitter() -> None:
    rng = np.random.default_rng(3)
    look_at = np.array([0.0, 0.6, 0.4])
    for _ in range(50):
        cam = sample_camera(rng, look_at)
        assert np.all(np.abs(np.subtract(cam.eye, CAMERA_EYE)) <= CAMERA_JITTER + 1e-6)
        aim = np.subtract(cam.target, cam.eye)
        want = look_at - np.asarray(cam.eye)
        cos = aim @ want / np.linalg.norm(aim) / np.linalg.norm(want)
        assert math.degrees(math.acos(min(1.0, cos))) <= math.sqrt(2) * AIM_JITTER_DEG + 1e-3
