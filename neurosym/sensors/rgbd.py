"""RGB-D frames with an instance mask, to scenes and back.

A robot's camera gives a depth image, its segmenter an instance mask (one
integer id per pixel, 0 for background), its calibration the intrinsics and
the camera's pose in the world frame of docs/formats.md.  Back-projecting the masked
pixels and cleaning each segment's cloud (``neurosym.sensors.cleaning``)
gives the scene the planner reads.  Every input is a file from outside, so
each reader checks what it got and names the file and the problem in a
:class:`~neurosym.errors.SensorError`.

Conventions (docs/real-robot.md has them with examples):

- **Pixels and camera frame** are OpenCV's: pixel ``(u, v)`` is (column,
  row) with the top-left pixel's centre at ``(0, 0)``; the camera looks
  along its +z, x to the right of the image, y down it.  A pixel with depth
  ``z`` (metres along the optical axis, not along the ray) is the camera
  point ``((u - cx) z / fx, (v - cy) z / fy, z)``.
- **Extrinsics** are the 4x4 camera-to-world matrix ``T``: a camera point
  ``p`` is the world point ``T @ [p, 1]``, world as in docs/formats.md (z up, +y
  away from the robot).
- **Depth** 0 (or NaN in ``.npy``) means no measurement.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from neurosym.atomic import atomic_output, write_text
from neurosym.errors import SensorError
from neurosym.extras import require
from neurosym.jsonfile import read_json
from neurosym.scene import KINDS, MAX_SCENE_BYTES, NAME_PATTERN, Scene, read_npy, validate
from neurosym.sensors.cleaning import Cleaning, clean_segments

#: Largest calibration or names file accepted (bytes): a few numbers, a line per segment.
MAX_TEXT_BYTES = 1024 * 1024
#: Largest image accepted (pixels); depth cameras make 0.3 to 4 megapixels.
MAX_IMAGE_PIXELS = 40_000_000
#: Millimetres per metre: the usual scale of 16-bit depth PNGs.
DEPTH_SCALE = 1000.0
#: How far a 3x3 rotation may be from orthonormal (calibration files carry rounded numbers).
ROTATION_TOLERANCE = 1e-3
#: File names of a frame folder written by :func:`save_frame`.
FRAME_FILES = {
    "depth": "depth.png",
    "mask": "mask.png",
    "rgb": "rgb.png",
    "intrinsics": "intrinsics.json",
    "extrinsics": "extrinsics.json",
    "names": "names.txt",
}


@dataclass(frozen=True)
class Intrinsics:
    """A pinhole camera in OpenCV's convention (see the module docstring), pixels as units.

    ``width`` and ``height`` are known when the calibration file states them;
    the images must then have that size.
    """

    fx: float
    fy: float
    cx: float
    cy: float
    width: int | None = None
    height: int | None = None

    def matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def to_json(self) -> dict[str, float | int]:
        out: dict[str, float | int] = {"fx": self.fx, "fy": self.fy, "cx": self.cx, "cy": self.cy}
        if self.width is not None and self.height is not None:
            out |= {"width": self.width, "height": self.height}
        return out


@dataclass(frozen=True)
class SegmentName:
    """One line of a names file: the mask id, the segment name, its kind where known."""

    id: int
    name: str
    kind: str | None = None


@dataclass(frozen=True)
class RGBDFrame:
    """One camera frame: depth, instance mask, optional colour, calibration."""

    depth: np.ndarray  # float64 (H, W): metres along the optical axis, 0 = no measurement
    mask: np.ndarray  # int64 (H, W): instance ids, 0 = background
    intrinsics: Intrinsics
    camera_to_world: np.ndarray  # float64 (4, 4)
    rgb: np.ndarray | None = None  # uint8 (H, W, 3)


def _fail(path: str | os.PathLike, message: str) -> SensorError:
    return SensorError(f"{path}: {message}")


def _check_size(path: str | os.PathLike, cap: int) -> None:
    try:
        size = os.path.getsize(path)
    except OSError as exc:
        raise _fail(path, f"cannot read the file ({exc.strerror}).") from None
    if size > cap:
        raise _fail(path, f"file is {size} bytes, over the {cap}-byte cap.")


def _read_text(path: str | os.PathLike) -> str:
    _check_size(path, MAX_TEXT_BYTES)
    try:
        return Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise _fail(path, f"cannot read the file as UTF-8 text ({exc}).") from None


def _read_json(path: str | os.PathLike) -> object:
    return read_json(path, "calibration file", SensorError, MAX_TEXT_BYTES)


def _matrix(
    path: str | os.PathLike, value: object, shape: tuple[int, int], what: str
) -> np.ndarray:
    """A finite float matrix of ``shape`` from JSON lists, or an error saying what was wrong."""
    try:
        m = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        m = None
    if m is None or m.shape != shape:
        got = "not a rectangular list of numbers" if m is None else f"shape {m.shape}"
        raise _fail(path, f"{what} must be a {shape[0]}x{shape[1]} list of numbers, got {got}.")
    if not np.isfinite(m).all():
        raise _fail(path, f"{what} holds NaN or infinite numbers.")
    return m


INTRINSICS_FORMS = (
    '{"fx": .., "fy": .., "cx": .., "cy": ..} (optionally "width", "height"), '
    '{"K": 3x3 matrix}, a bare 3x3 matrix, or an open3d PinholeCameraIntrinsic '
    '{"width", "height", "intrinsic_matrix": 9 numbers, column-major}'
)


def _image_size(path: str | os.PathLike, data: dict) -> tuple[int | None, int | None]:
    w, h = data.get("width"), data.get("height")
    if w is None and h is None:
        return None, None
    if not (isinstance(w, int) and isinstance(h, int) and w > 0 and h > 0):
        raise _fail(path, f"'width' and 'height' must be positive integers, got {w!r}, {h!r}.")
    return w, h


def parse_intrinsics(data: object, path: str | os.PathLike = "<intrinsics>") -> Intrinsics:
    """Intrinsics from any of the accepted JSON forms (INTRINSICS_FORMS)."""
    width = height = None
    if isinstance(data, list):
        k = _matrix(path, data, (3, 3), "the intrinsic matrix")
    elif isinstance(data, dict) and "intrinsic_matrix" in data:
        flat = _matrix(path, [data["intrinsic_matrix"]], (1, 9), "'intrinsic_matrix'")
        k = flat.reshape(3, 3, order="F")  # open3d stores the matrix column by column
        width, height = _image_size(path, data)
    elif isinstance(data, dict) and "K" in data:
        k = _matrix(path, data["K"], (3, 3), "'K'")
        width, height = _image_size(path, data)
    elif isinstance(data, dict) and {"fx", "fy", "cx", "cy"} <= data.keys():
        values = [data[key] for key in ("fx", "fy", "cx", "cy")]
        if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in values):
            raise _fail(path, f"fx, fy, cx, cy must be numbers, got {values}.")
        fx, fy, cx, cy = (float(v) for v in values)
        k = _matrix(path, [[fx, 0, cx], [0, fy, cy], [0, 0, 1]], (3, 3), "the intrinsics")
        width, height = _image_size(path, data)
    else:
        raise _fail(path, f"does not hold camera intrinsics; expected {INTRINSICS_FORMS}.")
    if k[1, 0] != 0 or k[2, 0] != 0 or k[2, 1] != 0 or k[2, 2] != 1:
        rows = "[fx s cx], [0 fy cy], [0 0 1]"
        raise _fail(path, f"the intrinsic matrix must have rows {rows}, got {k.tolist()}.")
    if abs(k[0, 1]) > 1e-9 * abs(k[0, 0]):
        raise _fail(path, f"the intrinsic matrix has skew {k[0, 1]}; only zero skew is supported.")
    if k[0, 0] <= 0 or k[1, 1] <= 0:
        raise _fail(path, f"focal lengths must be positive, got fx={k[0, 0]}, fy={k[1, 1]}.")
    return Intrinsics(float(k[0, 0]), float(k[1, 1]), float(k[0, 2]), float(k[1, 2]), width, height)


def read_intrinsics(path: str | os.PathLike) -> Intrinsics:
    return parse_intrinsics(_read_json(path), path)


def parse_extrinsics(data: object, path: str | os.PathLike = "<extrinsics>") -> np.ndarray:
    """A camera-to-world matrix from a bare 4x4 list or ``{"camera_to_world": 4x4}``."""
    if isinstance(data, dict) and "camera_to_world" in data:
        data = data["camera_to_world"]
    elif not isinstance(data, list):
        raise _fail(
            path, 'expected a 4x4 camera-to-world matrix, bare or as {"camera_to_world": ...}.'
        )
    t = _matrix(path, data, (4, 4), "the camera-to-world matrix")
    if np.abs(t[3] - [0, 0, 0, 1]).max() > 1e-9:
        last = t[3].tolist()
        raise _fail(path, f"the last row of a rigid transform is [0, 0, 0, 1], got {last}.")
    r = t[:3, :3]
    if np.abs(r @ r.T - np.eye(3)).max() > ROTATION_TOLERANCE or np.linalg.det(r) < 0:
        raise _fail(path, "the upper-left 3x3 block is not a rotation (orthonormal, det +1).")
    return t


def read_extrinsics(path: str | os.PathLike) -> np.ndarray:
    return parse_extrinsics(_read_json(path), path)


def read_names(path: str | os.PathLike) -> tuple[SegmentName, ...]:
    """A names file: ``id name [kind]`` per line, ``#`` comments; kinds on every line or none."""
    out: list[SegmentName] = []
    ids: dict[int, int] = {}
    names: dict[str, int] = {}
    for lineno, raw in enumerate(_read_text(path).splitlines(), start=1):
        fields = raw.split("#", 1)[0].split()
        if not fields:
            continue
        where = f"{path}:{lineno}"
        if len(fields) not in (2, 3) or not fields[0].isdigit():
            got = raw.strip()
            raise SensorError(f"{where}: expected 'id name' or 'id name kind', got {got!r}.")
        seg_id, name = int(fields[0]), fields[1]
        kind = fields[2] if len(fields) == 3 else None
        if seg_id == 0:
            raise SensorError(f"{where}: id 0 is the mask's background and cannot be named.")
        if not NAME_PATTERN.match(name):
            raise SensorError(f"{where}: name {name!r} does not match [A-Za-z_][A-Za-z0-9_]*.")
        if kind is not None and kind not in KINDS:
            raise SensorError(f"{where}: kind {kind!r}; expected 'object' or 'environment'.")
        if seg_id in ids:
            raise SensorError(f"{where}: id {seg_id} is already named on line {ids[seg_id]}.")
        if name in names:
            raise SensorError(f"{where}: name {name!r} is already used on line {names[name]}.")
        if out and (kind is None) != (out[0].kind is None):
            raise SensorError(
                f"{where}: give a kind on every line or on none (a scene's 'kind' key covers "
                "all segments)."
            )
        ids[seg_id], names[name] = lineno, lineno
        out.append(SegmentName(seg_id, name, kind))
    if not out:
        raise _fail(path, "names no segment; expected lines 'id name [kind]'.")
    return tuple(out)


