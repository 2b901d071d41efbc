"""Rendering and deprojection: points come back where the geometry is."""

from __future__ import annotations

import math

import numpy as np
import pytest
from simkit import TABLE_TOP, thing

from neurosym.errors import NeurosymError
from neurosym.sim.camera import (
    AIM_JITTER_DEG,
    CAMERA_EYE,
    CAMERA_JITTER,
    CAMERA_RANGES,
    DEFAULT_CAMERA,
    HELDOUT_CAMERA,
    TRAIN_CAMERA,
    WIDE_CAMERA,
    CameraRange,
    CameraSpec,
    camera_range,
    deproject,
    render,
    render_images,
    sample_camera,
)
from neurosym.sim.labels import MIN_VISIBLE_POINTS
from neurosym.sim.scenes import generate_world, scene_from_world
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


def orbit(cam: CameraSpec, look_at: np.ndarray) -> tuple[float, float, float]:
    """(height, floor-plane distance, azimuth in degrees, 0 = in front) of an eye about look_at."""
    dx, dy = cam.eye[0] - look_at[0], cam.eye[1] - look_at[1]
    return cam.eye[2], math.hypot(dx, dy), math.degrees(math.atan2(dx, -dy))


def test_the_default_preset_is_the_original_narrow_camera() -> None:
    look_at = np.array([0.0, 0.6, 0.4])
    a, b = np.random.default_rng(5), np.random.default_rng(5)
    for _ in range(20):
        assert sample_camera(a, look_at) == sample_camera(b, look_at, DEFAULT_CAMERA)
    cam = sample_camera(a, look_at)
    assert (cam.fov, cam.width, cam.height) == (60.0, 320, 240)
    assert camera_range("default") is DEFAULT_CAMERA and set(CAMERA_RANGES) == {
        "default",
        "wide",
        "train",
        "heldout",
    }


@pytest.mark.parametrize("span", [WIDE_CAMERA, HELDOUT_CAMERA], ids=lambda s: s.name)
def test_orbit_ranges_respect_their_bounds(span: CameraRange) -> None:
    rng = np.random.default_rng(11)
    look_at = np.array([0.05, 0.55, 0.35])
    sizes, fovs = set(), []
    for _ in range(300):
        cam = sample_camera(rng, look_at, span)
        height, distance, yaw = orbit(cam, look_at)
        assert span.height[0] - 1e-5 <= height <= span.height[1] + 1e-5
        assert span.distance[0] - 1e-4 <= distance <= span.distance[1] + 1e-4
        assert abs(yaw) <= span.yaw + 1e-3 and span.holds(height, yaw)
        assert 40.0 - 1e-6 <= cam.fov <= 70.0 + 1e-6
        assert 240 <= cam.height <= 480 and cam.width * 3 == cam.height * 4
        sizes.add((cam.width, cam.height))
        fovs.append(cam.fov)
        aim = np.subtract(cam.target, cam.eye)
        want = look_at - np.asarray(cam.eye)
        cos = aim @ want / np.linalg.norm(aim) / np.linalg.norm(want)
        # the aim is off by less than half the field of view: the furniture centre is in view
        assert math.degrees(math.acos(min(1.0, cos))) <= math.sqrt(2) * span.aim_jitter + 1e-3
    assert sizes == set(span.resolutions) and max(fovs) - min(fovs) > 20.0


def test_the_heldout_range_is_disjoint_from_the_wide_one_and_covers_both_sides() -> None:
    rng = np.random.default_rng(2)
    look_at = np.array([0.0, 0.6, 0.4])
    high = aside = 0
    for _ in range(300):
        height, _, yaw = orbit(sample_camera(rng, look_at, HELDOUT_CAMERA), look_at)
        assert not WIDE_CAMERA.holds(height, yaw)
        assert height < 0.55 or abs(yaw) > 25.0
        high += height < 0.55
        aside += height >= 0.55
    assert high > 50 and aside > 50
    for _ in range(100):
        height, _, yaw = orbit(sample_camera(rng, look_at, WIDE_CAMERA), look_at)
        assert not HELDOUT_CAMERA.holds(height, yaw)


def test_the_training_range_mixes_the_original_camera_with_the_orbit_and_avoids_heldout() -> None:
    rng = np.random.default_rng(4)
    look_at = np.array([0.0, 0.6, 0.4])
    original = 0
    for _ in range(300):
        cam = sample_camera(rng, look_at, TRAIN_CAMERA)
        height, _, yaw = orbit(cam, look_at)
        assert not HELDOUT_CAMERA.holds(height, yaw)
        fixed = np.all(np.abs(np.subtract(cam.eye, CAMERA_EYE)) <= CAMERA_JITTER + 1e-6)
        original += bool(fixed and (cam.fov, cam.width) == (60.0, 320))
        assert fixed or WIDE_CAMERA.holds(height, yaw)
    assert 100 < original < 200


def test_an_unknown_range_is_a_user_error_naming_the_presets() -> None:
    with pytest.raises(NeurosymError, match="default, wide, train, heldout"):
        camera_range("fisheye")


def test_a_range_that_avoids_everything_says_so() -> None:
    span = CameraRange("none", height=(0.6, 1.1), yaw=20.0, avoid=WIDE_CAMERA)
    with pytest.raises(ValueError, match="no pose"):
        sample_camera(np.random.default_rng(0), np.zeros(3), span)


def test_image_size_and_fov_reach_the_render_and_deprojection_stays_exact() -> None:
    cam = CameraSpec((0.0, -0.2, 0.9), (0.0, 0.6, 0.1), fov=42.0, width=640, height=480)
    with World(camera=cam) as world:
        world.add_object(thing("cube", (0.1, 0.1, 0.1), (0.0, 0.6, 0.0)))
        world.settle()
        depth, _, _ = render_images(world, cam)
        assert depth.shape == (480, 640)
        obs = render(world)
        lo, hi = world.box("cube")
        assert len(obs.points) > 2000
        assert np.all(obs.points >= lo - 0.003) and np.all(obs.points <= hi + 0.003)


@pytest.mark.parametrize("family", ["shelf", "table", "drawer"])
@pytest.mark.parametrize("span", ["wide", "train", "heldout"])
def test_a_randomised_camera_sees_the_furniture(family: str, span: str) -> None:
    with generate_world(family, 3, camera_range=camera_range(span), num_objects=2) as world:
        scene = scene_from_world(world)
        parts = [i for i, k in enumerate(scene.kind) if k == "environment"]
        assert any(scene.point_counts[i] >= MIN_VISIBLE_POINTS for i in parts)
        lo = np.min([world.box(world.bodies[i].name)[0] for i in parts], axis=0)
        hi = np.max([world.box(world.bodies[i].name)[1] for i in parts], axis=0)
        cam = world.camera
        view = np.asarray(cam.view_matrix()).reshape(4, 4, order="F")
        proj = np.asarray(cam.projection_matrix()).reshape(4, 4, order="F")
        clip = proj @ view @ np.append((lo + hi) / 2, 1.0)
        ndc = clip[:3] / clip[3]
        assert np.all(np.abs(ndc[:2]) < 1.0)  # the furniture's centre is in the picture
