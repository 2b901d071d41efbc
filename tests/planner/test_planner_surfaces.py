"""Surfaces from the points (neurosym.planner.surfaces): where furniture that is no box carries."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from placekit import place_reason
from surfacekit import TOP, cube, grid, legs, scene

from neurosym.lang.domain import default_domain
from neurosym.planner.geometry import Aim, SceneGeometry, skill_geometries
from neurosym.planner.placement import REASONS, place_batch
from neurosym.planner.surfaces import (
    AIM_REACH,
    FLAT_SUPPORT_FRACTION,
    SUPPORT_FRACTION,
    TOP_COMPANY,
    Surfaces,
    camera_eye,
    convex_hull,
    edge_on_tops,
    top_height,
    within_hull,
)
from neurosym.scene import Scene

BOX_LO, BOX_HI = (-0.02, 0.38, TOP), (0.02, 0.42, TOP + 0.04)


def l_desk() -> Scene:
    """An L-shaped top over x -0.4..0.4, y 0.3..0.9, missing the back-right quadrant."""
    top = grid(-0.4, 0.4, 0.3, 0.9, TOP, keep=lambda x, y: (x < 0.0) | (y < 0.6))
    desk = np.concatenate([top, legs(-0.4, 0.4, 0.3, 0.9)])
    return scene({
        "desk": ("environment", "support", desk),
        "box": ("object", "box", cube(BOX_LO, BOX_HI)),
    })  # fmt: skip


def l_desk_with_a_flying_pixel(height: float) -> Scene:
    """:func:`l_desk` with one point of the desk ``height`` above its top, as a noisy depth
    camera leaves at an edge."""
    s = l_desk()
    desk = np.concatenate([s.segment_points(0), [(-0.2, 0.4, TOP + height)]])
    box = s.segment_points(1)
    return scene({"desk": ("environment", "support", desk), "box": ("object", "box", box)})


def behind_a_crate(
    name: str, top: np.ndarray, rest: np.ndarray, eye: np.ndarray, lo: np.ndarray, hi: np.ndarray
) -> tuple[Scene, Callable[[np.ndarray], np.ndarray]]:
    """A top with a crate (box ``lo``-``hi``) on it and a box, seen from ``eye``: the top's
    points in the crate's shadow are left out; also the test of being seen past the crate."""

    def seen(pts: np.ndarray) -> np.ndarray:
        t = np.linspace(0.0, 0.99, 200)[None, :, None]
        ray = eye + t * (pts[:, None, :] - eye)
        return ~np.all((ray > lo) & (ray < hi), axis=2).any(axis=1)

    parts = {
        name: ("environment", "support", np.concatenate([top[seen(top)], rest])),
        "crate": ("object", "box", cube(lo, hi)),
        "box": ("object", "box", cube(BOX_LO, BOX_HI)),
    }
    return scene(parts, eye=tuple(eye)), seen


def judge(s: Scene, x: float, y: float, z: float = TOP) -> str:
    geometry = SceneGeometry.of(s, default_domain(), np.array([k == "object" for k in s.kind]))
    b = s.boxes()
    return place_reason(b.lo, b.hi, s.index("box"), x, y, z, geometry.hosts, geometry.surfaces)


def test_an_l_shaped_top_carries_only_where_it_is():
    s = l_desk()
    assert judge(s, -0.2, 0.75) == ""  # the left arm
    assert judge(s, 0.2, 0.45) == ""  # the front arm
    assert judge(s, 0.2, 0.75) == "no_surface"  # over the missing corner: its box has a top


def test_a_map_is_made_on_first_use_and_as_when_all_are_made():
    s = l_desk()
    lazy, eager = Surfaces.of(s), Surfaces.of(s)
    assert lazy.mapped.all() and not lazy.made.any()
    for i in (1, 0):
        eager.surface(i)
    b = s.boxes()
    rows = np.zeros(1, int)  # a footprint on the desk asks for the desk's map, not the box's
    xy, half = (np.array([-0.2]), np.array([0.75])), np.full((1, 2), 0.02)
    share = lazy.coverage(b.lo[None], rows, *xy, half)
    ok = share >= SUPPORT_FRACTION
    assert ok.all() and lazy.made.tolist() == [True, False]
    assert lazy.surface(0).sum() > 0
    for name in ("top", "count", "extremes"):
        np.testing.assert_array_equal(getattr(lazy, name)[0], getattr(eager, name)[0])


