"""The object library: train / held-out split, names, sizes."""

from __future__ import annotations

import numpy as np
import pytest

from neurosym.scene import NAME_PATTERN
from neurosym.sim.errors import FamilyError
from neurosym.sim.objects import (
    FLAT_BOX_RATIO,
    MESH_EXTENT,
    MESHES,
    TALL_CAN_ASPECT,
    meshes,
    sample_object,
    unique_name,
)


def draws(split: str, n: int = 400):
    rng = np.random.default_rng(7)
    return [sample_object(rng, split) for _ in range(n)]


def test_mesh_split_is_disjoint_and_covers_the_library() -> None:
    train, held = set(meshes("train")), set(meshes("heldout"))
    assert train and held and not train & held
    assert train | held == set(MESHES) == set(meshes("all"))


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
