"""Object memory files: ``.npz`` of plain arrays, written atomically, read without pickle.

A memory file lives between two runs of ``neurosym solve`` on a robot, so it
is as untrusted as a scene: it is loaded with ``allow_pickle=False``,
size-capped and checked key by key, and every problem names the file and
what was expected.

| key | dtype, shape | meaning |
| --- | --- | --- |
| ``format`` | unicode () | ``neurosym.memory/1`` |
| ``step`` | int64 () | observations taken in |
| ``order`` | unicode (K,) | names of the latest observation, in its order |
| ``last_input`` | unicode () | digest of the latest update's input |
| ``names`` | unicode (M,) | remembered segments, first seen first |
| ``kind`` / ``types`` | unicode (M,) | as in a scene; "" where unknown |
| ``points`` | float32 (N, 3) | last observed points of all segments |
| ``segment`` | int32 (N,) | which segment (index into ``names``) each point is |
| ``rgb`` | uint8 (N, 3) | their colours |
| ``has_rgb`` | bool (M,) | the segment's view had colours |
| ``centre`` / ``motion`` | float64 (M, 3) | box centre when last seen; predicted motion since |
| ``last_seen`` | int64 (M,) | the step that last showed the segment |
| ``missed`` | unicode (M,) | executed actions since then, one per line |
"""

from __future__ import annotations

import os

import numpy as np

from neurosym.errors import NeurosymError
from neurosym.memory.store import ObjectMemory, Remembered
from neurosym.scene import KINDS, MAX_SCENE_BYTES, NAME_PATTERN, atomic_savez, read_npz

FORMAT = "neurosym.memory/1"
#: Largest memory file accepted (bytes): a memory holds about one scene's points.
MAX_MEMORY_BYTES = MAX_SCENE_BYTES
#: key -> (dtype kind, number of dimensions, trailing shape)
_KEYS: dict[str, tuple[str, int, tuple[int, ...]]] = {
    "format": ("U", 0, ()),
    "step": ("i", 0, ()),
    "order": ("U", 1, ()),
    "last_input": ("U", 0, ()),
    "names": ("U", 1, ()),
    "kind": ("U", 1, ()),
    "types": ("U", 1, ()),
    "points": ("f", 2, (3,)),
    "segment": ("i", 1, ()),
    "rgb": ("u", 2, (3,)),
    "has_rgb": ("b", 1, ()),
    "centre": ("f", 2, (3,)),
    "motion": ("f", 2, (3,)),
    "last_seen": ("i", 1, ()),
    "missed": ("U", 1, ()),
}
_PER_SEGMENT = ("kind", "types", "has_rgb", "centre", "motion", "last_seen", "missed")


class MemoryFileError(NeurosymError):
    """A memory file that cannot be read back as an object memory."""


def memory_arrays(memory: ObjectMemory) -> dict[str, np.ndarray]:
    """The memory as the arrays of its file."""
    entries = list(memory.entries.values())
    zeros3 = np.zeros((0, 3))
    return {
        "format": np.array(FORMAT),
        "step": np.array(memory.step, np.int64),
        "order": np.array(memory.order, dtype=np.str_).reshape(-1),
        "last_input": np.array(memory.last_input),
        "names": np.array([e.name for e in entries], dtype=np.str_).reshape(-1),
        "kind": np.array([e.kind for e in entries], dtype=np.str_).reshape(-1),
        "types": np.array([e.type for e in entries], dtype=np.str_).reshape(-1),
        "points": np.concatenate([zeros3, *(e.points for e in entries)]).astype(np.float32),
        "segment": np.concatenate(
            [np.zeros(0), *(np.full(len(e.points), i) for i, e in enumerate(entries))]
        ).astype(np.int32),
        "rgb": np.concatenate(
            [zeros3]
            + [e.rgb if e.rgb is not None else np.zeros((len(e.points), 3)) for e in entries]
        ).astype(np.uint8),
        "has_rgb": np.array([e.rgb is not None for e in entries], bool),
        "centre": np.array([e.centre for e in entries], np.float64).reshape(-1, 3),
        "motion": np.array([e.motion for e in entries], np.float64).reshape(-1, 3),
        "last_seen": np.array([e.last_seen for e in entries], np.int64),
        "missed": np.array(["\n".join(e.missed) for e in entries], dtype=np.str_).reshape(-1),
    }


