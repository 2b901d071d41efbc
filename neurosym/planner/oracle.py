"""The geometric oracle successor: moves segment boxes by the commanded action.

It knows DESIGN.md's skill semantics exactly and grounds relations with the
same definitions as the simulator's labels, so it is the upper bound a learned
model can reach and the successor on which the search is tested.  Its
physics is deliberately simple: a moved object drops straight down onto the
highest surface under its footprint (or into the container it is lowered
into), and an action that would make it overlap another segment is invalid.
"""

from __future__ import annotations

import numpy as np

from neurosym.errors import NeurosymError
from neurosym.lang.domain import Domain
from neurosym.planner.actions import ActionBatch
from neurosym.planner.containers import known_containers, may_contain
from neurosym.planner.successor import Prediction, SuccessorStats, Timer
from neurosym.relations import Boxes, relation_tensor
from neurosym.scene import Scene

#: A placement this far below a surface's top still lands on it (metres).
SNAP = 0.02
#: Thickness assumed for a container's floor when an object is lowered into it.
CONTAINER_FLOOR = 0.01
#: Boxes may interpenetrate this much before a placement counts as a collision.
COLLISION_SLACK = 0.002


def settle_height(
    lo: np.ndarray,
    hi: np.ndarray,
    o: int,
    x: float,
    y: float,
    z: float,
    hosts: np.ndarray | None = None,
    open_tops: np.ndarray | None = None,
) -> float:
    """Height of the bottom of object ``o`` dropped at (x, y) from height ``z``.

    ``hosts`` (S,) marks the segments an object may be lowered into (containers:
    environment parts, never another object); None: every segment.
    ``open_tops`` (S,) marks known containers: an object released over one, even
    above its rim, falls in (a drawer's box top is its walls' rim, not a lid).
    """
    half = (hi[o, :2] - lo[o, :2]) / 2.0
    f_lo, f_hi = np.array([x, y]) - half, np.array([x, y]) + half
    rest = 0.0  # the floor
    for s in range(len(lo)):
        if s == o or np.isnan(lo[s, 0]):
            continue
        if not (np.all(f_lo < hi[s, :2]) and np.all(lo[s, :2] < f_hi)):
            continue
        inside = (
            (hosts is None or hosts[s]) and np.all(f_lo >= lo[s, :2]) and np.all(f_hi <= hi[s, :2])
        )
        falls_in = open_tops is not None and open_tops[s] and z >= lo[s, 2]
        if inside and (falls_in or lo[s, 2] <= z < hi[s, 2] - SNAP):
            rest = max(rest, lo[s, 2] + CONTAINER_FLOOR)
        elif hi[s, 2] <= z + SNAP:
            rest = max(rest, hi[s, 2])
    return rest


def collides(lo: np.ndarray, hi: np.ndarray, o: int, hosts: np.ndarray | None = None) -> bool:
    """Object ``o``'s box overlaps some other segment's box by more than the slack.

    ``hosts`` as for :func:`settle_height`: only those may hold ``o`` inside their box.
    """
    others = np.ones(len(lo), bool)
    others[o] = False
    others &= ~np.isnan(lo[:, 0])
    overlap = np.minimum(hi[o], hi[others]) - np.maximum(lo[o], lo[others])
    if not len(overlap):
        return False
    # An object in a container overlaps the container's whole box; only its walls
    # and floor would collide, so a box fully within a host's box is allowed.
    within = np.all(lo[o] >= lo[others] - COLLISION_SLACK, axis=1) & np.all(
        hi[o][:2] <= hi[others][:, :2] + COLLISION_SLACK, axis=1
    )
    if hosts is not None:
        within &= hosts[others]
    hit = np.all(overlap > COLLISION_SLACK, axis=1) & ~within
    return bool(hit.any())


#: How far in front of an overhead part a slid-in object starts (metres), as the skill does.
ENTRY_MARGIN = 0.02
#: Vertical play between a slid-in object and the part above it.
HEADROOM = 0.006


