"""What the scene's declared types tell the geometry: which segments can hold an object
inside their box, which have no top to hold one, and which objects stand on a flat bottom.

A segment's box is the whole body (docs/formats.md): a table's spans its legs, so
"inside the table's box" is the floor between the legs.  Where the scene
names segment types, only containers (and segments of unknown type) may take
an object in; planners aim placements and the oracle settles objects by it.
A frame (a shelf's side walls and back panel) has a box top but no surface
there: nothing is put on it.  A box, a can or a chips box stands on a bottom as
wide as its box; anything else (a mesh, a segment of unknown type) may rest on
a few points of its hull anywhere under it.
"""

from __future__ import annotations

import numpy as np

from neurosym.lang.domain import Domain
from neurosym.scene import Scene

#: Declared types (and their subtypes) whose bottom is as wide as their box.
FLAT_BOTTOMED = ("box", "cylinder", "chip")


def may_contain(scene: Scene, domain: Domain) -> np.ndarray:
    """(S,) false for segments whose declared type is known not to be a container."""
    if scene.types is None or "container" not in domain.types:
        return np.ones(scene.num_segments, bool)
    return np.array(
        [not t or domain.is_subtype(t, "container") or t not in domain.types for t in scene.types]
    )


def known_containers(scene: Scene, domain: Domain) -> np.ndarray:
    """(S,) true for segments the scene declares to be containers (open at the top)."""
    return _declared(scene, domain, ("container",))


def frames(scene: Scene, domain: Domain) -> np.ndarray:
    """(S,) true for segments the scene declares to be frames: no surface on their box top."""
    return _declared(scene, domain, ("frame",))


def flat_bottomed(scene: Scene, domain: Domain) -> np.ndarray:
    """(S,) true for segments the scene declares to stand on a bottom as wide as their box
    (:data:`FLAT_BOTTOMED`)."""
    return _declared(scene, domain, FLAT_BOTTOMED)


def _declared(scene: Scene, domain: Domain, parents: tuple[str, ...]) -> np.ndarray:
    """(S,) true for segments whose declared type is one of ``parents`` (those the domain
    declares) or a subtype of one."""
    known = [t for t in parents if t in domain.types]
    if scene.types is None or not known:
        return np.zeros(scene.num_segments, bool)
    return np.array(
        [bool(t) and t in domain.types and any(domain.is_subtype(t, k) for k in known)
         for t in scene.types]
    )  # fmt: skip
