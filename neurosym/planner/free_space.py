"""Where the furniture is, from its observed points rather than its boxes.

A part's box says little about the space it fills when the part is no box or
turned: a drawer turned by ten degrees has a box whose corners lie outside
its walls, so an object placed in a corner of the box lands on a wall.  The
box checks of :mod:`neurosym.planner.placement` therefore let an object
inside an environment part's box; this module then asks the points: an
object's box (its bottom raised off the surface it rests on) must hold no
observed point of the furniture.

The points are counted on a voxel grid with a summed-volume table, so a box
costs eight lookups whatever its size.  Only furniture (segments a skill
cannot move) is counted: furniture stays where it was seen along a plan.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from neurosym.scene import Scene

#: Voxel side (metres).  A box is widened to whole voxels, by less than one each way.
VOXEL = 0.01
#: A box's bottom is raised a voxel and this much (metres) before counting: the surface it
#: rests on, with that much noise on its points, stays out of the count.
FLOOR_SLACK = 0.005
#: A box's sides go out this much (metres) before counting: a partial view sees less of
#: an object than there is (its box falls short at the back by 6 mm at the median), so it
#: keeps the gap from furniture it keeps from other objects' boxes.
CLEARANCE = 0.01
#: Fewer points than this inside a box are stray measurements, not furniture.
MIN_POINTS = 3
#: Most voxels in a grid; a larger furniture extent gets larger voxels.
MAX_VOXELS = 2_000_000


@dataclass(frozen=True)
class FreeSpace:
    """Counts of furniture points on a voxel grid: ``count`` is its summed-volume table.

    ``origin`` (3,) is the grid's low corner, ``voxel`` its side; ``count``
    has one more entry than the grid along each axis (a leading zero plane).
    """

    origin: np.ndarray
    voxel: float
    count: np.ndarray

    @classmethod
    def of(cls, scene: Scene, movable: np.ndarray) -> FreeSpace:
        fixed = ~np.asarray(movable, bool)[np.asarray(scene.segment)]
        pts = np.asarray(scene.points, np.float64)[fixed]
        if not len(pts):
            return cls(np.zeros(3), VOXEL, np.zeros((2, 2, 2), np.int32))
        origin = pts.min(axis=0) - VOXEL
        extent = pts.max(axis=0) + VOXEL - origin
        voxel = max(VOXEL, float(np.cbrt(np.prod(extent) / MAX_VOXELS)))
        shape = np.ceil(extent / voxel).astype(int) + 1
        ijk = np.floor((pts - origin) / voxel).astype(int)
        grid = np.zeros(shape, np.int32)
        np.add.at(grid, tuple(ijk.T), 1)
        count = np.zeros(shape + 1, np.int32)
        count[1:, 1:, 1:] = grid.cumsum(0).cumsum(1).cumsum(2)
        return cls(origin, voxel, count)

    def points_in(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """(B,) furniture points in each box (B, 3) of ``lo``/``hi``, after the slacks."""
        lo = np.asarray(lo, np.float64) + (-CLEARANCE, -CLEARANCE, self.voxel + FLOOR_SLACK)
        hi = np.asarray(hi, np.float64) + (CLEARANCE, CLEARANCE, 0.0)
        n = np.array(self.count.shape) - 1
        a = np.clip(np.floor((lo - self.origin) / self.voxel).astype(int), 0, n)
        b = np.clip(np.floor((hi - self.origin) / self.voxel).astype(int) + 1, 0, n)
        b = np.maximum(a, b)
        k = self.count
        total = (
            k[b[:, 0], b[:, 1], b[:, 2]]
            - k[a[:, 0], b[:, 1], b[:, 2]]
            - k[b[:, 0], a[:, 1], b[:, 2]]
            - k[b[:, 0], b[:, 1], a[:, 2]]
            + k[a[:, 0], a[:, 1], b[:, 2]]
            + k[a[:, 0], b[:, 1], a[:, 2]]
            + k[b[:, 0], a[:, 1], a[:, 2]]
            - k[a[:, 0], a[:, 1], a[:, 2]]
        )
        return np.where(np.all(hi > lo, axis=1), total, 0)

    def blocked(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """(B,) the boxes hold furniture points (at least :data:`MIN_POINTS`)."""
        return self.points_in(lo, hi) >= MIN_POINTS
