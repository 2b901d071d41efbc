"""Free space from the furniture's points (neurosym.planner.free_space) in the skills' checks."""

from __future__ import annotations

import numpy as np
from surfacekit import TOP, cube, grid, legs, scene

from neurosym.lang.domain import default_domain
from neurosym.planner.free_space import FreeSpace
from neurosym.planner.geometry import SceneGeometry, skill_geometries
from neurosym.planner.placement import REASONS
from neurosym.scene import Scene

TURN = np.pi / 9  # 20 degrees


def turned(local: np.ndarray, centre=(0.0, 0.6), yaw: float = TURN) -> np.ndarray:
    """Points given about ``centre`` in the part's own frame, turned by ``yaw`` about z."""
    c, s = np.cos(yaw), np.sin(yaw)
    xy = local[:, :2] @ np.array([[c, -s], [s, c]]).T + centre
    return np.column_stack([xy, local[:, 2]])


def wall(x0, x1, y, z0, z1, step=0.01) -> np.ndarray:
    """A vertical wall along x at ``y``, as points."""
    xs, zs = np.meshgrid(np.arange(x0, x1 + 1e-9, step), np.arange(z0, z1 + 1e-9, step))
    return np.column_stack([xs.ravel(), np.full(xs.size, y), zs.ravel()])


def turned_bin() -> Scene:
    """A 0.3 x 0.3 bin with 8 cm walls turned by 20 degrees, on the floor, and a small box."""
    floor = grid(-0.15, 0.15, -0.15, 0.15, 0.0)
    sides = [wall(-0.15, 0.15, y, 0.0, 0.08) for y in (-0.15, 0.15)]
    sides += [wall(-0.15, 0.15, x, 0.0, 0.08)[:, [1, 0, 2]] for x in (-0.15, 0.15)]
    parts = {
        "bin": ("environment", "container", turned(np.concatenate([floor, *sides]))),
        "box": ("object", "box", cube((0.5, 0.5, 0.0), (0.56, 0.56, 0.05))),
    }
    return scene(parts)


def reason(s: Scene, skill: str, params: list[float], o: str = "box") -> str:
    domain = default_domain()
    geometry = SceneGeometry.of(s, domain, np.array([k == "object" for k in s.kind]))
    b = s.boxes()
    out = skill_geometries(domain)[skill].judge(
        b.lo[None], b.hi[None], np.array([s.index(o)]), np.array([params]), geometry
    )
    return REASONS[int(out.reason[0])]


def test_a_turned_bins_box_corner_is_its_wall():
    s = turned_bin()
    assert reason(s, "pick_place", [0.0, 0.6, 0.0]) == ""  # the middle of the bin
    # Inside the bin's box, over its wall (the box's own checks let an object in there).
    corner = turned(np.array([[0.15, 0.05, 0.0]]))[0]
    b = s.boxes()
    assert np.all(b.lo[0, :2] + 0.02 < corner[:2]) and np.all(corner[:2] < b.hi[0, :2] - 0.02)
    assert reason(s, "pick_place", [corner[0], corner[1], 0.0]) == "occupied"


def test_the_surface_under_a_box_is_not_furniture_in_it():
    top = grid(-0.4, 0.4, 0.3, 0.9, TOP)
    s = scene({
        "table": ("environment", "support", np.concatenate([top, legs(-0.4, 0.4, 0.3, 0.9)])),
        "box": ("object", "box", cube((0.0, 0.5, TOP), (0.05, 0.55, TOP + 0.05))),
    })  # fmt: skip
    free = FreeSpace.of(s, np.array([False, True]))
    resting = np.array([[0.1, 0.5, TOP]]), np.array([[0.15, 0.55, TOP + 0.05]])
    sunk = np.array([[0.1, 0.5, TOP - 0.02]]), np.array([[0.15, 0.55, TOP + 0.03]])
    assert free.points_in(*resting)[0] == 0
    assert free.blocked(*sunk)[0]


def box_by_a_turned_panel(gap: float) -> Scene:
    """A panel standing on the table, turned, and a 5 cm box ``gap`` metres in front of it:
    the panel's box holds the box, so only its points tell."""
    top = grid(-0.4, 0.4, 0.3, 0.9, TOP)
    panel = turned(wall(-0.4, 0.4, 0.0, TOP, TOP + 0.3), centre=(0.0, 0.7))
    centre = turned(np.array([[0.0, -0.025 - gap, 0.0]]), centre=(0.0, 0.7))[0]
    lo, hi = (centre[0] - 0.025, centre[1] - 0.025, TOP), (centre[0] + 0.025, centre[1] + 0.025)
    return scene({
        "table": ("environment", "support", np.concatenate([top, legs(-0.4, 0.4, 0.3, 0.9)])),
        "panel": ("environment", "frame", panel),
        "box": ("object", "box", cube(lo, (*hi, TOP + 0.05))),
    })  # fmt: skip


def test_a_push_into_a_turned_wall_is_blocked_and_away_from_it_needs_the_pusher_s_room():
    s = box_by_a_turned_panel(0.01)
    b = s.boxes()
    assert np.all(b.lo[1, :2] < b.lo[2, :2]) and np.all(b.hi[2, :2] < b.hi[1, :2])
    free = SceneGeometry.of(s, default_domain(), np.array([False, False, True])).free
    assert free.points_in(b.lo[2:], b.hi[2:])[0] > 0  # it starts touching the panel
    assert reason(s, "push", [0.0, 0.04]) == "path_blocked"
    assert reason(s, "push", [0.0, -0.03]) == "pusher_room"  # 1 cm: no room for the paddle
    away = box_by_a_turned_panel(0.05)
    assert reason(away, "push", [0.0, -0.01]) == ""  # and may leave it from 5 cm
    assert reason(away, "push", [0.0, 0.08]) == "path_blocked"


def cabinet_with_drawer(blocker_x: float) -> Scene:
    """A cabinet (top on two sides: its box reaches the floor) with a drawer pulled out,
    its front low enough that the camera sees the box's front face over it."""
    top = grid(-0.3, 0.3, 0.65, 1.05, 0.42)
    sides = [wall(0.65, 1.05, x, 0.0, 0.41)[:, [1, 0, 2]] for x in (-0.3, 0.3)]
    drawer = grid(-0.25, 0.25, 0.40, 0.95, 0.22)
    front = wall(-0.25, 0.25, 0.40, 0.22, 0.25)
    lo, hi = (blocker_x - 0.03, 0.52, 0.22), (blocker_x + 0.03, 0.58, 0.30)
    return scene({
        "cabinet": ("environment", "support", np.concatenate([top, *sides])),
        "drawer": ("environment", "container", np.concatenate([drawer, front])),
        "blocker": ("object", "box", cube(lo, hi)),
        "box": ("object", "box", cube((-0.03, 0.45, 0.22), (0.03, 0.48, 0.26))),
    })  # fmt: skip


def test_a_cabinet_top_over_a_drawer_is_overhead_by_its_points():
    # The slide in under the cabinet's top passes where the blocker stands.
    assert reason(cabinet_with_drawer(0.0), "pick_place", [0.0, 0.8, 0.22]) == "corridor"
    assert reason(cabinet_with_drawer(0.17), "pick_place", [0.0, 0.8, 0.22]) == ""
    # In the drawer's open part nothing is above: no slide, whatever is in front.
    assert reason(cabinet_with_drawer(0.0), "pick_place", [0.0, 0.62, 0.22]) == ""
