"""The geometric oracle successor: moves segment boxes by the commanded action.

It knows the skills' semantics (docs/formats.md) exactly and grounds relations with the
same definitions as the simulator's labels (on boxes, with the planner's
contact estimate: :mod:`neurosym.planner.box_relations`), so it is the
successor on which the search is tested and a reference for learned models.
Its physics is deliberately simple: a moved object drops straight down onto
the highest surface under its footprint (or into the container it is lowered
into), and a skill the boxes say cannot work is invalid
(:mod:`neurosym.planner.placement`).
"""

from __future__ import annotations

import numpy as np

from neurosym.errors import NeurosymError
from neurosym.lang.domain import Domain
from neurosym.planner.actions import ActionBatch
from neurosym.planner.box_relations import box_relations
from neurosym.planner.placement import Hosts, place_batch, push_batch
from neurosym.planner.successor import Prediction, SuccessorStats, Timer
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
        rel = box_relations(lo, hi, self.relations).astype(np.float32)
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
            lo, hi = boxes[:, :, 0], boxes[:, :, 1]
            o = np.asarray(actions.target, int)
            q = np.asarray(actions.params, float)
            if actions.skill == "pick_place":
                valid, new_lo, new_hi = place_batch(
                    lo, hi, o, q[:, 0], q[:, 1], q[:, 2], self._hosts
                )
            elif actions.skill == "push":
                valid, new_lo, new_hi = push_batch(lo, hi, o, q[:, 0], q[:, 1], self._hosts)
            else:
                raise NeurosymError(
                    "the oracle successor knows the skills pick_place and push, "
                    f"not {actions.skill!r}."
                )
            i = np.flatnonzero(valid)
            boxes[i, o[i], 0], boxes[i, o[i], 1] = new_lo[i], new_hi[i]
            return self._predict(boxes, valid)
