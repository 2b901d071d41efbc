"""Stray patches: points a segmenter gave an object that lie far from the object.

A segment's box is the extent of its points, so a patch of a dozen points
that an instance segmenter (or a mask bleeding at a depth edge) hands to a
small object half a metre away blows its box up to half a metre: every
placement near either then reads as occupied, and the object's box is
carried with the patch through a plan.  An object is one rigid body, so
the planner's geometry takes its box from its main body: the points are
split into groups that no gap of :data:`STRAY_GAP` separates, and a group
with fewer than :data:`STRAY_SHARE` of the largest group's points is left
out.  Two halves of an object that something thin hides the middle of are
both kept (neither is much smaller than the other).  Furniture keeps its
patches: a table's legs are seen apart from its top, and they are the table.

What furniture loses are the points above its top (:func:`top_height`): a
noisy depth camera leaves a few of a desk's points 1-7 cm above it where
depth jumps at an edge.  They lifted the desk's box, so that a placement was
released that far above the desk (a tall bottle dropped 7 cm and toppled)
and the box's top was not where anything rests.
"""

from __future__ import annotations

import numpy as np

from neurosym.planner.surfaces import top_height
from neurosym.scene import Scene

#: Points of one body lie closer than this (metres) to another point of it.
STRAY_GAP = 0.05
#: A group with fewer than this share of the largest group's points is a stray patch.
STRAY_SHARE = 0.5
#: The 26 neighbours of a voxel, and itself.
_NEIGHBOURS = np.array([(i, j, k) for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)])


def main_body(points: np.ndarray, gap: float = STRAY_GAP) -> np.ndarray:
    """(N,) bool: the points that belong to the body, not to a stray patch (module doc).

    Points are binned into voxels of side ``gap``; voxels that touch (the 26
    neighbours) form a group, so points of different groups lie at least
    ``gap`` apart.
    """
    if len(points) == 0:
        return np.zeros(0, bool)
    voxel = np.floor(np.asarray(points, np.float64) / gap).astype(np.int64)
    cells, of_point = np.unique(voxel, axis=0, return_inverse=True)
    of_point = of_point.reshape(-1)
    group = np.arange(len(cells))
    neighbour = [_lookup(cells, cells + d) for d in _NEIGHBOURS]
    for _ in range(len(cells)):  # labels spread one voxel per round
        before = group.copy()
        for nb in neighbour:
            has = nb >= 0
            group[has] = np.minimum(group[has], group[nb[has]])
        group = group[group]  # follow each label to its own label
        if np.array_equal(group, before):
            break
    counts = np.bincount(group[of_point], minlength=len(cells))
    keep = counts >= STRAY_SHARE * counts.max()
    return keep[group[of_point]]


def _lookup(cells: np.ndarray, wanted: np.ndarray) -> np.ndarray:
    """(M,) index of each ``wanted`` voxel among ``cells`` (sorted, unique), -1 where absent."""
    span = np.int64(1) << np.int64(20)
    lo = cells.min(axis=0)

    def code(v: np.ndarray) -> np.ndarray:
        v = v - lo + 1
        return (v[:, 0] * span + v[:, 1]) * span + v[:, 2]

    keys = code(cells)
    order = np.argsort(keys)
    found = np.searchsorted(keys[order], code(wanted))
    found = np.minimum(found, len(keys) - 1)
    hit = keys[order][found] == code(wanted)
    return np.where(hit, order[found], -1)


def without_strays(scene: Scene, movable: np.ndarray) -> Scene:
    """The scene with each object's (``movable`` (S,)) stray patches and the points above
    each piece of furniture's top left out; itself where there are none."""
    movable = np.asarray(movable, bool)
    keep = np.ones(len(scene.points), bool)
    for i in range(scene.num_segments):
        own = np.flatnonzero(scene.segment == i)
        if not len(own):
            continue
        pts = scene.points[own]
        keep[own] = main_body(pts) if movable[i] else pts[:, 2] <= top_height(pts[:, 2])
    return scene if keep.all() else scene.keeping(keep)
