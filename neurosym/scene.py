"""Scenes: the ``.npz`` format of docs/formats.md, validated, plus the per-segment sampling
the encoder needs.

A scene file comes from outside (a robot, a colleague's simulator), so it is
loaded with ``allow_pickle=False``, size-capped, and checked key by key; every
problem is reported as a :class:`~neurosym.errors.SceneError` naming the file,
the key and what was expected.
"""

from __future__ import annotations

import math
import os
import re
import zipfile
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import BinaryIO

import numpy as np

from neurosym.atomic import atomic_output
from neurosym.errors import NeurosymError, SceneError
from neurosym.jsonfile import parse_json
from neurosym.relations import Boxes, boxes_from_points

#: Largest scene file accepted (bytes); a partial view has thousands of points, not millions.
MAX_SCENE_BYTES = 256 * 1024 * 1024
#: Largest number of points accepted in one scene.
MAX_POINTS = 5_000_000
NAME_PATTERN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
KINDS = ("object", "environment")
REQUIRED_KEYS = ("points", "segment", "names")


@dataclass
class Scene:
    """One observation: world-frame points, their segment ids, segment names.

    ``kind`` (``object``/``environment``) and ``types`` (a domain type per
    segment, e.g. ``shelf_layer``) are optional; ``extra`` keeps every other key
    of the file (``sim``, camera, ...) untouched so that a scene round-trips.
    A segment listed in ``names`` with no points is unobserved in this view.
    """

    points: np.ndarray
    segment: np.ndarray
    names: tuple[str, ...]
    rgb: np.ndarray | None = None
    kind: tuple[str, ...] | None = None
    types: tuple[str, ...] | None = None
    extra: dict[str, np.ndarray] = field(default_factory=dict)
    path: str | None = None

    @property
    def num_segments(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        return self.names.index(name)

    def keeping(self, keep: np.ndarray) -> Scene:
        """The scene with only the points where ``keep`` (N,) is true; segments stay listed."""
        rgb = self.rgb[keep] if self.rgb is not None else None
        return Scene(
            self.points[keep], self.segment[keep], self.names, rgb, self.kind, self.types,
            self.extra, self.path,
        )

    def segment_points(self, i: int) -> np.ndarray:
        return self.points[self.segment == i]

    @property
    def point_counts(self) -> np.ndarray:
        return np.bincount(self.segment, minlength=self.num_segments)

    @property
    def observed(self) -> np.ndarray:
        """(S,) bool: the segment has points in this view."""
        return self.point_counts > 0

    @property
    def unobserved_names(self) -> tuple[str, ...]:
        return tuple(n for n, seen in zip(self.names, self.observed, strict=True) if not seen)

    def boxes(self) -> Boxes:
        return boxes_from_points(self.points, self.segment, self.num_segments)

    def movable(self) -> np.ndarray | None:
        """(S,) bool from the ``kind`` key, or None where the scene does not say."""
        if self.kind is None:
            return None
        return np.array([k == "object" for k in self.kind])

    def sim_state(self) -> dict | None:
        """The simulator's recreation record (``sim`` key, JSON), if present."""
        if "sim" not in self.extra:
            return None
        record = str(self.extra["sim"]).encode("utf-8", "replace")
        return parse_json(record, self.path or "<scene>", "key 'sim'", SceneError)


def _fail(path: str, message: str) -> SceneError:
    return SceneError(f"{path}: {message}")


def _unicode_tuple(path: str, data: dict, key: str, count: int | None) -> tuple[str, ...]:
    arr = data[key]
    if arr.dtype.kind != "U" or arr.ndim != 1:
        raise _fail(path, f"key '{key}' must be a 1-D unicode array, got {arr.dtype} {arr.shape}.")
    if count is not None and len(arr) != count:
        raise _fail(path, f"key '{key}' has {len(arr)} entries but 'names' has {count}.")
    return tuple(str(x) for x in arr)


def validate(data: dict[str, np.ndarray], path: str = "<scene>") -> Scene:
    """Build a Scene from raw arrays, checking the scene format."""
    for key in REQUIRED_KEYS:
        if key not in data:
            raise _fail(path, f"missing key '{key}' (a scene needs {', '.join(REQUIRED_KEYS)}).")
    points, segment = data["points"], data["segment"]
    if points.dtype != np.float32 or points.ndim != 2 or points.shape[1] != 3:
        got = f"{points.dtype} {points.shape}"
        raise _fail(path, f"key 'points' must be float32 (N, 3), got {got}.")
    if len(points) > MAX_POINTS:
        raise _fail(path, f"key 'points' has {len(points)} points, more than the cap {MAX_POINTS}.")
    if not np.isfinite(points).all():
        bad = int(np.argwhere(~np.isfinite(points))[0, 0])
        raise _fail(path, f"key 'points' holds NaN or inf (first at point {bad}).")
    if segment.dtype != np.int32 or segment.shape != (len(points),):
        raise _fail(
            path,
            f"key 'segment' must be int32 ({len(points)},) like 'points', "
            f"got {segment.dtype} {segment.shape}.",
        )
    names = _unicode_tuple(path, data, "names", None)
    for i, name in enumerate(names):
        if not NAME_PATTERN.match(name):
            pattern = "[A-Za-z_][A-Za-z0-9_]*"
            raise _fail(path, f"key 'names': segment {i} has name {name!r}; names match {pattern}.")
    seen: dict[str, int] = {}
    for i, name in enumerate(names):
        if name in seen:
            raise _fail(path, f"key 'names': {name!r} is used by segments {seen[name]} and {i}.")
        seen[name] = i
    if len(segment) and (segment.min() < 0 or segment.max() >= len(names)):
        bad = int(segment.min() if segment.min() < 0 else segment.max())
        raise _fail(path, f"key 'segment' holds index {bad}, outside [0, {len(names)}).")
    rgb = data.get("rgb")
    if rgb is not None and (rgb.dtype != np.uint8 or rgb.shape != points.shape):
        raise _fail(path, f"key 'rgb' must be uint8 {points.shape}, got {rgb.dtype} {rgb.shape}.")
    kind = None
    if "kind" in data:
        kind = _unicode_tuple(path, data, "kind", len(names))
        for i, k in enumerate(kind):
            if k not in KINDS:
                expected = "expected 'object' or 'environment'"
                raise _fail(path, f"key 'kind': segment {names[i]!r} has kind {k!r}; {expected}.")
    types = _unicode_tuple(path, data, "types", len(names)) if "types" in data else None
    known = set(REQUIRED_KEYS) | {"rgb", "kind", "types"}
    extra = {k: v for k, v in data.items() if k not in known}
    for key, value in extra.items():
        if np.asarray(value).dtype.hasobject:  # np.savez would pickle it; load_scene refuses that
            raise _fail(path, f"key '{key}' holds Python objects; scene keys must be plain arrays.")
    return Scene(points, segment, names, rgb, kind, types, extra, path)


#: Most arrays one ``.npz`` may hold; scenes and memories have about fifteen keys.
MAX_NPZ_MEMBERS = 256


def read_npz(
    path: str, cap: int, what: str, fail: Callable[[str, str], NeurosymError]
) -> dict[str, np.ndarray]:
    """The arrays of an untrusted ``.npz``, without unpickling and within a size cap.

    ``fail(path, message)`` makes the caller's error (its message names the file
    kind).  Every member's ``.npy`` header is read and checked before its array
    is allocated, so a small file whose header claims a terabyte is refused
    for what it is; anything else that goes wrong parsing the bytes is the
    file's fault too.
    """
    try:
        size = os.path.getsize(path)
        with open(path, "rb") as fh:
            head = fh.read(8)
    except OSError as exc:
        raise fail(path, f"cannot read the {what} file ({exc.strerror}).") from None
    if size > cap:
        raise fail(path, f"file is {size} bytes, over the {cap}-byte cap for {what} files.")
    if head.startswith(b"\x93NUMPY"):
        raise fail(path, "it holds a single .npy array, not an .npz archive of named arrays.")
    if not head.startswith(b"PK"):
        looks = "a text file" if _looks_like_text(head) else "some other binary file"
        what_npz = "an .npz archive (a zip of .npy arrays, as np.savez writes)"
        raise fail(path, f"it is not {what_npz} but {looks}.")
    try:
        with zipfile.ZipFile(path) as archive:
            members = archive.infolist()
            if len(members) > MAX_NPZ_MEMBERS:
                raise fail(path, f"it holds {len(members)} arrays, over the cap {MAX_NPZ_MEMBERS}.")
            # zipfile never inflates a member past its declared size, so the declared
            # sizes bound what a small file can unpack to: it cannot be a zip bomb.
            unpacked = sum(info.file_size for info in members)
            if unpacked > cap:
                raise fail(path, f"it unpacks to {unpacked} bytes, over the {cap}-byte cap.")
            return {_key(info): _read_member(archive, info, path, fail) for info in members}
    except NeurosymError:
        raise
    except Exception as exc:  # parsing untrusted bytes: any failure is the file's fault
        # zipfile and numpy raise many kinds on damaged input (BadZipFile, zlib.error,
        # EOFError, NotImplementedError, ValueError from a malformed header, ...).
        reason = f"{type(exc).__name__}: {exc}"
        raise fail(path, f"it is not a readable .npz archive ({reason}).") from None


def _looks_like_text(head: bytes) -> bool:
    return all(32 <= b < 127 or b in b"\t\r\n" for b in head)


def _key(info: zipfile.ZipInfo) -> str:
    return info.filename[:-4] if info.filename.endswith(".npy") else info.filename


def _read_member(
    archive: zipfile.ZipFile,
    info: zipfile.ZipInfo,
    path: str,
    fail: Callable[[str, str], NeurosymError],
) -> np.ndarray:
    """One ``.npy`` member of an archive."""
    if not info.filename.endswith(".npy"):
        raise fail(path, f"archive member {info.filename!r} is not a .npy array.")
    with archive.open(info) as member:
        return read_npy_stream(member, info.file_size, path, f"key '{_key(info)}'", fail)


def read_npy_stream(
    stream: BinaryIO,
    available: int,
    path: str,
    what: str,
    fail: Callable[[str, str], NeurosymError],
) -> np.ndarray:
    """A ``.npy`` array from ``stream``, its header checked against the ``available`` bytes.

    The array is allocated only once its declared size is known to fit, and
    an object dtype (which would need unpickling) is refused.
    """
    try:
        version = np.lib.format.read_magic(stream)
        if version == (1, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(stream)
        elif version == (2, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_2_0(stream)
        else:
            raise ValueError(f".npy format version {version}; 1.0 or 2.0 needed")
    except (ValueError, EOFError, SyntaxError, TypeError) as exc:
        reason = f"{type(exc).__name__}: {exc}"
        raise fail(path, f"{what} has no readable .npy header ({reason}).") from None
    if dtype.hasobject:
        raise fail(
            path,
            f"{what} holds pickled Python objects (dtype {dtype}); only plain arrays are read "
            "from untrusted files.",
        )
    nbytes = math.prod(shape) * dtype.itemsize
    if nbytes > available:
        raise fail(
            path,
            f"{what}: its header declares a {dtype} array of shape {shape} ({nbytes} bytes), "
            f"but the file holds only {available} bytes for it.",
        )
    buffer = bytearray(nbytes)
    got = stream.readinto(buffer)
    if got != nbytes or stream.read(1):  # reading to the end also checks a zip member's CRC
        raise fail(path, f"{what} holds a different number of data bytes than the {nbytes} "
                   "its header declares.")
    return np.frombuffer(buffer, dtype).reshape(shape, order="F" if fortran else "C")


def read_npy(
    path: str, cap: int, what: str, fail: Callable[[str, str], NeurosymError]
) -> np.ndarray:
    """The array of an untrusted ``.npy`` file, within a size cap, without unpickling."""
    try:
        size = os.path.getsize(path)
        if size > cap:
            raise fail(path, f"file is {size} bytes, over the {cap}-byte cap for {what} files.")
        with open(path, "rb") as fh:
            return read_npy_stream(fh, size, path, f"the {what} array", fail)
    except OSError as exc:
        raise fail(path, f"cannot read the {what} file ({exc.strerror}).") from None


def load_scene(path: str | os.PathLike) -> Scene:
    """Read and validate a scene file; never unpickles."""
    p = str(path)
    return validate(read_npz(p, MAX_SCENE_BYTES, "scene", _fail), p)


def scene_arrays(scene: Scene) -> dict[str, np.ndarray]:
    """The scene as the arrays of its file."""
    data: dict[str, np.ndarray] = dict(scene.extra)
    data["points"] = np.asarray(scene.points, np.float32)
    data["segment"] = np.asarray(scene.segment, np.int32)
    data["names"] = np.array(scene.names, dtype=np.str_)
    if scene.rgb is not None:
        data["rgb"] = np.asarray(scene.rgb, np.uint8)
    if scene.kind is not None:
        data["kind"] = np.array(scene.kind, dtype=np.str_)
    if scene.types is not None:
        data["types"] = np.array(scene.types, dtype=np.str_)
    return data


def save_scene(scene: Scene, path: str | os.PathLike) -> None:
    """Write a scene atomically: a reader never sees a half-written file."""
    validate(scene_arrays(scene), str(path))
    atomic_savez(path, scene_arrays(scene))


def atomic_savez(path: str | os.PathLike, arrays: dict[str, np.ndarray]) -> None:
    """``np.savez_compressed`` that never leaves a partial file behind."""
    with atomic_output(path, suffix=".npz") as tmp:
        np.savez_compressed(tmp, **arrays)


def farthest_point_indices(points: np.ndarray, n: int, start: int = 0) -> np.ndarray:
    """Indices of ``n`` points chosen by farthest-point sampling from ``start``.

    The same greedy rule as open3d's ``farthest_point_down_sample`` (each pick
    is the point farthest from those already picked), written out because
    importing open3d costs about 1.7 s, several times a one-step plan's budget.
    """
    # One contiguous array per axis: summing three columns of an (N, 3) array
    # row by row costs several times more than adding three vectors.
    x, y, z = np.array(points, np.float64).T.copy()
    nearest = np.full(len(x), np.inf)
    dist = np.empty_like(nearest)
    scratch = np.empty_like(nearest)
    chosen = np.empty(n, np.int64)
    current = start
    for i in range(n):
        chosen[i] = current
        np.subtract(x, x[current], out=dist)
        np.square(dist, out=dist)
        np.subtract(y, y[current], out=scratch)
        np.square(scratch, out=scratch)
        dist += scratch
        np.subtract(z, z[current], out=scratch)
        np.square(scratch, out=scratch)
        dist += scratch
        np.minimum(nearest, dist, out=nearest)
        current = int(np.argmax(nearest))
    return chosen


def sample_points(points: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """Exactly ``n`` points spread over a segment.

    Farthest-point sampling keeps thin parts such as a shelf's edge; with
    fewer than ``n`` points the set is padded by drawing with replacement.
    """
    m = len(points)
    if m == 0:
        return np.zeros((n, 3), np.float32)
    if m < n:
        extra = rng.integers(0, m, size=n - m)
        return np.concatenate([points, points[extra]]).astype(np.float32)
    if m == n:
        return points.astype(np.float32)
    start = int(rng.integers(0, m))
    # In input order, as open3d returns them: the datasets were sampled that way.
    return points[np.sort(farthest_point_indices(points, n, start))].astype(np.float32)


def centred(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points relative to their centroid, and the centroid (fed to the encoder separately)."""
    centroid = points.mean(axis=0) if len(points) else np.zeros(3, points.dtype)
    return (points - centroid).astype(np.float32), centroid.astype(np.float32)


def sample_segments(
    scene: Scene, n: int, seed: int = 0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-segment fixed-size samples for the encoder.

    Returns ``(local, centroid, observed)``: (S, n, 3) centred points,
    (S, 3) centroids and (S,) bool (segments without points are zeros).
    """
    rng = np.random.default_rng(seed)
    s = scene.num_segments
    local = np.zeros((s, n, 3), np.float32)
    cent = np.zeros((s, 3), np.float32)
    for i in range(s):
        pts = scene.segment_points(i)
        if len(pts):
            local[i], cent[i] = centred(sample_points(pts, n, rng))
    return local, cent, scene.observed


#: Points per segment kept for planning.  The encoder sees 128 farthest-point samples of
#: each segment and the surface maps size their cells to the points' spacing, so a denser
#: segment mostly costs time: a table scene tiled to 2,000,000 points spent 9 s of a 5 s
#: budget sampling them.
PLANNING_POINTS_PER_SEGMENT = 20_000


def limit_points(
    scene: Scene, budget: int = PLANNING_POINTS_PER_SEGMENT, seed: int = 0
) -> tuple[Scene, str | None]:
    """The scene with every segment above ``budget`` points thinned to ``budget``.

    Points are drawn uniformly without replacement (seeded, so a plan repeats)
    and kept in file order; the note says what was thinned, None when nothing was.
    """
    counts = scene.point_counts
    over = np.flatnonzero(counts > budget)
    if not len(over):
        return scene, None
    rng = np.random.default_rng(seed)
    keep = np.ones(len(scene.points), bool)
    for i in over:
        own = np.flatnonzero(scene.segment == i)
        keep[own] = False
        keep[rng.choice(own, budget, replace=False)] = True
    thinned = scene.keeping(keep)
    listed = ", ".join(f"{scene.names[i]} ({counts[i]})" for i in over)
    note = (
        f"{scene.path or '<scene>'}: note: {len(over)} segment(s) have more than {budget} points "
        f"and were thinned to {budget} at random for planning: {listed}."
    )
    return thinned, note