def test_a_shadow_over_an_l_shaped_tops_missing_corner_is_no_surface():
    # A tall crate on the front arm, near the inner corner: its shadow covers the front arm
    # behind it and runs on over the missing corner, which is inside the top's hull.
    eye = np.array([0.0, -0.6, 1.2])
    crate_lo, crate_hi = np.array([0.05, 0.45, TOP]), np.array([0.15, 0.5, TOP + 0.25])
    top = grid(-0.4, 0.4, 0.3, 0.9, TOP, keep=lambda x, y: (x < 0.0) | (y < 0.6))
    s, seen = behind_a_crate("desk", top, legs(-0.4, 0.4, 0.3, 0.9), eye, crate_lo, crate_hi)
    gap, arm = (0.1, 0.72), (0.1, 0.555)
    assert not seen(np.array([[*gap, TOP], [*arm, TOP]])).any()  # both in the shadow
    assert within_hull(np.array([gap]), convex_hull(top[:, :2])).all()  # not ruled out by the hull
    assert judge(s, *gap) == "no_surface"
    assert judge(s, *arm) == ""  # the shadow on the arm ends on seen top: it carries


def test_a_shadow_over_a_cut_out_is_no_surface_though_it_ends_on_the_far_rim():
    # A low crate in front of a cut-out (x -0.12..0.12, y 0.52-0.64), seen from a low
    # camera: its shadow covers the middle of the cut-out and ends on the top behind it,
    # but the cut-out shows open beside the shadow, so nothing says the top is there.
    eye = np.array([0.0, -0.6, 0.6])
    crate_lo, crate_hi = np.array([-0.03, 0.45, TOP]), np.array([0.03, 0.48, TOP + 0.04])
    hole = lambda x, y: (np.abs(x) < 0.12) & (y > 0.52) & (y < 0.64)  # noqa: E731
    rest = legs(-0.4, 0.4, 0.3, 0.9)
    cut = grid(-0.4, 0.4, 0.3, 0.9, TOP, keep=lambda x, y: ~hole(x, y))
    s, seen = behind_a_crate("desk", cut, rest, eye, crate_lo, crate_hi)
    inside, behind = (0.0, 0.58), (0.0, 0.7)
    assert not seen(np.array([[*inside, TOP], [*behind, TOP]])).any()  # both in the shadow
    assert judge(s, *inside) == "no_surface"
    assert judge(s, *behind) == ""  # behind the cut-out the shadow carries
    whole, _ = behind_a_crate("desk", grid(-0.4, 0.4, 0.3, 0.9, TOP), rest, eye, crate_lo, crate_hi)
    assert judge(whole, *inside) == ""  # without the hole beside it the shadow carries


def test_a_cut_out_is_no_surface():
    hole = lambda x, y: (np.abs(x) < 0.1) & (np.abs(y - 0.6) < 0.1)  # noqa: E731
    top = grid(-0.4, 0.4, 0.3, 0.9, TOP, keep=lambda x, y: ~hole(x, y))
    s = scene({
        "desk": ("environment", "support", np.concatenate([top, legs(-0.4, 0.4, 0.3, 0.9)])),
        "box": ("object", "box", cube(BOX_LO, BOX_HI)),
    })  # fmt: skip
    assert judge(s, 0.0, 0.6) == "no_surface"
    assert judge(s, 0.25, 0.6) == ""


def test_a_footprint_partly_over_a_cut_out_works_but_is_crowded():
    """A fifth of a footprint may hang over a gap (SUPPORT_FRACTION), not a quarter: a mesh
    rests on three points of its hull, and one of them may be over the gap. The search
    takes spots wholly over the seen surface first (placement.Outcome.crowding)."""
    s, geometry = _beside_a_cut_out("mesh")
    # The 10 cm object's left side at 7.5, 9 and 12 cm; the cut-out ends at 10 cm.
    for x, reason, crowding in ((0.125, "no_surface", 1), (0.14, "", 1), (0.17, "", 0)):
        out = _put(s, geometry, x)
        assert REASONS[out.reason[0]] == reason and out.crowding[0] == crowding


