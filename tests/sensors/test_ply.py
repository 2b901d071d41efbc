"""``neurosym scene from-ply`` and ``scene export --ply``: one cloud file per segment."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import open3d as o3d
import pytest

from neurosym.cli import main
from neurosym.scene import Scene, load_scene, save_scene

EMPTY_PLY = (
    "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
    "property float z\nend_header\n"
)


def small_scene() -> Scene:
    rng = np.random.default_rng(0)
    points = np.concatenate(
        [rng.uniform((-0.4, 0.3, 0.0), (0.4, 0.9, 0.0), (200, 3)), rng.uniform(0, 0.1, (50, 3))]
    ).astype(np.float32)
    segment = np.repeat(np.arange(2, dtype=np.int32), (200, 50))
    rgb = rng.integers(0, 256, (250, 3)).astype(np.uint8)
    kind = ("environment", "object", "object")
    return Scene(points, segment, ("table", "cube", "lost"), rgb, kind)


def test_export_then_import_gives_the_scene_back(tmp_path: Path, capsys) -> None:
    save_scene(small_scene(), tmp_path / "scene.npz")
    assert (
        main(["scene", "export", str(tmp_path / "scene.npz"), "--ply", str(tmp_path / "ply")]) == 0
    )
    assert "lost" in capsys.readouterr().err  # no points: nothing to write
    assert sorted(p.name for p in (tmp_path / "ply").iterdir()) == [
        "cube.ply",
        "kinds.json",
        "table.ply",
    ]
    assert (
        main(["scene", "from-ply", str(tmp_path / "ply"), "--out", str(tmp_path / "back.npz")]) == 0
    )
    back, orig = load_scene(tmp_path / "back.npz"), small_scene()
    assert back.names == ("cube", "table") and back.kind == ("object", "environment")
    for name in back.names:
        mine, theirs = back.segment == back.index(name), orig.segment == orig.index(name)
        np.testing.assert_array_equal(back.points[mine], orig.points[theirs])
        np.testing.assert_array_equal(back.rgb[mine], orig.rgb[theirs])


def test_pcd_files_without_colours_or_kinds(tmp_path: Path) -> None:
    folder = tmp_path / "clouds"
    folder.mkdir()
    for name, offset in (("mug", 0.0), ("shelf_top", 1.0)):
        pts = np.random.default_rng(1).uniform(0, 0.1, (30, 3)) + offset
        cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
        o3d.io.write_point_cloud(str(folder / f"{name}.pcd"), cloud)
    assert main(["scene", "from-ply", str(folder), "--out", str(tmp_path / "s.npz")]) == 0
    scene = load_scene(tmp_path / "s.npz")
    assert scene.names == ("mug", "shelf_top") and scene.kind is None and scene.rgb is None
    assert scene.point_counts.tolist() == [30, 30]


def _write(folder: Path, files: dict[str, str]) -> None:
    folder.mkdir()
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.eye(3)))
    for name, text in files.items():
        if text == "cloud":
            o3d.io.write_point_cloud(str(folder / name), cloud)
        else:
            (folder / name).write_text(text)


@pytest.mark.parametrize(
    "files, culprit, says",
    [
        ({"a.ply": "cloud", "empty.ply": EMPTY_PLY}, "empty.ply", "holds no points"),
        ({"a.ply": "cloud", "b.ply": "not a ply"}, "b.ply", "not a PLY point cloud"),
        ({"2cups.ply": "cloud"}, "2cups.ply", "does not match"),
        ({"a.ply": "cloud", "kinds.json": '{"b": "object"}'}, "kinds.json", "no cloud file"),
        ({"a.ply": "cloud", "kinds.json": '{"a": "thing"}'}, "kinds.json", "kind 'thing'"),
        ({"notes.txt": "x"}, "", "no .ply or .pcd"),
    ],
)
def test_bad_folders_exit_2_naming_the_file(tmp_path: Path, capsys, files, culprit, says) -> None:
    folder = tmp_path / "clouds"
    _write(folder, files)
    out = tmp_path / "s.npz"
    assert main(["scene", "from-ply", str(folder), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert str(folder / culprit).rstrip("/") in err and says in err
    assert err.strip().count("\n") == 0
    assert not out.exists()