@contextmanager
def _quiet_open3d() -> Iterator[None]:
    """open3d prints its own warning for an unreadable file; ours names the file and the fix."""
    o3d = require("open3d")

    with o3d.utility.VerbosityContextManager(o3d.utility.VerbosityLevel.Error):
        yield


def _image_pixels(path: str | os.PathLike, what: str) -> None:
    """Refuse an image whose header declares more pixels than a camera makes, before decoding.

    A PNG of a few kilobytes can declare 100,000 x 100,000 pixels; decoding it
    would allocate tens of gigabytes.  Pillow (matplotlib's image library)
    reads only the header here; open3d decodes.
    """
    from PIL import Image

    try:
        with Image.open(path) as image:
            width, height = image.size
    except Exception as exc:  # untrusted bytes: any failure is the file's fault
        reason = f"{type(exc).__name__}: {exc}"
        raise _fail(path, f"cannot read the {what} image (not a PNG or JPEG: {reason}).") from None
    if width * height > MAX_IMAGE_PIXELS:
        raise _fail(
            path,
            f"the {what} image declares {width} x {height} pixels, over the cap of "
            f"{MAX_IMAGE_PIXELS} pixels.",
        )


def _read_image(path: str | os.PathLike, what: str) -> np.ndarray:
    import open3d as o3d

    _check_size(path, MAX_SCENE_BYTES)
    _image_pixels(path, what)
    with _quiet_open3d():
        image = o3d.io.read_image(str(path))
    if image.is_empty():
        raise _fail(path, f"cannot read the {what} image (not a readable PNG or JPEG).")
    return np.asarray(image).copy()