@pytest.mark.parametrize("kind", ["box", "cylinder", "chip"])
def test_what_stands_on_a_flat_bottom_may_hang_half_over_a_cut_out(kind):
    s, geometry = _beside_a_cut_out(kind)
    assert geometry.rest_share[s.index("box")] == FLAT_SUPPORT_FRACTION
    assert REASONS[_put(s, geometry, 0.125).reason[0]] == ""  # a quarter over the cut-out
    assert REASONS[_put(s, geometry, 0.09).reason[0]] == "no_surface"  # its centre over it


def test_an_object_of_no_declared_type_needs_four_fifths_under_it():
    s, _ = _beside_a_cut_out("box")
    s = dataclasses.replace(s, types=None)
    geometry = SceneGeometry.of(s, default_domain(), np.array([k == "object" for k in s.kind]))
    assert (geometry.rest_share == SUPPORT_FRACTION).all()
    assert REASONS[_put(s, geometry, 0.125).reason[0]] == "no_surface"


def test_what_the_camera_missed_of_an_object_needs_surface_under_it_too():
    # The mesh may reach 3 cm past both of its sides along x (hidden_reach): placed with its
    # seen left side at 9 cm, 1 cm past the cut-out, the real one may hang 4 of 16 cm over.
    s, geometry = _beside_a_cut_out("mesh")
    reach = np.zeros((s.num_segments, 2))
    reach[s.index("box")] = (0.03, 0.0)
    assert REASONS[_put(s, geometry, 0.14, reach).reason[0]] == "no_surface"
    assert REASONS[_put(s, geometry, 0.17, reach).reason[0]] == ""


def _beside_a_cut_out(kind: str) -> tuple[Scene, SceneGeometry]:
    """A desk with a 20 x 20 cm cut-out around (0, 0.6), and a 10 cm object of the declared
    type ``kind`` in front of it."""
    hole = lambda x, y: (np.abs(x) < 0.1) & (np.abs(y - 0.6) < 0.1)  # noqa: E731
    top = grid(-0.4, 0.4, 0.3, 0.9, TOP, keep=lambda x, y: ~hole(x, y))
    s = scene({
        "desk": ("environment", "support", np.concatenate([top, legs(-0.4, 0.4, 0.3, 0.9)])),
        "box": ("object", kind, cube((-0.05, 0.33, TOP), (0.05, 0.43, TOP + 0.1))),
    })  # fmt: skip
    return s, SceneGeometry.of(s, default_domain(), np.array([k == "object" for k in s.kind]))


def _put(s: Scene, geometry: SceneGeometry, x: float, reach: np.ndarray | None = None):
    """The outcome of releasing the object on the desk with its bottom-centre at (x, 0.6)."""
    b, box = s.boxes(), np.array([s.index("box")])
    xyz = np.array([x]), np.array([0.6]), np.array([TOP])
    return place_batch(b.lo[None], b.hi[None], box, *xyz, geometry.hosts, geometry.surfaces,
                       reach=reach, rest_share=geometry.rest_share)  # fmt: skip


def test_a_recessed_basin_is_no_surface_at_the_rim_height():
    basin = lambda x, y: (np.abs(x) < 0.12) & (np.abs(y - 0.6) < 0.12)  # noqa: E731
    rim = grid(-0.4, 0.4, 0.3, 0.9, TOP, keep=lambda x, y: ~basin(x, y))
    floor = grid(-0.4, 0.4, 0.3, 0.9, TOP - 0.08, keep=basin)
    s = scene({
        "desk": ("environment", "support", np.concatenate([rim, floor, legs(-0.4, 0.4, 0.3, 0.9)])),
        "box": ("object", "box", cube(BOX_LO, BOX_HI)),
    })  # fmt: skip
    assert judge(s, 0.0, 0.6) == "no_surface"


def turned_table(yaw: float = np.pi / 6) -> tuple[Scene, np.ndarray]:
    """A 0.6 x 0.4 top turned by ``yaw`` about (0, 0.6), and its turn (local to world)."""
    turn = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
    local = grid(-0.3, 0.3, -0.2, 0.2, TOP)
    top = np.column_stack([local[:, :2] @ turn.T + (0.0, 0.6), local[:, 2]])
    s = scene({
        "table": ("environment", "support", np.concatenate([top, legs(-0.2, 0.2, 0.45, 0.75)])),
        "box": ("object", "box", cube(BOX_LO, BOX_HI)),
    })  # fmt: skip
    return s, turn


