"""Procedural furniture: families composed from parts, drawn per scene, turned, variously segmented.

Each builder draws its parameters from the scene's numpy generator, builds
the furniture around the origin (front toward the robot, -y), and
:func:`_stand` turns it by up to YAW_DEG and sets it down within reach, its
front at least MIN_FRONT_Y from the robot.  How finely furniture is cut into
segments is drawn too, as a tracker may report a shelf's walls as one frame
or as three segments.

Names follow ``<furniture>_<part>[_<index>]`` (docs/furniture.md), indices
counted from the bottom: ``shelf_layer_0``, ``shelf_frame`` or
``shelf_side_left`` / ``shelf_side_right`` / ``shelf_back``;
``cabinet_body``, ``cabinet_drawer_0``; ``table_top``, ``table_tray_0``,
``table_bin_0``, ``table_crate_0``, ``table_basin``; ``desk_top``, ``desk_basin``;
``stack_board_0``; ``wall_panel``, ``wall_board_0``.

Solid parts (boards, legs) have one component per piece, open boxes one
component for all their pieces (``neurosym.sim.parts``), so that relations
see an L-shaped top as its two arms and a bin as the box it is.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from neurosym.sim.parts import (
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
    PartSpec,
    Rgba,
    Surface,
    open_box,
    piece,
    posed,
    rotation,
    rounded,
    tint,
    vec,
)

#: Furniture is turned by up to this much (degrees) about the vertical.
YAW_DEG = 30.0
#: Farthest any furniture reaches from the robot's centre line (metres, |x|), the
#: pick-and-place bounds of domains/tabletop.pddl less a margin.
REACH_X = 0.58
#: Farthest any furniture reaches from the robot (metres, y).
REACH_Y = 1.25
#: Room above a top surface with nothing over it (metres).
OPEN_ROOM = 0.3
#: Legs and posts (metres, square section).
LEG = 0.04
#: Share of tables whose top has a basin sunk into it.
BASIN_SHARE = 0.3

Box = tuple[tuple[float, float, float], tuple[float, float, float]]


def _solid(
    name: str, type_: str, boxes: list[Box], colour: Rgba, surfaces: tuple[Surface, ...] = ()
) -> PartSpec:
    """A part of solid boxes, one component each, its origin at the centre of their hull."""
    lo = np.min([b[0] for b in boxes], axis=0)
    hi = np.max([b[1] for b in boxes], axis=0)
    origin = vec(*((lo + hi) / 2))
    pieces = tuple(piece(a, b, origin) for a, b in boxes)
    groups = tuple((i,) for i in range(len(pieces))) if len(pieces) > 1 else ()
    return PartSpec(name, type_, origin, pieces, colour, surfaces, components=groups)


def _surface(lo: tuple[float, float], hi: tuple[float, float], z: float, room: float) -> Surface:
    m = EDGE_MARGIN
    return Surface(
        (rounded(lo[0] + m), rounded(lo[1] + m)),
        (rounded(hi[0] - m), rounded(hi[1] - m)),
        rounded(z),
        rounded(room),
    )


def _stand(rng: np.random.Generator, parts: list[PartSpec]) -> tuple[PartSpec, ...]:
    """Turn the furniture by a random yaw and set it down in front of the robot, within reach."""
    yaw = math.radians(float(rng.uniform(-YAW_DEG, YAW_DEG)))
    corners = np.concatenate([np.array(p_.bounds())[:, :2] for p_ in parts])
    box = np.array([[x, y] for x in corners[:, 0] for y in corners[:, 1]])
    turned = box @ rotation(yaw).T
    lo, hi = turned.min(axis=0), turned.max(axis=0)
    x_lo = max(CENTRE_X[0], -REACH_X - lo[0])
    x_hi = max(x_lo, min(CENTRE_X[1], REACH_X - hi[0]))
    y_lo = max(CENTRE_Y[0], MIN_FRONT_Y - lo[1])
    y_hi = max(y_lo, min(CENTRE_Y[1], REACH_Y - hi[1]))
    return posed(tuple(parts), float(rng.uniform(x_lo, x_hi)), float(rng.uniform(y_lo, y_hi)), yaw)


# -- shelves ----------------------------------------------------------------


def shelf(rng: np.random.Generator) -> tuple[PartSpec, ...]:
    """2-4 layers of random spacing and depth; walls as one frame, as separate segments, or none.

    With no walls the layers hang as if fixed to a room wall the camera does
    not segment.  Four layers with separate walls leave out the back, so that
    no more than six segments are furniture.
    """
    n = int(rng.integers(2, 5))
    width = float(rng.uniform(0.45, 0.8))
    depth = float(rng.uniform(0.25, 0.42))
    gaps = rng.uniform(0.18, 0.3, size=n - 1)
    tops = float(rng.uniform(0.04, 0.15)) + np.concatenate([[0.0], np.cumsum(gaps)])
    walls = str(rng.choice(["frame", "separate", "absent"]))
    thick = rng.uniform(0.015, 0.03, size=n)
    depths = depth * rng.uniform(0.65, 1.0, size=n)
    x0, x1, y1 = -width / 2, width / 2, depth / 2
    colour = tint(rng, WOOD)
    parts = []
    for i in range(n):
        lo, hi = (x0, y1 - depths[i], tops[i] - thick[i]), (x1, y1, tops[i])
        room = float(tops[i + 1] - thick[i + 1] - tops[i] - 0.03) if i + 1 < n else OPEN_ROOM
        surface = _surface(lo[:2], hi[:2], hi[2], room)
        parts.append(_solid(f"shelf_layer_{i}", "support", [(lo, hi)], colour, (surface,)))
    z_top = float(tops[-1]) + float(rng.uniform(0.0, 0.1))
    sides = {
        "shelf_side_left": ((x0 - BOARD, -y1, 0.0), (x0, y1, z_top)),
        "shelf_side_right": ((x1, -y1, 0.0), (x1 + BOARD, y1, z_top)),
        "shelf_back": ((x0 - BOARD, y1, 0.0), (x1 + BOARD, y1 + BOARD, z_top)),
    }
    frame_colour = tint(rng, DARK_WOOD)
    if walls == "frame":
        parts.append(_solid("shelf_frame", "frame", list(sides.values()), frame_colour))
    elif walls == "separate":
        keep = list(sides) if n < 4 else ["shelf_side_left", "shelf_side_right"]
        parts += [_solid(k, "frame", [sides[k]], frame_colour) for k in keep]
    return _stand(rng, parts)


# -- cabinets and dressers --------------------------------------------------


def cabinet(rng: np.random.Generator) -> tuple[PartSpec, ...]:
    """A carcass with 1-3 drawers in rows at random heights, of random widths, pulled open.

    Lower drawers are pulled out further, so that part of each lies in the
    open, in front of the drawer above it; only that part takes objects.
    """
    n = int(rng.integers(1, 4))
    width = float(rng.uniform(0.45, 0.8))
    depth = float(rng.uniform(0.35, 0.5))
    heights = rng.uniform(0.08, 0.13, size=n)
    spacing = rng.uniform(0.03, 0.08, size=n)
    base = float(rng.uniform(0.03, 0.1))
    height = base + float(np.sum(heights + spacing)) + float(rng.uniform(0.0, 0.15)) + BOARD
    x0, x1, y0, y1 = -width / 2, width / 2, -depth / 2, depth / 2
    inner = width - 2 * BOARD
    pulls = np.sort(rng.uniform(0.35, 0.8, size=n))[::-1] * depth  # bottom row furthest out
    boxes = [
        ((x0, y0, height - BOARD), (x1, y1, height)),
        ((x0, y0, 0.0), (x0 + BOARD, y1, height - BOARD)),
        ((x1 - BOARD, y0, 0.0), (x1, y1, height - BOARD)),
        ((x0 + BOARD, y1 - BOARD, 0.0), (x1 - BOARD, y1, height - BOARD)),
    ]
    colour, drawer_colour = tint(rng, WOOD), tint(rng, DARK_WOOD)
    drawers: list[PartSpec] = []
    z = base
    rows = []
    for i in range(n):
        boxes.append(((x0 + BOARD, y0, z - BOARD), (x1 - BOARD, y1 - BOARD, z)))  # runner board
        slot_top = z + heights[i] + 0.01
        dw = inner * float(rng.uniform(0.55, 1.0)) - 0.01
        dx0 = x0 + BOARD + 0.005 + float(rng.uniform(0.0, inner - 0.01 - dw))
        rows.append((z, slot_top, dx0, dw))
        z = slot_top + spacing[i]
    # Closed fronts between the drawer rows, from the floor to the carcass top.
    lows = [0.0] + [r[1] for r in rows]
    highs = [r[0] - BOARD for r in rows] + [height - BOARD]
    for lo_z, hi_z in zip(lows, highs, strict=True):
        if hi_z - lo_z > 0.005:
            boxes.append(((x0 + BOARD, y0, lo_z), (x1 - BOARD, y0 + BOARD, hi_z)))
    drawer_d = depth - BOARD - 0.01
    for i, (zb, slot_top, dx0, dw) in enumerate(rows):
        front = y0 + 0.005 - float(pulls[i])
        box = open_box(
            f"cabinet_drawer_{i}",
            "container",
            vec(dx0, front, zb + 0.002),
            vec(dw, drawer_d, slot_top - zb - 0.012),
            0.012,
            drawer_colour,
            wall=0.012,
        )
        # Open from above: in front of the carcass and of any drawer over this one.
        cover = y0
        for j in range(i + 1, n):
            if rows[j][2] < dx0 + dw and dx0 < rows[j][2] + rows[j][3]:
                cover = min(cover, y0 + 0.005 - float(pulls[j]))
        s = box.surfaces[0]
        hi_y = rounded(min(s.hi[1], cover - EDGE_MARGIN))
        surfaces = (
            (Surface(s.lo, (s.hi[0], hi_y), s.z, s.max_height, True),)
            if hi_y - s.lo[1] > 0.06
            else ()
        )
        drawers.append(PartSpec(box.name, box.type, box.position, box.pieces, box.colour, surfaces))
    top = _surface((x0, y0), (x1, y1), height, OPEN_ROOM)
    body = _solid("cabinet_body", "support", boxes, colour, (top,))
    return _stand(rng, [body, *drawers])


# -- tables with trays, bins and crates -------------------------------------


def _leg(corner: tuple[float, float], toward: tuple[float, float], z: float) -> Box:
    """A square leg up to ``z``, its outer corner at ``corner``, reaching toward ``toward``."""
    x, y = corner
    ax, bx = sorted((x, x + math.copysign(LEG, toward[0] - x)))
    ay, by = sorted((y, y + math.copysign(LEG, toward[1] - y)))
    return ((ax, ay, 0.0), (bx, by, z))


def table(rng: np.random.Generator) -> tuple[PartSpec, ...]:
    """A table of random size carrying 1-3 trays, bins and crates of random size and wall height.

    Some tables have a basin sunk into the top, rim flush (``table_basin``).
    """
    width = float(rng.uniform(0.6, 1.0))
    depth = float(rng.uniform(0.4, 0.7))
    height = float(rng.uniform(0.35, 0.8))
    thick = float(rng.uniform(0.02, 0.04))
    x0, x1, y0, y1 = -width / 2, width / 2, -depth / 2, depth / 2
    corners = [
        (x0 + 0.03, y0 + 0.03),
        (x1 - 0.03, y0 + 0.03),
        (x1 - 0.03, y1 - 0.03),
        (x0 + 0.03, y1 - 0.03),
    ]
    legs = [_leg(c, (0.0, 0.0), height - thick) for c in corners]
    items: list[PartSpec] = []
    placed: list[tuple[float, float, float, float]] = []
    if rng.random() < BASIN_SHARE:
        # A basin sunk into the top, its rim flush with it (a counter's sink): the top is
        # the boards round the hole, and what stands on it keeps clear of the hole.
        rects, hole = _top_rects(rng, "basin", width, depth)
        items.append(_sunk_basin(rng, "table_basin", hole, height, height - thick))
        placed.append(hole)
    else:
        rects = [(x0, y0, x1, y1)]
    top = [((a, b, height - thick), (c, e, height)) for a, b, c, e in rects]
    counts = {"tray": 0, "bin": 0, "crate": 0}
    for _ in range(int(rng.integers(1, 4))):
        kind = str(rng.choice(list(counts)))
        if kind == "tray":
            size = (rng.uniform(0.18, 0.3), rng.uniform(0.14, 0.24), rng.uniform(0.02, 0.035))
        elif kind == "bin":
            size = (rng.uniform(0.14, 0.25), rng.uniform(0.14, 0.22), rng.uniform(0.06, 0.15))
        else:
            size = (rng.uniform(0.2, 0.3), rng.uniform(0.18, 0.26), rng.uniform(0.1, 0.2))
        w, d, h = (float(v) for v in size)
        for _try in range(20):
            bx = float(rng.uniform(x0 + 0.03, x1 - 0.03 - w))
            by = float(rng.uniform(y0 + 0.03, y1 - 0.03 - d))
            if all(
                bx + w + 0.04 < a or a2 + 0.04 < bx or by + d + 0.04 < b or b2 + 0.04 < by
                for a, b, a2, b2 in placed
            ):
                break
        else:
            continue
        placed.append((bx, by, bx + w, by + d))
        name = f"table_{kind}_{counts[kind]}"
        counts[kind] += 1
        if kind == "tray":
            # The inner floor above the tray's box centre: what rests in it is ``above`` it.
            tray = open_box(
                name,
                "support",
                vec(bx, by, height),
                vec(w, d, h),
                0.6 * h,
                tint(rng, GREY),
                wall=0.008,
            )
            surface = replace(tray.surfaces[0], max_height=OPEN_ROOM)
            items.append(replace(tray, surfaces=(surface,)))
        else:
            wall = WALL if kind == "bin" else 0.015
            items.append(
                open_box(
                    name,
                    "container",
                    vec(bx, by, height),
                    vec(w, d, h),
                    0.01,
                    tint(rng, PLASTIC),
                    wall=wall,
                )
            )
    # The table top's surfaces; placement finds the items' room taken by the engine.
    surfaces = _board_surfaces(rects, height)
    main = _solid("table_top", "support", top + legs, tint(rng, WOOD), surfaces)
    return _stand(rng, [main, *items])


# -- furniture that is not a box --------------------------------------------


def _top_rects(
    rng: np.random.Generator, kind: str, w: float, d: float
) -> tuple[list, tuple | None]:
    """Rectangles (x0, y0, x1, y1) of a desk top of ``kind``, and the hole of a basin or cut-out."""
    x0, x1, y0, y1 = -w / 2, w / 2, -d / 2, d / 2
    if kind == "l_shape":
        arm = float(rng.uniform(0.4, 0.6)) * d
        split = x0 + float(rng.uniform(0.35, 0.6)) * w
        if rng.random() < 0.5:
            return [(x0, y0, x1, y0 + arm), (split, y0 + arm, x1, y1)], None
        return [(x0, y0, x1, y0 + arm), (x0, y0 + arm, split, y1)], None
    if kind == "notch":
        nw, nd = float(rng.uniform(0.2, 0.35)) * w, float(rng.uniform(0.3, 0.5)) * d
        nx = float(rng.uniform(x0 + 0.1, x1 - 0.1 - nw))
        return [(x0, y0, nx, y1), (nx, y0 + nd, nx + nw, y1), (nx + nw, y0, x1, y1)], None
    # a cut-out or a basin: a hole with the top all round it
    hw, hd = float(rng.uniform(0.2, 0.35)) * w, float(rng.uniform(0.3, 0.5)) * d
    hx = float(rng.uniform(x0 + 0.12, x1 - 0.12 - hw))
    hy = float(rng.uniform(y0 + 0.1, y1 - 0.1 - hd))
    rects = [
        (x0, y0, x1, hy),
        (x0, hy + hd, x1, y1),
        (x0, hy, hx, hy + hd),
        (hx + hw, hy, x1, hy + hd),
    ]
    return rects, (hx, hy, hx + hw, hy + hd)


def _corner_legs(rects: list, z: float, inset: float = 0.03) -> list[Box]:
    """Four legs under a top of rectangles: at the hull's corners, or where the hull's corner
    has no top over it (an L's notch), at the nearest corner of a rectangle."""
    xs = [r[0] for r in rects] + [r[2] for r in rects]
    ys = [r[1] for r in rects] + [r[3] for r in rects]
    hull = [(min(xs), min(ys)), (max(xs), min(ys)), (max(xs), max(ys)), (min(xs), max(ys))]
    own = [((x, y), r) for r in rects for x in (r[0], r[2]) for y in (r[1], r[3])]
    out = []
    for hx, hy in hull:
        (x, y), r = min(own, key=lambda c: math.hypot(c[0][0] - hx, c[0][1] - hy))
        mid = ((r[0] + r[2]) / 2, (r[1] + r[3]) / 2)
        corner = (x + math.copysign(inset, mid[0] - x), y + math.copysign(inset, mid[1] - y))
        out.append(_leg(corner, mid, z))
    return out


def _board_surfaces(rects: list, height: float) -> tuple[Surface, ...]:
    """The open surface of each board of a top wide enough to stand something on."""
    return tuple(
        _surface((a, b), (c, e), height, OPEN_ROOM)
        for a, b, c, e in rects
        if min(c - a, e - b) > 0.1
    )


def _sunk_basin(
    rng: np.random.Generator, name: str, hole: tuple, height: float, underside: float
) -> PartSpec:
    """A basin filling ``hole`` in a top at ``height``, its rim flush with the top, and deep
    enough to hold an object but 5 cm clear of the ground below ``underside``."""
    depth = float(rng.uniform(0.08, min(0.16, underside - 0.05)))
    hx0, hy0, hx1, hy1 = hole
    return open_box(
        name,
        "container",
        vec(hx0, hy0, height - depth),
        vec(hx1 - hx0, hy1 - hy0, depth),
        0.012,
        tint(rng, GREY),
    )


def desk(rng: np.random.Generator) -> tuple[PartSpec, ...]:
    """A top that is not a box: L-shaped, notched, with a cut-out, with a basin, or overhanging.

    The top's boards and its legs (or pedestal) are one segment, ``desk_top``,
    one component each; a basin is a container of its own, ``desk_basin``.
    """
    kind = str(rng.choice(["l_shape", "notch", "cutout", "basin", "overhang"]))
    w, d = float(rng.uniform(0.6, 0.95)), float(rng.uniform(0.45, 0.7))
    height = float(rng.uniform(0.35, 0.75))
    thick = float(rng.uniform(0.02, 0.04))
    z0 = height - thick
    colour = tint(rng, WOOD)
    parts: list[PartSpec] = []
    if kind == "overhang":
        pw, pd = w * float(rng.uniform(0.3, 0.55)), d * float(rng.uniform(0.3, 0.6))
        px = float(rng.uniform(-w / 2, w / 2 - pw))
        py = float(rng.uniform(-d / 2, d / 2 - pd))
        boxes = [
            ((-w / 2, -d / 2, z0), (w / 2, d / 2, height)),
            ((px, py, 0.0), (px + pw, py + pd, z0)),
        ]
        surfaces = (_surface((-w / 2, -d / 2), (w / 2, d / 2), height, OPEN_ROOM),)
    else:
        rects, hole = _top_rects(rng, kind, w, d)
        boxes = [((a, b, z0), (c, e, height)) for a, b, c, e in rects]
        boxes += _corner_legs(rects, z0)
        surfaces = _board_surfaces(rects, height)
        if kind == "basin" and hole is not None:
            parts.append(_sunk_basin(rng, "desk_basin", hole, height, z0))
    parts.insert(0, _solid("desk_top", "support", boxes, colour, surfaces))
    return _stand(rng, parts)


def _stacked(rng: np.random.Generator, n: int, colour: Rgba) -> list[PartSpec]:
    """Boards on spacer blocks, each on the one below, smaller and set back so that each shows."""
    w, d = float(rng.uniform(0.5, 0.85)), float(rng.uniform(0.32, 0.5))
    x0, y0, z = -w / 2, -d / 2, 0.0
    layout = []
    for i in range(n):
        block = float(rng.uniform(0.1, 0.22)) if i else float(rng.uniform(0.02, 0.08))
        thick = float(rng.uniform(0.02, 0.04))
        layout.append((x0, y0, w, d, z, block, thick))
        z += block + thick
        nw, nd = w * float(rng.uniform(0.55, 0.85)), d * float(rng.uniform(0.5, 0.75))
        x0, y0, w, d = x0 + float(rng.uniform(0.0, w - nw)), y0 + d - nd, nw, nd
    parts = []
    for i, (bx, by, bw, bd, bz, block, thick) in enumerate(layout):
        inset = [(a, b) for a in (bx + 0.02, bx + bw - 0.02) for b in (by + 0.02, by + bd - 0.02)]
        mid = (bx + bw / 2, by + bd / 2)
        blocks = [_leg(c, mid, block) for c in inset]
        blocks = [((lo[0], lo[1], bz), (hi[0], hi[1], bz + block)) for lo, hi in blocks]
        top = bz + block + thick
        board = ((bx, by, bz + block), (bx + bw, by + bd, top))
        if i + 1 < n:  # in front of the next board it is open; under it, room to its blocks
            ny = layout[i + 1][1]
            surfaces = (
                _surface((bx, by), (bx + bw, ny), top, OPEN_ROOM),
                _surface((bx, ny), (bx + bw, by + bd), top, layout[i + 1][5] - 0.03),
            )
        else:
            surfaces = (_surface((bx, by), (bx + bw, by + bd), top, OPEN_ROOM),)
        surfaces = tuple(s for s in surfaces if s.hi[1] - s.lo[1] > 0.06)
        parts.append(_solid(f"stack_board_{i}", "support", [board, *blocks], colour, surfaces))
    return parts


def _wall_mounted(rng: np.random.Generator, n: int, colour: Rgba) -> list[PartSpec]:
    """A wall panel (a frame segment) with boards on brackets at random heights and widths."""
    w = float(rng.uniform(0.6, 0.95))
    wall_h = float(rng.uniform(0.8, 1.1))
    wy = float(rng.uniform(0.05, 0.15))
    panel = _solid(
        "wall_panel", "frame", [((-w / 2, wy, 0.0), (w / 2, wy + BOARD, wall_h))], tint(rng, GREY)
    )
    parts = [panel]
    z = float(rng.uniform(0.12, 0.3))
    for i in range(n):
        if z > wall_h - 0.05:
            break
        bw, bd = w * float(rng.uniform(0.45, 0.95)), float(rng.uniform(0.18, 0.3))
        bx = float(rng.uniform(-w / 2, w / 2 - bw))
        thick = float(rng.uniform(0.02, 0.035))
        board = ((bx, wy - bd, z - thick), (bx + bw, wy, z))
        brackets = [
            ((a, wy - 0.6 * bd, z - thick - 0.06), (a + 0.02, wy, z - thick))
            for a in (bx + 0.03, bx + bw - 0.05)
        ]
        gap = float(rng.uniform(0.22, 0.34))
        room = gap - 0.1 if i + 1 < n else OPEN_ROOM
        surface = _surface(board[0][:2], board[1][:2], z, room)
        parts.append(_solid(f"wall_board_{i}", "support", [board, *brackets], colour, (surface,)))
        z += gap
    return parts


def boards(rng: np.random.Generator) -> tuple[PartSpec, ...]:
    """2-3 boards stacked on spacer blocks, or mounted on a wall panel on brackets.

    Each board with the blocks or brackets under it is one segment.
    """
    n = int(rng.integers(2, 4))
    colour = tint(rng, WOOD)
    build = _stacked if rng.random() < 0.5 else _wall_mounted
    return _stand(rng, build(rng, n, colour))


Builder = Callable[[np.random.Generator], tuple[PartSpec, ...]]
#: name -> (builder, summary, most environment segments it makes)
BUILDERS: dict[str, tuple[Builder, str, int]] = {
    "proc_shelf": (shelf, "2-4 layers; walls as one frame, three segments, or none", 6),
    "proc_cabinet": (cabinet, "a carcass with 1-3 open drawers in rows", 4),
    "proc_table": (table, "a table with 1-3 trays, bins and crates, or a sunk basin", 5),
    "proc_desk": (desk, "an L-shaped, notched, cut-out, basin or overhanging top", 2),
    "proc_boards": (boards, "stacked boards, or boards on a wall panel", 4),
}
