"""Where things can rest: per-segment height maps of the observed points.

A segment's box top is where a box would carry things, but furniture is
often no box: an L-shaped desk has no surface over its missing corner, a
top with a cut-out or a recessed basin has none at its box top there, a
frame has none at all.  The points say where the surface is: each segment's
footprint is cut into cells, and a cell holds its top surface when the
segment's highest point in it is within :data:`TOP_TOLERANCE` of the box top.

A cell without points is either hidden (behind or under something else, or
between the sparse samples of a farthest-point-sampled segment) or open
(seen through: a gap, a cut-out).  Hidden cells are taken to continue the
surface; open ones are not surface:

- with the camera's pose (scene key ``camera_to_world``) a cell is hidden when
  the ray from the camera to it passes through another segment's box;
- without it, when another segment stands on or next to it, closer than
  that segment is tall (the longest shadow a camera above 45 degrees casts);
- a single empty cell between two surface cells is a sampling gap.

Maps are kept relative to the segment's box corner, so they travel with the
segment's box through a plan (translation only, like every predicted box).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from neurosym.errors import SceneError
from neurosym.scene import Scene

#: A cell's highest point this close (metres) below the box top makes it top surface.
TOP_TOLERANCE = 0.015
#: Smallest and largest cell side (metres); in between, cells hold a few points each.
CELL_MIN, CELL_MAX = 0.02, 0.06
#: Cells per point spacing: a cell is this many times the mean spacing of the top points.
CELL_PER_SPACING = 1.6
#: Most cells along one side of a map (a larger segment gets larger cells).
GRID_MAX = 64
#: Share of an object's footprint that must lie over surface cells for it to rest there.
SUPPORT_FRACTION = 0.5
#: Scene key holding the camera's pose (4, 4), when the sensor knows it.
CAMERA_KEY = "camera_to_world"


@dataclass(frozen=True)
class Surfaces:
    """Top-surface cells of S segments, on grids anchored at each box's low corner.

    ``cell`` (S,) is each grid's cell side, ``top`` (S, G, G) marks cells of
    the top surface (x index first), ``count`` (S, G+1, G+1) is the summed-area
    table of ``top`` so that any footprint's support is four lookups, and
    ``mapped`` (S,) is false for segments without points, which fall back to
    their box.
    """

    cell: np.ndarray
    top: np.ndarray
    count: np.ndarray
    mapped: np.ndarray

    @classmethod
    def of(cls, scene: Scene) -> Surfaces:
        boxes = scene.boxes()
        s = scene.num_segments
        eye = camera_eye(scene)
        cell = np.full(s, CELL_MAX)
        top = np.zeros((s, GRID_MAX, GRID_MAX), bool)
        mapped = np.zeros(s, bool)
        for i in range(s):
            pts = scene.segment_points(i)
            if not len(pts):
                continue
            side = _cell_side(pts, boxes.lo[i], boxes.hi[i])
            if side is None:
                continue
            mapped[i] = True
            cell[i], top[i] = side, _height_map(pts, boxes.lo, boxes.hi, i, side, eye)
        count = np.zeros((s, GRID_MAX + 1, GRID_MAX + 1), np.int32)
        count[:, 1:, 1:] = top.cumsum(axis=1).cumsum(axis=2)
        return cls(cell, top, count, mapped)

    def support(
        self,
        lo: np.ndarray,
        carrier: np.ndarray,
        x: np.ndarray,
        y: np.ndarray,
        half: np.ndarray,
    ) -> np.ndarray:
        """(B,) a footprint of half-sides ``half`` (B, 2) centred at (x, y) rests on the carrier.

        ``lo`` (B, S, 3) are the rows' boxes, ``carrier`` (B,) segment indices
        (negative: the floor, which is everywhere).  The cell under the centre
        must be top surface and :data:`SUPPORT_FRACTION` of the footprint's
        cells too; segments without a map rest things anywhere on their box.
        """
        rows = np.arange(len(carrier))
        c = np.maximum(carrier, 0)
        cell = self.cell[c]
        origin = lo[rows, c, :2]
        centre = np.stack([x, y], axis=1)
        ci = np.floor((centre - origin) / cell[:, None]).astype(int)
        inside = np.all((ci >= 0) & (ci < GRID_MAX), axis=1)
        ci = np.clip(ci, 0, GRID_MAX - 1)
        centre_ok = inside & self.top[c, ci[:, 0], ci[:, 1]]
        a = np.floor((centre - half - origin) / cell[:, None]).astype(int)
        b = np.ceil((centre + half - origin) / cell[:, None]).astype(int)
        total = np.prod(np.maximum(b - a, 1), axis=1)
        a, b = np.clip(a, 0, GRID_MAX), np.clip(b, 0, GRID_MAX)
        k = self.count
        held = k[c, b[:, 0], b[:, 1]] - k[c, a[:, 0], b[:, 1]] - k[c, b[:, 0], a[:, 1]]
        held = held + k[c, a[:, 0], a[:, 1]]
        ok = centre_ok & (held >= SUPPORT_FRACTION * total)
        return (carrier < 0) | ~self.mapped[c] | ok

    def cells(self, segment: int, lo: np.ndarray) -> np.ndarray:
        """(N, 2) world (x, y) centres of the segment's top-surface cells, its box at ``lo``."""
        ij = np.argwhere(self.top[segment])
        return lo[:2] + (ij + 0.5) * self.cell[segment]