def test_a_centre_just_past_a_turned_edge_is_no_surface():
    # The cell under the centre holds surface points, but the edge runs through it.
    s, turn = turned_table()
    past = turn @ (0.1, 0.205) + (0.0, 0.6)
    surfaces = Surfaces.of(s)
    b = s.boxes()
    cell = np.floor((past - b.lo[0, :2]) / surfaces.cell[0]).astype(int)
    assert surfaces.surface(0)[cell[0], cell[1]]
    assert judge(s, *past) == "no_surface"
    assert judge(s, *(turn @ (0.1, 0.18) + (0.0, 0.6))) == ""  # 2 cm inside the edge


def test_a_surface_hidden_behind_an_object_still_carries():
    # A tall crate hides the table behind it from the camera: no table points there.
    crate_lo, crate_hi = (-0.1, 0.5, TOP), (0.1, 0.55, TOP + 0.25)
    shadow = lambda x, y: (np.abs(x) < 0.1) & (y > 0.5) & (y < 0.75)  # noqa: E731
    table = np.concatenate(
        [grid(-0.4, 0.4, 0.3, 0.9, TOP, keep=lambda x, y: ~shadow(x, y)), legs(-0.4, 0.4, 0.3, 0.9)]
    )
    parts = {
        "table": ("environment", "support", table),
        "crate": ("object", "box", cube(crate_lo, crate_hi)),
        "box": ("object", "box", cube(BOX_LO, BOX_HI)),
    }
    assert judge(scene(parts), 0.0, 0.7) == ""  # the camera's ray there passes through the crate
    assert judge(scene(parts, eye=None), 0.0, 0.62) == ""  # without a camera: near a tall box


def test_without_a_camera_an_unexplained_gap_is_no_surface():
    s = l_desk()
    s = Scene(s.points, s.segment, s.names, s.rgb, s.kind, s.types, {}, s.path)
    assert judge(s, 0.2, 0.75) == "no_surface"


def test_a_sparse_segment_falls_back_to_its_box():
    # Too few points to tell a gap from a sampling hole: the box top carries everywhere.
    rng = np.random.default_rng(0)
    top = grid(-0.4, 0.4, 0.3, 0.9, TOP)[rng.choice(81 * 61, 30, replace=False)]
    s = scene({
        "desk": ("environment", "support", np.concatenate([top, legs(-0.4, 0.4, 0.3, 0.9)])),
        "box": ("object", "box", cube(BOX_LO, BOX_HI)),
    })  # fmt: skip
    assert not Surfaces.of(s).mapped[0]
    assert judge(s, 0.2, 0.75) == ""


def aimed(s: Scene) -> tuple[np.ndarray, SceneGeometry]:
    """400 placements of the box (segment 1) aimed at segment 0, none uniform; the geometry."""
    domain = default_domain()
    geometry = SceneGeometry.of(s, domain, np.array([False, True]))
    b = s.boxes()
    rng = np.random.default_rng(0)
    place = skill_geometries(domain)["pick_place"]
    return place.propose(b.lo, b.hi, 1, Aim(0), 400, rng, 0.0, geometry), geometry


def test_placements_aim_where_a_surface_was_seen():
    params, _ = aimed(l_desk())
    x, y = params[:, 0], params[:, 1]
    assert not np.any((x > 0.03) & (y > 0.63))  # none over the missing corner (cell slack)


@pytest.mark.parametrize("height", [0.02, 0.05])
def test_one_flying_pixel_above_a_top_leaves_its_map_as_it_was(height):
    # Against the stray point's height no cell of the desk would be top surface, its map
    # would not be made, and the whole box, missing corner and all, would carry.
    s = l_desk_with_a_flying_pixel(height)
    z = TOP + height  # released at the box's top
    assert judge(s, -0.2, 0.75, z) == ""
    assert judge(s, 0.2, 0.75, z) == "no_surface"
    assert top_height(s.segment_points(0)[:, 2]) == pytest.approx(TOP)


