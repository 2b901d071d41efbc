"""Environment families: shelves, tables, drawer cabinets, as boxes.

Every environment part is one fixed body built from box pieces and is one
segment, so its relation box is exactly the union of its pieces (and the
engine's AABB agrees).  Furniture is axis-aligned on purpose: a yawed shelf
would have a loose AABB, and ``on``/``inside`` labels on loose boxes stop
meaning what a user reads into them.

Each part also carries the :class:`Surface` rectangles where objects may be
set down (a layer's top, a bin's inner floor), with the height that fits
there, so that object placement and skill-target sampling never guess.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from neurosym.sim.errors import FamilyError

FAMILIES: tuple[str, ...] = ("shelf", "table", "drawer")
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


@dataclass(frozen=True)
class Surface:
    """A horizontal rectangle (world xy) at height ``z`` where objects may rest.

    ``max_height`` is the tallest object that fits: below the next shelf layer,
    or low enough that an object in a container has its centre below the rim
    (what ``inside`` asks for).
    """

    lo: tuple[float, float]
    hi: tuple[float, float]
    z: float
    max_height: float
    container: bool = False

    @property
    def area(self) -> float:
        return max(0.0, self.hi[0] - self.lo[0]) * max(0.0, self.hi[1] - self.lo[1])


@dataclass(frozen=True)
class BoxPiece:
    """One box of a part: half extents and centre offset from the part's position."""

    half_extents: Vec3
    offset: Vec3


@dataclass(frozen=True)
class PartSpec:
    """One fixed environment body (one segment)."""

    name: str
    type: str
    position: Vec3
    pieces: tuple[BoxPiece, ...]
    colour: Rgba
    surfaces: tuple[Surface, ...] = ()

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """World AABB of the part, from its pieces (the engine agrees for boxes)."""
        pos = np.asarray(self.position)
        lo = np.min([pos + np.subtract(p.offset, p.half_extents) for p in self.pieces], axis=0)
        hi = np.max([pos + np.add(p.offset, p.half_extents) for p in self.pieces], axis=0)
        return lo, hi


def _f(x: float) -> float:
    return float(round(float(x), 6))


def _v(x: float, y: float, z: float) -> Vec3:
    return (_f(x), _f(y), _f(z))


def _piece(
    lo: tuple[float, float, float], hi: tuple[float, float, float], origin: Vec3
) -> BoxPiece:
    """A piece given by its world corners, stored relative to the part origin."""
    half = [(h - lo_) / 2.0 for lo_, h in zip(lo, hi, strict=True)]
    centre = [(h + lo_) / 2.0 - o for lo_, h, o in zip(lo, hi, origin, strict=True)]
    return BoxPiece(_v(*half), _v(*centre))


def _tint(rng: np.random.Generator, base: tuple[float, float, float]) -> Rgba:
    c = np.clip(np.asarray(base) + rng.uniform(-0.06, 0.06, size=3), 0.0, 1.0)
    return (_f(c[0]), _f(c[1]), _f(c[2]), 1.0)


WOOD = (0.62, 0.45, 0.28)
DARK_WOOD = (0.42, 0.3, 0.2)
GREY = (0.6, 0.6, 0.62)
PLASTIC = (0.3, 0.45, 0.6)


def _centre(
    rng: np.random.Generator, depth: float, front_extra: float = 0.0
) -> tuple[float, float]:
    """Centre (x, y) of an environment of this depth, its front at least MIN_FRONT_Y away."""
    y_lo = max(CENTRE_Y[0], MIN_FRONT_Y + front_extra + depth / 2.0)
    y_hi = max(y_lo, CENTRE_Y[1])
    return float(rng.uniform(*CENTRE_X)), float(rng.uniform(y_lo, y_hi))


def _slab(name: str, type_: str, lo: Vec3, hi: Vec3, colour: Rgba, surfaces=()) -> PartSpec:
    origin = _v(*[(a + b) / 2.0 for a, b in zip(lo, hi, strict=True)])
    return PartSpec(name, type_, origin, (_piece(lo, hi, origin),), colour, tuple(surfaces))