def _read_npy(path: str | os.PathLike, what: str) -> np.ndarray:
    arr = read_npy(os.fspath(path), MAX_SCENE_BYTES, what, _fail)
    if arr.ndim == 2 and arr.size > MAX_IMAGE_PIXELS:
        raise _fail(path, f"the {what} has {arr.size} pixels, over the cap of {MAX_IMAGE_PIXELS}.")
    return arr


def _suffix(path: str | os.PathLike, allowed: tuple[str, ...], what: str) -> str:
    suffix = Path(path).suffix.lower()
    if suffix not in allowed:
        raise _fail(path, f"a {what} file must end in {' or '.join(allowed)}, not {suffix!r}.")
    return suffix


def read_depth(path: str | os.PathLike, scale: float = DEPTH_SCALE) -> np.ndarray:
    """Depth in metres (0 = none) from a 16-bit PNG (units of 1/scale m) or a float .npy (m)."""
    if not (math.isfinite(scale) and scale > 0):
        raise SensorError(f"the depth scale must be a positive number, got {scale}.")
    if _suffix(path, (".png", ".npy"), "depth") == ".png":
        raw = _read_image(path, "depth")
        if raw.dtype != np.uint16 or raw.ndim != 2:
            raise _fail(
                path,
                f"a depth PNG must be single-channel 16-bit, got {raw.dtype} with shape "
                f"{raw.shape} (an 8-bit or colour image is a visualisation, not depth).",
            )
        depth = raw.astype(np.float64) / scale
    else:
        raw = _read_npy(path, "depth image")
        if raw.ndim != 2 or raw.dtype.kind != "f":
            raise _fail(
                path,
                f"a depth .npy must be a 2-D float array in metres, got {raw.dtype} {raw.shape} "
                "(integer millimetres belong in a 16-bit PNG).",
            )
        depth = raw.astype(np.float64)
        depth[~np.isfinite(depth)] = 0.0
    if (depth < 0).any():
        raise _fail(path, f"holds negative depth (down to {depth.min():.3f} m).")
    if not depth.any():
        raise _fail(
            path,
            "every pixel is 0: the image holds no depth measurement (a wrong file, or a "
            "float image saved as integers?).",
        )
    return depth


