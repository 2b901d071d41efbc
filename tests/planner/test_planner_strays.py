"""Stray patches: the planner's geometry takes an object's box from its main body, and a
piece of furniture's from the points up to its top."""

from __future__ import annotations

import numpy as np
import plankit
import pytest
from surfacekit import TOP, cube, grid, legs, scene

from neurosym.planner.strays import STRAY_GAP, main_body, without_strays

BODY_LO, BODY_HI = np.array([0.0, 0.6, TOP]), np.array([0.1, 0.7, TOP + 0.05])


def blob(centre, n: int = 15, radius: float = 0.01) -> np.ndarray:
    rng = np.random.default_rng(0)
    return np.asarray(centre) + rng.uniform(-radius, radius, size=(n, 3))


def test_a_far_patch_is_no_part_of_the_body():
    body = cube(BODY_LO, BODY_HI)
    pts = np.concatenate([body, blob((-0.4, 0.3, TOP))])
    keep = main_body(pts)
    assert keep[: len(body)].all() and not keep[len(body) :].any()


def test_two_halves_of_a_body_are_both_kept():
    left = cube(BODY_LO, BODY_HI)
    right = left + (0.1 + 2 * STRAY_GAP, 0.0, 0.0)  # something thin hides the middle
    assert main_body(np.concatenate([left, right])).all()


def test_a_near_patch_is_kept():
    body = cube(BODY_LO, BODY_HI)
    near = blob((0.1 + STRAY_GAP / 2, 0.65, TOP + 0.02))
    assert main_body(np.concatenate([body, near])).all()


def test_objects_lose_their_strays_and_furniture_keeps_its_legs():
    table = np.concatenate([grid(-0.4, 0.4, 0.3, 0.9, TOP), legs(-0.4, 0.4, 0.3, 0.9)])
    obj = np.concatenate([cube(BODY_LO, BODY_HI), blob((-0.3, 0.35, TOP + 0.01))])
    s = scene({"table": ("environment", "support", table), "box": ("object", "box", obj)})
    clean = without_strays(s, s.movable())
    b, raw = clean.boxes(), s.boxes()
    assert np.allclose(b.lo[1], BODY_LO, atol=1e-6) and np.allclose(b.hi[1], BODY_HI, atol=1e-6)
    assert raw.lo[1, 0] < -0.25  # the patch stretched the object's box
    assert np.array_equal(b.lo[0], raw.lo[0]) and np.array_equal(b.hi[0], raw.hi[0])
    assert without_strays(clean, clean.movable()) is clean


def test_the_planner_carries_the_main_body_box():
    table = np.concatenate([grid(-0.4, 0.4, 0.3, 0.9, TOP), legs(-0.4, 0.4, 0.3, 0.9)])
    obj = np.concatenate([cube(BODY_LO, BODY_HI), blob((-0.3, 0.35, TOP + 0.01))])
    s = scene({"table": ("environment", "support", table), "box": ("object", "box", obj)})
    pred = plankit.oracle().initial(s)
    assert np.allclose(pred.lo[0, 1, :2], BODY_LO[:2], atol=1e-6)
    assert np.allclose(pred.hi[0, 1], BODY_HI, atol=1e-6)


def test_furniture_loses_the_flying_pixels_above_its_top():
    # A streak a noisy camera leaves 4-7 cm above a desk's edge, fewer points within 5 mm
    # of each other than TOP_COMPANY of the desk's: no top, and not the desk's box.
    streak = np.column_stack([np.full(12, 0.3), np.linspace(0.50, 0.52, 12),
                              np.linspace(TOP + 0.04, TOP + 0.07, 12)])  # fmt: skip
    table = np.concatenate([grid(-0.4, 0.4, 0.3, 0.9, TOP), legs(-0.4, 0.4, 0.3, 0.9), streak])
    s = scene({"table": ("environment", "support", table),
               "box": ("object", "box", cube(BODY_LO, BODY_HI))})  # fmt: skip
    assert s.boxes().hi[0, 2] == pytest.approx(TOP + 0.07)
    clean = without_strays(s, s.movable())
    assert clean.boxes().hi[0, 2] == pytest.approx(TOP)
    assert np.array_equal(clean.boxes().lo, s.boxes().lo)  # its legs and the box are kept
    pred = plankit.oracle().initial(s)
    assert pred.hi[0, 0, 2] == pytest.approx(TOP)  # so a placement is released on the desk
