"""Transition datasets from ``neurosym.sim.collect``: the documented format, labels that
agree with themselves, determinism, resumption, and the contract with the model's loader.

One tiny collection (4 episodes of 2 steps, 2 episodes per shard) is made once per
module and shared; tests that need another run make their own in ``tmp_path``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from datakit import read_shards

import neurosym.sim.collect as collect_mod
from neurosym.dataset_stats import dataset_stats, format_stats
from neurosym.errors import NeurosymError
from neurosym.lang.domain import default_domain
from neurosym.relations import RELATIONS
from neurosym.sim.collect import FAMILIES, MANIFEST_FORMAT, MAX_SEGMENTS, CollectSettings, collect

TINY = CollectSettings(episodes=4, steps=2, seed=0, points=16, episodes_per_shard=2)
SHARDS = ("shard_00000.npz", "shard_00001.npz")
REAL_COLLECT_SHARD = collect_mod.collect_shard
#: key -> (dtype, shape without the leading E axis, with K, S, P, R, D as letters)
FORMAT = {
    "points": (np.float16, ("K1", "S", "P", 3)),
    "observed": (np.bool_, ("K1", "S")),
    "valid": (np.bool_, ("S",)),
    "movable": (np.bool_, ("S",)),
    "relations": (np.bool_, ("K1", "S", "S", "R")),
    "centre": (np.float32, ("K1", "S", 3)),
    "skill": (np.int8, ("K",)),
    "target": (np.int16, ("K",)),
    "support": (np.int16, ("K",)),
    "params": (np.float32, ("K", "D")),
    "achieved": (np.float32, ("K", "D")),
    "step_ok": (np.bool_, ("K",)),
    "occluded": (np.bool_, ("K",)),
    "env": (np.int8, ()),
    "heldout": (np.bool_, ()),
    "names": (np.str_, ("S",)),
}


def assert_same_arrays(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for shard in a:
        assert a[shard].keys() == b[shard].keys(), shard
        for key in a[shard]:
            x, y = a[shard][key], b[shard][key]
            assert x.dtype == y.dtype and x.shape == y.shape, (shard, key)
            np.testing.assert_array_equal(x, y, err_msg=f"{shard}/{key}")


def concat(shards: dict[str, dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    names = sorted(shards)
    return {k: np.concatenate([shards[n][k] for n in names]) for k in shards[names[0]]}


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("tiny")
    collect(folder, TINY, workers=1, progress=False)
    return folder


@pytest.fixture(scope="module")
def tiny_arrays(tiny: Path) -> dict[str, dict[str, np.ndarray]]:
    return read_shards(tiny)


def test_manifest_lists_the_vocabulary_sizes_settings_and_shards(tiny: Path) -> None:
    manifest = json.loads((tiny / "manifest.json").read_text(encoding="utf-8"))
    domain = default_domain()
    assert manifest["format"] == MANIFEST_FORMAT
    assert manifest["relations"] == list(RELATIONS)
    assert manifest["skills"] == {n: list(s.param_names) for n, s in domain.skills.items()}
    assert manifest["envs"] == list(FAMILIES)
    assert (manifest["S"], manifest["P"], manifest["K"]) == (MAX_SEGMENTS, 16, 2)
    assert manifest["shards"] == list(SHARDS)
    assert (manifest["episodes"], manifest["transitions"]) == (4, 8)
    assert manifest["settings"]["seed"] == 0 and manifest["settings"]["episodes"] == 4
    assert manifest["last_run"]["transitions"] == 8 and manifest["last_run"]["workers"] == 1
    assert sorted(p.name for p in tiny.iterdir()) == sorted([*SHARDS, "manifest.json"])


def test_shards_have_the_documented_keys_dtypes_and_shapes(tiny_arrays: dict) -> None:
    d = max(len(s.param_names) for s in default_domain().skills.values())
    sizes = {"K1": 3, "K": 2, "S": MAX_SEGMENTS, "P": 16, "R": len(RELATIONS), "D": d}
    assert sorted(tiny_arrays) == list(SHARDS)
    for name, arrays in tiny_arrays.items():
        assert set(arrays) == set(FORMAT), name
        for key, (dtype, shape) in FORMAT.items():
            expected = (2, *(sizes.get(s, s) for s in shape))
            assert arrays[key].shape == expected, (name, key)
            if dtype is np.str_:
                assert arrays[key].dtype.kind == "U", (name, key)
            else:
                assert arrays[key].dtype == dtype, (name, key)


def test_labels_and_padding_are_consistent(tiny_arrays: dict) -> None:
    a = concat(tiny_arrays)
    valid, movable, rel = a["valid"], a["movable"], a["relations"]
    s = valid.sum(axis=1)
    # valid segments come first, padding after; names say the same
    assert np.all(valid == (np.arange(MAX_SEGMENTS)[None] < s[:, None]))
    assert np.all((a["names"] != "") == valid)
    assert np.all(s >= 2) and np.all(movable <= valid) and np.all(movable.sum(axis=1) >= 1)
    # no relation relates a segment to itself; padding rows and columns are false
    assert not rel[:, :, np.arange(MAX_SEGMENTS), np.arange(MAX_SEGMENTS)].any()
    padding = ~(valid[:, :, None] & valid[:, None, :])  # (E, S, S): a padding row or column
    assert not rel[np.broadcast_to(padding[:, None, :, :, None], rel.shape)].any()
    # mirrored relations agree with each other (labels from one geometry)
    r = {name: rel[..., i] for i, name in enumerate(RELATIONS)}
    for x, y in (("left", "right"), ("front", "behind"), ("above", "below")):
        np.testing.assert_array_equal(r[x], r[y].transpose(0, 1, 3, 2), err_msg=x)
    np.testing.assert_array_equal(r["contact"], r["contact"].transpose(0, 1, 3, 2))
    # observations: padding never observed, unobserved points are zero, observed ones are not
    assert not (a["observed"] & ~valid[:, None]).any()
    pts = a["points"].astype(np.float32)
    assert not pts[~a["observed"]].any()
    assert np.all(np.abs(pts[a["observed"]]).sum(axis=(-1, -2)) > 0)
    assert np.all(np.isfinite(a["centre"])) and not a["centre"].transpose(0, 2, 1, 3)[~valid].any()
    # actions name valid movable segments; push has no support; support is -1 or a segment
    skills = list(default_domain().skills)
    push, place = skills.index("push"), skills.index("pick_place")
    assert set(np.unique(a["skill"])) <= {push, place}
    rows = np.arange(len(valid))[:, None]
    assert movable[rows, a["target"]].all()
    assert np.all(a["support"][a["skill"] == push] == -1)
    sup = a["support"]
    assert np.all((sup == -1) | ((sup >= 0) & valid[rows, np.maximum(sup, 0)]))
    assert np.all(sup != a["target"])
    # push has two parameters: the third column is padding
    assert not a["params"][a["skill"] == push][:, 2].any()
    assert np.all(np.isfinite(a["params"]))
    assert set(np.unique(a["env"])) <= set(range(len(FAMILIES)))
    # episode e uses environment e mod 3 (settings.envs order)
    np.testing.assert_array_equal(a["env"], [0, 1, 2, 0])


def test_uniform_samples_stay_inside_the_domain_bounds(tmp_path: Path) -> None:
    settings = CollectSettings(
        episodes=2,
        steps=3,
        seed=5,
        points=8,
        episodes_per_shard=2,
        occlusion_rate=0.0,
        uniform_rate=1.0,
    )
    collect(tmp_path, settings, progress=False)
    a = concat(read_shards(tmp_path))
    domain = default_domain()
    names = list(domain.skills)
    for k, (name, skill) in enumerate(domain.skills.items()):
        mine = a["params"][a["skill"] == k]
        low, high = skill.bounds
        d = len(low)
        assert np.all(mine[:, :d] >= low) and np.all(mine[:, :d] <= high), name
        assert not mine[:, d:].any(), name
    # a uniform pick-and-place has no proposed support: it comes from the target position
    assert np.all(a["support"][a["skill"] == names.index("push")] == -1)


def test_same_seed_same_arrays_other_seed_other_arrays(tiny_arrays: dict, tmp_path: Path) -> None:
    collect(tmp_path / "again", TINY, progress=False)
    assert_same_arrays(tiny_arrays, read_shards(tmp_path / "again"))
    other = CollectSettings(**{**TINY.__dict__, "seed": 1})
    collect(tmp_path / "other", other, progress=False)
    b = read_shards(tmp_path / "other")
    for name in SHARDS:
        assert not np.array_equal(tiny_arrays[name]["centre"], b[name]["centre"]), name


def _recording(monkeypatch: pytest.MonkeyPatch, fail_on: int | None = None) -> list[int]:
    made: list[int] = []

    def wrapper(settings: CollectSettings, shard: int):
        if shard == fail_on:
            raise KeyboardInterrupt
        made.append(shard)
        return REAL_COLLECT_SHARD(settings, shard)

    monkeypatch.setattr(collect_mod, "collect_shard", wrapper)
    return made


def test_a_deleted_shard_is_made_again_and_only_it(
    tiny: Path, tiny_arrays: dict, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    folder = tmp_path / "data"
    folder.mkdir()
    for name in (*SHARDS, "manifest.json"):
        (folder / name).write_bytes((tiny / name).read_bytes())
    manifest = json.loads((folder / "manifest.json").read_text(encoding="utf-8"))
    manifest["shards"].remove("shard_00001.npz")
    (folder / "manifest.json").write_text(json.dumps(manifest), encoding="utf-8")
    (folder / "shard_00001.npz").unlink()
    made = _recording(monkeypatch)
    result = collect(folder, TINY, progress=False)
    assert made == [1]
    assert result["shards"] == list(SHARDS) and result["last_run"]["transitions"] == 4
    assert_same_arrays(tiny_arrays, read_shards(folder))
    # a shard still listed in the manifest but whose file is gone is made again too
    (folder / "shard_00000.npz").unlink()
    made.clear()
    collect(folder, TINY, progress=False)
    assert made == [0]
    assert_same_arrays(tiny_arrays, read_shards(folder))


def test_an_interrupted_collection_resumes_where_it_stopped(
    tiny_arrays: dict, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _recording(monkeypatch, fail_on=1)
    with pytest.raises(KeyboardInterrupt):
        collect(tmp_path, TINY, progress=False)
    manifest = json.loads((tmp_path / "manifest.json").read_text(encoding="utf-8"))
    assert manifest["shards"] == ["shard_00000.npz"] and manifest["transitions"] == 4
    assert not (tmp_path / "shard_00001.npz").exists()
    made = _recording(monkeypatch)
    result = collect(tmp_path, TINY, progress=False)
    assert made == [1] and result["transitions"] == 8
    assert_same_arrays(tiny_arrays, read_shards(tmp_path))
    # everything done: a third run makes nothing and changes nothing
    made.clear()
    assert collect(tmp_path, TINY, progress=False)["last_run"]["transitions"] == 0
    assert made == []


def test_a_folder_collected_with_other_settings_is_refused(tiny: Path, tmp_path: Path) -> None:
    (tmp_path / "manifest.json").write_bytes((tiny / "manifest.json").read_bytes())
    for change in ({"seed": 3}, {"steps": 3}, {"points": 32}, {"envs": ("shelf",)}):
        with pytest.raises(NeurosymError, match="other settings"):
            collect(tmp_path, CollectSettings(**{**TINY.__dict__, **change}), progress=False)
    (tmp_path / "manifest.json").write_text("{not json", encoding="utf-8")
    with pytest.raises(NeurosymError, match="manifest"):
        collect(tmp_path, TINY, progress=False)
    assert not list(tmp_path.glob("shard_*"))


@pytest.mark.parametrize(
    "change, message",
    [
        ({"envs": ("kitchen",)}, "unknown environment"),
        ({"episodes": 0}, "at least one"),
        ({"camera": "fisheye"}, "unknown camera range 'fisheye'; use one of default, wide"),
        ({"object_split": "all"}, "unknown object split 'all'; use one of mixed, train"),
        ({"object_library": "ycb"}, "unknown object library 'ycb'; use one of classic"),
        ({"heldout_family": "kitchen"}, "unknown held-out family 'kitchen'"),
    ],
)
def test_bad_settings_are_user_errors(change: dict, message: str, tmp_path: Path) -> None:
    with pytest.raises(NeurosymError, match=message):
        collect(tmp_path / "d", CollectSettings(**{**TINY.__dict__, **change}), progress=False)


def test_a_short_last_shard_holds_the_remaining_episodes(tmp_path: Path) -> None:
    settings = CollectSettings(envs=("table",), episodes=3, steps=1, points=8, episodes_per_shard=2)
    manifest = collect(tmp_path, settings, progress=False)
    assert manifest["episodes"] == 3 and manifest["transitions"] == 3
    shards = read_shards(tmp_path)
    assert [shards[n]["valid"].shape[0] for n in sorted(shards)] == [2, 1]
    assert np.all(concat(shards)["env"] == FAMILIES.index("table"))


def test_two_workers_give_the_same_arrays_as_one(tiny_arrays: dict, tmp_path: Path) -> None:
    manifest = collect(tmp_path, TINY, workers=2, progress=False)
    assert manifest["last_run"]["workers"] == 2 and manifest["shards"] == list(SHARDS)
    assert_same_arrays(tiny_arrays, read_shards(tmp_path))


def test_dataset_stats_count_what_the_arrays_hold(tiny: Path, tiny_arrays: dict) -> None:
    a = concat(tiny_arrays)
    stats = dataset_stats(tiny)
    assert stats["episodes"] == 4 and stats["transitions"] == 8
    assert stats["heldout_episodes"] == int(a["heldout"].sum())
    assert stats["occlusion_events"] == int(a["occluded"].sum())
    for i, env in enumerate(FAMILIES):
        mine = int((a["env"] == i).sum())
        assert stats["per_env"][env] == {"episodes": mine, "transitions": 2 * mine}
    for k, skill in enumerate(default_domain().skills):
        steps = a["skill"] == k
        assert stats["per_skill"][skill] == {
            "steps": int(steps.sum()),
            "ok": int((steps & a["step_ok"]).sum()),
        }
    changed = np.any(a["relations"][:, 1:] != a["relations"][:, :-1], axis=(2, 3, 4)).sum()
    assert stats["transitions_changing_relations"] == int(changed)
    valid = a["valid"]
    pairs = (valid[:, :, None] & valid[:, None, :]).sum() - valid.sum()
    for i, r in enumerate(RELATIONS):
        rate = a["relations"][..., i].sum() / (3 * pairs)
        assert stats["relation_base_rates"][r] == pytest.approx(rate), r
    objects = np.broadcast_to((valid & a["movable"])[:, None], a["observed"].shape)
    seen = (a["observed"] & objects).sum() / objects.sum()
    assert stats["objects_observed_fraction"] == pytest.approx(seen)
    text = format_stats(stats)
    assert "episodes 4" in text and "transitions 8" in text


def test_dataset_stats_name_a_missing_or_broken_dataset(tiny: Path, tmp_path: Path) -> None:
    with pytest.raises(NeurosymError, match="not a readable transition dataset"):
        dataset_stats(tmp_path)
    (tmp_path / "manifest.json").write_bytes((tiny / "manifest.json").read_bytes())
    (tmp_path / SHARDS[0]).write_bytes(b"not a zip")
    with pytest.raises(NeurosymError, match="shard_00000.npz"):
        dataset_stats(tmp_path)


def test_the_model_loader_reads_a_collected_dataset(tiny: Path, tiny_arrays: dict) -> None:
    from neurosym.model.data import load_episodes

    manifest, episodes = load_episodes(tiny)
    a = concat(tiny_arrays)
    assert manifest.relations == RELATIONS
    assert manifest.skills == {n: s.param_names for n, s in default_domain().skills.items()}
    assert (manifest.segments, manifest.points, manifest.steps) == (MAX_SEGMENTS, 16, 2)
    assert manifest.shards == SHARDS
    assert len(episodes) == 4 and episodes.steps == 2
    assert episodes.local.shape == a["points"].shape
    np.testing.assert_array_equal(episodes.relations, a["relations"])
    np.testing.assert_array_equal(episodes.skill, a["skill"])
    np.testing.assert_array_equal(episodes.support, a["support"])
    np.testing.assert_array_equal(episodes.params, a["params"])
    np.testing.assert_array_equal(episodes.heldout, a["heldout"])
    # every observed segment is present to the encoder; padding never is
    assert episodes.present[a["observed"]].all()
    assert not episodes.present[~np.broadcast_to(a["valid"][:, None], a["observed"].shape)].any()


def test_object_splits_keep_the_world_seeds_and_force_the_flag() -> None:
    mixed = CollectSettings(episodes=40, seed=4)
    flags = set()
    for e in range(40):
        env, seed, held = collect_mod._episode_plan(mixed, e)
        flags.add(held)
        for split in ("train", "heldout"):
            forced = CollectSettings(episodes=40, seed=4, object_split=split)
            assert collect_mod._episode_plan(forced, e) == (env, seed, split == "heldout")
    assert flags == {True, False}


def test_the_world_draws_its_camera_from_the_chosen_range() -> None:
    from neurosym.sim.camera import HELDOUT_CAMERA

    settings = CollectSettings(camera="heldout", object_library="extended")
    with collect_mod._world_with_objects("table", 12, "heldout", 3, settings) as world:
        boxes = [world.box(b.name) for b in world.bodies if b.kind == "environment"]
        centre = (np.min([lo for lo, _ in boxes], axis=0) + np.max([hi for _, hi in boxes], axis=0))
        cam = world.camera
        dx, dy = cam.eye[0] - centre[0] / 2, cam.eye[1] - centre[1] / 2
        assert HELDOUT_CAMERA.holds(cam.eye[2], float(np.degrees(np.arctan2(dx, -dy))))
        assert 40.0 <= cam.fov <= 70.0 and (cam.width, cam.height) in HELDOUT_CAMERA.resolutions
        assert world.objects() and all(o.spec.split == "heldout" for o in world.objects())


def test_a_heldout_collection_records_its_world_settings(tmp_path: Path) -> None:
    settings = CollectSettings(
        envs=("table", "shelf"),
        episodes=2,
        steps=1,
        points=8,
        episodes_per_shard=2,
        camera="heldout",
        object_split="heldout",
        object_library="extended",
        heldout_family="shelf",
    )
    manifest = collect(tmp_path, settings, progress=False)
    s = manifest["settings"]
    assert (s["camera"], s["object_split"], s["object_library"], s["heldout_family"]) == (
        "heldout",
        "heldout",
        "extended",
        "shelf",
    )
    assert manifest["camera_range"]["name"] == "heldout"
    assert manifest["camera_range"]["avoid"]["name"] == "wide"
    a = concat(read_shards(tmp_path))
    assert a["heldout"].all()
    assert list(a["env"]) == [FAMILIES.index("table"), FAMILIES.index("shelf")]


def test_a_manifest_from_before_the_world_settings_resumes(tiny: Path, tmp_path: Path) -> None:
    for name in SHARDS:
        (tmp_path / name).write_bytes((tiny / name).read_bytes())
    old = json.loads((tiny / "manifest.json").read_text(encoding="utf-8"))
    for key in ("noise", "camera", "object_split", "object_library", "heldout_family"):
        del old["settings"][key]
    (tmp_path / "manifest.json").write_text(json.dumps(old), encoding="utf-8")
    assert collect(tmp_path, TINY, progress=False)["last_run"]["transitions"] == 0