def read_mask(path: str | os.PathLike) -> np.ndarray:
    """Instance ids (0 = background) from an 8- or 16-bit single-channel PNG or an integer .npy."""
    if _suffix(path, (".png", ".npy"), "mask") == ".png":
        raw = _read_image(path, "mask")
    else:
        raw = _read_npy(path, "mask")
        if raw.dtype.kind not in "biu":
            raise _fail(path, f"a mask .npy holds integer ids, got {raw.dtype}.")
    if raw.ndim != 2:
        raise _fail(
            path,
            f"a mask must be a single-channel image of instance ids, got shape {raw.shape} "
            "(a colour rendering of a mask loses the ids).",
        )
    mask = raw.astype(np.int64)
    if (mask < 0).any():
        raise _fail(path, f"holds negative id {int(mask.min())}; ids are >= 0, 0 = background.")
    return mask


def read_rgb(path: str | os.PathLike) -> np.ndarray:
    """8-bit colour (H, W, 3) from a PNG or JPEG; alpha is dropped, grey is repeated."""
    _suffix(path, (".png", ".jpg", ".jpeg"), "colour image")
    raw = _read_image(path, "colour")
    if raw.dtype != np.uint8:
        raise _fail(path, f"a colour image must be 8-bit, got {raw.dtype}.")
    if raw.ndim == 2:
        return np.repeat(raw[:, :, None], 3, axis=2)
    if raw.ndim == 3 and raw.shape[2] in (3, 4):
        return np.ascontiguousarray(raw[:, :, :3])
    raise _fail(path, f"a colour image has 3 or 4 channels, got shape {raw.shape}.")


