"""Where things can rest: per-segment height maps of the observed points.

A segment's box top is where a box would carry things, but furniture is
often no box: an L-shaped desk has no surface over its missing corner, a
top with a cut-out or a recessed basin has none at its box top there, a
frame has none at all.  The points say where the surface is: each segment's
footprint is cut into cells, and a cell holds its top surface when the
segment's highest point in it is within :data:`TOP_TOLERANCE` of the segment's top
(its box top, unless that is a stray point's: :func:`top_height`).

A cell without points is either hidden (behind or under something else, or
between the sparse samples of a farthest-point-sampled segment) or open
(seen through: a gap, a cut-out).  Hidden cells are taken to continue the
surface; open ones are not surface:

- with the camera's pose (scene key ``camera_to_world``) a cell is hidden when
  another segment's points lie nearer on the ray from the camera to it (the
  points, not their boxes: a turned wall's box covers much that it hides not);
  an object, or a part standing on the segment (a bin on a table), hides the
  surface under and behind it, but what other furniture hides continues the
  surface only with seen surface on both sides of it (along its row or its
  column): behind the wall a board hangs on, the board's box goes on but the
  board does not;
- without it, when another segment stands on or next to it, closer than
  that segment is tall (the longest shadow a camera above 45 degrees casts);
- a single empty cell between two surface cells is a sampling gap.

Hidden cells continue the surface only inside the convex hull of the
segment's own points: a low camera's shadow behind an object runs on past a
turned desk's far edge, still inside the desk's box.  With the camera's pose,
what lies past and beside the shadow decides too: walking away from the camera,
it must end on seen surface (or run to an edge), not on an open cell inside the
hull (a can's shadow over an L-shaped desk's inner corner ends in the open
corner, which the hull holds), and it must have no open cell beside it, across
the ray (a low camera's shadow over a cut-out ends on the cut-out's far rim, and
the hole shows on both sides of it).
A top the camera sees edge-on (under :data:`MIN_ELEVATION`, or from below)
shows its front edge and nothing behind it; its surface is then the cells of
the hull of all its points (legs and edges mark a turned desk's corners,
which its box does not) that lie behind a seen edge: a notch in the front
shows no edge, and nothing says the top is there.  Through a cut-out such a
camera sees the far rim's face a few millimetres under the top: the rays there
ran under the top's height where the top would have stopped them (or, from a camera
below the top, rose through it), and the cells they crossed are open
(:func:`_seen_under`).  Such a hull is a guess past the
edge (a cut-out in the middle of a desk seen level with its top shows nothing), so
placements aim at the cells within :data:`AIM_REACH` of the seen edge, behind it from
the camera, where any lies there (in front of an edge seen in the middle of the top may
lie the cut-out whose far rim it is); the rest of the hull stays surface for what the
search samples uniformly.

Cells are a few centimetres wide, coarser than where an edge runs: an object
whose centre is a few millimetres past a turned table's edge sits over a cell
that holds surface points, and falls when released.  So each surface cell
also keeps its points' extremes in eight directions (an octagon around what
it holds; a hidden cell is its whole square), and the object's centre must
lie :data:`SUPPORT_MARGIN` inside the hull of the surface around it.

Maps are kept relative to the segment's box corner, so they travel with the
segment's box through a plan (translation only, like every predicted box).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from neurosym.errors import SceneError
from neurosym.relations import Boxes
from neurosym.scene import Scene

#: A cell's highest point this close (metres) below the segment's top makes it top surface.
TOP_TOLERANCE = 0.015
#: A top is a height this share of the segment's points (at least :data:`TOP_COMPANY_MIN`)
#: lies within :data:`TOP_TOLERANCE` under: one flying pixel above a desk is no top.
TOP_COMPANY = 0.002
TOP_COMPANY_MIN = 3
#: ... and the same share (no minimum) within this much (metres) under: a noisy camera's
#: flying pixels spread over a centimetre or two above a desk, its top's points do not.
TOP_WINDOW = 0.005
#: Smallest and largest cell side (metres); in between, cells hold a few points each.
CELL_MIN, CELL_MAX = 0.02, 0.06
#: Cells per point spacing: a cell is this many times the mean spacing of the top points.
CELL_PER_SPACING = 1.6
#: Most cells along one side of a map (a larger segment gets larger cells).
GRID_MAX = 64
#: Share of an object's footprint that must lie over surface cells for it to rest there.
#: A mesh rests on three points of its hull that may lie anywhere under its box, and tips
#: over an edge when one of them has nothing under it (benchmarks/RESULTS.md, session 27).
SUPPORT_FRACTION = 0.8
#: ... and for an object declared to stand on a bottom as wide as its box
#: (:data:`~neurosym.planner.containers.FLAT_BOTTOMED`): with its centre over the surface,
#: half of it may hang over a gap.
FLAT_SUPPORT_FRACTION = 0.5
#: How far (metres) an object's centre must lie inside the surface seen around it.
SUPPORT_MARGIN = 0.01
#: Directions whose extreme points stand for a cell's surface (an octagon around them).
DIRECTIONS = np.array([[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1]])
#: Angular bin (radians) of the depth the camera saw, splatted from the observed points.
ANGLE_BIN = np.radians(0.5)
#: A part whose bottom is this close (metres) to a segment's top stands on it.
STANDS_ON = 0.02
#: A point hides what lies this much (metres) farther on its ray, not less.
OCCLUSION_SLACK = 0.02
#: Directions whose extreme points bound a segment's hull before its chain is run.
HULL_DIRECTIONS = 32
#: Open cells among a cell and its eight neighbours that make it a gap a shadow can end in.
OPEN_AREA = 4
#: A top the camera sees at a lower elevation (radians) than this is mapped by its hull.
MIN_ELEVATION = np.radians(5.0)
#: Scene key holding the camera's pose (4, 4), when the sensor knows it.
CAMERA_KEY = "camera_to_world"
#: On a top seen edge-on, placements aim this close (metres) to its seen edge.
AIM_REACH = 0.08
#: A ray to an observed point that runs between these depths (metres) under a top's height
#: went where the top would be: a top is thicker than the deeper one (the simulator's are
#: 1.5-4 cm), and the shallower one keeps the sensor's noise out.
UNDER_TOP = (0.002, 0.01)
#: Only a point this far (metres) under the top casts such a ray: the top's own points lie
#: a few millimetres under its height (the sensor's noise, a slightly tilted board).
UNDER_POINT = 0.006
#: Rays (to distinct points) that must cross a cell so for it to be open.
UNDER_RAYS = 2
#: A cell holding the segment's points this close (metres) to its top keeps its surface.
SEEN_TOP = 0.003
#: Points of the top that must lie that close to its height for the rays to count: a
#: height above the surface (a noisy top seen at 4 degrees) puts what stands on it under.
TOP_SEEN = 20
#: Rays followed at once, and the most samples along one: a ray's stretch under the top is
#: shorter than the ray, and 2.5 m of it still gets samples a centimetre apart (half the
#: smallest cell).
RAY_CHUNK, RAY_STEPS = 1024, 256


@dataclass(frozen=True)
class Surfaces:
    """Top-surface cells of S segments, on grids anchored at each box's low corner.

    ``cell`` (S,) is each grid's cell side and ``mapped`` (S,) is false for
    segments without points (or too few near their top), which fall back to
    their box.  ``top`` (S, G, G) marks cells of the top surface (x index
    first), ``aim`` (S, G, G) those placements aim at (:meth:`aims`),
    ``count`` (S, G+1, G+1) is the summed-area table of ``top`` so that any
    footprint's support is four lookups, and ``extremes`` (S, G, G, 8, 2) are
    each top cell's surface points farthest along
    :data:`DIRECTIONS` (relative to the box corner).  Those four are filled
    per segment on first use (``made`` (S,) says which are), since a plan
    places things on a few of a scene's segments: read a map through
    :meth:`surface`, :meth:`coverage` or :meth:`aims`.
    """

    cell: np.ndarray
    mapped: np.ndarray
    top: np.ndarray
    aim: np.ndarray
    count: np.ndarray
    extremes: np.ndarray
    made: np.ndarray
    source: _Source = field(repr=False, compare=False)

    @classmethod
    def of(cls, scene: Scene, movable: np.ndarray | None = None) -> Surfaces:
        """The maps of every segment, each made on first use; ``movable`` (S,) says which
        segments are objects (None: the scene's kinds, else none)."""
        if movable is None:
            movable = scene.movable()
        if movable is None:
            movable = np.zeros(scene.num_segments, bool)
        boxes, eye, s = surface_boxes(scene), camera_eye(scene), scene.num_segments
        edge = np.array([eye is not None and _edge_on(eye, boxes.lo[i], boxes.hi[i])
                         for i in range(s)], bool)  # fmt: skip
        source = _Source(scene, boxes, np.asarray(movable, bool), eye, edge)
        cell = np.full(s, CELL_MAX)
        mapped = np.zeros(s, bool)
        for i in range(s):
            pts = scene.segment_points(i)
            if not len(pts):
                continue
            lo, hi = boxes.lo[i], boxes.hi[i]
            side = _cell_side(pts, lo, hi)
            if edge[i]:
                side = side or max(CELL_MAX, float(np.max(hi[:2] - lo[:2])) / GRID_MAX + 1e-9)
            if side is not None:
                mapped[i], cell[i] = True, side
        return cls(
            cell,
            mapped,
            np.zeros((s, GRID_MAX, GRID_MAX), bool),
            np.zeros((s, GRID_MAX, GRID_MAX), bool),
            np.zeros((s, GRID_MAX + 1, GRID_MAX + 1), np.int32),
            np.zeros((s, GRID_MAX, GRID_MAX, len(DIRECTIONS), 2)),
            ~mapped,  # an unmapped segment has no map to make
            source,
        )

    @property
    def view(self) -> View | None:
        """The depth the camera saw (None: the scene has no camera pose)."""
        return self.source.view

    def surface(self, segment: int) -> np.ndarray:
        """(G, G) the segment's cells of the top surface (none where it is unmapped)."""
        self._make(np.array([segment]))
        return self.top[segment]

    def _make(self, segments: np.ndarray) -> None:
        """Fill the maps of those of ``segments`` (indices) not made yet."""
        src = self.source
        lo, hi = src.boxes.lo, src.boxes.hi
        for i in np.unique(segments[~self.made[segments]]):
            pts = src.scene.segment_points(i)
            side = float(self.cell[i])
            if src.edge_on[i]:
                self.top[i] = _hull_cells(pts, lo[i], hi[i], side)
                self.top[i] &= _behind_an_edge(pts, lo[i], hi[i], side, src.eye)
                self.top[i] &= ~_seen_under(src.scene.points, pts, lo[i], hi[i], side, src.eye)
                self.aim[i] = _near_the_edge(pts, lo[i], hi[i], side, self.top[i], src.eye)
            else:
                on = src.movable | (np.abs(lo[:, 2] - hi[i, 2]) < STANDS_ON)
                on[i] = False
                self.top[i] = _height_map(pts, lo, hi, i, side, src.view, on)
                self.aim[i] = self.top[i]
            _extremes(pts, lo[i], hi[i], side, self.top[i], self.extremes[i])
            self.count[i, 1:, 1:] = self.top[i].cumsum(axis=0).cumsum(axis=1)
            self.made[i] = True

    def coverage(
        self, lo: np.ndarray, carrier: np.ndarray, x: np.ndarray, y: np.ndarray, half: np.ndarray
    ) -> np.ndarray:
        """(B,) the share of a footprint of half-sides ``half`` (B, 2) centred at (x, y) that
        lies over the carrier's seen surface cells (it rests there from
        :data:`SUPPORT_FRACTION` on).

        ``lo`` (B, S, 3) are the rows' boxes, ``carrier`` (B,) segment indices
        (negative: the floor, which is everywhere: 1).  The share is 0 unless the
        cell under the centre is top surface and the centre lies
        :data:`SUPPORT_MARGIN` inside the surface around it (:meth:`_surrounds`);
        segments without a map rest things anywhere on their box (1).
        """
        rows = np.arange(len(carrier))
        c = np.maximum(carrier, 0)
        self._make(c)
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
        share = np.where(centre_ok & self._surrounds(c, ci, centre - origin), held / total, 0.0)
        return np.where((carrier < 0) | ~self.mapped[c], 1.0, share)

    def _surrounds(self, c: np.ndarray, ci: np.ndarray, at: np.ndarray) -> np.ndarray:
        """(B,) surface points of the 3x3 cells around ``at`` lie all round it.

        ``at`` (B, 2) is relative to segment ``c``'s box corner and lies in
        cell ``ci``; the maps of ``c`` are made (:meth:`coverage`).  A point set
        surrounds a centre when every quadrant around it holds one of its
        points; with each point at least :data:`SUPPORT_MARGIN` away along both
        axes, the whole square of that half-side around the centre lies inside
        the points' hull.
        """
        offsets = np.array([(i, j) for i in (-1, 0, 1) for j in (-1, 0, 1)])
        near = ci[:, None, :] + offsets[None]  # (B, 9, 2)
        valid = np.all((near >= 0) & (near < GRID_MAX), axis=2)
        near = np.clip(near, 0, GRID_MAX - 1)
        cc = c[:, None]
        valid &= self.top[cc, near[..., 0], near[..., 1]]
        rel = self.extremes[cc, near[..., 0], near[..., 1]] - at[:, None, None, :]
        ok = np.ones(len(c), bool)
        for sx in (-1.0, 1.0):
            for sy in (-1.0, 1.0):
                there = (sx * rel[..., 0] >= SUPPORT_MARGIN) & (sy * rel[..., 1] >= SUPPORT_MARGIN)
                ok &= np.any(there & valid[..., None], axis=(1, 2))
        return ok

    def aims(self, segment: int, lo: np.ndarray) -> np.ndarray:
        """(N, 2) world (x, y) centres of the cells placements on the segment aim at, its
        box at ``lo``.

        Its top cells; on a top seen edge-on, those of them within
        :data:`AIM_REACH` of its seen edge, where any is (module docstring).
        """
        self._make(np.array([segment]))
        ij = np.argwhere(self.aim[segment])
        return lo[:2] + (ij + 0.5) * self.cell[segment]


@dataclass(frozen=True)
class _Source:
    """What the maps are made from, kept until each segment's is made; ``edge_on`` (S,)
    marks the tops the camera sees edge-on (:func:`_edge_on`)."""

    scene: Scene
    boxes: Boxes
    movable: np.ndarray
    eye: np.ndarray | None
    edge_on: np.ndarray

    @cached_property
    def view(self) -> View | None:
        """The depth the camera saw, made once for all maps (None: no camera pose)."""
        return None if self.eye is None else View.of(self.scene, self.eye)


def surface_boxes(scene: Scene) -> Boxes:
    """The segments' boxes with each top at :func:`top_height`, the height the maps are
    made against.

    A box's top is its highest point, and a noisy depth camera leaves the odd point a
    couple of centimetres above a desk (at its edges, where depth jumps): against
    that top no cell of the desk is top surface, the map has too few points to be
    made, and the whole box would carry.
    """
    boxes = scene.boxes()
    hi = boxes.hi.copy()
    for i in range(scene.num_segments):
        pts = scene.segment_points(i)
        if len(pts):
            hi[i, 2] = top_height(pts[:, 2])
    return Boxes(boxes.lo, hi)


def top_height(z: np.ndarray) -> float:
    """The highest of the heights ``z`` under which :data:`TOP_COMPANY` of them (at least
    :data:`TOP_COMPANY_MIN`) lie within :data:`TOP_TOLERANCE`, and that share within
    :data:`TOP_WINDOW`; the highest where none is.

    The window alone would do for a desk of thousands of points, but it would lower the
    top of a sparse object (a mesh seen from the side has a point every centimetre or
    so), where the minimum of three decides; the share, a handful of a desk's points,
    is what a few flying pixels spread over the tolerance can reach, and not the window.
    """
    up = np.sort(np.asarray(z, float))
    rank = np.arange(1, len(up) + 1)
    company = rank - np.searchsorted(up, up - TOP_TOLERANCE, side="left")
    close = rank - np.searchsorted(up, up - TOP_WINDOW, side="left")
    share = TOP_COMPANY * len(up)
    enough = np.flatnonzero((company >= max(TOP_COMPANY_MIN, share)) & (close >= share))
    return float(up[enough[-1]] if len(enough) else up[-1])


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


def _hull_cells(pts: np.ndarray, lo: np.ndarray, hi: np.ndarray, cell: float) -> np.ndarray:
    """(G, G) the cells whose whole square lies inside the hull of the points (x, y)."""
    n = _cells_along(lo, hi, cell)
    ij = np.argwhere(np.ones(n, bool))
    inside = np.ones(len(ij), bool)
    hull = convex_hull(pts[:, :2])
    for corner in ((0, 0), (1, 0), (0, 1), (1, 1)):
        inside &= within_hull(lo[:2] + (ij + corner) * cell, hull)
    grid = np.zeros((GRID_MAX, GRID_MAX), bool)
    grid[tuple(ij[inside].T)] = True
    return grid


def _behind_an_edge(
    pts: np.ndarray, lo: np.ndarray, hi: np.ndarray, cell: float, eye: np.ndarray
) -> np.ndarray:
    """(G, G) cells of a top seen edge-on that lie behind its seen edge, from the camera.

    Such a camera sees the top's front edge and nothing behind it; where the
    top is missing in front (an L-shaped desk's front arm, a notch) it sees
    no edge at all, and a cell that no seen edge stands before is no
    surface: on the way from it to the camera no cell holds the top's points.
    """
    n = _cells_along(lo, hi, cell)
    edge = _edge_cells(pts, lo, hi, cell)
    ij = np.argwhere(np.ones(n, bool) & ~edge[: n[0], : n[1]])
    xy = lo[:2] + (ij + 0.5) * cell
    ray = _unit(eye[:2] - xy)
    ones = np.ones((GRID_MAX, GRID_MAX))
    behind = edge.copy()
    behind[tuple(ij.T)] = _first_past(xy, ray, lo, cell, n, ~edge, ones) == 1.0
    return behind


def _seen_under(
    points: np.ndarray,
    pts: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    cell: float,
    eye: np.ndarray,
) -> np.ndarray:
    """(G, G) cells of a top seen edge-on that rays to observed points crossed just under it.

    A camera level with a desk sees through a cut-out the far rim's face, or what lies
    below: its ray passes under the top's height where the top would have stopped it.
    A camera below the top sees the rim's face from under it: its ray rises through
    the top's height on the way.  Between :data:`UNDER_TOP` under the top the ray
    would be inside the top itself, so a cell that :data:`UNDER_RAYS` such rays cross
    holds no top, unless it holds the segment's own points at the top (``pts``).
    ``points`` are the scene's.
    """
    n = _cells_along(lo, hi, cell)
    grid = np.zeros((GRID_MAX, GRID_MAX), bool)
    shallow, deep = hi[2] - UNDER_TOP[0], hi[2] - UNDER_TOP[1]
    seen = pts[pts[:, 2] >= hi[2] - SEEN_TOP]
    p = np.asarray(points, np.float64)
    if eye[2] > hi[2]:
        p = p[p[:, 2] < hi[2] - UNDER_POINT]
    if not len(p) or len(seen) < TOP_SEEN:
        return grid
    rise = p[:, 2] - eye[2]
    p, rise = p[rise != 0.0], rise[rise != 0.0]
    level = np.stack([(shallow - eye[2]) / rise, (deep - eye[2]) / rise])  # along each ray
    start, end = np.clip(level.min(axis=0), 0.0, 1.0), np.clip(level.max(axis=0), 0.0, 1.0)
    p, start, end = p[start < end], start[start < end], end[start < end]
    a = eye[:2] + start[:, None] * (p[:, :2] - eye[:2])
    b = eye[:2] + end[:, None] * (p[:, :2] - eye[:2])
    box_lo, box_hi = lo[:2] - cell, hi[:2] + cell
    near = np.all((np.maximum(a, b) >= box_lo) & (np.minimum(a, b) <= box_hi), axis=1)
    a, b = a[near], b[near]
    if not len(a):
        return grid
    rays = np.zeros(GRID_MAX * GRID_MAX, np.int64)  # per cell, the rays that crossed it
    for part in np.array_split(np.arange(len(a)), -(-len(a) // RAY_CHUNK)):
        span = float(np.max(np.linalg.norm(b[part] - a[part], axis=1)))
        f = np.linspace(0.0, 1.0, min(RAY_STEPS, int(np.ceil(span / (cell / 2))) + 1))
        xy = a[part, None] + f[None, :, None] * (b[part] - a[part])[:, None]  # (R, F, 2)
        rel = xy - lo[:2]
        inside = np.all((rel >= 0) & (rel < n * cell), axis=2)
        ray, _ = np.nonzero(inside)
        ij = np.floor(rel[inside] / cell).astype(int)
        flat = np.unique(ray * GRID_MAX * GRID_MAX + ij[:, 0] * GRID_MAX + ij[:, 1])
        np.add.at(rays, flat % (GRID_MAX * GRID_MAX), 1)
    crossed = np.flatnonzero(rays >= UNDER_RAYS)
    grid[crossed // GRID_MAX, crossed % GRID_MAX] = True
    grid[tuple(_cell_of(seen[:, :2] - lo[:2], cell, n).T)] = False
    return grid


def _edge_cells(pts: np.ndarray, lo: np.ndarray, hi: np.ndarray, cell: float) -> np.ndarray:
    """(G, G) the cells holding the segment's points at its top: a top seen edge-on shows
    there its edge and nothing else."""
    rim = pts[pts[:, 2] >= hi[2] - TOP_TOLERANCE]
    edge = np.zeros((GRID_MAX, GRID_MAX), bool)
    edge[tuple(_cell_of(rim[:, :2] - lo[:2], cell, _cells_along(lo, hi, cell)).T)] = True
    return edge


def _near_the_edge(
    pts: np.ndarray, lo: np.ndarray, hi: np.ndarray, cell: float, top: np.ndarray, eye: np.ndarray
) -> np.ndarray:
    """(G, G) the ``top`` cells whose centre lies within :data:`AIM_REACH` of the centre
    of a cell holding seen edge points, and not in front of it; all of ``top`` where none
    does.

    A seen edge is where the top begins, seen from the camera: the top runs on away
    from the camera behind it.  In front of it may lie the hole whose far rim it is (a
    cut-out in the middle of a desk shows its far rim at the top's height), so a cell
    counts as near an edge only where it lies no nearer the camera, along the way from
    the camera to that edge, than the edge does.
    """
    ij, edge = np.argwhere(top), np.argwhere(_edge_cells(pts, lo, hi, cell))
    if not len(edge) or not len(ij):
        return top
    near = np.zeros(len(ij), bool)
    for chunk in np.array_split(edge, max(1, len(edge) // 256)):
        offset = (ij[:, None] - chunk[None]) * cell  # (C, E, 2) from each edge cell
        away = _unit(lo[:2] + (chunk + 0.5) * cell - eye[:2])  # (E, 2) camera to edge
        behind = np.einsum("ced,ed->ce", offset, away) >= 0.0
        near |= np.any((np.linalg.norm(offset, axis=2) <= AIM_REACH) & behind, axis=1)
    if not near.any():
        return top
    out = np.zeros_like(top)
    out[tuple(ij[near].T)] = True
    return out


def top_elevation(eye: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
    """The camera's elevation (radians) over the box's top, from the top's centre; negative
    for a camera below it."""
    centre = (lo[:2] + hi[:2]) / 2.0
    return float(np.arctan2(eye[2] - hi[2], np.linalg.norm(centre - eye[:2])))


def _edge_on(eye: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
    """Whether the camera sees the box's top at under :data:`MIN_ELEVATION` (or from below).

    A camera level with a desk's top sees its front edge and none of the
    surface behind it: the top's points would say there is no surface, where
    the objects standing on it say there is.
    """
    return top_elevation(eye, lo, hi) < MIN_ELEVATION


def edge_on_tops(scene: Scene, segments: Iterable[int]) -> dict[int, float]:
    """Of ``segments`` (indices), those with points whose top the camera sees edge-on, each
    with the camera's elevation over it (radians); none without the camera's pose.

    Behind such a top's front edge the surface is a guess (the hull of its points), so
    a caller tells the user where a plan rests things on one.
    """
    segments = sorted(set(segments))
    eye = camera_eye(scene)
    if eye is None or not segments:
        return {}
    boxes, counts = surface_boxes(scene), scene.point_counts
    out = {}
    for i in segments:
        elevation = top_elevation(eye, boxes.lo[i], boxes.hi[i])
        if counts[i] and elevation < MIN_ELEVATION:
            out[i] = elevation
    return out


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
    pts: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    i: int,
    cell: float,
    view: View | None,
    on: np.ndarray,
) -> np.ndarray:
    """(G, G) top-surface cells of segment ``i`` from its points, on cells of side ``cell``;
    ``on`` (S,) marks the segments that stand on it (objects, parts resting on its top)."""
    n = _cells_along(lo[i], hi[i], cell)
    ij = _cell_of(pts[:, :2] - lo[i, :2], cell, n)
    highest = np.full((GRID_MAX, GRID_MAX), -np.inf)
    np.maximum.at(highest, (ij[:, 0], ij[:, 1]), pts[:, 2])
    seen = np.isfinite(highest)
    top = highest >= hi[i, 2] - TOP_TOLERANCE
    grid = np.zeros((GRID_MAX, GRID_MAX), bool)
    grid[: n[0], : n[1]] = True
    empty = grid & ~seen
    centres = lo[i, :2] + (np.argwhere(empty) + 0.5) * cell
    if view is None:
        hidden = _near_tall(centres, hi[i, 2], lo, hi, i)
    else:
        spots = np.column_stack([centres, np.full(len(centres), hi[i, 2])])
        enclosed = _enclosed(top)[tuple(np.argwhere(empty).T)]
        beside = ~on
        beside[i] = False
        hidden = view.hides(spots, on)
        if enclosed.any():  # other furniture's depth image only where it could count
            hidden[enclosed] |= view.hides(spots[enclosed], beside)
    if hidden.any():
        hull = convex_hull(pts[:, :2])
        hidden[hidden] = within_hull(centres[hidden], hull)
    if view is not None and hidden.any():
        shade = np.zeros_like(top)
        shade[tuple(np.argwhere(empty)[hidden].T)] = True
        cells = np.argwhere(grid)
        inside = np.zeros_like(top)
        inside[tuple(cells.T)] = within_hull(lo[i, :2] + (cells + 0.5) * cell, hull)
        hidden[hidden] = _surface_goes_on(
            centres[hidden], view.eye, lo[i], cell, n, top, shade, inside
        )
    top[tuple(np.argwhere(empty)[hidden].T)] = True
    gaps = empty & ~top
    between = np.zeros_like(top)
    between[1:-1, :] |= top[:-2, :] & top[2:, :]
    between[:, 1:-1] |= top[:, :-2] & top[:, 2:]
    return top | (gaps & between)


def _surface_goes_on(
    xy: np.ndarray,
    eye: np.ndarray,
    corner: np.ndarray,
    cell: float,
    n: np.ndarray,
    top: np.ndarray,
    shade: np.ndarray,
    inside: np.ndarray,
) -> np.ndarray:
    """(M,) the surface goes on under the hidden cells at ``xy``, by what lies past and
    beside their shadow.

    ``shade`` (G, G) is the shadow (hidden cells), ``inside`` (G, G) the cells
    inside the segment's hull.  Walking away from the camera, the shadow ends
    on seen top (the surface goes on behind what hides it) or on an open cell
    inside the hull: it may hang over a gap, as over the inner corner of an
    L-shaped desk behind a can, which the camera cannot see is empty.  Where
    it runs to an edge instead (past the hull, or into the box's outermost
    cells, which the top covers only in part: a can at a table's back edge),
    nothing past it says more.  Either way what lies on both sides of it,
    across the ray, decides too: an open cell inside the hull on either side
    rules the surface out, seen top or another edge does not.  A low camera's
    shadow over a cut-out ends on the cut-out's far rim, and the hole shows
    beside it.  An open patch of fewer than :data:`OPEN_AREA` cells (with its
    neighbours) is a hole in the shadow, walked through.
    """
    ends = np.where(inside, top.astype(float), np.nan)
    border = np.ones(tuple(n), bool)
    border[1:-1, 1:-1] = False
    ends[: n[0], : n[1]][border & ~top[: n[0], : n[1]]] = np.nan  # a box's edge cells are partial
    gap = (ends == 0.0) & ~shade
    padded = np.pad(gap, 1)
    g = gap.shape
    near = sum(padded[1 + da : 1 + da + g[0], 1 + db : 1 + db + g[1]]
               for da in (-1, 0, 1) for db in (-1, 0, 1))  # fmt: skip
    shade = shade | (gap & (near < OPEN_AREA))  # a hole or two in a shadow is no gap
    ray = _unit(xy - eye[:2])
    lands = _first_past(xy, ray, corner, cell, n, shade, ends)
    across = np.column_stack([-ray[:, 1], ray[:, 0]])
    sides = [_first_past(xy, d, corner, cell, n, shade, ends) for d in (across, -across)]
    flanked = (sides[0] == 0.0) | (sides[1] == 0.0)
    return ((lands == 1.0) | np.isnan(lands)) & ~flanked


def _unit(v: np.ndarray) -> np.ndarray:
    """(M, 2) the rows of ``v`` scaled to length one (zero rows stay zero)."""
    return v / np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-9)


def _first_past(
    xy: np.ndarray,
    ray: np.ndarray,
    corner: np.ndarray,
    cell: float,
    n: np.ndarray,
    shade: np.ndarray,
    ends: np.ndarray,
) -> np.ndarray:
    """(M,) ``ends`` (G, G) at the first cell out of ``shade`` from ``xy`` along ``ray`` (M, 2),
    in half-cell steps; NaN where the walk leaves the grid first."""
    result = np.full(len(xy), np.nan)
    going = np.ones(len(xy), bool)
    for k in range(1, int(np.ceil(2 * np.hypot(*n))) + 2):
        at = np.floor((xy + ray * (k * cell / 2) - corner[:2]) / cell).astype(int)
        out = (at < 0).any(axis=1) | (at >= n).any(axis=1)
        a, b = np.clip(at, 0, n - 1).T
        land = going & ~out & ~shade[a, b]
        result[land] = ends[a[land], b[land]]
        going &= ~out & ~land
        if not going.any():
            break
    return result


def within_hull(xy: np.ndarray, hull: np.ndarray) -> np.ndarray:
    """(N,) ``xy`` lies inside ``hull`` (:func:`convex_hull` of a segment's points), edges
    included; nowhere when the hull has no area.

    A hidden cell continues the surface only within the hull of what was seen
    of the segment: the long shadow that a low camera sees behind an object
    reaches past the far edge of a turned desk, where nothing would carry it.
    """
    if len(xy) == 0 or len(hull) < 3:
        return np.zeros(len(xy), bool)
    return _inside_by(xy, hull) >= -1e-9


def convex_hull(points: np.ndarray) -> np.ndarray:
    """(H, 2) the convex hull of ``points`` counter-clockwise (Andrew's monotone chain).

    Points strictly inside the polygon of the extreme points along
    :data:`HULL_DIRECTIONS` directions are no hull vertices and are dropped
    first (Akl and Toussaint), which leaves the chain a few dozen of a
    segment's thousands; the chain runs on Python floats, not array rows.
    """
    pts = np.asarray(points, np.float64)
    angles = np.linspace(0.0, 2.0 * np.pi, HULL_DIRECTIONS, endpoint=False)
    order = np.argmax(pts @ np.stack([np.cos(angles), np.sin(angles)]), axis=0)
    corners = [int(k) for n, k in enumerate(order) if k != order[n - 1]]  # counter-clockwise
    if len(set(corners)) >= 3:
        pts = pts[_inside_by(pts, pts[corners]) <= 1e-12]  # on or outside the polygon
    pts = np.unique(pts, axis=0)
    if len(pts) < 3:
        return pts

    def turn(o: list[float], a: list[float], b: list[float]) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    def chain(seq: list[list[float]]) -> list[list[float]]:
        out: list[list[float]] = []
        for p in seq:
            while len(out) >= 2 and turn(out[-2], out[-1], p) <= 0:
                out.pop()
            out.append(p)
        return out

    rows = pts.tolist()
    lower, upper = chain(rows), chain(rows[::-1])
    return np.array(lower[:-1] + upper[:-1])


def _inside_by(xy: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """(N,) how far inside the convex ``polygon`` (counter-clockwise) each of ``xy`` lies, as
    the least cross product with its edges: positive inside, zero on an edge."""
    edge = np.roll(polygon, -1, axis=0) - polygon
    rel = xy[:, None, :] - polygon[None]
    return np.min(edge[None, :, 0] * rel[..., 1] - edge[None, :, 1] * rel[..., 0], axis=1)


def _enclosed(seen: np.ndarray) -> np.ndarray:
    """(G, G) cells with seen surface on both sides along their row or along their column.

    Only such a cell that furniture hides continues the surface: behind a wall
    that a board is mounted on, the board's box goes on but the board does not.
    """
    before = [np.logical_or.accumulate(seen, axis=a) for a in (0, 1)]
    after = [np.flip(np.logical_or.accumulate(np.flip(seen, a), axis=a), a) for a in (0, 1)]
    return (before[0] & after[0]) | (before[1] & after[1])


def _cells_along(lo: np.ndarray, hi: np.ndarray, cell: float) -> np.ndarray:
    """(2,) how many cells of side ``cell`` a box's footprint spans along x and y."""
    return np.clip(np.ceil((hi[:2] - lo[:2]) / cell).astype(int), 1, GRID_MAX)


def _cell_of(rel: np.ndarray, cell: float, n: np.ndarray) -> np.ndarray:
    """(N, 2) the cells of points ``rel`` (relative to the box corner) on an n[0] x n[1] grid."""
    return np.clip(np.floor(rel / cell).astype(int), 0, n - 1)


#: (G, G, 8, 2) every cell's corners and side midpoints along :data:`DIRECTIONS`, on a grid
#: of unit cells.
_SQUARES = (
    np.stack(np.meshgrid(np.arange(GRID_MAX), np.arange(GRID_MAX), indexing="ij"), -1)[
        :, :, None, :
    ]
    + DIRECTIONS * 0.5
    + 0.5
)


def _extremes(
    pts: np.ndarray, lo: np.ndarray, hi: np.ndarray, cell: float, top: np.ndarray, out: np.ndarray
) -> None:
    """Fill ``out`` (G, G, 8, 2) with each top cell's near-top points farthest along
    :data:`DIRECTIONS`.

    A top cell without such points (hidden, or a sampling gap) stands for its
    whole square: its corners and side midpoints.  Relative to the box corner;
    cells off the top are left as they are (nothing reads them).
    """
    out[top] = _SQUARES[top] * cell
    rel = pts[pts[:, 2] >= hi[2] - TOP_TOLERANCE, :2] - lo[:2]
    ij = _cell_of(rel, cell, _cells_along(lo, hi, cell))
    keep = top[ij[:, 0], ij[:, 1]]
    rel, ij = rel[keep], ij[keep]
    if not len(rel):
        return
    # By cell (stable), then per cell and direction the last point that reaches farthest.
    flat = ij[:, 0] * GRID_MAX + ij[:, 1]
    order = np.argsort(flat, kind="stable")
    rel, ij, flat = rel[order], ij[order], flat[order]
    first = np.r_[True, flat[1:] != flat[:-1]]
    starts = np.flatnonzero(first)
    reach = rel @ DIRECTIONS.T  # (N, D)
    best = np.maximum.reduceat(reach, starts, axis=0)
    at_best = reach == best[np.cumsum(first) - 1]
    pick = np.maximum.reduceat(np.where(at_best, np.arange(len(rel))[:, None], -1), starts, axis=0)
    cells = ij[starts]
    out[cells[:, 0, None], cells[:, 1, None], np.arange(len(DIRECTIONS))[None]] = rel[pick]


def _near_tall(xy: np.ndarray, z: float, lo: np.ndarray, hi: np.ndarray, i: int) -> np.ndarray:
    """(N,) points (x, y, z) of segment ``i``'s top that another segment may hide, camera unknown.

    Within a segment's height of its box (the shadow of a camera above 45 degrees).
    """
    others = [j for j in range(len(lo)) if j != i and np.isfinite(lo[j, 0])]
    if not len(xy) or not others:
        return np.zeros(len(xy), bool)
    o_lo, o_hi = lo[others], hi[others]
    tall = np.maximum(o_hi[:, 2] - z, 0.0)
    below = o_lo[None, :, :2] - xy[:, None]
    gap = np.maximum(np.maximum(below, xy[:, None] - o_hi[None, :, :2]), 0.0)
    reach = np.linalg.norm(gap, axis=2)
    return np.any((reach <= tall[None]) & (o_hi[None, :, 2] > z), axis=1)


@dataclass(frozen=True)
class View:
    """The observed points as the camera saw them: direction bins and distances.

    A depth image splatted back from the points, so that "is this spot
    hidden" asks what the camera saw in front of it, per segment.  Azimuths
    are taken from the points' mean direction, so no scene straddles the
    angle's wrap.
    """

    eye: np.ndarray  # (3,)
    heading: float  # azimuth of the points' mean direction
    bins: np.ndarray  # (N, 2) azimuth and elevation bins of every point
    distance: np.ndarray  # (N,)
    segment: np.ndarray  # (N,)

    @classmethod
    def of(cls, scene: Scene, eye: np.ndarray) -> View:
        pts = np.asarray(scene.points, np.float64)
        mean = pts.mean(axis=0) - eye if len(pts) else np.array([0.0, 1.0, 0.0])
        heading = float(np.arctan2(mean[1], mean[0]))
        bins, distance = _direction(pts, eye, heading)
        return cls(eye, heading, bins, distance, np.asarray(scene.segment))

    def hides(self, targets: np.ndarray, among: np.ndarray, spread: bool = True) -> np.ndarray:
        """(M,) a segment of ``among`` (S,) has points nearer the camera along each target's ray.

        With ``spread``, points within one bin of the ray count, so the gaps
        between sparse points do not let a hidden spot through.  Without, the
        ray's own bin decides where it holds a point (a spot just past a
        shadow's edge is seen, the surface behind it in view), and its
        neighbours only where it holds none (a thinned segment's gaps).
        """
        others = np.asarray(among, bool)[self.segment]
        if not len(targets) or not others.any():
            return np.zeros(len(targets), bool)
        bins, distance = _direction(targets, self.eye, self.heading)
        src, dist = self.bins[others], self.distance[others]
        lo = np.minimum(src.min(axis=0), bins.min(axis=0)) - 1  # one empty bin on each side
        shape = tuple(np.maximum(src.max(axis=0), bins.max(axis=0)) - lo + 2)
        depth = np.full(shape, np.inf)
        np.minimum.at(depth, tuple((src - lo).T), dist)
        nearest = depth
        for axis in (0, 1):  # the 3x3 minimum, one axis at a time
            shifted = np.minimum(np.roll(nearest, 1, axis), np.roll(nearest, -1, axis))
            nearest = np.minimum(nearest, shifted)
        if not spread:
            nearest = np.where(np.isfinite(depth), depth, nearest)
        a, e = (bins - lo).T
        return nearest[a, e] < distance - OCCLUSION_SLACK


def _direction(pts: np.ndarray, eye: np.ndarray, heading: float) -> tuple[np.ndarray, np.ndarray]:
    """(N, 2) azimuth (from ``heading``) and elevation bins of points seen from ``eye``, and
    their distances."""
    d = pts - eye
    azimuth = np.angle(np.exp(1j * (np.arctan2(d[:, 1], d[:, 0]) - heading)))
    elevation = np.arctan2(d[:, 2], np.hypot(d[:, 0], d[:, 1]))
    bins = np.floor(np.column_stack([azimuth, elevation]) / ANGLE_BIN).astype(np.int64)
    return bins, np.linalg.norm(d, axis=1)
