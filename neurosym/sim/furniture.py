"""Environment families: the three original ones, and the registry of every family.

The original families (``shelf``, ``table``, ``drawer``) are axis-aligned
and every part of them is one component (``neurosym.sim.parts``), so their
relation boxes are exactly the union of their pieces; the first shipped model was
trained on them and their names and numbers are kept as they were.  The
procedural families (``neurosym.sim.procedural``) compose furniture from
parts, turn it, and randomise how finely it is segmented.

:data:`FAMILY_SPECS` is the registry (name -> :class:`FamilySpec`) that
``neurosym collect --env``, ``neurosym tasks --env`` and a held-out family
choose from; :data:`FAMILIES` lists its names, the original three first, so
that a dataset's environment indices keep meaning what they meant.

Segment names follow one scheme (docs/furniture.md): the originals keep
theirs (``shelf_bottom``, ``shelf_middle``, ``shelf_top``, ``shelf_frame``;
``table``, ``platform``, ``low_table``, ``tray``, ``bin``; ``cabinet``,
``drawer``, ``drawer_left``, ``drawer_right``); procedural parts are named
``<furniture>_<part>[_<index>]``, e.g. ``shelf_layer_0`` (layers counted
from the bottom), ``shelf_side_left``, ``cabinet_drawer_1`` (from the
bottom), ``desk_top``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from neurosym.sim import procedural
from neurosym.sim.errors import FamilyError
from neurosym.sim.parts import (  # noqa: F401  (BoxPiece, Surface, WALL, EDGE_MARGIN: re-exported)
    BOARD,
    CENTRE_X,
    CENTRE_Y,
    DARK_WOOD,
    EDGE_MARGIN,
    GREY,
    MIN_FRONT_Y,
    PLASTIC,
    WALL,
    WOOD,
    BoxPiece,
    PartSpec,
    Rgba,
    Surface,
    Vec3,
    open_box,
    piece,
    rounded,
    slab,
    tint,
    top_surface,
    vec,
)


def _centre(
    rng: np.random.Generator, depth: float, front_extra: float = 0.0
) -> tuple[float, float]:
    """Centre (x, y) of an environment of this depth, its front at least MIN_FRONT_Y away."""
    y_lo = max(CENTRE_Y[0], MIN_FRONT_Y + front_extra + depth / 2.0)
    y_hi = max(y_lo, CENTRE_Y[1])
    return float(rng.uniform(*CENTRE_X)), float(rng.uniform(y_lo, y_hi))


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
    colour = tint(rng, WOOD)
    parts = []
    for i, (name, top) in enumerate(zip(names, tops, strict=True)):
        lo, hi = vec(x0, y0, top - BOARD), vec(x1, y1, top)
        room = float(tops[i + 1] - BOARD - top - 0.03) if i + 1 < n else 0.3
        parts.append(slab(name, "support", lo, hi, colour, [top_surface(lo, hi, room)]))
    z_top = float(tops[-1])
    origin = vec(cx, cy, z_top / 2)
    frame = (
        piece((x0 - BOARD, y0, 0.0), (x0, y1, z_top), origin),
        piece((x1, y0, 0.0), (x1 + BOARD, y1, z_top), origin),
        piece((x0 - BOARD, y1, 0.0), (x1 + BOARD, y1 + BOARD, z_top), origin),
    )
    parts.append(PartSpec("shelf_frame", "frame", origin, frame, tint(rng, DARK_WOOD)))
    return tuple(parts)


def _table_body(name: str, lo: Vec3, hi: Vec3, colour: Rgba, room: float) -> PartSpec:
    """A top board on four legs, one body whose box includes the legs."""
    origin = vec((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2)
    leg, inset = 0.04, 0.03
    x0, y0, x1, y1, h = lo[0], lo[1], hi[0], hi[1], hi[2]
    pieces = [piece((x0, y0, h - 0.03), (x1, y1, h), origin)]
    for lx in (x0 + inset, x1 - inset - leg):
        for ly in (y0 + inset, y1 - inset - leg):
            pieces.append(piece((lx, ly, 0.0), (lx + leg, ly + leg, h - 0.03), origin))
    return PartSpec(name, "support", origin, tuple(pieces), colour, (top_surface(lo, hi, room),))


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
    lo, hi = vec(x0, y0, 0.0), vec(x1, y1, height)
    if platform:
        parts.append(
            slab(main_name, "support", lo, hi, tint(rng, GREY), [top_surface(lo, hi, 0.3)])
        )
    else:
        parts.append(_table_body(main_name, lo, hi, tint(rng, WOOD), 0.3))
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
            vec(bx, by, height),
            vec(bin_w, bin_d, bin_h),
            0.01,
            tint(rng, PLASTIC),
        )
    )
    if low_table:
        low_h = float(rng.uniform(0.2, height - 0.15))
        lx0 = x1 + 0.05 if low_side > 0 else x0 - 0.05 - low_width
        low_depth = float(rng.uniform(0.35, depth))
        ly0 = cy - low_depth / 2
        lo2, hi2 = vec(lx0, ly0, 0.0), vec(lx0 + low_width, ly0 + low_depth, low_h)
        parts.append(_table_body("low_table", lo2, hi2, tint(rng, DARK_WOOD), 0.3))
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
            vec(tx, ty, height),
            vec(tray_w, tray_d, 0.025),
            0.015,
            tint(rng, GREY),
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
    origin = vec(cx, cy, height / 2)
    slot_top = height - BOARD
    slot_bottom = slot_top - drawer_h - 0.01
    pieces = [
        piece((x0, y0, height - BOARD), (x1, y1, height), origin),  # top
        piece((x0, y0, 0.0), (x0 + BOARD, y1, height - BOARD), origin),  # sides
        piece((x1 - BOARD, y0, 0.0), (x1, y1, height - BOARD), origin),
        piece((x0 + BOARD, y1 - BOARD, 0.0), (x1 - BOARD, y1, height - BOARD), origin),  # back
        # closed front below the drawer row, and the shelf the drawers run on
        piece((x0 + BOARD, y0, 0.0), (x1 - BOARD, y0 + BOARD, slot_bottom), origin),
        piece(
            (x0 + BOARD, y0 + BOARD, slot_bottom - BOARD),
            (x1 - BOARD, y1 - BOARD, slot_bottom),
            origin,
        ),
    ]
    inner_w = width - 2 * BOARD
    slot_w = (inner_w - BOARD * (n - 1)) / n
    if n == 2:
        mid = x0 + BOARD + slot_w
        pieces.append(piece((mid, y0, slot_bottom), (mid + BOARD, y1 - BOARD, slot_top), origin))
    top_lo, top_hi = vec(x0, y0, 0.0), vec(x1, y1, height)
    cabinet = PartSpec(
        "cabinet",
        "support",
        origin,
        tuple(pieces),
        tint(rng, WOOD),
        (top_surface(top_lo, top_hi, 0.3),),
    )
    parts = [cabinet]
    names = ("drawer",) if n == 1 else ("drawer_left", "drawer_right")
    colour = tint(rng, DARK_WOOD)
    for i, name in enumerate(names):
        dx0 = x0 + BOARD + i * (slot_w + BOARD) + 0.005
        dw = slot_w - 0.01
        dy0 = y0 + 0.005 - float(pulls[i])
        box = open_box(
            name,
            "container",
            vec(dx0, dy0, slot_bottom + 0.002),
            vec(dw, drawer_d, drawer_h),
            0.012,
            colour,
            wall=0.012,
        )
        # Only the part pulled out of the cabinet is open from above.
        inner = box.surfaces[0]
        exposed = Surface(
            inner.lo,
            (inner.hi[0], rounded(min(inner.hi[1], y0 - EDGE_MARGIN))),
            inner.z,
            inner.max_height,
            True,
        )
        parts.append(PartSpec(box.name, box.type, box.position, box.pieces, box.colour, (exposed,)))
    return tuple(parts)


Builder = Callable[[np.random.Generator], tuple[PartSpec, ...]]


@dataclass(frozen=True)
class FamilySpec:
    """One environment family: its name, how it draws a piece of furniture, and what it is.

    ``procedural`` families turn their furniture and randomise its
    segmentation; ``segments`` bounds the environment segments it makes, so
    that a collector can pad episodes (objects come on top).
    """

    name: str
    build: Builder
    summary: str
    procedural: bool
    segments: int


FAMILY_SPECS: dict[str, FamilySpec] = {
    spec.name: spec
    for spec in (
        FamilySpec("shelf", shelf, "2-3 layers in one frame segment", False, 4),
        FamilySpec("table", table, "a table or platform, a bin, a tray or lower table", False, 3),
        FamilySpec("drawer", drawer, "a cabinet with 1-2 open drawers", False, 3),
        *(
            FamilySpec(name, build, summary, True, segments)
            for name, (build, summary, segments) in procedural.BUILDERS.items()
        ),
    )
}
#: Every family's name, the original three first (dataset environment indices).
FAMILIES: tuple[str, ...] = tuple(FAMILY_SPECS)
#: The families the first shipped model was trained on.
ORIGINAL_FAMILIES: tuple[str, ...] = ("shelf", "table", "drawer")


def sample_furniture(family: str, rng: np.random.Generator) -> tuple[PartSpec, ...]:
    """The parts of one randomised environment of ``family``."""
    if family not in FAMILY_SPECS:
        raise FamilyError(
            f"unknown environment family {family!r}; the simulator builds {', '.join(FAMILIES)}."
        )
    return FAMILY_SPECS[family].build(rng)
