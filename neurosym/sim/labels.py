"""Ground-truth labels of a world state: relations, poses, kinds, visibility.

Relations come from the full geometry, never from the partial view: each
segment's box is the exact box of its whole body (the engine's own AABB is
loose for rotated meshes and cans) and contact is the engine's closest-point
distance, both fed to
:func:`neurosym.relations.relation_tensor`, the project's only definition of
what a relation means.  Visibility comes from an observation's pixel counts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from neurosym.relations import CONTACT_TOLERANCE, RELATIONS, Boxes, box_gap, relation_tensor
from neurosym.sim.camera import Observation
from neurosym.sim.world import World

#: A segment with fewer visible pixels than this is unobserved in that view.
MIN_VISIBLE_POINTS = 15
#: Engine contact geometry reaches up to this far (metres) beyond a mesh's vertices.
MARGIN_SLACK = 0.005


@dataclass(frozen=True)
class Labels:
    """Per-segment and per-pair ground truth, in the world's segment order."""

    names: tuple[str, ...]
    kind: tuple[str, ...]
    types: tuple[str, ...]
    boxes: Boxes
    contact: np.ndarray  # bool (S, S)
    relations: np.ndarray  # bool (S, S, R), R in RELATIONS order
    position: np.ndarray  # float (S, 3): box centres
    orientation: np.ndarray  # float (S, 4): body quaternions (x, y, z, w)
    pixels: np.ndarray  # int (S,): visible pixels in the observation, 0 without one
    visible: np.ndarray  # bool (S,)

    def holds(self, relation: str, a: str, b: str) -> bool:
        """Whether ``relation(a, b)`` is true; ``on`` is above and contact, as in the domains."""
        i, j = self.names.index(a), self.names.index(b)
        if relation == "on":
            return self.holds("above", a, b) and self.holds("contact", a, b)
        return bool(self.relations[i, j, RELATIONS.index(relation)])

    def true_literals(self) -> list[str]:
        """Every true base relation as ``rel(a, b)``, for reports and debugging."""
        out = []
        for i, j, r in zip(*np.nonzero(self.relations), strict=True):
            out.append(f"{RELATIONS[r]}({self.names[i]}, {self.names[j]})")
        return out

    def hidden(self) -> tuple[str, ...]:
        return tuple(n for n, v in zip(self.names, self.visible, strict=True) if not v)


def body_boxes(world: World) -> Boxes:
    """Exact boxes of every segment body, whole body each (see :meth:`World.box`)."""
    lo, hi = zip(*(world.box(b.name) for b in world.bodies), strict=True)
    return Boxes(np.asarray(lo, float), np.asarray(hi, float))


def contact_matrix(world: World, boxes: Boxes | None = None) -> np.ndarray:
    """(S, S) bool: the engine's closest points of two bodies are within CONTACT_TOLERANCE.

    Pairs whose boxes are clearly farther apart than that are skipped; the
    slack covers the engine's collision margin around mesh hulls.
    """
    bodies = world.bodies
    boxes = boxes or body_boxes(world)
    near = box_gap(boxes) <= CONTACT_TOLERANCE + MARGIN_SLACK
    n = len(bodies)
    out = np.zeros((n, n), bool)
    for i in range(n):
        for j in range(i + 1, n):
            if near[i, j] and world.bc.getClosestPoints(
                bodies[i].id, bodies[j].id, distance=CONTACT_TOLERANCE
            ):
                out[i, j] = out[j, i] = True
    return out


def compute_labels(world: World, observation: Observation | None = None) -> Labels:
    """Labels of the world now; visibility from ``observation`` (all hidden without one)."""
    bodies = world.bodies
    boxes = body_boxes(world)
    contact = contact_matrix(world, boxes)
    orientation = np.array([world.bc.getBasePositionAndOrientation(b.id)[1] for b in bodies], float)
    pixels = np.array(
        [observation.pixels.get(b.id, 0) if observation else 0 for b in bodies], np.int64
    )
    return Labels(
        names=tuple(b.name for b in bodies),
        kind=tuple(b.kind for b in bodies),
        types=tuple(b.type for b in bodies),
        boxes=boxes,
        contact=contact,
        relations=relation_tensor(boxes, contact=contact),
        position=boxes.centre,
        orientation=orientation,
        pixels=pixels,
        visible=pixels >= MIN_VISIBLE_POINTS,
    )


def newly_hidden(before: Labels, after: Labels) -> tuple[str, ...]:
    """Segments visible in ``before`` and hidden in ``after`` (an occluding step)."""
    seen = {n for n, v in zip(before.names, before.visible, strict=True) if v}
    return tuple(n for n, v in zip(after.names, after.visible, strict=True) if n in seen and not v)