def save_memory(memory: ObjectMemory, path: str | os.PathLike) -> None:
    """Write the memory atomically: a robot loop never reads a half-written memory."""
    atomic_savez(path, memory_arrays(memory))


def _fail(path: str, message: str) -> MemoryFileError:
    return MemoryFileError(
        f"{path}: {message} An object memory file is the .npz that 'neurosym solve --memory' "
        f"or 'neurosym run' writes (format {FORMAT}); delete it to start a new memory."
    )


def _read(path: str) -> dict[str, np.ndarray]:
    return read_npz(path, MAX_MEMORY_BYTES, "memory", _fail)


def load_memory(path: str | os.PathLike) -> ObjectMemory:
    """Read and check a memory file; never unpickles."""
    p = str(path)
    data = _read(p)
    for key, (kind, ndim, tail) in _KEYS.items():
        if key not in data:
            raise _fail(p, f"key '{key}' is missing.")
        value = data[key]
        if not isinstance(value, np.ndarray) or value.dtype.kind != kind or value.ndim != ndim:
            got = f"{getattr(value, 'dtype', type(value).__name__)} {getattr(value, 'shape', '')}"
            expected = f"a {ndim}-D array of dtype kind '{kind}'"
            raise _fail(p, f"key '{key}' must be {expected}, got {got}.")
        if value.shape[1:] != tail:
            raise _fail(p, f"key '{key}' must have shape (n, {tail[0]}), got {value.shape}.")
    if str(data["format"]) != FORMAT:
        raise _fail(p, f"key 'format' is {str(data['format'])!r}, expected {FORMAT!r}.")
    names = [str(n) for n in data["names"]]
    for name in names:
        if not NAME_PATTERN.match(name):
            raise _fail(p, f"key 'names' holds {name!r}, which is not a segment name.")
    for kind in data["kind"]:
        if str(kind) not in ("", *KINDS):
            raise _fail(p, f"key 'kind' holds {str(kind)!r}; expected object, environment or ''.")
    if len(set(names)) != len(names):
        raise _fail(p, "key 'names' lists a segment twice.")
    for key in _PER_SEGMENT:
        if len(data[key]) != len(names):
            raise _fail(p, f"key '{key}' has {len(data[key])} entries for {len(names)} names.")
    n = len(data["points"])
    if data["segment"].shape != (n,) or data["rgb"].shape != (n, 3):
        raise _fail(p, f"keys 'segment' and 'rgb' must have one row per point ({n}).")
    if n and (data["segment"].min() < 0 or data["segment"].max() >= len(names)):
        raise _fail(p, f"key 'segment' holds an index outside [0, {len(names)}).")
    for key in ("points", "centre", "motion"):
        if not np.isfinite(data[key]).all():
            raise _fail(p, f"key '{key}' holds NaN or inf.")
    step = int(data["step"])
    seen = data["last_seen"]
    if step < 0 or (len(seen) and not 0 <= seen.min() <= seen.max() <= step):
        raise _fail(p, f"keys 'step' and 'last_seen' must satisfy 0 <= last_seen <= step={step}.")
    entries = {}
    for i, name in enumerate(names):
        mask = data["segment"] == i
        if not mask.any():
            raise _fail(p, f"segment '{name}' has no points; a memory keeps observed ones only.")
        missed = str(data["missed"][i])
        entries[name] = Remembered(
            name=name,
            points=data["points"][mask].astype(np.float32),
            rgb=data["rgb"][mask] if data["has_rgb"][i] else None,
            kind=str(data["kind"][i]),
            type=str(data["types"][i]),
            centre=data["centre"][i].astype(np.float64),
            motion=data["motion"][i].astype(np.float64),
            last_seen=int(data["last_seen"][i]),
            missed=tuple(missed.split("\n")) if missed else (),
        )
    order = tuple(str(x) for x in data["order"])
    return ObjectMemory(entries, step, order, str(data["last_input"]))