def placement_free(
    lo: np.ndarray, hi: np.ndarray, o: int, x: float, y: float, z: float, hosts: np.ndarray | None
) -> bool:
    """Whether object ``o`` can be put with its bottom-centre at (x, y, z).

    The spot must be free, and where something is right above it (a shelf
    layer, a cabinet top) the skill slides the object in from the robot's side
    at the target height: that corridor must be free too.
    """
    lo, hi = lo.copy(), hi.copy()
    size = hi[o] - lo[o]
    lo[o] = (x - size[0] / 2, y - size[1] / 2, z)
    hi[o] = (x + size[0] / 2, y + size[1] / 2, z + size[2])
    if collides(lo, hi, o, hosts):
        return False
    others = np.ones(len(lo), bool)
    others[o] = False
    others &= ~np.isnan(lo[:, 0])
    footprint = np.all(lo[:, :2] < hi[o, :2], axis=1) & np.all(lo[o, :2] < hi[:, :2], axis=1)
    overhead = others & footprint & (lo[:, 2] >= hi[o, 2] - HEADROOM)
    if not overhead.any():
        return True
    # The corridor: from in front of the overhead part to the spot, at the spot's height.
    # Only objects block it (furniture it passes was already cleared by the spot test
    # and its boxes, a shelf frame's say, enclose the corridor without touching it).
    start = float(lo[overhead, 1].min()) - size[1] - ENTRY_MARGIN
    c_lo = np.array([lo[o, 0], min(start, lo[o, 1]), lo[o, 2]])
    c_hi = np.array([hi[o, 0], hi[o, 1], hi[o, 2] - HEADROOM])
    objects = others if hosts is None else others & ~hosts
    overlap = np.minimum(c_hi, hi[objects]) - np.maximum(c_lo, lo[objects])
    return not bool(np.all(overlap > COLLISION_SLACK, axis=1).any())


class OracleSuccessor:
    """Exact-semantics successor over boxes; see the module docstring."""

    name = "oracle"

    def __init__(self, relations: tuple[str, ...], domain: Domain | None = None) -> None:
        self.relations = relations
        self.domain = domain
        self._hosts: np.ndarray | None = None
        self._walls: np.ndarray | None = None
        self._open: np.ndarray | None = None
        self.stats = SuccessorStats()
        self._movable: np.ndarray | None = None

    def _predict(self, boxes: np.ndarray, valid: np.ndarray) -> Prediction:
        lo, hi = boxes[:, :, 0], boxes[:, :, 1]
        rel = np.stack(
            [relation_tensor(Boxes(lo[b], hi[b]), relations=self.relations) for b in range(len(lo))]
        ).astype(np.float32)
        movable = np.repeat(self._movable[None].astype(np.float32), len(lo), axis=0)
        return Prediction(boxes, rel, movable, lo, hi, valid)

    def initial(self, scene: Scene) -> Prediction:
        movable = scene.movable()
        if movable is None:
            raise NeurosymError(
                f"{scene.path}: the oracle successor needs the scene's 'kind' key to know "
                "which segments are movable."
            )
        with Timer(self.stats, "encode_seconds"):
            self._movable = movable
            containers = np.ones(len(movable), bool)
            self._open = np.zeros(len(movable), bool)
            if self.domain is not None:
                containers = may_contain(scene, self.domain)
                self._open = known_containers(scene, self.domain)
            # Objects are never containers here.  Any environment box may enclose an
            # object without collision (a shelf's frame encloses its layers), but only
            # possible containers take in an object lowered into them.
            self._walls = ~movable
            self._hosts = ~movable & containers
            b = scene.boxes()
            boxes = np.stack([b.lo, b.hi], axis=1)[None]
            return self._predict(boxes, np.ones(1, bool))

    def successors(
        self, parent: Prediction, index: int | np.ndarray, actions: ActionBatch
    ) -> Prediction:
        with Timer(self.stats, "step_seconds", len(actions)):
            rows = np.broadcast_to(np.asarray(index), (len(actions),))
            boxes = parent.states[rows].copy()
            valid = np.ones(len(actions), bool)
            for i in range(len(actions)):
                valid[i] = self._apply(boxes[i], actions, i)
            return self._predict(boxes, valid)

    def _apply(self, box: np.ndarray, actions: ActionBatch, i: int) -> bool:
        lo, hi = box[:, 0], box[:, 1]
        o = int(actions.target[i])
        p = actions.params[i]
        size = hi[o] - lo[o]
        if actions.skill == "pick_place":
            x, y, z = (float(v) for v in p[:3])
        elif actions.skill == "push":
            c = (lo[o] + hi[o]) / 2.0
            x, y, z = c[0] + float(p[0]), c[1] + float(p[1]), float(lo[o, 2])
        else:
            raise NeurosymError(
                f"the oracle successor knows the skills pick_place and push, not {actions.skill!r}."
            )
        lo[o] = [x - size[0] / 2, y - size[1] / 2, 0.0]
        hi[o] = [x + size[0] / 2, y + size[1] / 2, size[2]]
        bottom = settle_height(lo, hi, o, x, y, z, self._hosts, self._open)
        if actions.skill == "pick_place" and not placement_free(
            lo, hi, o, x, y, bottom, self._walls
        ):
            return False
        lo[o, 2], hi[o, 2] = bottom, bottom + size[2]
        return not collides(lo, hi, o, self._walls)
