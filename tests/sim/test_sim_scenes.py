"""Scenes from simulated worlds: format, determinism, and rebuilding from the ``sim`` key."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from neurosym.errors import NeurosymError
from neurosym.scene import Scene, load_scene, save_scene, scene_arrays, validate
from neurosym.sim.errors import SimStateError
from neurosym.sim.labels import MIN_VISIBLE_POINTS, compute_labels
from neurosym.sim.scenes import generate_world, observe, scene_from_world, world_from_scene
from neurosym.sim.state import SIM_FORMAT, SimState
from neurosym.sim.world import World

FAMILIES = ("shelf", "table", "drawer")


def arrays_of(family: str, seed: int) -> dict[str, np.ndarray]:
    with generate_world(family, seed) as world:
        return scene_arrays(scene_from_world(world))


@pytest.mark.parametrize("family", FAMILIES)
def test_same_seed_gives_identical_scene_bytes(family: str) -> None:
    a, b = arrays_of(family, 11), arrays_of(family, 11)
    assert a.keys() == b.keys()
    for key in a:
        assert a[key].dtype == b[key].dtype and a[key].tobytes() == b[key].tobytes(), key
    c = arrays_of(family, 12)
    assert c["sim"].tobytes() != a["sim"].tobytes()


@pytest.mark.parametrize("family", FAMILIES)
def test_scene_has_the_design_keys_and_validates(family: str, tmp_path: Path) -> None:
    with generate_world(family, 4) as world:
        scene, labels = observe(world)
    assert scene.points.dtype == np.float32 and scene.segment.dtype == np.int32
    assert scene.rgb is not None and scene.rgb.dtype == np.uint8
    assert scene.kind == labels.kind and scene.types == labels.types
    counts = scene.point_counts
    assert np.all((counts == 0) | (counts >= MIN_VISIBLE_POINTS))
    np.testing.assert_array_equal(counts > 0, labels.visible)
    assert scene.extra["sim"].ndim == 0
    save_scene(scene, tmp_path / "s.npz")
    loaded = load_scene(tmp_path / "s.npz")
    assert loaded.names == scene.names
    assert loaded.sim_state()["format"] == SIM_FORMAT


@pytest.mark.parametrize("family", FAMILIES)
def test_world_rebuilt_from_the_sim_key_has_the_same_relations(family: str) -> None:
    with generate_world(family, 8) as world:
        scene, labels = observe(world)
    rebuilt_scene = validate(scene_arrays(scene))
    with world_from_scene(rebuilt_scene) as again:
        assert again.names == labels.names
        relabelled = compute_labels(again)
        np.testing.assert_array_equal(relabelled.relations, labels.relations)
        np.testing.assert_allclose(relabelled.boxes.lo, labels.boxes.lo, atol=1e-9)
        second = scene_from_world(again)
        np.testing.assert_allclose(second.points, scene.points, atol=1e-6)


def test_sim_state_round_trips_through_json() -> None:
    with generate_world("table", 2) as world:
        state = world.sim_state()
    again = SimState.from_json(state.to_json())
    assert again == state


def test_scene_without_sim_key_cannot_be_rebuilt() -> None:
    scene = Scene(np.zeros((0, 3), np.float32), np.zeros(0, np.int32), ("a",))
    with pytest.raises(SimStateError, match="no 'sim' key"):
        world_from_scene(scene)


def good_record() -> dict:
    with generate_world("shelf", 1) as world:
        return json.loads(world.sim_state().to_json())


@pytest.mark.parametrize(
    "edit, field",
    [
        (lambda d: d.update(format="other/9"), "format"),
        (lambda d: d.update(family="garage"), "family"),
        (
            lambda d: d["objects"][0].update(shape="mesh", mesh="../../etc/passwd", scale=1.0),
            "objects[0].mesh",
        ),
        (lambda d: d["objects"][0].update(orientation=[0, 0, 0.5, 0.5]), "objects[0].orientation"),
        (lambda d: d["objects"][0].update(size=[0.05, "wide", 0.05]), "objects[0].size[1]"),
        (lambda d: d["objects"][0].update(name=d["parts"][0]["name"]), "objects[0].name"),
        (lambda d: d["parts"][0].update(pieces=[]), "parts[0].pieces"),
        (lambda d: d["camera"].update(far=0.01), "camera.far"),
        (lambda d: d.pop("camera"), "<record>"),
    ],
)
def test_bad_sim_records_name_the_field(edit, field: str) -> None:
    record = good_record()
    edit(record)
    with pytest.raises(SimStateError, match=re.escape(f"field '{field}'")):
        World.from_sim_state(record)


def test_sim_record_that_is_not_json() -> None:
    with pytest.raises(NeurosymError, match="not valid JSON"):
        World.from_sim_state("{not json")
