"""Tests of the scene file format (:mod:`neurosym.scene`): load, validate, save, sample."""

from __future__ import annotations

import io
import json
import os
import zipfile
from pathlib import Path

import numpy as np
import pytest

import neurosym.scene as scene_mod
from neurosym.errors import NeurosymError, SceneError
from neurosym.scene import (
    load_scene,
    sample_points,
    sample_segments,
    save_scene,
    scene_arrays,
    validate,
)

NAMES = ("table", "red_box", "can")
SIM = json.dumps({"world": "shelf", "seed": 7, "objects": ["red_box", "can"]})


def scene_data(with_optional: bool = True) -> dict[str, np.ndarray]:
    """A small valid scene: 40 table points, 12 box points, the can unobserved."""
    rng = np.random.default_rng(3)
    table = rng.uniform([0, 0, 0], [1.2, 0.8, 0.75], size=(40, 3))
    box = rng.uniform([0.2, 0.2, 0.75], [0.3, 0.3, 0.85], size=(12, 3))
    data = {
        "points": np.concatenate([table, box]).astype(np.float32),
        "segment": np.array([0] * 40 + [1] * 12, dtype=np.int32),
        "names": np.array(NAMES),
    }
    if with_optional:
        data["rgb"] = rng.integers(0, 256, size=(52, 3), dtype=np.uint8)
        data["kind"] = np.array(["environment", "object", "object"])
        data["types"] = np.array(["table", "box", "can"])
        data["sim"] = np.array(SIM)
        data["camera"] = np.eye(4, dtype=np.float64)
    return data


def write_npz(path: Path, data: dict[str, np.ndarray]) -> Path:
    np.savez(path, **data)
    return path


def listing(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


# --------------------------------------------------------------------------- round trip


def test_round_trip_keeps_everything(tmp_path):
    data = scene_data()
    path = tmp_path / "scene.npz"
    save_scene(validate(data), path)
    assert listing(tmp_path) == ["scene.npz"]  # no temporary file left behind
    scene = load_scene(path)
    assert scene.path == str(path)
    assert scene.names == NAMES
    np.testing.assert_array_equal(scene.points, data["points"])
    assert scene.points.dtype == np.float32
    np.testing.assert_array_equal(scene.segment, data["segment"])
    assert scene.segment.dtype == np.int32
    np.testing.assert_array_equal(scene.rgb, data["rgb"])
    assert scene.kind == ("environment", "object", "object")
    assert scene.types == ("table", "box", "can")
    assert set(scene.extra) == {"sim", "camera"}
    np.testing.assert_array_equal(scene.extra["camera"], np.eye(4))
    assert scene.sim_state() == json.loads(SIM)
    # And again: saving what was loaded gives the same arrays.
    path2 = tmp_path / "again.npz"
    save_scene(scene, path2)
    again = load_scene(path2)
    a, b = scene_arrays(scene), scene_arrays(again)
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])
        assert a[key].dtype == b[key].dtype


def test_round_trip_without_optional_keys(tmp_path):
    data = scene_data(with_optional=False)
    path = tmp_path / "plain.npz"
    save_scene(validate(data), path)
    scene = load_scene(path)
    assert scene.rgb is None and scene.kind is None and scene.types is None
    assert scene.extra == {}
    assert scene.movable() is None
    assert scene.sim_state() is None
    with np.load(path) as npz:
        assert sorted(npz.files) == ["names", "points", "segment"]


def test_save_creates_missing_folders(tmp_path):
    path = tmp_path / "a" / "b" / "scene.npz"
    save_scene(validate(scene_data()), path)
    assert load_scene(path).names == NAMES


def test_save_replaces_existing_file(tmp_path):
    path = tmp_path / "scene.npz"
    save_scene(validate(scene_data(with_optional=False)), path)
    data = scene_data()
    data["names"] = np.array(["shelf", "red_box", "can"])
    save_scene(validate(data), path)
    assert load_scene(path).names == ("shelf", "red_box", "can")
    assert listing(tmp_path) == ["scene.npz"]


