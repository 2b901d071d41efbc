"""Placement proposals aimed at the goal's lateral literals (neurosym.planner.proposals)."""

from __future__ import annotations

import numpy as np
import pytest
from plankit import flat_scene, goal

from neurosym.lang.domain import default_domain
from neurosym.planner.geometric_successor import LATERAL_MARGIN
from neurosym.planner.proposals import SIDE_CLEARANCE, place_proposals, side_region
from neurosym.planner.search import goal_aim
from neurosym.relations import LATERAL, lateral_offsets

#: A table 0.8 x 0.6 m, a reference box near its middle, the object to place (a 4 cm cube).
LO = np.array([[-0.4, 0.3, 0.0], [-0.05, 0.55, 0.4], [0.3, 0.8, 0.4]])
HI = np.array([[0.4, 0.9, 0.4], [0.05, 0.65, 0.5], [0.34, 0.84, 0.44]])
TABLE, REF, OBJ = 0, 1, 2


def support_window() -> tuple[np.ndarray, np.ndarray]:
    half = (HI[OBJ, :2] - LO[OBJ, :2]) / 2.0
    return LO[TABLE, :2] + half, HI[TABLE, :2] - half


def placed(centres: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(N, 3, 3) boxes with the object's box centred at each of ``centres`` (N, 2)."""
    lo = np.repeat(LO[None], len(centres), 0)
    hi = np.repeat(HI[None], len(centres), 0)
    half = (HI[OBJ, :2] - LO[OBJ, :2]) / 2.0
    lo[:, OBJ, :2], hi[:, OBJ, :2] = centres - half, centres + half
    return lo, hi


@pytest.mark.parametrize("relation", sorted(LATERAL))
def test_every_centre_of_a_side_region_shows_its_relation_beyond_the_planners_margin(relation):
    region = side_region(LO, HI, OBJ, ((relation, REF),), *support_window())
    assert region is not None
    r_lo, r_hi = region
    rng = np.random.default_rng(0)
    centres = np.concatenate([rng.uniform(r_lo, r_hi, size=(500, 2)), [r_lo, r_hi]])
    lo, hi = placed(centres)
    shown = lateral_offsets(lo, hi, (relation,), margin=LATERAL_MARGIN)[:, OBJ, REF, 0]
    assert shown.all()
    # ... and the region is not the whole table: the other side is left out.
    opposite = {"left": "right", "right": "left", "front": "behind", "behind": "front"}[relation]
    assert not lateral_offsets(lo, hi, (opposite,))[:, OBJ, REF, 0].any()


def test_the_planners_margin_is_inside_the_clearance_aimed_at():
    assert SIDE_CLEARANCE > LATERAL_MARGIN


def test_sides_that_contradict_each_other_or_leave_the_support_give_no_region():
    window = support_window()
    assert side_region(LO, HI, OBJ, (("left", REF), ("right", REF)), *window) is None
    # Left of a reference at the table's left edge: no room on the table.
    lo, hi = LO.copy(), HI.copy()
    lo[REF, 0], hi[REF, 0] = -0.4, -0.3
    assert side_region(lo, hi, OBJ, (("left", REF),), *window) is None
    assert side_region(LO, HI, OBJ, (), *window) is None


def test_half_the_aimed_placements_go_where_the_goal_puts_the_object():
    skill = default_domain().skills["pick_place"]
    sides = ((("behind", REF),),)
    rng = np.random.default_rng(1)
    aimed = place_proposals(skill, LO, HI, OBJ, TABLE, 400, rng, 0.0, sides=sides)
    plain = place_proposals(skill, LO, HI, OBJ, TABLE, 400, np.random.default_rng(1), 0.0)
    r_lo, r_hi = side_region(LO, HI, OBJ, sides[0], *support_window())

    def share(q: np.ndarray) -> float:
        return float(np.mean(np.all((q[:, :2] >= r_lo) & (q[:, :2] <= r_hi), axis=1)))

    assert share(aimed) >= 0.5
    assert share(plain) < 0.2  # the region is a small part of the table
    assert np.all(aimed[::2, 1] >= r_lo[1])  # every other one, as the search keeps them


def test_the_goal_aims_each_disjunct_from_the_placed_objects_side():
    scene = flat_scene()
    names = list(scene.names)
    red, blue, green = (names.index(n) for n in ("red_box", "blue_box", "green_box"))
    text = (
        "(right(blue_box, red_box) and front(red_box, green_box) and not left(red_box, "
        "tray) and on(red_box, tray)) or behind(red_box, blue_box)"
    )
    aim = goal_aim(goal(text, scene), red, names.index("tray"))
    assert aim.support == names.index("tray")
    assert aim.sides == ((("left", blue), ("front", green)), (("behind", blue),))
    assert set(aim.references) == {blue, green, names.index("tray")}


def test_placements_aim_beside_a_reference_only_on_the_surface_they_aim_at():
    # Seen surface cells (2 cm) only in the table's front half: the rectangle behind the
    # reference holds none of them (a top seen edge-on aims only near its seen edge).
    skill = default_domain().skills["pick_place"]
    xs, ys = np.meshgrid(np.arange(-0.37, 0.38, 0.02), np.arange(0.33, 0.5, 0.02))
    cells = np.column_stack([xs.ravel(), ys.ravel()])
    sides = ((("behind", REF),),)
    rng = np.random.default_rng(3)
    q = place_proposals(
        skill, LO, HI, OBJ, TABLE, 400, rng, 0.0, cells=cells, cell=0.02, sides=sides
    )
    assert np.all(q[:, 1] <= 0.51)
    # Cells behind the reference as well: every other placement goes there.
    more = np.concatenate([cells, [[0.0, 0.75], [0.02, 0.8]]])
    q = place_proposals(
        skill, LO, HI, OBJ, TABLE, 400, rng, 0.0, cells=more, cell=0.02, sides=sides
    )
    r_lo, r_hi = side_region(LO, HI, OBJ, sides[0], *support_window())
    assert np.all((q[::2, :2] >= r_lo) & (q[::2, :2] <= r_hi))
