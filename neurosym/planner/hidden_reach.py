"""How far an object may reach past its box where other segments hide it from the camera.

A partial view sees an object only where nothing stands between it and the
camera.  Of a box in a drawer it sees what rises above the drawer's front
wall; of a box behind a can, what the can leaves in view.  The box of its
points is then short on the hidden side, by up to most of the object (a box
in a drawer seen 5.8 cm deep and 12.2 cm deep in the world).  pick_place puts
the *real* object's bottom-centre where it is told, so the part nobody saw
reaches out on both sides of the spot, and the way down ends on the
drawer's wall or a neighbour ("the way was blocked").

So, per object and side, spots are walked outward from the side of its box,
across the side and at its top and mid height.  The object may reach as far
as every spot is hidden by another segment's points nearer the camera, and
no other object's box and no furniture point is there.  A side the camera
sees past (the drawer's floor beyond it, the table) reaches nothing.  The
far sides an object hides itself are not counted: every placement keeps a
clearance for those (:data:`~neurosym.planner.placement.OBJECT_CLEARANCE`).
"""

from __future__ import annotations

import numpy as np

from neurosym.planner.free_space import FreeSpace
from neurosym.planner.surfaces import View
from neurosym.scene import Scene

#: Step (metres) of the walk away from a side, and the farthest it goes.
STEP = 0.005
MAX_REACH = 0.08
#: Spots lie this far (metres) in from the side's ends and under the box's top.
INSET = 0.005
UNDER_TOP = 0.003
#: Half-size (metres) of the box around a spot in which furniture points end the walk
#: (the free-space counts add their clearance to it).
SPOT = 0.002


def hidden_reach(
    scene: Scene, movable: np.ndarray, view: View | None, free: FreeSpace
) -> np.ndarray:
    """(S, 2, 2) how far (metres) each object may reach past its box along x and y, toward
    minus and plus; zero for furniture, unobserved segments and scenes without a camera pose."""
    s = scene.num_segments
    reach = np.zeros((s, 2, 2))
    if view is None:
        return reach
    boxes, movable = scene.boxes(), np.asarray(movable, bool)
    steps = STEP * np.arange(1, int(round(MAX_REACH / STEP)) + 1)
    for i in np.flatnonzero(movable & scene.observed):
        lo, hi = boxes.lo[i], boxes.hi[i]
        spots, owner = _side_spots(lo, hi, steps)
        others = np.ones(s, bool)
        others[i] = False
        # The ray's own bin where it holds a point: the one-bin spread that keeps sparse
        # points from letting a hidden spot through would also hide the spots just past a
        # shadow's edge, where the camera sees the surface behind them.
        open_ = ~view.hides(spots, others, spread=False)
        near = movable & others & scene.observed
        inside = (spots[:, None] >= boxes.lo[near]) & (spots[:, None] <= boxes.hi[near])
        open_ |= np.all(inside, axis=2).any(axis=1)
        open_ |= free.blocked(spots - SPOT, spots + SPOT)
        # A step is hidden when all of its spots are; the walk ends at the first that is not.
        hidden = ~np.bincount(owner, open_, minlength=4 * len(steps)).astype(bool)
        hidden = hidden.reshape(4, len(steps))
        walked = np.argmin(np.column_stack([hidden, np.zeros(4, bool)]), axis=1)
        reach[i] = (walked * STEP).reshape(2, 2)
    return reach


def _side_spots(lo: np.ndarray, hi: np.ndarray, steps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The spots of every side and step, and for each the index (side * len(steps) + step);
    sides in the order -x, +x, -y, +y."""
    heights = np.unique([max(hi[2] - UNDER_TOP, lo[2]), (lo[2] + hi[2]) / 2.0])
    spots, owner = [], []
    for side in range(4):
        axis, sign = divmod(side, 2)
        other = 1 - axis
        span = hi[other] - lo[other]
        across = (
            np.linspace(lo[other] + INSET, hi[other] - INSET, 3)
            if span > 2 * INSET
            else np.array([(lo[other] + hi[other]) / 2.0])
        )
        face = hi[axis] if sign else lo[axis]
        grid = np.array(np.meshgrid(steps, across, heights, indexing="ij")).reshape(3, -1).T
        pts = np.empty((len(grid), 3))
        pts[:, axis] = face + (grid[:, 0] if sign else -grid[:, 0])
        pts[:, other] = grid[:, 1]
        pts[:, 2] = grid[:, 2]
        spots.append(pts)
        per_step = len(across) * len(heights)
        owner.append(side * len(steps) + np.repeat(np.arange(len(steps)), per_step))
    return np.concatenate(spots), np.concatenate(owner)
