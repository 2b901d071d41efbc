"""Small scenes for the goal-language tests (imported as ``langkit``, like ``simkit``)."""

from __future__ import annotations

import numpy as np

from neurosym.scene import Scene, validate

#: The scene most tests use: three objects on furniture, one remembered but unseen.
NAMES = ("red_box", "blue_box", "can", "shelf_bottom", "table", "ghost")
KINDS = ("object", "object", "object", "environment", "environment", "object")
MOVABLE = ("red_box", "blue_box", "can", "ghost")
ENVIRONMENT = ("shelf_bottom", "table")


def make_scene(
    names: tuple[str, ...] = NAMES,
    kinds: tuple[str, ...] | None = KINDS,
    unobserved: tuple[str, ...] = ("ghost",),
    types: tuple[str, ...] | None = None,
) -> Scene:
    """A scene with three points per observed segment; geometry does not matter here."""
    seen = [i for i, n in enumerate(names) if n not in unobserved]
    rng = np.random.default_rng(0)
    data = {
        "points": rng.random((3 * len(seen), 3)).astype(np.float32),
        "segment": np.repeat(np.array(seen, dtype=np.int32), 3),
        "names": np.array(names, dtype=np.str_),
    }
    if kinds is not None:
        data["kind"] = np.array(kinds, dtype=np.str_)
    if types is not None:
        data["types"] = np.array(types, dtype=np.str_)
    return validate(data, "scene.npz")


def index(name: str) -> int:
    return NAMES.index(name)