def load_frame(
    depth: str | os.PathLike,
    mask: str | os.PathLike,
    intrinsics: str | os.PathLike,
    extrinsics: str | os.PathLike | None = None,
    rgb: str | os.PathLike | None = None,
    depth_scale: float = DEPTH_SCALE,
) -> RGBDFrame:
    """Read a frame's files and check that they fit together (same image size).

    Without ``extrinsics`` the camera frame is the world frame (identity).
    """
    d = read_depth(depth, depth_scale)
    m = read_mask(mask)
    k = read_intrinsics(intrinsics)
    t = read_extrinsics(extrinsics) if extrinsics is not None else np.eye(4)
    colour = read_rgb(rgb) if rgb is not None else None
    h, w = d.shape
    if m.shape != d.shape:
        raise _fail(
            mask, f"the mask is {m.shape[1]}x{m.shape[0]} but the depth image {depth} is {w}x{h}."
        )
    if colour is not None and colour.shape[:2] != d.shape:
        size = f"{colour.shape[1]}x{colour.shape[0]}"
        raise _fail(rgb, f"the colour image is {size} but the depth image {depth} is {w}x{h}.")
    if k.width is not None and (k.width, k.height) != (w, h):
        raise _fail(
            intrinsics,
            f"the calibration is for {k.width}x{k.height} images but {depth} is {w}x{h}.",
        )
    return RGBDFrame(d, m, k, t, colour)


def backproject(
    depth: np.ndarray,
    intrinsics: Intrinsics,
    camera_to_world: np.ndarray,
    mask: np.ndarray | None = None,
) -> np.ndarray:
    """World points (M, 3) of the pixels of ``mask`` (all pixels without one), row-major order."""
    if mask is None:
        mask = np.ones(depth.shape, bool)
    rows, cols = np.nonzero(mask)
    z = depth[rows, cols]
    cam = np.stack(
        [(cols - intrinsics.cx) * z / intrinsics.fx, (rows - intrinsics.cy) * z / intrinsics.fy, z],
        axis=1,
    )
    return cam @ camera_to_world[:3, :3].T + camera_to_world[:3, 3]


def _segment_names(
    frame: RGBDFrame, names: tuple[SegmentName, ...] | None, where: str
) -> tuple[SegmentName, ...]:
    """The segments of the scene, in its order: the names file's, else ascending mask ids."""
    ids, counts = np.unique(frame.mask[frame.mask > 0], return_counts=True)
    if not len(ids):
        raise SensorError(f"{where}: every pixel is 0 (background); the mask has no segment.")
    if names is None:
        return tuple(SegmentName(int(i), f"segment_{int(i)}") for i in ids)
    known = {n.id for n in names}
    for i, c in zip(ids, counts, strict=True):
        if int(i) not in known:
            raise SensorError(
                f"{where}: mask id {int(i)} ({int(c)} pixels) has no line in the names file; "
                f"add a line '{int(i)} <name>' or leave the id out of the mask."
            )
    return names