def test_invalid_scene_is_refused_before_writing(tmp_path):
    scene = validate(scene_data())
    scene.names = ("table", "red_box", "red_box")
    path = tmp_path / "out" / "scene.npz"
    with pytest.raises(SceneError) as info:
        save_scene(scene, path)
    assert str(path) in str(info.value)
    assert not path.exists()
    assert not (tmp_path / "out").exists() or listing(tmp_path / "out") == []


def test_failed_save_keeps_old_file_and_leaves_no_temp(tmp_path, monkeypatch):
    path = tmp_path / "scene.npz"
    save_scene(validate(scene_data()), path)
    before = path.read_bytes()

    def broken_savez(file, **arrays):
        Path(file).write_bytes(b"PK\x03\x04 half a zip")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(np, "savez_compressed", broken_savez)
    with pytest.raises(OSError):
        save_scene(validate(scene_data(with_optional=False)), path)
    assert path.read_bytes() == before
    assert listing(tmp_path) == ["scene.npz"]


def test_interrupted_save_leaves_no_file(tmp_path, monkeypatch):
    def interrupted(file, **arrays):
        Path(file).write_bytes(b"PK")
        raise KeyboardInterrupt

    monkeypatch.setattr(np, "savez_compressed", interrupted)
    with pytest.raises(KeyboardInterrupt):
        save_scene(validate(scene_data()), tmp_path / "scene.npz")
    assert listing(tmp_path) == []


def test_save_refuses_python_objects_in_extra_keys(tmp_path):
    # np.savez would pickle them, and load_scene (rightly) refuses pickles.
    scene = validate(scene_data())
    scene.extra["sim"] = {"world": "shelf"}
    path = tmp_path / "scene.npz"
    with pytest.raises(SceneError, match="'sim'") as info:
        save_scene(scene, path)
    assert str(path) in str(info.value)
    assert listing(tmp_path) == []


def test_save_accepts_plain_values_in_extra_keys(tmp_path):
    scene = validate(scene_data(with_optional=False))
    scene.extra["sim"] = SIM  # a str becomes a 0-d unicode array
    scene.extra["exposure"] = 0.01
    save_scene(scene, tmp_path / "scene.npz")
    loaded = load_scene(tmp_path / "scene.npz")
    assert loaded.sim_state() == json.loads(SIM)
    assert float(loaded.extra["exposure"]) == 0.01


# --------------------------------------------------------------------------- validation


def _drop(key):
    def edit(d):
        del d[key]
    return edit


def _set(key, value):
    def edit(d):
        d[key] = value(d) if callable(value) else value
    return edit


def _nan_at(row, value):
    def edit(d):
        d["points"][row, 1] = value
    return edit


def _segment_value(value):
    def edit(d):
        d["segment"][5] = value
    return edit


