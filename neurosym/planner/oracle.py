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
from neurosym.planner.placement import Hosts, place, push_to
from neurosym.planner.successor import Prediction, SuccessorStats, Timer
from neurosym.relations import Boxes, relation_tensor
from neurosym.scene import Scene


class OracleSuccessor:
    """Exact-semantics successor over boxes; see the module docstring."""

    name = "oracle"

    def __init__(self, relations: tuple[str, ...], domain: Domain | None = None) -> None:
        self.relations = relations
        self.domain = domain
        self._hosts: Hosts | None = None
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
            self._hosts = Hosts.of(scene, self.domain, movable)  # objects are never containers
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
        hosts = self._hosts
        if actions.skill == "pick_place":
            placed = place(lo, hi, o, *(float(v) for v in p[:3]), hosts)
            if placed is None:
                return False
            lo[o], hi[o] = placed
            return True
        if actions.skill != "push":
            raise NeurosymError(
                f"the oracle successor knows the skills pick_place and push, not {actions.skill!r}."
            )
        pushed = push_to(lo, hi, o, float(p[0]), float(p[1]), hosts)
        if pushed is None:
            return False
        lo[o], hi[o] = pushed
        return True
