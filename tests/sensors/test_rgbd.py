"""``neurosym scene from-rgbd``: depth + mask + calibration to a scene, checked against the
simulator's own scene of the same view, and every kind of bad input refused with exit 2."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import open3d as o3d
import pytest
from sensorkit import INTRINSICS, NAMES, rgbd_argv, synthetic_frame

from neurosym.cli import main
from neurosym.errors import SensorError
from neurosym.scene import load_scene
from neurosym.sensors.rgbd import (
    backproject,
    parse_extrinsics,
    parse_intrinsics,
    read_names,
    save_frame,
)
from neurosym.sim.camera import deproject, metric_depth, pinhole, render_images, sensor_frame
from neurosym.sim.scenes import generate_world, scene_from_world

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "rgbd"
#: Round trip through the files, default cleaning, against the simulator's scene (measured
#: worst over table/shelf/drawer seeds 0-3: centroid 1.7 cm, Chamfer 2.3 mm, 96 % kept).
CENTROID_TOLERANCE = 0.02
CHAMFER_TOLERANCE = 0.003


def chamfer(a: np.ndarray, b: np.ndarray) -> float:
    """Symmetric mean nearest-neighbour distance (metres)."""
    ca, cb = (o3d.geometry.PointCloud(o3d.utility.Vector3dVector(x.astype(float))) for x in (a, b))
    d_ab = np.asarray(ca.compute_point_cloud_distance(cb))
    d_ba = np.asarray(cb.compute_point_cloud_distance(ca))
    return float((d_ab.mean() + d_ba.mean()) / 2)


def test_synthetic_frame_lands_where_the_numbers_say(frame_files, tmp_path) -> None:
    out = tmp_path / "scene.npz"
    assert main(rgbd_argv(frame_files, out, "--keep-outliers")) == 0
    scene = load_scene(out)
    assert scene.names == ("slab", "block") and scene.kind == ("environment", "object")
    block = scene.segment_points(1)
    assert len(block) == 12 * 16
    np.testing.assert_allclose(block[:, 2], 0.1, atol=1e-6)  # 1 m camera, 0.9 m depth
    k = INTRINSICS
    np.testing.assert_allclose(block[:, 0].min(), (24 - k.cx) * 0.9 / k.fx, atol=1e-6)
    np.testing.assert_allclose(block[:, 0].max(), (39 - k.cx) * 0.9 / k.fx, atol=1e-6)
    np.testing.assert_allclose(block[:, 1].max(), -(18 - k.cy) * 0.9 / k.fy, atol=1e-6)  # y down
    assert (scene.rgb[scene.segment == 1] == (200, 20, 20)).all()
    np.testing.assert_allclose(scene.extra["camera_K"], k.matrix())


def test_pinhole_calibration_of_the_simulator_camera_reproduces_its_deprojection() -> None:
    with generate_world("shelf", 0, "train", 2) as world:
        buffer, seg, _ = render_images(world, world.camera)
    keep = buffer < 1.0
    intrinsics, camera_to_world = pinhole(world.camera)
    ours = backproject(metric_depth(buffer, world.camera), intrinsics, camera_to_world, keep)
    assert np.abs(ours - deproject(buffer, world.camera, keep)).max() < 1e-5
    assert camera_to_world[2, 2] < 0  # the camera looks down: its +z has a negative world z


@pytest.mark.parametrize("family, seed", [("table", 0), ("shelf", 2), ("drawer", 1)])
def test_round_trip_through_files_matches_the_simulator_scene(family, seed, tmp_path) -> None:
    with generate_world(family, seed, "train", 3) as world:
        direct = scene_from_world(world)
        frame, names = sensor_frame(world)
    paths = save_frame(tmp_path / "frame", frame, names)
    assert main(rgbd_argv(paths, tmp_path / "exact.npz", "--keep-outliers")) == 0
    assert main(rgbd_argv(paths, tmp_path / "clean.npz")) == 0
    exact, clean = load_scene(tmp_path / "exact.npz"), load_scene(tmp_path / "clean.npz")
    for back in (exact, clean):
        assert back.names == direct.names and back.kind == direct.kind
        assert (back.observed == direct.observed).all()
    for i in np.nonzero(direct.observed)[0]:
        want = direct.segment_points(i)
        # Without cleaning the same pixels come back, off only by the PNG's millimetres.
        assert np.abs(exact.segment_points(i) - want).max() < 1e-3
        assert (exact.rgb[exact.segment == i] == direct.rgb[direct.segment == i]).all()
        got = clean.segment_points(i)
        assert len(got) >= 0.9 * len(want)
        assert np.linalg.norm(got.mean(axis=0) - want.mean(axis=0)) < CENTROID_TOLERANCE
        assert chamfer(got, want) < CHAMFER_TOLERANCE


def test_example_converts_and_the_oracle_solves_it(tmp_path, capsys) -> None:
    names = read_names(EXAMPLE / "names.txt")
    assert all(n.kind is not None for n in names)
    paths = {key: EXAMPLE / f for key, f in (("depth", "depth.png"), ("mask", "mask.png"),
             ("rgb", "rgb.png"), ("intrinsics", "intrinsics.json"),
             ("extrinsics", "extrinsics.json"), ("names", "names.txt"))}  # fmt: skip
    out = tmp_path / "scene.npz"
    assert main(rgbd_argv(paths, out)) == 0
    shipped, converted = load_scene(EXAMPLE / "scene.npz"), load_scene(out)
    assert converted.names == shipped.names and converted.kind == shipped.kind
    np.testing.assert_allclose(converted.point_counts, shipped.point_counts, rtol=0.01)
    assert main(["solve", str(out), str(EXAMPLE / "goal.g"), "--model", "oracle"]) == 0
    assert "plan found" in capsys.readouterr().out


def test_default_names_no_kinds_and_small_segments_dropped(tmp_path, capsys) -> None:
    frame = synthetic_frame()
    frame.mask[40:42, 10:12] = 3  # four pixels: a segmenter's speck
    paths = save_frame(tmp_path / "frame", frame, NAMES)
    del paths["names"]
    out = tmp_path / "scene.npz"
    assert main(rgbd_argv(paths, out)) == 0
    scene = load_scene(out)
    assert scene.names == ("segment_1", "segment_2") and scene.kind is None
    err = capsys.readouterr().err
    assert "segment_3" in err and "dropped" in err


def test_voxel_thins_and_npy_inputs_read_like_pngs(frame_files, tmp_path) -> None:
    frame = synthetic_frame()
    np.save(tmp_path / "depth.npy", frame.depth)
    np.save(tmp_path / "mask.npy", frame.mask.astype(np.int32))
    npy = dict(frame_files, depth=tmp_path / "depth.npy", mask=tmp_path / "mask.npy")
    assert main(rgbd_argv(frame_files, tmp_path / "png.npz")) == 0
    assert main(rgbd_argv(npy, tmp_path / "npy.npz")) == 0
    assert main(rgbd_argv(frame_files, tmp_path / "voxel.npz", "--voxel", "0.05")) == 0
    png, from_npy = load_scene(tmp_path / "png.npz"), load_scene(tmp_path / "npy.npz")
    np.testing.assert_allclose(png.points, from_npy.points, atol=1e-6)
    voxel = load_scene(tmp_path / "voxel.npz")
    assert voxel.names == png.names and len(voxel.points) < len(png.points) / 4


def test_every_intrinsics_form_gives_the_same_camera() -> None:
    k = INTRINSICS.matrix()
    forms = [
        {"fx": 60.0, "fy": 60.0, "cx": 31.5, "cy": 23.5, "width": 64, "height": 48},
        {"K": k.tolist(), "width": 64, "height": 48},
        {"width": 64, "height": 48, "intrinsic_matrix": k.flatten(order="F").tolist()},
    ]
    for form in forms:
        assert parse_intrinsics(form) == INTRINSICS
    assert parse_intrinsics(k.tolist()).matrix().tolist() == k.tolist()


@pytest.mark.parametrize(
    "text, wrong",
    [
        ("1 a\n1 b\n", "already named"),
        ("1 a\n2 a\n", "already used"),
        ("1 a object\n2 b\n", "every line or on none"),
        ("1 a thing\n", "kind 'thing'"),
        ("0 a\n", "background"),
        ("1 9lives\n", "does not match"),
    ],
)
def test_bad_names_files_point_at_the_line(tmp_path, text, wrong) -> None:
    path = tmp_path / "names.txt"
    path.write_text(text)
    with pytest.raises(SensorError, match=wrong):
        read_names(path)


def test_extrinsics_must_be_a_rigid_transform() -> None:
    with pytest.raises(SensorError, match="not a rotation"):
        parse_extrinsics([[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    with pytest.raises(SensorError, match="last row"):
        parse_extrinsics({"camera_to_world": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [1] * 4]})


def _swap(paths: dict[str, Path], key: str, new: Path) -> Path:
    paths[key] = new
    return new


def _bad_input(case: str, paths: dict[str, Path], tmp: Path) -> Path:
    """Spoil one input of a good frame; returns the file the message must name."""
    if case == "sizes":
        np.save(tmp / "small.npy", np.ones((10, 10), np.int32))
        return _swap(paths, "mask", tmp / "small.npy")
    if case == "unnamed id":
        paths["names"].write_text("1 slab environment\n")
        return paths["mask"]
    if case == "zero depth":
        o3d.io.write_image(str(tmp / "zero.png"), o3d.geometry.Image(np.zeros((48, 64), np.uint16)))
        return _swap(paths, "depth", tmp / "zero.png")
    if case == "intrinsics json":
        paths["intrinsics"].write_text('{"fx": 60, "fy": ')
        return paths["intrinsics"]
    if case == "intrinsics keys":
        paths["intrinsics"].write_text(json.dumps({"focal": 60}))
        return paths["intrinsics"]
    if case == "calibrated size":
        paths["intrinsics"].write_text(json.dumps(dict(INTRINSICS.to_json(), width=640)))
        return paths["intrinsics"]
    if case == "pickled npy":
        np.save(tmp / "obj.npy", np.array([{"a": 1}], dtype=object), allow_pickle=True)
        return _swap(paths, "depth", tmp / "obj.npy")
    raise AssertionError(case)


@pytest.mark.parametrize(
    "case, says",
    [
        ("sizes", "10x10"),
        ("unnamed id", "mask id 2"),
        ("zero depth", "every pixel is 0"),
        ("intrinsics json", "not valid JSON"),
        ("intrinsics keys", "does not hold camera intrinsics"),
        ("calibrated size", "640x48"),
        ("pickled npy", "pickled Python objects"),
    ],
)
def test_bad_input_exits_2_naming_the_file_and_writes_nothing(
    frame_files, tmp_path, capsys, case, says
) -> None:
    culprit = _bad_input(case, frame_files, tmp_path)
    out = tmp_path / "scene.npz"
    assert main(rgbd_argv(frame_files, out)) == 2
    err = capsys.readouterr().err
    assert str(culprit) in err and says in err
    assert err.strip().count("\n") == 0  # one paragraph
    assert not out.exists() and not list(tmp_path.glob(".scene.npz*"))
