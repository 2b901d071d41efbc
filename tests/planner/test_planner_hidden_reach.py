"""How far an object may reach where others hide it (neurosym.planner.hidden_reach)."""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from plankit import domain
from surfacekit import EYE, TOP, grid, scene

from neurosym.planner.geometry import SceneGeometry
from neurosym.planner.hidden_reach import MAX_REACH, STEP, hidden_reach
from neurosym.planner.placement import REASONS, place_batch
from neurosym.scene import Scene, limit_points

#: A drawer on the floor of a cabinet: floor at TOP, 10 cm walls 1 cm thick.
FLOOR = (-0.2, 0.2, 0.3, 0.6)
WALL_TOP = TOP + 0.10
WALLS = [
    ((-0.2, 0.29, TOP), (0.2, 0.30, WALL_TOP)),  # front, toward the camera
    ((-0.2, 0.60, TOP), (0.2, 0.61, WALL_TOP)),  # back
    ((-0.21, 0.29, TOP), (-0.2, 0.61, WALL_TOP)),
    ((0.2, 0.29, TOP), (0.21, 0.61, WALL_TOP)),
]
#: A flat box 12 cm deep at the drawer's front, whose front the front wall hides, and one
#: at the back that the camera sees whole over the wall.
LOW_BOX = ((-0.05, 0.31, TOP), (0.05, 0.43, TOP + 0.025))
BACK_BOX = ((0.05, 0.50, TOP), (0.15, 0.58, TOP + 0.025))


def solid(lo, hi, step=0.005) -> np.ndarray:
    """Points on every face of the box ``lo``-``hi``."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    axes = [np.arange(lo[k], hi[k] + 1e-9, step) for k in range(3)]
    pts = np.array(np.meshgrid(*axes, indexing="ij")).reshape(3, -1).T
    on_face = np.any(np.isclose(pts, lo) | np.isclose(pts, hi), axis=1)
    return pts[on_face]


def seen_from(eye: np.ndarray, pts: np.ndarray, blockers: list[tuple]) -> np.ndarray:
    """(N,) no blocker's box lies between ``eye`` and each point (the point's own face aside)."""
    t = np.linspace(0.0, 0.98, 300)[None, :, None]
    ray = eye + t * (pts[:, None, :] - eye)
    hidden = np.zeros(len(pts), bool)
    for lo, hi in blockers:
        inside = np.all((ray > np.asarray(lo) + 1e-4) & (ray < np.asarray(hi) - 1e-4), axis=2)
        hidden |= inside.any(axis=1)
    return ~hidden


@cache
def drawer_scene(eye=EYE) -> Scene:
    """The drawer, both boxes and only the points a camera at ``eye`` sees."""
    solids = [*WALLS, LOW_BOX, BACK_BOX]
    drawer = np.concatenate([grid(*FLOOR, TOP, step=0.005)] + [solid(lo, hi) for lo, hi in WALLS])
    parts = {
        "drawer": ("environment", "container", drawer),
        "low_box": ("object", "box", solid(*LOW_BOX)),
        "back_box": ("object", "box", solid(*BACK_BOX)),
    }
    view = np.asarray(EYE if eye is None else eye, float)
    kept = {n: (k, t, p[seen_from(view, p, solids)]) for n, (k, t, p) in parts.items()}
    return scene(kept, eye=eye)


def reach_of(s: Scene) -> np.ndarray:
    geometry = SceneGeometry.of(s, domain(), np.array([k == "object" for k in s.kind]))
    return hidden_reach(s, geometry.movable, geometry.surfaces.view, geometry.free)


def test_a_box_behind_a_drawers_front_wall_reaches_toward_it():
    s = drawer_scene()
    low = s.index("low_box")
    b = s.boxes()
    hidden_depth = float(b.lo[low, 1]) - LOW_BOX[0][1]
    assert hidden_depth > 0.05  # the camera sees only the back of its top
    reach = reach_of(s)[low]
    # Toward the wall, it may reach as far as the wall (less the walk's step and the
    # furniture points' clearance) or the walk's bound; nowhere else.
    assert reach[1, 0] >= min(hidden_depth - 0.02, MAX_REACH)
    assert reach[1, 0] <= MAX_REACH
    assert reach[1, 1] == 0.0 and reach[0, 0] == 0.0 and reach[0, 1] == 0.0


def test_a_box_seen_whole_reaches_nowhere():
    s = drawer_scene()
    assert not reach_of(s)[s.index("back_box")].any()
    assert not reach_of(s)[s.index("drawer")].any()  # furniture: never


def test_without_the_cameras_pose_nothing_reaches():
    assert not reach_of(drawer_scene(eye=None)).any()


@pytest.mark.parametrize("y, works", [(0.345, True), (0.40, True)])
def test_without_reach_the_boxes_allow_a_spot_by_the_front_wall(y, works):
    s = drawer_scene()
    geometry = SceneGeometry.of(s, domain(), np.array([k == "object" for k in s.kind]))
    reason = _place(s, geometry, y, reach=None)
    assert (reason == "") == works


def test_a_box_that_may_reach_past_its_seen_front_keeps_that_from_the_wall():
    s = drawer_scene()
    geometry = SceneGeometry.of(s, domain(), np.array([k == "object" for k in s.kind]))
    low = s.index("low_box")
    assert geometry.reach[low, 1] == pytest.approx(reach_of(s)[low, 1].sum() / 2)
    # Where its seen box fits by the front wall, the real box, centred there, meets it.
    assert _place(s, geometry, 0.345, reach=geometry.reach) == "occupied"
    assert _place(s, geometry, 0.45, reach=geometry.reach) == ""


def _place(s: Scene, geometry: SceneGeometry, y: float, reach: np.ndarray | None) -> str:
    b = s.boxes()
    low = s.index("low_box")
    o = np.array([low])
    x, y_, z = np.array([-0.08]), np.array([y]), np.array([TOP + 0.01])  # the drawer's floor
    out = place_batch(
        b.lo[None], b.hi[None], o, x, y_, z, geometry.hosts, geometry.surfaces, geometry.free,
        reach,
    )  # fmt: skip
    return REASONS[int(out.reason[0])]


def test_the_walk_goes_in_whole_steps():
    steps = reach_of(drawer_scene()) / STEP
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-9)


def test_a_thinned_wall_hides_as_much_as_a_dense_one():
    # Planning thins dense segments (scene.limit_points); the gaps that leaves between the
    # wall's points are no view past it.
    s = drawer_scene()
    low = s.index("low_box")
    drawer_points = int(s.point_counts[s.index("drawer")])
    thinned, note = limit_points(s, budget=drawer_points // 4)
    assert note is not None
    assert reach_of(s)[low, 1, 0] > 0.05
    # Within one step: the walk's last spot may meet one furniture point fewer.
    np.testing.assert_allclose(reach_of(thinned)[low], reach_of(s)[low], atol=STEP + 1e-9)
