"""How far executed actions moved each segment, as the successor predicts it.

The object memory cannot see a hidden object move; it asks the same world
model the planner uses.  The executed steps are rolled out from the belief
scene (what was remembered when they were chosen), one successor call per
step, and each segment's predicted box centre after the last step minus the
one before the first is its predicted translation.  The oracle and the
learned successors both predict boxes, so this works for either.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from neurosym.lang.domain import Domain
from neurosym.plan import PlanStep
from neurosym.planner.actions import step_action
from neurosym.planner.successor import Prediction, Successor
from neurosym.scene import Scene


def predicted_motion(
    successor: Successor,
    scene: Scene,
    steps: Sequence[PlanStep],
    domain: Domain,
    start: Prediction | None = None,
) -> dict[str, np.ndarray]:
    """Predicted translation (3,) of every segment of ``scene`` over the executed ``steps``.

    ``start`` is the successor's reading of ``scene`` where the caller has one.
    Segments without a predicted box (no points in ``scene``) are left out:
    nothing is known of them to move.
    """
    if not steps:
        return {}
    if start is None:
        start = successor.initial(scene)
    pred = start
    for step in steps:
        pred = successor.successors(pred, 0, step_action(step, scene, domain))
    change = pred.centre[0] - start.centre[0]
    return {
        name: change[i].astype(np.float64)
        for i, name in enumerate(scene.names)
        if np.isfinite(change[i]).all()
    }