def camera_eye(scene: Scene) -> np.ndarray | None:
    """The camera's world position, from the scene's optional ``camera_to_world`` key.

    RGB-D scenes carry the calibration's 4x4 camera-to-world matrix
    (:mod:`neurosym.sensors.rgbd`) and the simulator writes the same; its
    translation is where the camera is.
    """
    if CAMERA_KEY not in scene.extra:
        return None
    pose = np.asarray(scene.extra[CAMERA_KEY])
    if pose.shape != (4, 4) or pose.dtype.kind not in "fi" or not np.isfinite(pose).all():
        raise SceneError(
            f"{scene.path or 'the scene'}: key '{CAMERA_KEY}' must be a finite 4x4 "
            f"camera-to-world matrix (metres), got {pose.dtype} {pose.shape}."
        )
    return pose[:3, 3].astype(np.float64)


def _cell_side(pts: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float | None:
    """A cell side that holds a few of the segment's top points; None where they are too sparse.

    Too few points near the top to tell a gap from a sampling hole (cells
    would have to exceed :data:`CELL_MAX`) leave the segment unmapped: it
    then rests things anywhere on its box, as a box would.
    """
    extent = hi[:2] - lo[:2]
    near_top = int(np.sum(pts[:, 2] >= hi[2] - TOP_TOLERANCE))
    area = max(float(extent[0] * extent[1]), 1e-6)
    wanted = CELL_PER_SPACING * np.sqrt(area / max(near_top, 1))
    if wanted > CELL_MAX:
        return None
    return max(float(np.clip(wanted, CELL_MIN, CELL_MAX)), float(extent.max()) / GRID_MAX + 1e-9)


def _height_map(
    pts: np.ndarray, lo: np.ndarray, hi: np.ndarray, i: int, cell: float, eye: np.ndarray | None
) -> np.ndarray:
    """(G, G) top-surface cells of segment ``i`` from its points, on cells of side ``cell``."""
    extent = hi[i, :2] - lo[i, :2]
    n = np.minimum(np.ceil(extent / cell).astype(int), GRID_MAX)
    n = np.maximum(n, 1)
    ij = np.clip(np.floor((pts[:, :2] - lo[i, :2]) / cell).astype(int), 0, n - 1)
    highest = np.full((GRID_MAX, GRID_MAX), -np.inf)
    np.maximum.at(highest, (ij[:, 0], ij[:, 1]), pts[:, 2])
    seen = np.isfinite(highest)
    top = highest >= hi[i, 2] - TOP_TOLERANCE
    grid = np.zeros((GRID_MAX, GRID_MAX), bool)
    grid[: n[0], : n[1]] = True
    empty = grid & ~seen
    centres = lo[i, :2] + (np.argwhere(empty) + 0.5) * cell
    hidden = _hidden(centres, hi[i, 2], lo, hi, i, eye)
    top[tuple(np.argwhere(empty)[hidden].T)] = True
    gaps = empty & ~top
    between = np.zeros_like(top)
    between[1:-1, :] |= top[:-2, :] & top[2:, :]
    between[:, 1:-1] |= top[:, :-2] & top[:, 2:]
    return top | (gaps & between)


def _hidden(
    xy: np.ndarray, z: float, lo: np.ndarray, hi: np.ndarray, i: int, eye: np.ndarray | None
) -> np.ndarray:
    """(N,) which points (x, y, z) of segment ``i``'s top another segment's box hides."""
    others = [j for j in range(len(lo)) if j != i and np.isfinite(lo[j, 0])]
    if not len(xy) or not others:
        return np.zeros(len(xy), bool)
    o_lo, o_hi = lo[others], hi[others]
    if eye is None:
        tall = np.maximum(o_hi[:, 2] - z, 0.0)
        below = o_lo[None, :, :2] - xy[:, None]
        gap = np.maximum(np.maximum(below, xy[:, None] - o_hi[None, :, :2]), 0.0)
        reach = np.linalg.norm(gap, axis=2)
        return np.any((reach <= tall[None]) & (o_hi[None, :, 2] > z), axis=1)
    target = np.column_stack([xy, np.full(len(xy), z)])
    d = target - eye  # (N, 3); the ray is eye + t * d for t in (0, 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (o_lo[None] - eye) / d[:, None]
        t2 = (o_hi[None] - eye) / d[:, None]
    parallel = np.abs(d)[:, None] < 1e-12
    inside_slab = (eye >= o_lo[None]) & (eye <= o_hi[None])
    t_near = np.where(parallel, np.where(inside_slab, -np.inf, np.inf), np.minimum(t1, t2))
    t_far = np.where(parallel, np.where(inside_slab, np.inf, -np.inf), np.maximum(t1, t2))
    enter, leave = t_near.max(axis=2), t_far.min(axis=2)
    # A box that holds the point itself (a shelf's frame around its layers) does not hide it.
    holds = np.all((target[:, None] >= o_lo[None]) & (target[:, None] <= o_hi[None]), axis=2)
    crosses = (enter <= leave) & (leave > 0.0) & (enter < 1.0 - 1e-6) & ~holds
    return np.any(crosses, axis=1)