def test_flying_pixels_spread_above_a_noisy_top_leave_its_map_as_it_was():
    # A noisy camera scatters the desk's top over a few millimetres and leaves a few of
    # its points 1-2.5 cm above it, as many as TOP_COMPANY asks for within TOP_TOLERANCE.
    # Against their height the desk would have no map and its missing corner would carry.
    s = l_desk()
    rng = np.random.default_rng(0)
    desk = s.segment_points(0).copy()
    on_top = desk[:, 2] == TOP
    desk[on_top, 2] += rng.uniform(-0.002, 0.002, int(on_top.sum()))
    n = int(np.ceil(TOP_COMPANY * len(desk))) + 1  # the share of the desk and them
    flying = np.column_stack([np.linspace(-0.3, 0.3, n), np.full(n, 0.35),
                              np.linspace(TOP + 0.012, TOP + 0.025, n)])  # fmt: skip
    noisy = scene({
        "desk": ("environment", "support", np.concatenate([desk, flying])),
        "box": ("object", "box", s.segment_points(1)),
    })  # fmt: skip
    assert top_height(noisy.segment_points(0)[:, 2]) == pytest.approx(TOP, abs=0.003)
    z = TOP + 0.025  # released at the box's top
    assert judge(noisy, -0.2, 0.75, z) == ""
    assert judge(noisy, 0.2, 0.75, z) == "no_surface"


def test_a_top_is_the_highest_height_with_company():
    z = np.concatenate([np.full(500, 0.40), np.linspace(0.0, 0.39, 200), [0.43]])
    assert top_height(z) == pytest.approx(0.40)  # one point above is no top
    assert top_height(np.array([0.1, 0.2])) == pytest.approx(0.2)  # too few to tell: the highest
    # an object's side seen a point every 5 mm: TOP_WINDOW asks only the share, not three
    assert top_height(np.linspace(0.0, 0.1, 21)) == pytest.approx(0.1)


def test_the_camera_pose_must_be_a_matrix():
    s = l_desk()
    s.extra["camera_to_world"] = np.zeros(3)
    with pytest.raises(Exception, match="camera_to_world.*4x4"):
        camera_eye(s)


def test_a_turned_boards_box_behind_its_wall_is_no_surface():
    # A board hung on a wall, both turned: the board's box reaches behind the wall, where
    # the camera sees nothing (the wall hides it) and there is no board.
    c, si = np.cos(np.pi / 6), np.sin(np.pi / 6)
    turn = np.array([[c, -si], [si, c]])

    def place(local: np.ndarray) -> np.ndarray:
        return np.column_stack([local[:, :2] @ turn.T + (0.0, 0.6), local[:, 2]])

    board = place(grid(-0.3, 0.3, -0.1, 0.1, TOP))
    xs, zs = np.meshgrid(np.arange(-0.4, 0.4 + 1e-9, 0.01), np.arange(0.0, 0.9, 0.01))
    panel = place(np.column_stack([xs.ravel(), np.full(xs.size, 0.11), zs.ravel()]))
    s = scene({
        "board": ("environment", "support", board),
        "panel": ("environment", "frame", panel),
        "box": ("object", "box", cube((0.5, 0.3, 0.0), (0.54, 0.34, 0.04))),
    })  # fmt: skip
    behind = turn @ (-0.2, 0.2) + (0.0, 0.6)
    b = s.boxes()
    assert np.all(b.lo[0, :2] < behind) and np.all(behind < b.hi[0, :2])  # in the board's box
    assert judge(s, *behind) == "no_surface"
    assert judge(s, 0.0, 0.6) == ""  # on the board


def test_a_low_cameras_shadow_past_a_turned_edge_is_no_surface():
    # A tall crate near a turned table's far edge, seen from a low camera: its shadow
    # runs on past the edge, inside the table's box, where nothing would carry a box.
    eye = np.array([0.0, -0.6, 0.55])
    crate_lo, crate_hi = np.array([-0.175, 0.62, TOP]), np.array([0.025, 0.67, TOP + 0.25])
    turn = turned_table()[1]
    local = grid(-0.3, 0.3, -0.2, 0.2, TOP)
    top = np.column_stack([local[:, :2] @ turn.T + (0.0, 0.6), local[:, 2]])
    s, seen = behind_a_crate("table", top, legs(-0.2, 0.2, 0.45, 0.75), eye, crate_lo, crate_hi)
    past, behind = turn @ (0.0, 0.3) + (0.0, 0.6), turn @ (0.0, 0.17) + (0.0, 0.6)
    b = s.boxes()
    assert np.all(b.lo[0, :2] < past) and np.all(past < b.hi[0, :2])  # in the table's box
    assert not seen(np.array([[*past, TOP], [*behind, TOP]])).any()  # both in the shadow
    assert judge(s, *past) == "no_surface"
    assert judge(s, *behind) == ""  # the shadow on the table still carries


