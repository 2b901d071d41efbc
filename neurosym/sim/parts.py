"""Environment parts as records: box pieces, components, surfaces, a pose in yaw.

A part is one fixed body and one segment.  Its geometry is a set of box
*pieces*, axis-aligned in the part's own frame; the part stands at
``position`` turned by ``yaw`` about the vertical.  Its pieces are grouped in
*components*, each the hull (box) of some pieces, which is how relations see a
part that is not a box (``neurosym.sim.labels``): an open box's floor and
walls are one component, because what lies in the box is in it, while the two
arms of an L-shaped top are two, because the notch between them is not part
of the top.  A part that names no components is one component: the hull of
all its pieces, which is what the three original families are.

Each part also carries the :class:`Surface` rectangles where objects may be
set down (a layer's top, a bin's inner floor), with the height that fits
there, so that object placement and skill-target sampling never guess.
Nothing here touches the engine.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

#: Board thickness of shelf layers, table tops, cabinet panels (metres).
BOARD = 0.02
#: Wall thickness of bins, trays and drawers (metres).
WALL = 0.01
#: Margin kept between a surface's usable rectangle and its edges or walls (metres).
EDGE_MARGIN = 0.02
#: Nearest the front of any furniture may come to the robot at the origin (metres, y).
MIN_FRONT_Y = 0.15
#: Range of an environment's centre in y (metres): "0.3-0.9 m in front of the robot".
CENTRE_Y = (0.3, 0.9)
#: Range of an environment's centre in x (metres).
CENTRE_X = (-0.15, 0.15)

Vec3 = tuple[float, float, float]
Rgba = tuple[float, float, float, float]


def rotation(yaw: float) -> np.ndarray:
    """2x2 rotation by ``yaw`` radians (counter-clockwise seen from above)."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


@dataclass(frozen=True)
class Surface:
    """A horizontal rectangle at height ``z`` where objects may rest.

    ``lo`` and ``hi`` are corners in the frame turned by ``yaw`` about the
    world's vertical axis (``R(-yaw) @ xy``), so that the surface of a turned
    part is still a rectangle; with ``yaw`` 0 they are world xy.
    ``max_height`` is the tallest object that fits: below the next shelf
    layer, or low enough that an object in a container has its centre below
    the rim (what ``inside`` asks for).
    """

    lo: tuple[float, float]
    hi: tuple[float, float]
    z: float
    max_height: float
    container: bool = False
    yaw: float = 0.0

    @property
    def area(self) -> float:
        return max(0.0, self.hi[0] - self.lo[0]) * max(0.0, self.hi[1] - self.lo[1])

    def to_world(self, u: float, v: float) -> tuple[float, float]:
        """World (x, y) of the point (u, v) given in the surface's frame."""
        x, y = rotation(self.yaw) @ (u, v)
        return float(x), float(y)

    def reach(self, half_xy: np.ndarray) -> np.ndarray:
        """Half extents, in the surface's frame, of a world-axis box with ``half_xy``."""
        return np.abs(rotation(-self.yaw)) @ np.asarray(half_xy, float)[:2]


@dataclass(frozen=True)
class BoxPiece:
    """One box of a part: half extents and centre offset from the part's position."""

    half_extents: Vec3
    offset: Vec3


@dataclass(frozen=True)
class Rect:
    """A component's hull: an upright box turned by ``yaw``, as relations see it."""

    centre: np.ndarray  # (2,) world xy
    half: np.ndarray  # (2,) half extents along the turned axes
    yaw: float
    z_lo: float
    z_hi: float

    def corners(self) -> np.ndarray:
        """(4, 2) world xy corners of the footprint."""
        signs = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float)
        return self.centre + (signs * self.half) @ rotation(self.yaw).T


@dataclass(frozen=True)
class PartSpec:
    """One fixed environment body (one segment).

    ``components`` lists groups of piece indices, each one hull (module
    docstring); empty means a single component of all pieces.
    """

    name: str
    type: str
    position: Vec3
    pieces: tuple[BoxPiece, ...]
    colour: Rgba
    surfaces: tuple[Surface, ...] = ()
    yaw: float = 0.0
    components: tuple[tuple[int, ...], ...] = ()

    def _corners(self, indices: tuple[int, ...] | range) -> np.ndarray:
        """(8 n, 3) world corners of the given pieces."""
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        local = np.concatenate(
            [
                np.asarray(self.pieces[i].offset) + signs * self.pieces[i].half_extents
                for i in indices
            ]
        )
        xy = local[:, :2] @ rotation(self.yaw).T
        return np.column_stack([xy, local[:, 2]]) + np.asarray(self.position)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Exact world AABB of the part, from its (turned) pieces."""
        corners = self._corners(range(len(self.pieces)))
        return corners.min(axis=0), corners.max(axis=0)

    def piece_bounds(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Exact world AABB of each (turned) piece: a carcass's top apart from its sides."""
        out = []
        for i in range(len(self.pieces)):
            corners = self._corners((i,))
            out.append((corners.min(axis=0), corners.max(axis=0)))
        return out

    def groups(self) -> tuple[tuple[int, ...], ...]:
        return self.components or (tuple(range(len(self.pieces))),)

    def rects(self) -> list[Rect]:
        """The hull of each component, in the part's turned frame."""
        out = []
        for group in self.groups():
            lo = np.min(
                [np.subtract(self.pieces[i].offset, self.pieces[i].half_extents) for i in group],
                axis=0,
            )
            hi = np.max(
                [np.add(self.pieces[i].offset, self.pieces[i].half_extents) for i in group], axis=0
            )
            centre = np.asarray(self.position[:2]) + rotation(self.yaw) @ ((lo[:2] + hi[:2]) / 2)
            z0 = self.position[2]
            out.append(Rect(centre, (hi[:2] - lo[:2]) / 2, self.yaw, z0 + lo[2], z0 + hi[2]))
        return out

    @property
    def plain(self) -> bool:
        """One axis-aligned component: its box is all relations need."""
        return self.yaw == 0.0 and len(self.groups()) == 1


