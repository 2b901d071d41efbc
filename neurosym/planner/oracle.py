"""The geometric oracle: a world model that knows skills only through their geometry.

It predicts no motion of its own and no relations: the planner's geometric
layer (:mod:`neurosym.planner.geometric_successor`) moves the acted-on
object's box exactly as the skills' semantics (docs/formats.md) say and grounds the
relations on the boxes with the simulator's definitions (the planner's
contact estimate: :mod:`neurosym.planner.box_relations`).  So it is the
successor on which the search is tested and a reference for learned models.
Its physics is deliberately simple: a moved object drops straight down onto
the highest surface under its footprint (or into the container it is lowered
into), and a skill the geometry says cannot work is invalid.
"""

from __future__ import annotations

import numpy as np

from neurosym.errors import NeurosymError
from neurosym.planner.actions import ActionBatch
from neurosym.planner.successor import ModelStep
from neurosym.scene import Scene


class BoxModel:
    """The oracle's world model; its states are the (B, S) movable flags."""

    name = "oracle"

    def encode(self, scene: Scene) -> ModelStep:
        movable = scene.movable()
        if movable is None:
            raise NeurosymError(
                f"{scene.path}: the oracle successor needs the scene's 'kind' key to know "
                "which segments are movable."
            )
        flags = movable[None].astype(np.float32)
        return ModelStep(flags, None, flags, None)

    def step(self, states: np.ndarray, actions: ActionBatch) -> ModelStep:
        return ModelStep(states, None, states, None)
