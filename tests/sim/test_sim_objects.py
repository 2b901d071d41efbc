"""The object libraries: train / held-out split, names, sizes, and that the skills can use them."""

from __future__ import annotations

import hashlib
import math

import numpy as np
import pytest
from simkit import TABLE_TOP

from neurosym.scene import NAME_PATTERN
from neurosym.sim.errors import FamilyError
from neurosym.sim.objects import (
    BANDS,
    CLASSIC_MESHES,
    FLAT_BOX_RATIO,
    GRASP_WIDTH,
    HELDOUT_SHARE,
    MESH_EXTENT,
    MESHES,
    RANDOM_URDFS,
    TALL_CAN_ASPECT,
    ObjectSpec,
    mesh_scale_range,
    mesh_split,
    mesh_vertices,
    meshes,
    sample_object,
    unique_name,
)
from neurosym.sim.skills import pick_place, push
from neurosym.sim.world import World


def draws(split: str, n: int = 400, library: str = "classic"):
    rng = np.random.default_rng(7)
    return [sample_object(rng, split, library) for _ in range(n)]


def test_mesh_split_is_disjoint_and_covers_the_library() -> None:
    train, held = set(meshes("train")), set(meshes("heldout"))
    assert train and held and not train & held
    assert train | held == set(CLASSIC_MESHES) == set(meshes("all"))


def test_mesh_files_exist() -> None:
    for entry in MESHES.values():
        with open(entry.path):
            pass


@pytest.mark.parametrize("split", ["train", "heldout"])
def test_draws_respect_their_split(split: str) -> None:
    for obj in draws(split):
        assert obj.split == split
        if obj.shape == "mesh":
            assert MESHES[obj.mesh].split == split
        if obj.shape == "cylinder":
            aspect = obj.size[2] / obj.size[0]
            assert (aspect < TALL_CAN_ASPECT) == (split == "train")
        if obj.shape == "box":
            flat = obj.size[2] < FLAT_BOX_RATIO * min(obj.size[:2])
            assert flat == (split == "heldout")


def test_all_split_mixes_both() -> None:
    splits = {obj.split for obj in draws("all")}
    assert splits == {"train", "heldout"}


def test_names_are_readable_identifiers() -> None:
    for obj in draws("all"):
        assert NAME_PATTERN.match(obj.name)
        if obj.shape == "mesh":
            assert obj.name == obj.mesh
        else:
            stem = {"box": "_box", "chip": "_chips", "cylinder": "_can"}[obj.shape]
            assert obj.name.endswith(stem)


def test_sizes_masses_frictions_in_range() -> None:
    for obj in draws("all"):
        assert 0.0 < min(obj.size) and max(obj.size) <= 0.15 + 1e-6
        assert 0.05 <= obj.mass <= 0.4 and 0.5 <= obj.friction <= 1.0
        if obj.shape == "mesh":
            assert MESH_EXTENT[0] - 1e-3 <= max(obj.size) <= MESH_EXTENT[1] + 1e-3


def test_duplicate_names_get_suffixes() -> None:
    taken = {"red_box", "red_box_2"}
    assert unique_name("red_box", taken) == "red_box_3"
    assert unique_name("duck", taken) == "duck"


def test_unknown_split_is_a_user_error() -> None:
    with pytest.raises(FamilyError, match="train, heldout, all"):
        sample_object(np.random.default_rng(0), "test")


def stem(obj: ObjectSpec) -> str:
    return "mesh" if obj.shape == "mesh" else obj.name.rsplit("_", 1)[-1]


def test_extended_mesh_split_is_by_folder_hash_disjoint_and_keeps_the_classic_split() -> None:
    train, held = set(meshes("train", "extended")), set(meshes("heldout", "extended"))
    assert len(held) > 100 and len(train) > 500 and not train & held
    assert train | held == set(meshes("all", "extended"))
    for key in CLASSIC_MESHES:  # nothing the shipped model trained on is ever held out
        assert key in train | held and (key in held) == (MESHES[key].split == "heldout")
    for i in range(RANDOM_URDFS):
        folder = f"{i:03d}"
        if f"mesh_{folder}" in CLASSIC_MESHES:
            continue
        first = hashlib.sha256(folder.encode()).digest()[0]
        assert mesh_split(folder) == ("heldout" if first < HELDOUT_SHARE * 256 else "train")
    shares = [MESHES[k].split == "heldout" for k in MESHES if k not in CLASSIC_MESHES]
    assert 0.15 < np.mean(shares) < 0.25