def posed(parts: tuple[PartSpec, ...], x: float, y: float, yaw: float) -> tuple[PartSpec, ...]:
    """Parts built around the origin, moved to (x, y) and turned by ``yaw``, all as one."""
    turn = rotation(yaw)
    shift = np.array([x, y])
    back = rotation(-yaw) @ shift  # the shift in the turned frame of the surfaces
    out = []
    for part in parts:
        xy = turn @ np.asarray(part.position[:2]) + shift
        surfaces = tuple(
            replace(
                s,
                lo=(rounded(s.lo[0] + back[0]), rounded(s.lo[1] + back[1])),
                hi=(rounded(s.hi[0] + back[0]), rounded(s.hi[1] + back[1])),
                yaw=rounded(yaw),
            )
            for s in part.surfaces
        )
        position = vec(xy[0], xy[1], part.position[2])
        out.append(replace(part, position=position, surfaces=surfaces, yaw=rounded(yaw)))
    return tuple(out)


def rounded(x: float) -> float:
    """Coordinates are kept to the micrometre, so that records print short and compare equal."""
    return float(round(float(x), 6))


def vec(x: float, y: float, z: float) -> Vec3:
    return (rounded(x), rounded(y), rounded(z))


def piece(lo: tuple[float, float, float], hi: tuple[float, float, float], origin: Vec3) -> BoxPiece:
    """A piece given by its corners (in the part's frame), stored relative to the part origin."""
    half = [(h - lo_) / 2.0 for lo_, h in zip(lo, hi, strict=True)]
    centre = [(h + lo_) / 2.0 - o for lo_, h, o in zip(lo, hi, origin, strict=True)]
    return BoxPiece(vec(*half), vec(*centre))


def tint(rng: np.random.Generator, base: tuple[float, float, float]) -> Rgba:
    c = np.clip(np.asarray(base) + rng.uniform(-0.06, 0.06, size=3), 0.0, 1.0)
    return (rounded(c[0]), rounded(c[1]), rounded(c[2]), 1.0)


WOOD = (0.62, 0.45, 0.28)
DARK_WOOD = (0.42, 0.3, 0.2)
GREY = (0.6, 0.6, 0.62)
PLASTIC = (0.3, 0.45, 0.6)


def slab(name: str, type_: str, lo: Vec3, hi: Vec3, colour: Rgba, surfaces=()) -> PartSpec:
    origin = vec(*[(a + b) / 2.0 for a, b in zip(lo, hi, strict=True)])
    return PartSpec(name, type_, origin, (piece(lo, hi, origin),), colour, tuple(surfaces))


def top_surface(lo: Vec3, hi: Vec3, max_height: float) -> Surface:
    m = EDGE_MARGIN
    return Surface(
        (rounded(lo[0] + m), rounded(lo[1] + m)),
        (rounded(hi[0] - m), rounded(hi[1] - m)),
        rounded(hi[2]),
        rounded(max_height),
    )


def open_box(
    name: str,
    type_: str,
    lo: Vec3,
    size: Vec3,
    floor: float,
    colour: Rgba,
    wall: float = WALL,
) -> PartSpec:
    """A box open at the top (bin, tray, drawer): floor plus four walls, one body.

    Its surface is the inner floor; objects taller than twice the inner wall
    height would have their centre above the rim and not be ``inside``.
    """
    x0, y0, z0 = lo
    x1, y1, z1 = x0 + size[0], y0 + size[1], z0 + size[2]
    origin = vec((x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2)
    zf = z0 + floor
    pieces = (
        piece((x0, y0, z0), (x1, y1, zf), origin),
        piece((x0, y0, zf), (x0 + wall, y1, z1), origin),
        piece((x1 - wall, y0, zf), (x1, y1, z1), origin),
        piece((x0 + wall, y0, zf), (x1 - wall, y0 + wall, z1), origin),
        piece((x0 + wall, y1 - wall, zf), (x1 - wall, y1, z1), origin),
    )
    m = wall + 0.005
    inner = Surface(
        (rounded(x0 + m), rounded(y0 + m)),
        (rounded(x1 - m), rounded(y1 - m)),
        rounded(zf),
        rounded(2.0 * (z1 - zf) - 0.01),
        container=type_ == "container",
    )
    return PartSpec(name, type_, origin, pieces, colour, (inner,))