def scene_from_frame(
    frame: RGBDFrame,
    names: tuple[SegmentName, ...] | None = None,
    cleaning: Cleaning | None = None,
    where: str = "<frame>",
) -> tuple[Scene, list[str]]:
    """The frame as a scene, and a report line per segment that cleaning dropped.

    A segment left with fewer than ``cleaning.min_points`` points keeps its
    name with no points (unobserved, as in the simulator) when the names file
    lists it, and is left out when it only has a default ``segment_<id>``
    name.  ``where`` names the mask file in messages.
    """
    segments = _segment_names(frame, names, where)
    valid = (frame.mask > 0) & (frame.depth > 0)
    if not valid.any():
        raise SensorError(f"{where}: no segment pixel has a depth measurement.")
    points = backproject(frame.depth, frame.intrinsics, frame.camera_to_world, valid)
    rgb = frame.rgb[valid] if frame.rgb is not None else None
    cleaned = clean_segments(points, frame.mask[valid], rgb, cleaning)
    in_mask = set(np.unique(frame.mask).tolist())
    report: list[str] = []
    kept = []
    for seg in segments:
        n = cleaned.after.get(seg.id, 0)
        if n < cleaned.min_points:
            if seg.id not in in_mask:
                why = "not in the mask"
            elif seg.id not in cleaned.before:
                why = "no pixel of it has depth"
            else:
                why = (
                    f"{n} points after cleaning ({cleaned.before[seg.id]} before), "
                    f"fewer than {cleaned.min_points}"
                )
            fate = "kept as an unobserved name" if names is not None else "dropped"
            report.append(f"segment {seg.name!r} (mask id {seg.id}): {why}; {fate}.")
            if names is None:
                continue
        kept.append(seg)
    if len(cleaned.label) == 0:
        raise SensorError(f"{where}: no segment keeps {cleaned.min_points} points after cleaning.")
    order = {seg.id: i for i, seg in enumerate(kept)}
    ids, inverse = np.unique(cleaned.label, return_inverse=True)
    segment = np.array([order[int(i)] for i in ids], np.int32)[inverse]
    kinds = tuple(seg.kind for seg in kept)
    data = {
        "points": np.ascontiguousarray(cleaned.points, np.float32),
        "segment": np.ascontiguousarray(segment, np.int32),
        "names": np.array([seg.name for seg in kept], dtype=np.str_),
        "camera_K": frame.intrinsics.matrix(),
        "camera_to_world": np.asarray(frame.camera_to_world, np.float64),
    }
    if cleaned.rgb is not None:
        data["rgb"] = np.ascontiguousarray(cleaned.rgb, np.uint8)
    if all(k is not None for k in kinds):
        data["kind"] = np.array(kinds, dtype=np.str_)
    return validate(data, where), report


def _write_png(path: Path, image: np.ndarray) -> None:
    o3d = require("open3d")

    with atomic_output(path, suffix=".png") as tmp:
        if not o3d.io.write_image(str(tmp), o3d.geometry.Image(np.ascontiguousarray(image))):
            raise _fail(path, "open3d could not write the image.")


def save_frame(
    folder: str | os.PathLike,
    frame: RGBDFrame,
    names: tuple[SegmentName, ...],
    depth_scale: float = DEPTH_SCALE,
) -> dict[str, Path]:
    """Write a frame as the files ``from-rgbd`` reads (FRAME_FILES); returns their paths.

    Depth goes to a 16-bit PNG in units of 1/depth_scale metres (depths
    beyond its range become 0, no measurement); the mask to an 8-bit PNG,
    or a 16-bit one when ids exceed 255.
    """
    out = Path(folder)
    paths = {key: out / name for key, name in FRAME_FILES.items()}
    units = np.rint(frame.depth * depth_scale)
    units[(units > np.iinfo(np.uint16).max) | (units < 0)] = 0
    _write_png(paths["depth"], units.astype(np.uint16))
    mask_type = np.uint8 if frame.mask.max() <= np.iinfo(np.uint8).max else np.uint16
    _write_png(paths["mask"], frame.mask.astype(mask_type))
    if frame.rgb is not None:
        _write_png(paths["rgb"], frame.rgb.astype(np.uint8))
    else:
        del paths["rgb"]
    write_text(paths["intrinsics"], json.dumps(frame.intrinsics.to_json(), indent=1) + "\n")
    rows = ",\n  ".join(json.dumps(r) for r in np.round(frame.camera_to_world, 9).tolist())
    write_text(paths["extrinsics"], f'{{"camera_to_world": [\n  {rows}\n]}}\n')
    lines = [f"{n.id} {n.name}" + (f" {n.kind}" if n.kind else "") for n in names]
    write_text(paths["names"], "# mask id, segment name, kind\n" + "\n".join(lines) + "\n")
    return paths
