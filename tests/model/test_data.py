"""The transition-dataset reader, training windows and scene input."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from neurosym.errors import NeurosymError
from neurosym.model.data import (
    HORIZON,
    WindowDataset,
    load_episodes,
    read_manifest,
    scene_input,
    split_episodes,
)
from neurosym.relations import RELATIONS
from neurosym.scene import Scene


def test_reads_every_shard_in_the_documented_format(dataset_dir: Path) -> None:
    manifest, episodes = load_episodes(dataset_dir)
    assert manifest.relations == RELATIONS
    assert list(manifest.skills) == ["pick_place", "push"]
    assert len(episodes) == 6 and episodes.steps == 3
    assert episodes.local.shape == (6, 4, 6, 32, 3)
    assert episodes.relations.shape == (6, 4, 6, 6, len(RELATIONS))
    assert not episodes.present[:, :, 5].any()  # padding
    centred = episodes.local[episodes.present].astype(np.float32).mean(axis=1)
    assert np.abs(centred).max() < 1e-3


def test_unobserved_segment_is_remembered_where_it_moved(dataset_dir: Path) -> None:
    _, episodes = load_episodes(dataset_dir)
    e = 1  # box_1 is hidden in observation 1 of odd episodes
    assert not episodes.observed[e, 1, 1] and episodes.present[e, 1, 1]
    np.testing.assert_array_equal(episodes.local[e, 1, 1], episodes.local[e, 0, 1])
    moved = episodes.centre[e, 1, 1] - episodes.centre[e, 0, 1]
    np.testing.assert_allclose(
        episodes.centroid[e, 1, 1], episodes.centroid[e, 0, 1] + moved, atol=1e-5
    )


def test_windows_are_padded_at_the_episode_end(dataset_dir: Path) -> None:
    _, episodes = load_episodes(dataset_dir)
    windows = WindowDataset(episodes, [0], max_ids=8, random_ids=False)
    assert len(windows) == 3
    last = windows[2]
    assert last["local"].shape == (HORIZON + 1, 6, 32, 3)
    assert last["step_mask"].tolist() == [True, False, False]
    assert last["present"][2:].sum() == 0
    assert last["ids"].tolist() == list(range(6))


def test_random_ids_are_distinct_and_reproducible(dataset_dir: Path) -> None:
    _, episodes = load_episodes(dataset_dir)
    windows = WindowDataset(episodes, [0, 1], max_ids=32, random_ids=True, seed=3)
    ids = windows[1]["ids"]
    assert len(set(ids.tolist())) == 6 and 0 <= ids.min() and ids.max() < 32
    assert windows[1]["ids"].tolist() == ids.tolist()
    windows.set_epoch(1)
    assert windows[1]["ids"].tolist() != ids.tolist()


def test_too_few_ids_for_the_scene_size_is_reported(dataset_dir: Path) -> None:
    _, episodes = load_episodes(dataset_dir)
    with pytest.raises(NeurosymError, match="6 segments.*4 segment IDs"):
        WindowDataset(episodes, [0], max_ids=4)


def test_validation_holds_heldout_episodes_and_a_fraction(dataset_dir: Path) -> None:
    _, episodes = load_episodes(dataset_dir)
    train, val = split_episodes(episodes)
    assert val.tolist() == [5] and train.tolist() == [0, 1, 2, 3, 4]
    train, val = split_episodes(episodes, val_fraction=0.4, seed=1)
    assert 5 in val and len(val) == 3 and not set(train) & set(val)


def test_missing_manifest_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(NeurosymError, match="no manifest.json"):
        read_manifest(tmp_path)


def test_shard_without_a_key_names_file_and_key(tmp_path: Path, dataset_factory) -> None:
    folder = dataset_factory(tmp_path / "d", episodes=2, shards=1)
    shard = folder / "shard_00000.npz"
    with np.load(shard) as npz:
        data = {k: npz[k] for k in npz.files if k != "centre"}
    np.savez_compressed(shard, **data)
    with pytest.raises(NeurosymError, match=r"shard_00000.npz: shard lacks key\(s\) \['centre'\]"):
        load_episodes(folder)


def test_shard_with_a_wrong_shape_is_reported(tmp_path: Path, dataset_factory) -> None:
    folder = dataset_factory(tmp_path / "d", episodes=2, shards=1)
    manifest = json.loads((folder / "manifest.json").read_text())
    manifest["P"] = 64
    (folder / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(NeurosymError, match="key 'points' has shape"):
        load_episodes(folder)


def test_garbage_shard_is_reported(tmp_path: Path, dataset_factory) -> None:
    folder = dataset_factory(tmp_path / "d", episodes=2, shards=1)
    (folder / "shard_00000.npz").write_bytes(b"not a zip file")
    with pytest.raises(NeurosymError, match="not a readable .npz shard"):
        load_episodes(folder)


def test_scene_input_centres_segments_and_masks_unobserved() -> None:
    rng = np.random.default_rng(0)
    points = np.concatenate([rng.normal([0, 0.5, 0.1], 0.02, (50, 3)),
                             rng.normal([0.2, 0.6, 0.1], 0.02, (10, 3))]).astype(np.float32)
    segment = np.repeat(np.array([0, 2], np.int32), [50, 10])
    scene = Scene(points, segment, ("a", "hidden", "b"))
    data = scene_input(scene, 32)
    assert data.local.shape == (1, 3, 32, 3) and data.mask.tolist() == [[True, False, True]]
    assert abs(float(data.centroid[0, 2, 0]) - 0.2) < 0.02
    assert abs(float(data.local[0, 0].mean())) < 1e-5