def _top_surface(lo: Vec3, hi: Vec3, max_height: float) -> Surface:
    m = EDGE_MARGIN
    return Surface(
        (_f(lo[0] + m), _f(lo[1] + m)), (_f(hi[0] - m), _f(hi[1] - m)), _f(hi[2]), _f(max_height)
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
    origin = _v((x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2)
    zf = z0 + floor
    pieces = (
        _piece((x0, y0, z0), (x1, y1, zf), origin),
        _piece((x0, y0, zf), (x0 + wall, y1, z1), origin),
        _piece((x1 - wall, y0, zf), (x1, y1, z1), origin),
        _piece((x0 + wall, y0, zf), (x1 - wall, y0 + wall, z1), origin),
        _piece((x0 + wall, y1 - wall, zf), (x1 - wall, y1, z1), origin),
    )
    m = wall + 0.005
    inner = Surface(
        (_f(x0 + m), _f(y0 + m)),
        (_f(x1 - m), _f(y1 - m)),
        _f(zf),
        _f(2.0 * (z1 - zf) - 0.01),
        container=type_ == "container",
    )
    return PartSpec(name, type_, origin, pieces, colour, (inner,))


def shelf(rng: np.random.Generator) -> tuple[PartSpec, ...]:
    """2-3 layers (each a segment) held by a frame of side walls and a back panel."""
    n = int(rng.integers(2, 4))
    width = float(rng.uniform(0.5, 1.0))
    depth = float(rng.uniform(0.25, 0.45))
    gaps = rng.uniform(0.2, 0.35, size=n - 1)
    bottom = float(rng.uniform(0.05, 0.15))
    cx, cy = _centre(rng, depth)
    tops = bottom + np.concatenate([[0.0], np.cumsum(gaps)])
    names = {2: ("shelf_bottom", "shelf_top"), 3: ("shelf_bottom", "shelf_middle", "shelf_top")}[n]
    x0, x1, y0, y1 = cx - width / 2, cx + width / 2, cy - depth / 2, cy + depth / 2
    colour = _tint(rng, WOOD)
    parts = []
    for i, (name, top) in enumerate(zip(names, tops, strict=True)):
        lo, hi = _v(x0, y0, top - BOARD), _v(x1, y1, top)
        room = float(tops[i + 1] - BOARD - top - 0.03) if i + 1 < n else 0.3
        parts.append(_slab(name, "support", lo, hi, colour, [_top_surface(lo, hi, room)]))
    z_top = float(tops[-1])
    origin = _v(cx, cy, z_top / 2)
    frame = (
        _piece((x0 - BOARD, y0, 0.0), (x0, y1, z_top), origin),
        _piece((x1, y0, 0.0), (x1 + BOARD, y1, z_top), origin),
        _piece((x0 - BOARD, y1, 0.0), (x1 + BOARD, y1 + BOARD, z_top), origin),
    )
    parts.append(PartSpec("shelf_frame", "frame", origin, frame, _tint(rng, DARK_WOOD)))
    return tuple(parts)


def _table_body(name: str, lo: Vec3, hi: Vec3, colour: Rgba, room: float) -> PartSpec:
    """A top board on four legs, one body whose box includes the legs."""
    origin = _v((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2)
    leg, inset = 0.04, 0.03
    x0, y0, x1, y1, h = lo[0], lo[1], hi[0], hi[1], hi[2]
    pieces = [_piece((x0, y0, h - 0.03), (x1, y1, h), origin)]
    for lx in (x0 + inset, x1 - inset - leg):
        for ly in (y0 + inset, y1 - inset - leg):
            pieces.append(_piece((lx, ly, 0.0), (lx + leg, ly + leg, h - 0.03), origin))
    return PartSpec(name, "support", origin, tuple(pieces), colour, (_top_surface(lo, hi, room),))


def table(rng: np.random.Generator) -> tuple[PartSpec, ...]:
    """A table (or floor-level platform), a tray or a lower table, and an open bin."""
    platform = bool(rng.random() < 0.3)
    low_table = not platform and bool(rng.random() < 0.5)
    width = float(rng.uniform(0.6, 0.9) if low_table else rng.uniform(0.6, 1.2))
    depth = float(rng.uniform(0.4, 0.7))
    height = float(rng.uniform(0.03, 0.08) if platform else rng.uniform(0.4, 0.8))
    cx, cy = _centre(rng, depth)
    parts: list[PartSpec] = []
    main_name = "platform" if platform else "table"
    low_width = float(rng.uniform(0.4, 0.6))
    low_side = 1.0 if rng.random() < 0.5 else -1.0
    if low_table:
        cx -= low_side * (low_width + 0.05) / 2.0
    x0, x1, y0, y1 = cx - width / 2, cx + width / 2, cy - depth / 2, cy + depth / 2
    lo, hi = _v(x0, y0, 0.0), _v(x1, y1, height)
    if platform:
        parts.append(
            _slab(main_name, "support", lo, hi, _tint(rng, GREY), [_top_surface(lo, hi, 0.3)])
        )
    else:
        parts.append(_table_body(main_name, lo, hi, _tint(rng, WOOD), 0.3))
    # The bin takes one side of the main surface, the tray (if any) the other.
    bin_w, bin_d = float(rng.uniform(0.15, 0.25)), float(rng.uniform(0.15, 0.25))
    bin_h = float(rng.uniform(0.08, 0.14))
    bin_side = 1.0 if rng.random() < 0.5 else -1.0
    if low_table:
        bin_side = -low_side
    bx = (x1 - 0.03 - bin_w) if bin_side > 0 else (x0 + 0.03)
    by = float(rng.uniform(y0 + 0.03, y1 - 0.03 - bin_d))
    parts.append(
        open_box(
            "bin",
            "container",
            _v(bx, by, height),
            _v(bin_w, bin_d, bin_h),
            0.01,
            _tint(rng, PLASTIC),
        )
    )
    if low_table:
        low_h = float(rng.uniform(0.2, height - 0.15))
        lx0 = x1 + 0.05 if low_side > 0 else x0 - 0.05 - low_width
        low_depth = float(rng.uniform(0.35, depth))
        ly0 = cy - low_depth / 2
        lo2, hi2 = _v(lx0, ly0, 0.0), _v(lx0 + low_width, ly0 + low_depth, low_h)
        parts.append(_table_body("low_table", lo2, hi2, _tint(rng, DARK_WOOD), 0.3))
    else:
        # A tray's inner floor must lie above the tray's box centre, or nothing
        # resting in it would count as ``above`` the tray: a thick base, low rim.
        tray_w, tray_d = float(rng.uniform(0.2, 0.3)), float(rng.uniform(0.15, 0.25))
        tray_w = min(tray_w, width - bin_w - 0.12)
        tx = (x0 + 0.03) if bin_side > 0 else (x1 - 0.03 - tray_w)
        ty = float(rng.uniform(y0 + 0.03, y1 - 0.03 - tray_d))
        tray = open_box(
            "tray",
            "support",
            _v(tx, ty, height),
            _v(tray_w, tray_d, 0.025),
            0.015,
            _tint(rng, GREY),
            wall=0.008,
        )
        parts.append(tray)
    return tuple(parts)


def drawer(rng: np.random.Generator) -> tuple[PartSpec, ...]:
    """A cabinet whose top is a support, with 1-2 side-by-side drawers pulled open."""
    n = int(rng.integers(1, 3))
    width = float(rng.uniform(0.5, 0.9))
    depth = float(rng.uniform(0.35, 0.5))
    height = float(rng.uniform(0.3, 0.6))
    drawer_h = float(rng.uniform(0.1, 0.15))
    drawer_d = depth - BOARD - 0.01
    pulls = rng.uniform(0.6, 0.85, size=n) * drawer_d
    cx, cy = _centre(rng, depth, front_extra=float(pulls.max()))
    x0, x1, y0, y1 = cx - width / 2, cx + width / 2, cy - depth / 2, cy + depth / 2
    origin = _v(cx, cy, height / 2)
    slot_top = height - BOARD
    slot_bottom = slot_top - drawer_h - 0.01
    pieces = [
        _piece((x0, y0, height - BOARD), (x1, y1, height), origin),  # top
        _piece((x0, y0, 0.0), (x0 + BOARD, y1, height - BOARD), origin),  # sides
        _piece((x1 - BOARD, y0, 0.0), (x1, y1, height - BOARD), origin),
        _piece((x0 + BOARD, y1 - BOARD, 0.0), (x1 - BOARD, y1, height - BOARD), origin),  # back
        # closed front below the drawer row, and the shelf the drawers run on
        _piece((x0 + BOARD, y0, 0.0), (x1 - BOARD, y0 + BOARD, slot_bottom), origin),
        _piece(
            (x0 + BOARD, y0 + BOARD, slot_bottom - BOARD),
            (x1 - BOARD, y1 - BOARD, slot_bottom),
            origin,
        ),
    ]
    inner_w = width - 2 * BOARD
    slot_w = (inner_w - BOARD * (n - 1)) / n
    if n == 2:
        mid = x0 + BOARD + slot_w
        pieces.append(_piece((mid, y0, slot_bottom), (mid + BOARD, y1 - BOARD, slot_top), origin))
    top_lo, top_hi = _v(x0, y0, 0.0), _v(x1, y1, height)
    cabinet = PartSpec(
        "cabinet",
        "support",
        origin,
        tuple(pieces),
        _tint(rng, WOOD),
        (_top_surface(top_lo, top_hi, 0.3),),
    )
    parts = [cabinet]
    names = ("drawer",) if n == 1 else ("drawer_left", "drawer_right")
    colour = _tint(rng, DARK_WOOD)
    for i, name in enumerate(names):
        dx0 = x0 + BOARD + i * (slot_w + BOARD) + 0.005
        dw = slot_w - 0.01
        dy0 = y0 + 0.005 - float(pulls[i])
        box = open_box(
            name,
            "container",
            _v(dx0, dy0, slot_bottom + 0.002),
            _v(dw, drawer_d, drawer_h),
            0.012,
            colour,
            wall=0.012,
        )
        # Only the part pulled out of the cabinet is open from above.
        inner = box.surfaces[0]
        exposed = Surface(
            inner.lo,
            (inner.hi[0], _f(min(inner.hi[1], y0 - EDGE_MARGIN))),
            inner.z,
            inner.max_height,
            True,
        )
        parts.append(PartSpec(box.name, box.type, box.position, box.pieces, box.colour, (exposed,)))
    return tuple(parts)


_BUILDERS = {"shelf": shelf, "table": table, "drawer": drawer}


def sample_furniture(family: str, rng: np.random.Generator) -> tuple[PartSpec, ...]:
    """The parts of one randomised environment of ``family``."""
    if family not in _BUILDERS:
        raise FamilyError(
            f"unknown environment family {family!r}; the simulator builds {', '.join(FAMILIES)}."
        )
    return _BUILDERS[family](rng)