BAD = {
    "missing points": (_drop("points"), "points", "missing key 'points'"),
    "missing segment": (_drop("segment"), "segment", "missing key 'segment'"),
    "missing names": (_drop("names"), "names", "missing key 'names'"),
    "points float64": (
        _set("points", lambda d: d["points"].astype(np.float64)), "points", "float32 (N, 3)"
    ),
    "points (N, 2)": (_set("points", lambda d: d["points"][:, :2].copy()), "points", "(52, 2)"),
    "points 1-D": (_set("points", lambda d: d["points"].ravel()), "points", "(156,)"),
    "points NaN": (_nan_at(7, np.nan), "points", "NaN or inf (first at point 7)"),
    "points inf": (_nan_at(30, -np.inf), "points", "NaN or inf (first at point 30)"),
    "segment int64": (
        _set("segment", lambda d: d["segment"].astype(np.int64)), "segment", "int32 (52,)"
    ),
    "segment uint8": (
        _set("segment", lambda d: d["segment"].astype(np.uint8)), "segment", "got uint8"
    ),
    "segment short": (_set("segment", lambda d: d["segment"][:-1].copy()), "segment", "(51,)"),
    "segment 2-D": (
        _set("segment", lambda d: d["segment"].reshape(4, 13)), "segment", "(4, 13)"
    ),
    "segment too big": (_segment_value(3), "segment", "index 3, outside [0, 3)"),
    "segment negative": (_segment_value(-1), "segment", "index -1, outside [0, 3)"),
    "names bytes": (_set("names", np.array([b"table", b"red_box", b"can"])), "names", "unicode"),
    "names 2-D": (_set("names", np.array([["table", "red_box", "can"]])), "names", "1-D"),
    "names int": (_set("names", np.arange(3)), "names", "unicode"),
    "duplicate names": (
        _set("names", np.array(["table", "can", "can"])),
        "names",
        "'can' is used by segments 1 and 2",
    ),
    "name with digit first": (_set("names", np.array(["table", "1box", "can"])), "names", "'1box'"),
    "name with space": (_set("names", np.array(["table", "red box", "can"])), "names", "'red box'"),
    "name with dash": (_set("names", np.array(["table", "red-box", "can"])), "names", "'red-box'"),
    "empty name": (_set("names", np.array(["table", "", "can"])), "names", "segment 1"),
    "non-ascii name": (_set("names", np.array(["table", "böx", "can"])), "names", "'böx'"),
    "name with newline": (_set("names", np.array(["table", "box\n", "can"])), "names", "'box\\n'"),
    "bad kind": (
        _set("kind", np.array(["environment", "thing", "object"])), "kind", "'thing'"
    ),
    "kind length": (
        _set("kind", np.array(["environment", "object"])), "kind", "2 entries but 'names' has 3"
    ),
    "kind bytes": (_set("kind", np.array([b"object"] * 3)), "kind", "unicode"),
    "types length": (_set("types", np.array(["table"])), "types", "1 entries but 'names' has 3"),
    "types int": (_set("types", np.zeros(3, np.int32)), "types", "unicode"),
    "rgb float": (_set("rgb", lambda d: d["rgb"].astype(np.float32)), "rgb", "uint8 (52, 3)"),
    "rgb short": (_set("rgb", lambda d: d["rgb"][:10].copy()), "rgb", "got uint8 (10, 3)"),
    "rgb (N, 4)": (_set("rgb", np.zeros((52, 4), np.uint8)), "rgb", "(52, 4)"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_validation_error_names_file_and_key(tmp_path, case):
    edit, key, expected = BAD[case]
    data = scene_data()
    edit(data)
    path = write_npz(tmp_path / "bad.npz", data)
    with pytest.raises(SceneError) as info:
        load_scene(path)
    message = str(info.value)
    assert message.startswith(f"{path}: "), message
    assert f"'{key}'" in message, message
    assert expected in message, message
    assert isinstance(info.value, NeurosymError)


def test_validate_without_file_names_a_placeholder():
    data = scene_data()
    del data["names"]
    with pytest.raises(SceneError, match=r"^<scene>: missing key 'names'"):
        validate(data)
    with pytest.raises(SceneError, match=r"^robot/view3: missing key 'names'"):
        validate(data, "robot/view3")


def test_point_cap(tmp_path, monkeypatch):
    monkeypatch.setattr(scene_mod, "MAX_POINTS", 51)
    path = write_npz(tmp_path / "big.npz", scene_data())
    with pytest.raises(SceneError, match="52 points, more than the cap 51") as info:
        load_scene(path)
    assert str(path) in str(info.value)
    monkeypatch.setattr(scene_mod, "MAX_POINTS", 52)
    assert load_scene(path).num_segments == 3


def test_file_size_cap(tmp_path, monkeypatch):
    path = write_npz(tmp_path / "scene.npz", scene_data())
    size = path.stat().st_size
    monkeypatch.setattr(scene_mod, "MAX_SCENE_BYTES", size - 1)
    with pytest.raises(SceneError, match=f"file is {size} bytes, over the {size - 1}-byte cap"):
        load_scene(path)
    monkeypatch.setattr(scene_mod, "MAX_SCENE_BYTES", size)
    assert load_scene(path).names == NAMES


def test_unpacked_size_cap_stops_zip_bombs(tmp_path, monkeypatch):
    data = scene_data()
    data["padding"] = np.zeros(2_000_000, np.uint8)  # 2 MB that compress to a few kB
    path = tmp_path / "bomb.npz"
    np.savez_compressed(path, **data)
    size = path.stat().st_size
    assert size < 100_000
    monkeypatch.setattr(scene_mod, "MAX_SCENE_BYTES", 1_000_000)
    with pytest.raises(SceneError, match="unpack") as info:
        load_scene(path)
    assert str(path) in str(info.value)


def test_missing_file(tmp_path):
    path = tmp_path / "nowhere.npz"
    with pytest.raises(SceneError, match="cannot read the scene file") as info:
        load_scene(path)
    assert str(path) in str(info.value)


def test_folder_instead_of_file(tmp_path):
    with pytest.raises(SceneError) as info:
        load_scene(tmp_path)
    assert str(tmp_path) in str(info.value)


GARBAGE = {
    "text": b"points,segment,names\n0,0,0\n",
    "empty": b"",
    "zip magic then junk": b"PK\x03\x04" + bytes(range(256)) * 4,
    "npy magic then junk": b"\x93NUMPY\x01\x00" + b"\xff" * 64,
    "pickle": b"\x80\x04\x95\x10\x00\x00\x00\x00\x00\x00\x00}\x94\x8c\x01a\x94K\x01s.",
}


@pytest.mark.parametrize("case", sorted(GARBAGE))
def test_garbage_is_a_scene_error(tmp_path, case):
    path = tmp_path / "garbage.npz"
    path.write_bytes(GARBAGE[case])
    with pytest.raises(SceneError) as info:
        load_scene(path)
    assert str(info.value).startswith(f"{path}: ")


def test_single_npy_array_is_refused(tmp_path):
    path = tmp_path / "points.npz"
    with open(path, "wb") as fh:
        np.save(fh, np.zeros((5, 3), np.float32))
    with pytest.raises(SceneError, match=r"\.npz") as info:
        load_scene(path)
    assert str(path) in str(info.value)


def test_zip_member_that_is_not_an_array(tmp_path):
    path = tmp_path / "odd.npz"
    buf = io.BytesIO()
    np.save(buf, scene_data()["names"])
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("points.npy", b"these are not the bytes of an array")
        zf.writestr("segment.npy", b"")
        zf.writestr("names.npy", buf.getvalue())
    with pytest.raises(SceneError, match="'points'") as info:
        load_scene(path)
    assert str(path) in str(info.value)


def _stored_scene_bytes() -> bytes:
    buf = io.BytesIO()
    np.savez_compressed(buf, **scene_data())
    return buf.getvalue()


def test_corrupt_compressed_member(tmp_path):
    raw = bytearray(_stored_scene_bytes())
    start = raw.index(b"points.npy") + len("points.npy")
    for i in range(start, start + 40):
        raw[i] ^= 0x5A
    path = tmp_path / "corrupt.npz"
    path.write_bytes(bytes(raw))
    with pytest.raises(SceneError) as info:
        load_scene(path)
    assert str(path) in str(info.value)


def test_unsupported_compression_method(tmp_path):
    raw = bytearray(_stored_scene_bytes())
    # Compression method field of every local and central header: 99 is not a real one.
    for sig, offset in ((b"PK\x03\x04", 8), (b"PK\x01\x02", 10)):
        at = raw.find(sig)
        while at >= 0:
            raw[at + offset : at + offset + 2] = (99).to_bytes(2, "little")
            at = raw.find(sig, at + 4)
    path = tmp_path / "method.npz"
    path.write_bytes(bytes(raw))
    with pytest.raises(SceneError) as info:
        load_scene(path)
    assert str(path) in str(info.value)


def test_array_header_claiming_huge_shape(tmp_path):
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f4", "fortran_order": False, "shape": (10**12, 3)}
    )
    path = tmp_path / "huge.npz"
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("points.npy", header.getvalue() + b"\x00" * 24)
    with pytest.raises(SceneError) as info:
        load_scene(path)
    assert str(path) in str(info.value)


class _Trap:
    """Unpickling this creates a folder: proof that a pickle was executed."""

    def __init__(self, marker: str):
        self.marker = marker

    def __reduce__(self):
        return (os.mkdir, (self.marker,))


@pytest.mark.parametrize("key", ["names", "sim"])
def test_pickled_object_array_is_refused_not_unpickled(tmp_path, key):
    marker = tmp_path / "pwned"
    data = scene_data()
    trap = np.empty(3, dtype=object)
    trap[:] = [_Trap(str(marker)), "red_box", "can"]
    data[key] = trap
    path = tmp_path / "evil.npz"
    np.savez(path, **data)  # np.savez pickles object arrays
    with pytest.raises(SceneError, match="pickle") as info:
        load_scene(path)
    assert str(path) in str(info.value)
    assert not marker.exists()


def test_unobserved_segments_are_not_an_error(tmp_path):
    path = write_npz(tmp_path / "scene.npz", scene_data())
    scene = load_scene(path)
    assert scene.unobserved_names == ("can",)
    assert scene.observed.tolist() == [True, True, False]
    assert scene.point_counts.tolist() == [40, 12, 0]
    boxes = scene.boxes()
    assert np.isnan(boxes.lo[2]).all()
    np.testing.assert_array_equal(boxes.lo[1], scene.segment_points(1).min(axis=0))


def test_scene_without_points(tmp_path):
    data = {
        "points": np.zeros((0, 3), np.float32),
        "segment": np.zeros(0, np.int32),
        "names": np.array(["a", "b"]),
    }
    scene = load_scene(write_npz(tmp_path / "empty.npz", data))
    assert scene.unobserved_names == ("a", "b")
    local, cent, observed = sample_segments(scene, 8)
    assert local.shape == (2, 8, 3) and not local.any()
    assert not observed.any()


def test_scene_with_no_segments(tmp_path):
    data = {
        "points": np.zeros((0, 3), np.float32),
        "segment": np.zeros(0, np.int32),
        "names": np.array([], dtype="<U1"),
    }
    scene = load_scene(write_npz(tmp_path / "none.npz", data))
    assert scene.num_segments == 0 and scene.unobserved_names == ()
    # ... but points need a segment to belong to.
    data["points"] = np.zeros((1, 3), np.float32)
    data["segment"] = np.zeros(1, np.int32)
    with pytest.raises(SceneError, match="index 0, outside"):
        load_scene(write_npz(tmp_path / "orphan.npz", data))


def test_scene_helpers():
    scene = validate(scene_data())
    assert scene.num_segments == 3
    assert scene.index("red_box") == 1
    assert scene.movable().tolist() == [False, True, True]
    np.testing.assert_array_equal(scene.segment_points(1), scene_data()["points"][40:])
    assert scene.segment_points(2).shape == (0, 3)


def test_sim_state_invalid_json():
    data = scene_data()
    data["sim"] = np.array("{not json")
    with pytest.raises(SceneError, match="^view.npz: key 'sim' is not valid JSON"):
        validate(data, "view.npz").sim_state()
    scene = validate(data)
    scene.path = None  # built in memory, never read from a file
    with pytest.raises(SceneError, match="^<scene>: key 'sim' is not valid JSON"):
        scene.sim_state()


def test_saved_scene_is_readable_like_any_new_file(tmp_path):
    umask = os.umask(0o022)
    os.umask(umask)
    save_scene(validate(scene_data()), tmp_path / "scene.npz")
    (tmp_path / "plain.txt").write_text("x")
    mode = (tmp_path / "scene.npz").stat().st_mode & 0o777
    assert mode == (tmp_path / "plain.txt").stat().st_mode & 0o777 == 0o666 & ~umask


# --------------------------------------------------------------------------- sampling


def _as_set(points: np.ndarray) -> set[tuple[float, ...]]:
    return {tuple(p) for p in points.tolist()}


@pytest.fixture
def cloud() -> np.ndarray:
    return np.random.default_rng(0).uniform(-1, 1, size=(30, 3)).astype(np.float32)


@pytest.mark.parametrize("m", [1, 7, 29])
def test_sample_points_pads_small_segments(cloud, m):
    pts = cloud[:m]
    out = sample_points(pts, 30, np.random.default_rng(1))
    assert out.shape == (30, 3) and out.dtype == np.float32
    assert _as_set(out) == _as_set(pts)  # every input point kept, nothing invented
    np.testing.assert_array_equal(out[:m], pts)


def test_sample_points_exact_size_returns_the_points(cloud):
    out = sample_points(cloud, 30, np.random.default_rng(1))
    assert out.dtype == np.float32
    np.testing.assert_array_equal(out, cloud)


@pytest.mark.parametrize("n", [1, 5, 29])
def test_sample_points_downsamples_large_segments(cloud, n):
    out = sample_points(cloud, n, np.random.default_rng(1))
    assert out.shape == (n, 3) and out.dtype == np.float32
    assert _as_set(out) <= _as_set(cloud)
    assert len(_as_set(out)) == n  # distinct points: farthest-point sampling never repeats


def test_sample_points_from_float64_input():
    pts = np.random.default_rng(5).normal(size=(50, 3))
    out = sample_points(pts, 10, np.random.default_rng(0))
    assert out.dtype == np.float32 and out.shape == (10, 3)
    assert _as_set(out) <= _as_set(pts.astype(np.float32))


@pytest.mark.parametrize("m", [10, 30])
def test_sample_points_deterministic_for_seed(cloud, m):
    a = sample_points(cloud[:m], 20, np.random.default_rng(42))
    b = sample_points(cloud[:m], 20, np.random.default_rng(42))
    np.testing.assert_array_equal(a, b)


def test_sample_points_seed_changes_the_start():
    pts = np.random.default_rng(9).uniform(size=(500, 3)).astype(np.float32)
    runs = {sample_points(pts, 4, np.random.default_rng(s)).tobytes() for s in range(6)}
    assert len(runs) > 1


def test_sample_points_keeps_thin_far_parts():
    rng = np.random.default_rng(2)
    blob = rng.normal(scale=0.01, size=(1000, 3))
    edge = np.array([[1.0, 0, 0], [-1.0, 0, 0], [0, 1.0, 0], [0, -1.0, 0]])
    pts = np.concatenate([blob, edge]).astype(np.float32)
    out = sample_points(pts, 8, np.random.default_rng(0))
    assert _as_set(edge.astype(np.float32)) <= _as_set(out)


def test_sample_points_empty_segment():
    out = sample_points(np.zeros((0, 3), np.float32), 6, np.random.default_rng(0))
    assert out.shape == (6, 3) and out.dtype == np.float32 and not out.any()


def test_sample_segments():
    scene = validate(scene_data())
    local, cent, observed = sample_segments(scene, 16, seed=3)
    assert local.shape == (3, 16, 3) and local.dtype == np.float32
    assert cent.shape == (3, 3) and cent.dtype == np.float32
    assert observed.tolist() == [True, True, False]
    np.testing.assert_allclose(local[:2].mean(axis=1), 0.0, atol=1e-6)
    for i in (0, 1):
        # Centred sample + centroid gives back points of that segment (40 > 16 > 12).
        restored = local[i] + cent[i]
        seg = scene.segment_points(i)
        dist = np.linalg.norm(restored[:, None, :] - seg[None, :, :], axis=-1).min(axis=1)
        assert dist.max() < 1e-6
        assert np.all(cent[i] >= seg.min(axis=0)) and np.all(cent[i] <= seg.max(axis=0))
    assert not local[2].any() and not cent[2].any()
    again = sample_segments(scene, 16, seed=3)
    np.testing.assert_array_equal(again[0], local)
    np.testing.assert_array_equal(again[1], cent)


def test_sample_segments_single_point_segment():
    data = scene_data(with_optional=False)
    data["segment"][-1] = 2  # the can is seen as one point
    scene = validate(data)
    local, cent, observed = sample_segments(scene, 5)
    assert observed.tolist() == [True, True, True]
    np.testing.assert_allclose(cent[2], data["points"][-1], atol=1e-6)
    np.testing.assert_allclose(local[2], 0.0, atol=1e-6)  # five copies of one point, centred


def test_farthest_point_sampling_matches_open3d():
    import open3d as o3d

    from neurosym.scene import farthest_point_indices

    pts = np.random.default_rng(3).random((500, 3))
    ours = pts[farthest_point_indices(pts, 40, start=0)]
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    theirs = np.asarray(cloud.farthest_point_down_sample(40).points)
    # The same points are chosen; open3d lists them in input order.
    assert np.allclose(pts[np.sort(farthest_point_indices(pts, 40, start=0))], theirs)
    assert len(np.unique(ours, axis=0)) == 40