@given(st.lists(st.tuples(st.integers(-100, 100), st.integers(-100, 100)), min_size=1, max_size=40))
def test_the_hull_holds_its_points_and_nothing_outside(xy):
    pts = np.array(xy, float) / 100.0
    hull = convex_hull(pts)
    if np.linalg.matrix_rank(pts - pts[0]) == 2:  # a flat set has no inside
        assert within_hull(pts, hull).all()
        assert within_hull(pts.mean(axis=0, keepdims=True), hull).all()
    else:
        assert not within_hull(pts, hull).any()
    assert not within_hull(pts.max(axis=0, keepdims=True) + 0.01, hull).any()


def front_edge_table(eye_z: float) -> Scene:
    """A table of which only the front edge (y 0.30-0.33) and the legs were seen."""
    edge = grid(-0.4, 0.4, 0.3, 0.33, TOP)
    front = np.column_stack([edge[:, 0], np.full(len(edge), 0.3), edge[:, 2] - 0.01])
    table = np.concatenate([edge, front, legs(-0.4, 0.4, 0.3, 0.9)])
    parts = {
        "table": ("environment", "support", table),
        "box": ("object", "box", cube(BOX_LO, BOX_HI)),
    }
    return scene(parts, eye=(0.0, -0.6, eye_z))


def test_a_top_seen_edge_on_is_its_box():
    # A camera level with the table sees the top's front edge and nothing behind it.
    level, above = front_edge_table(TOP + 0.02), front_edge_table(1.2)
    assert judge(level, 0.0, 0.7) == ""  # behind the edge, within what was seen of the table
    assert judge(above, 0.0, 0.7) == "no_surface"  # seen from above, that is open


def test_the_tops_seen_edge_on_are_named_with_the_camera_s_elevation():
    level, above = front_edge_table(TOP + 0.02), front_edge_table(1.2)
    tops = edge_on_tops(level, [0, 1, 0])
    assert 0.0 < tops[0] < np.radians(2.0)  # 2 cm over the table's top, 0.9 m away
    assert tops[1] < 0.0  # the box's top, 2 cm over the camera
    assert list(edge_on_tops(level, [0])) == [0]
    assert edge_on_tops(above, [0, 1]) == {}
    assert edge_on_tops(scene({"table": ("environment", "support", grid(-0.4, 0.4, 0.3, 0.9, TOP))},
                              eye=None), [0]) == {}  # fmt: skip


def test_placements_on_a_top_seen_edge_on_aim_near_its_seen_edge():
    # Nothing shows the top behind its front edge (a cut-out there would look the same):
    # placements aim within AIM_REACH of the edge, yet a sample behind still rests there.
    level = front_edge_table(TOP + 0.02)
    params, geometry = aimed(level)
    cell = float(geometry.surfaces.cell[0])
    assert params[:, 1].max() <= 0.33 + AIM_REACH + cell
    assert params[:, 1].max() > 0.33 + AIM_REACH / 2  # the whole reach, not the edge alone
    assert judge(level, 0.0, 0.7) == ""


def test_placements_on_a_top_seen_edge_on_aim_behind_an_inner_rim_not_in_front_of_it():
    # Level with the top, the camera sees its front edge (y 0.30-0.33) and, through a
    # cut-out (x -0.1..0.1, y 0.45-0.60), the cut-out's far rim (y 0.60-0.62): the top runs
    # on behind that rim, and in front of it is the hole.
    s = front_edge_table(TOP + 0.02)
    rim = grid(-0.1, 0.1, 0.6, 0.62, TOP)
    face = np.column_stack([rim[:, 0], np.full(len(rim), 0.6), rim[:, 2] - 0.01])
    table = np.concatenate([s.segment_points(0), rim, face])
    box = cube(BOX_LO, BOX_HI)
    parts = {"table": ("environment", "support", table), "box": ("object", "box", box)}
    params, geometry = aimed(scene(parts, eye=(0.0, -0.6, TOP + 0.02)))
    x, y = params[:, 0], params[:, 1]
    cell = float(geometry.surfaces.cell[0])
    hole = (np.abs(x) < 0.1 - cell) & (y > 0.33 + AIM_REACH + cell) & (y < 0.6 - cell)
    assert not hole.any()
    assert np.any((np.abs(x) < 0.1) & (y > 0.6))  # behind the rim, near it


