"""Per-segment point-cloud files (PLY, PCD), to scenes and back.

Segmentation pipelines built on PCL or open3d often end in one cloud file per
segment rather than an instance mask; ``neurosym scene from-ply`` reads such
a folder (the file stem is the segment name) and ``neurosym scene export
--ply`` writes one, so that a scene can be inspected in MeshLab or
CloudCompare.  Points are taken as given, in the world frame of docs/formats.md: such
files are usually already cleaned and transformed by the pipeline that made
them.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from neurosym.atomic import atomic_output, write_text
from neurosym.errors import SensorError
from neurosym.extras import require
from neurosym.jsonfile import read_json
from neurosym.scene import KINDS, MAX_POINTS, MAX_SCENE_BYTES, NAME_PATTERN, Scene, validate
from neurosym.sensors.cloud_header import check_cloud_header
from neurosym.sensors.rgbd import MAX_TEXT_BYTES

CLOUD_SUFFIXES = (".ply", ".pcd")
KINDS_FILE = "kinds.json"
#: Largest coordinate accepted (metres); anything beyond is a unit or parsing error.
MAX_COORDINATE = 1e6


def _read_cloud(path: Path, declared: int) -> tuple[np.ndarray, np.ndarray | None]:
    """A file's points (float64 (N, 3)) and its 8-bit colours where it has them.

    ``declared`` is the point count its header gave (checked by
    :func:`check_cloud_header`); open3d reading fewer means the data ended early.
    NaN and infinite points, which organised PCD files use for pixels without
    depth, are removed.
    """
    o3d = require("open3d")

    with o3d.utility.VerbosityContextManager(o3d.utility.VerbosityLevel.Error):
        cloud = o3d.io.read_point_cloud(
            str(path), remove_nan_points=False, remove_infinite_points=False
        )
    points = np.asarray(cloud.points)
    if len(points) != declared:
        raise SensorError(
            f"{path}: the header declares {declared} points but {len(points)} could be read; "
            "the file is cut off or damaged."
        )
    finite = np.isfinite(points).all(axis=1)
    if not finite.any():
        raise SensorError(
            f"{path}: holds no points with finite coordinates; every segment file needs at "
            "least one point."
        )
    if np.abs(points[finite]).max() > MAX_COORDINATE:
        raise SensorError(
            f"{path}: holds a coordinate beyond {MAX_COORDINATE:g} m; points are in metres in "
            "the world frame."
        )
    colours = None
    if cloud.has_colors():
        unit = np.clip(np.nan_to_num(np.asarray(cloud.colors)[finite]), 0.0, 1.0)
        colours = np.rint(unit * 255.0).astype(np.uint8)
    return points[finite], colours


def _declared_points(files: list[Path]) -> list[int]:
    """Each file's declared point count, all checked before any file's points are read."""
    counts = []
    for f in files:
        size = f.stat().st_size
        if size > MAX_SCENE_BYTES:
            raise SensorError(f"{f}: file is {size} bytes, over the {MAX_SCENE_BYTES}-byte cap.")
        counts.append(check_cloud_header(f, MAX_POINTS).points)
        if sum(counts) > MAX_POINTS:
            raise SensorError(
                f"{f.parent}: the files' headers declare {sum(counts)} points up to {f.name}, "
                f"over the cap of {MAX_POINTS} per scene."
            )
    return counts


def _read_kinds(path: Path, names: list[str]) -> tuple[str, ...]:
    """``kinds.json`` ({name: kind}) for exactly the folder's segments."""
    data = read_json(path, "kinds file", SensorError, MAX_TEXT_BYTES)
    if not isinstance(data, dict):
        raise SensorError(f'{path}: expected an object {{"name": "object" | "environment"}}.')
    extra = sorted(set(data) - set(names))
    missing = [n for n in names if n not in data]
    if extra:
        raise SensorError(f"{path}: names {extra} have no cloud file in {path.parent}.")
    if missing:
        raise SensorError(f"{path}: gives no kind for {missing}; give one for every segment.")
    for name, kind in data.items():
        if kind not in KINDS:
            raise SensorError(f"{path}: {name!r} has kind {kind!r}; expected one of {KINDS}.")
    return tuple(data[n] for n in names)


def scene_from_ply(folder: str | os.PathLike) -> Scene:
    """A scene from one ``.ply`` or ``.pcd`` per segment, in file-name order.

    Colours are kept when every file has them.  ``kinds.json`` in the folder,
    if there, gives the scene its ``kind`` key.
    """
    root = Path(folder)
    if not os.path.isdir(root):  # False, not OSError, for a name the system refuses
        raise SensorError(f"{root}: not a folder of per-segment .ply / .pcd files.")
    files = sorted(f for f in root.iterdir() if f.suffix.lower() in CLOUD_SUFFIXES)
    if not files:
        raise SensorError(f"{root}: holds no .ply or .pcd file (one per segment, named after it).")
    seen: dict[str, Path] = {}
    for f in files:
        if not NAME_PATTERN.match(f.stem):
            raise SensorError(
                f"{f}: the file name is the segment name, and {f.stem!r} does not match "
                "[A-Za-z_][A-Za-z0-9_]*; rename the file."
            )
        if f.stem in seen:
            raise SensorError(f"{f}: segment {f.stem!r} also has the file {seen[f.stem].name}.")
        seen[f.stem] = f
    clouds = [_read_cloud(f, n) for f, n in zip(files, _declared_points(files), strict=True)]
    names = [f.stem for f in files]
    data = {
        "points": np.concatenate([pts for pts, _ in clouds]).astype(np.float32),
        "segment": np.concatenate(
            [np.full(len(pts), i, np.int32) for i, (pts, _) in enumerate(clouds)]
        ),
        "names": np.array(names, dtype=np.str_),
    }
    if all(rgb is not None for _, rgb in clouds):
        data["rgb"] = np.concatenate([rgb for _, rgb in clouds])
    if (root / KINDS_FILE).exists():
        data["kind"] = np.array(_read_kinds(root / KINDS_FILE, names), dtype=np.str_)
    return validate(data, str(root))


def export_ply(scene: Scene, folder: str | os.PathLike) -> tuple[list[Path], list[str]]:
    """One binary PLY per observed segment (colours if the scene has them), plus kinds.json.

    Returns the files written and the names of segments without points,
    which have nothing to write (a PLY needs points) and are left out.
    """
    o3d = require("open3d")

    root = Path(folder)
    root.mkdir(parents=True, exist_ok=True)
    written, skipped = [], []
    for i, name in enumerate(scene.names):
        own = scene.segment == i
        if not own.any():
            skipped.append(name)
            continue
        cloud = o3d.geometry.PointCloud(
            o3d.utility.Vector3dVector(scene.points[own].astype(np.float64))
        )
        if scene.rgb is not None:
            cloud.colors = o3d.utility.Vector3dVector(scene.rgb[own].astype(np.float64) / 255.0)
        target = root / f"{name}.ply"
        with atomic_output(target, suffix=".ply") as tmp:
            if not o3d.io.write_point_cloud(str(tmp), cloud, write_ascii=False):
                raise SensorError(f"{target}: open3d could not write the cloud.")
        written.append(target)
    if scene.kind is not None:
        kinds = {n: k for n, k in zip(scene.names, scene.kind, strict=True) if n not in skipped}
        write_text(root / KINDS_FILE, json.dumps(kinds, indent=1) + "\n")
        written.append(root / KINDS_FILE)
    return written, skipped