def test_unusable_meshes_are_skipped() -> None:
    assert not np.all(np.isfinite(mesh_vertices("mesh_168")))  # a random_urdfs file of NaNs
    assert mesh_scale_range("mesh_168") is None
    assert "mesh_168" not in meshes("all", "extended")
    usable = meshes("all", "extended")
    assert 900 < len(usable) < len(MESHES)


def test_extended_draws_are_deterministic() -> None:
    assert draws("all", 200, "extended") == draws("all", 200, "extended")


@pytest.mark.parametrize("split", ["train", "heldout"])
def test_extended_draws_respect_their_bands_and_the_gripper(split: str) -> None:
    objs = draws(split, 600, "extended")
    kinds = {stem(o) for o in objs}
    assert {"bar", "plate", "bottle", "cube", "mesh", "box", "can"} <= kinds
    for obj in objs:
        assert obj.split == split and NAME_PATTERN.match(obj.name)
        x, y, z = obj.size
        assert GRASP_WIDTH[0] - 1e-3 <= min(x, y) <= GRASP_WIDTH[1] + 1e-3, obj
        assert z >= 0.01 - 1e-6 and max(obj.size) <= 0.21, obj
        kind = stem(obj)
        lo, hi = BANDS[kind][split] if kind in BANDS else (0.0, math.inf)
        if kind == "bar":
            assert lo - 1e-2 <= max(x, y) / min(x, y) <= hi + 1e-2
        elif kind == "plate":
            assert z <= 0.018 + 1e-6 and lo - 1e-2 <= max(x, y) / min(x, y) <= hi + 1e-2
        elif kind == "bottle":
            assert lo - 1e-2 <= z / x <= hi + 1e-2
        elif kind == "cube":
            bands = (BANDS["small"][split], BANDS["large"][split])
            assert x == y == z and any(a - 1e-5 <= x <= b + 1e-5 for a, b in bands)
        elif kind == "mesh":
            assert MESHES[obj.mesh].split == split
            assert MESH_EXTENT[0] - 1e-3 <= max(obj.size) <= MESH_EXTENT[1] + 1e-3


def test_extended_heldout_objects_are_outside_the_classic_training_split() -> None:
    classic_train_meshes = set(meshes("train"))
    for obj in draws("heldout", 600, "extended"):
        x, y, z = obj.size
        if obj.shape == "mesh":
            assert obj.mesh not in classic_train_meshes
        elif obj.shape == "cylinder":
            assert z / x > TALL_CAN_ASPECT  # classic training cans stay below it
        elif obj.shape == "box":
            flat = z < FLAT_BOX_RATIO * min(x, y)
            outside = max(x, y) > 0.1 + 1e-6 or min(x, y) < 0.04 - 1e-6  # classic footprint
            assert flat or outside, obj


def _one_of_each(split: str) -> list[ObjectSpec]:
    chosen: dict[str, ObjectSpec] = {}
    for obj in draws(split, 400, "extended"):
        key = stem(obj) if stem(obj) != "cube" else ("small" if obj.size[0] < 0.05 else "large")
        chosen.setdefault(key, obj)
    return [chosen[k] for k in ("bar", "plate", "bottle", "small", "large", "mesh")]


@pytest.mark.parametrize("split", ["train", "heldout"])
def test_variations_settle_and_the_skills_can_move_them(table_world: World, split: str) -> None:
    for obj in _one_of_each(split):  # one at a time on the table
        at = (0.0, 0.5, TABLE_TOP + obj.size[2] / 2 + 0.002)
        table_world.add_object(
            ObjectSpec("thing", obj.shape, obj.size, obj.mass, obj.friction, obj.colour, split,
                       at, mesh=obj.mesh, scale=obj.scale)
        )
        assert table_world.settle().settled, obj
        lo, _ = table_world.box("thing")
        assert abs(lo[2] - TABLE_TOP) < 0.01, obj  # rests on the table, did not fall off
        moved = pick_place(table_world, "thing", 0.2, 0.75, TABLE_TOP)
        assert moved.ok, (obj, moved.reason)
        pushed = push(table_world, "thing", -0.08, -0.05)
        assert pushed.ok, (obj, pushed.reason)
        table_world.remove_object("thing")