def test_a_turned_top_seen_edge_on_carries_within_its_corners():
    # Only a turned table's legs and front edge are seen; its box's corners are no table.
    s, turn = turned_table()
    pts = s.segment_points(0)
    local = (pts[:, :2] - (0.0, 0.6)) @ turn  # world to the table's own frame
    front = pts[(local[:, 1] < -0.17) | (pts[:, 2] < TOP - 0.005)]
    corners = turn @ np.array([[-0.3, -0.2], [0.3, -0.2], [0.3, 0.2], [-0.3, 0.2]]).T
    poles = [np.column_stack([np.full(20, x), np.full(20, y), np.linspace(0, TOP, 20)])
             for x, y in (corners.T + (0.0, 0.6))]  # fmt: skip
    parts = {
        "table": ("environment", "support", np.concatenate([front, *poles])),
        "box": ("object", "box", cube(BOX_LO, BOX_HI)),
    }
    level = scene(parts, eye=(0.0, -0.6, TOP + 0.02))
    b = level.boxes()
    corner = b.lo[0, :2] + 0.03  # inside the box, outside the turned top
    assert judge(level, *corner) == "no_surface"
    assert judge(level, *(turn @ (0.1, 0.1) + (0.0, 0.6))) == ""  # behind the edge, on it


def test_a_top_seen_edge_on_carries_only_behind_an_edge_it_shows():
    # A desk with a notch in its front, seen level: the camera sees the front edge and the
    # notch's back edge, and nothing of the top where the notch is.
    notch = lambda x, y: (np.abs(x) < 0.15) & (y < 0.5)  # noqa: E731
    rim = grid(-0.4, 0.4, 0.3, 0.53, TOP, keep=lambda x, y: ~notch(x, y) & ~notch(x, y - 0.03))
    legs_ = legs(-0.4, 0.4, 0.3, 0.9)
    parts = {
        "desk": ("environment", "support", np.concatenate([rim, legs_])),
        "box": ("object", "box", cube((-0.3, 0.38, TOP), (-0.26, 0.42, TOP + 0.04))),
    }
    level = scene(parts, eye=(0.0, -0.6, TOP + 0.02))
    assert judge(level, 0.0, 0.38) == "no_surface"  # in the notch: no edge before it
    assert judge(level, 0.0, 0.7) == ""  # behind the notch's back edge
    assert judge(level, 0.3, 0.7) == ""  # behind the front edge


def test_a_top_seen_edge_on_keeps_the_edges_its_points_show():
    # Under 5 degrees a camera still sees some of a top's points: where they show a notch's
    # side (x = 0.13) running through a cell, an object's centre must be 1 cm inside it,
    # as on a top seen from above, not anywhere in the cell.
    notch = lambda x, y: (np.abs(x) < 0.13) & (y < 0.5)  # noqa: E731
    top = grid(-0.4, 0.4, 0.3, 0.9, TOP, keep=lambda x, y: ~notch(x, y))
    parts = {
        "desk": ("environment", "support", np.concatenate([top, legs(-0.4, 0.4, 0.3, 0.9)])),
        "box": ("object", "box", cube((-0.3, 0.6, TOP), (-0.26, 0.64, TOP + 0.04))),
    }
    low = scene(parts, eye=(0.3, -0.6, TOP + 0.08))
    assert Surfaces.of(low).source.edge_on[0]
    assert judge(low, 0.13, 0.35) == "no_surface"  # on the notch's side: half over the notch
    assert judge(low, 0.145, 0.35) == ""  # 1.5 cm inside it


