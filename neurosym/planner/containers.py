"""Which segments can hold an object inside their box, and which have no top to hold one.

A segment's box is the whole body (docs/formats.md): a table's spans its legs, so
"inside the table's box" is the floor between the legs.  Where the scene
names segment types, only containers (and segments of unknown type) may take
an object in; planners aim placements and the oracle settles objects by it.
A frame (a shelf's side walls and back panel) has a box top but no surface
there: nothing is put on it.
"""

from __future__ import annotations

import numpy as np

from neurosym.lang.domain import Domain
from neurosym.scene import Scene


def may_contain(scene: Scene, domain: Domain) -> np.ndarray:
    """(S,) false for segments whose declared type is known not to be a container."""
    if scene.types is None or "container" not in domain.types:
        return np.ones(scene.num_segments, bool)
    return np.array(
        [not t or domain.is_subtype(t, "container") or t not in domain.types for t in scene.types]
    )


def known_containers(scene: Scene, domain: Domain) -> np.ndarray:
    """(S,) true for segments the scene declares to be containers (open at the top)."""
    if scene.types is None or "container" not in domain.types:
        return np.zeros(scene.num_segments, bool)
    return np.array(
        [bool(t) and t in domain.types and domain.is_subtype(t, "container") for t in scene.types]
    )


def frames(scene: Scene, domain: Domain) -> np.ndarray:
    """(S,) true for segments the scene declares to be frames: no surface on their box top."""
    if scene.types is None or "frame" not in domain.types:
        return np.zeros(scene.num_segments, bool)
    return np.array(
        [bool(t) and t in domain.types and domain.is_subtype(t, "frame") for t in scene.types]
    )
