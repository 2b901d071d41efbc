"""Ground-truth labels of a world state: relations, poses, kinds, visibility.

Relations come from the full geometry, never from the partial view: each
segment's box is the exact box of its whole body (the engine's own AABB is
loose for rotated meshes and cans) and contact is the engine's closest-point
distance, both fed to
:func:`neurosym.relations.relation_tensor`, the project's only definition of
what a relation means.  Visibility comes from an observation's pixel counts.

A part that is not one axis-aligned box (turned, or of several components:
an L-shaped top, a shelf frame's three walls; ``neurosym.sim.parts``) would
be misjudged by its box alone: an object in the notch of an L would be
``inside`` it, one next to a turned bin inside the bin.  For every pair with
such a part, :func:`part_relations` recomputes ``above``, ``below`` and
``inside`` from the part's components, exactly (turned footprints compared
by separating axes): ``above(a, b)`` holds when some component of ``a`` is
above some component of ``b`` by the box definition, ``below`` mirrors it,
and ``inside(a, b)`` when all of ``a`` lies in some component of ``b``.
``left``/``right``/``front``/``behind`` keep the whole segment's box, which is
where the segment is as the robot sees it, and contact is the engine's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from neurosym.relations import (
    CONTACT_TOLERANCE,
    INSIDE_TOLERANCE,
    RELATIONS,
    Boxes,
    box_gap,
    relation_tensor,
)
from neurosym.sim.camera import Observation
from neurosym.sim.parts import Rect, rotation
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


def _rects(world: World, boxes: Boxes) -> list[list[Rect]]:
    """Each segment's components: a part's own, an object's exact box."""
    out = []
    for i, b in enumerate(world.bodies):
        if b.kind == "environment":
            out.append(b.spec.rects())
        else:
            lo, hi = boxes.lo[i], boxes.hi[i]
            out.append([Rect((lo[:2] + hi[:2]) / 2, (hi[:2] - lo[:2]) / 2, 0.0, lo[2], hi[2])])
    return out


def _overlap(a: Rect, b: Rect) -> bool:
    """Whether the footprints' interiors meet: no side of either separates them."""
    d = b.centre - a.centre
    ra, rb = rotation(a.yaw), rotation(b.yaw)
    for axis in (*ra.T, *rb.T):
        reach_a = float(np.abs(ra.T @ axis) @ a.half)
        reach_b = float(np.abs(rb.T @ axis) @ b.half)
        if abs(float(d @ axis)) >= reach_a + reach_b:
            return False
    return True


def _above(a: Rect, b: Rect) -> bool:
    """The box definition of ``above`` (neurosym.relations) for one component pair."""
    return (a.z_lo + a.z_hi) / 2 > b.z_hi and a.z_lo > (b.z_lo + b.z_hi) / 2 and _overlap(a, b)


def _inside(a: list[Rect], a_lo: np.ndarray, a_hi: np.ndarray, b: Rect) -> bool:
    """All of ``a``'s footprint within component ``b`` (give or take INSIDE_TOLERANCE), ``a``'s
    bottom not below ``b``'s and its centre below ``b``'s top: the box definition, turned."""
    corners = np.concatenate([r.corners() for r in a]) - b.centre
    local = np.abs(corners @ rotation(b.yaw))
    return bool(
        np.all(local <= b.half + INSIDE_TOLERANCE)
        and a_lo[2] >= b.z_lo - INSIDE_TOLERANCE
        and (a_lo[2] + a_hi[2]) / 2 < b.z_hi
    )


def part_relations(world: World, boxes: Boxes, relations: np.ndarray) -> np.ndarray:
    """``relations`` with above / below / inside of every pair with a turned or many-component
    part recomputed from components (module docstring)."""
    out = relations.copy()
    rects = _rects(world, boxes)
    plain = [b.kind == "object" or b.spec.plain for b in world.bodies]
    above, below, inside = (RELATIONS.index(r) for r in ("above", "below", "inside"))
    n = len(rects)
    for i in range(n):
        for j in range(n):
            if i == j or (plain[i] and plain[j]):
                continue
            up = any(_above(a, b) for a in rects[i] for b in rects[j])
            out[i, j, above] = out[j, i, below] = up
            out[i, j, inside] = any(
                _inside(rects[i], boxes.lo[i], boxes.hi[i], b) for b in rects[j]
            )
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
        relations=part_relations(world, boxes, relation_tensor(boxes, contact=contact)),
        position=boxes.centre,
        orientation=orientation,
        pixels=pixels,
        visible=pixels >= MIN_VISIBLE_POINTS,
    )


def newly_hidden(before: Labels, after: Labels) -> tuple[str, ...]:
    """Segments visible in ``before`` and hidden in ``after`` (an occluding step)."""
    seen = {n for n, v in zip(before.names, before.visible, strict=True) if v}
    return tuple(n for n, v in zip(after.names, after.visible, strict=True) if n in seen and not v)