def test_a_cut_out_seen_level_with_the_top_is_open_where_rays_passed_under_it():
    # 3 degrees above the top the camera sees the front edge and, through a cut-out
    # (x -0.1..0.1, y 0.45-0.60), its far rim's face a few millimetres under the top: on
    # the way there the rays ran where the top would be, so the top is not there.
    eye = (0.0, -0.6, TOP + 0.06)
    edge = grid(-0.4, 0.4, 0.3, 0.33, TOP)
    rim = grid(-0.1, 0.1, 0.6, 0.62, TOP)
    face = np.concatenate([np.column_stack([rim[:, 0], np.full(len(rim), 0.6),
                                            np.full(len(rim), TOP - d)])
                           for d in (0.005, 0.007)])  # fmt: skip
    table = np.concatenate([edge, rim, face, legs(-0.4, 0.4, 0.3, 0.9)])
    box = ("object", "box", cube(BOX_LO, BOX_HI))
    seen = scene({"table": ("environment", "support", table), "box": box}, eye=eye)
    assert Surfaces.of(seen).source.edge_on[0]
    assert judge(seen, 0.0, 0.56) == "no_surface"  # where the rays to the face passed under
    assert judge(seen, 0.3, 0.56) == ""  # beside the cut-out: no ray passed under the top
    assert judge(seen, 0.0, 0.7) == ""  # behind the far rim
    # Without the face under the top nothing shows the cut-out: the hull carries there.
    blind = scene({"table": ("environment", "support", np.concatenate([edge, rim,
                   legs(-0.4, 0.4, 0.3, 0.9)])), "box": box}, eye=eye)  # fmt: skip
    assert judge(blind, 0.0, 0.56) == ""


def test_a_cut_out_seen_from_under_the_top_is_open_where_rays_rose_through_it():
    # 10 cm under the top the camera sees the top's front face and, through a cut-out,
    # its far rim's face (x -0.1..0.1, y 0.6): the rays to the rim's upper part rose
    # through the top's height in front of it, where the top would have stopped them.
    def face(x0: float, x1: float, y: float, z0: float, z1: float) -> np.ndarray:
        xs, zs = np.meshgrid(np.arange(x0, x1 + 1e-9, 0.01), np.arange(z0, z1 + 1e-9, 0.0025))
        return np.column_stack([xs.ravel(), np.full(xs.size, y), zs.ravel()])

    front = face(-0.4, 0.4, 0.3, TOP - 0.015, TOP)
    rim = face(-0.1, 0.1, 0.6, TOP - 0.015, TOP - 0.0025)
    table = np.concatenate([front, rim, legs(-0.4, 0.4, 0.3, 0.9)])
    box = ("object", "box", cube((0.3, 0.2, 0.0), (0.34, 0.24, 0.04)))
    s = scene({"table": ("environment", "support", table), "box": box}, eye=(0.0, -0.6, TOP - 0.1))
    assert Surfaces.of(s).source.edge_on[0]
    assert judge(s, 0.0, 0.55) == "no_surface"  # just in front of the rim: the rays rose there
    assert judge(s, 0.3, 0.55) == ""  # beside the cut-out
    assert judge(s, 0.0, 0.7) == ""  # behind the rim


def test_rays_under_a_top_whose_height_is_not_seen_open_nothing():
    # Five flying pixels 1 cm over a desk seen level set its height (top_height), so the
    # desk's own points and the bottom of a crate standing on it lie under that height:
    # the rays to them say nothing about where the top is.
    eye = (0.0, -0.6, TOP + 0.06)
    edge = grid(-0.4, 0.4, 0.3, 0.33, TOP)
    flying = np.column_stack([np.linspace(-0.3, 0.3, 5), np.full(5, 0.31), np.full(5, TOP + 0.01)])
    table = np.concatenate([edge, flying, legs(-0.4, 0.4, 0.3, 0.9)])
    parts = {
        "table": ("environment", "support", table),
        "crate": ("object", "box", cube((0.2, 0.7, TOP), (0.4, 0.75, TOP + 0.04), step=0.005)),
        "box": ("object", "box", cube(BOX_LO, BOX_HI)),
    }
    seen = scene(parts, eye=eye)
    assert seen.boxes().hi[0, 2] == pytest.approx(TOP + 0.01, abs=1e-6)
    assert judge(seen, 0.3, 0.62, TOP + 0.01) == ""  # in front of the crate, on the desk
