"""Environment families: segment names, kinds, and dimensions within the documented ranges."""

from __future__ import annotations

import numpy as np
import pytest

from neurosym.scene import NAME_PATTERN
from neurosym.sim.errors import FamilyError
from neurosym.sim.furniture import (
    BOARD,
    CENTRE_Y,
    MIN_FRONT_Y,
    PartSpec,
    sample_furniture,
)
from neurosym.sim.scenes import generate_world

SEEDS = range(12)


def parts_of(family: str, seed: int) -> dict[str, PartSpec]:
    return {pt.name: pt for pt in sample_furniture(family, np.random.default_rng(seed))}


def bounds(part: PartSpec) -> tuple[np.ndarray, np.ndarray]:
    return part.bounds()


@pytest.mark.parametrize("seed", SEEDS)
def test_shelf_layers_are_separate_segments_within_range(seed: int) -> None:
    parts = parts_of("shelf", seed)
    layers = [n for n in ("shelf_bottom", "shelf_middle", "shelf_top") if n in parts]
    assert layers[0] == "shelf_bottom" and layers[-1] == "shelf_top" and len(layers) in (2, 3)
    assert set(parts) == set(layers) | {"shelf_frame"}
    tops = [bounds(parts[n])[1][2] for n in layers]
    assert all(0.2 - 1e-6 <= b - a <= 0.35 + 1e-6 for a, b in zip(tops, tops[1:], strict=False))
    lo, hi = bounds(parts["shelf_bottom"])
    assert 0.5 - 1e-6 <= hi[0] - lo[0] <= 1.0 + 1e-6
    assert 0.25 - 1e-6 <= hi[1] - lo[1] <= 0.45 + 1e-6
    assert hi[2] - lo[2] == pytest.approx(BOARD)
    assert all(parts[n].type == "support" for n in layers)


@pytest.mark.parametrize("seed", SEEDS)
def test_table_family_has_a_main_surface_a_second_surface_and_a_bin(seed: int) -> None:
    parts = parts_of("table", seed)
    main = "table" if "table" in parts else "platform"
    second = "tray" if "tray" in parts else "low_table"
    assert set(parts) == {main, second, "bin"}
    height = bounds(parts[main])[1][2]
    if main == "table":
        assert 0.4 <= height <= 0.8
        assert len(parts[main].pieces) == 5  # top and four legs in one body
    else:
        assert height <= 0.1
    assert parts["bin"].type == "container" and parts["bin"].surfaces[0].container
    if second == "low_table":
        assert bounds(parts["low_table"])[1][2] < height


@pytest.mark.parametrize("seed", SEEDS)
def test_drawer_family_has_one_or_two_open_drawers(seed: int) -> None:
    parts = parts_of("drawer", seed)
    drawers = [n for n in parts if n.startswith("drawer")]
    assert drawers in (["drawer"], ["drawer_left", "drawer_right"])
    cab_lo, _ = bounds(parts["cabinet"])
    for name in drawers:
        d_lo, d_hi = bounds(parts[name])
        assert parts[name].type == "container"
        assert d_lo[1] < cab_lo[1] - 0.1  # pulled out toward the robot
        surf = parts[name].surfaces[0]
        assert surf.hi[1] < cab_lo[1]  # only the pulled-out part takes objects
        assert d_lo[2] < surf.z < d_hi[2]  # the drawer's box includes its walls


@pytest.mark.parametrize("family", ["shelf", "table", "drawer"])
def test_furniture_stands_in_front_of_the_robot(family: str) -> None:
    for seed in SEEDS:
        parts = sample_furniture(family, np.random.default_rng(seed))
        lo = np.min([pt.bounds()[0] for pt in parts], axis=0)
        hi = np.max([pt.bounds()[1] for pt in parts], axis=0)
        assert lo[1] >= MIN_FRONT_Y - 1e-5
        main = parts[0].bounds()
        assert CENTRE_Y[0] - 1e-6 <= (main[0][1] + main[1][1]) / 2 <= CENTRE_Y[1] + 0.2
        assert lo[2] >= -1e-5 and hi[2] < 1.0


@pytest.mark.parametrize("family", ["shelf", "table", "drawer"])
def test_generated_world_segments_have_kinds_types_and_valid_names(family: str) -> None:
    with generate_world(family, 3) as world:
        for body in world.bodies:
            assert NAME_PATTERN.match(body.name)
            assert body.kind in ("environment", "object")
            if body.kind == "environment":
                assert body.type in ("support", "container", "frame")
                assert world.bc.getDynamicsInfo(body.id, -1)[0] == 0.0  # fixed
            else:
                assert body.type in ("box", "chip", "cylinder", "mesh")
        assert world.floor not in world.segment_ids()
        assert len(world.objects()) >= 1


def test_engine_agrees_with_part_bounds() -> None:
    with generate_world("drawer", 5) as world:
        for body in world.parts():
            lo, hi = world.bc.getAABB(body.id)
            want_lo, want_hi = body.spec.bounds()
            np.testing.assert_allclose(lo, want_lo, atol=1e-6)
            np.testing.assert_allclose(hi, want_hi, atol=1e-6)


def test_unknown_family_names_the_known_ones() -> None:
    with pytest.raises(FamilyError, match="shelf, table, drawer"):
        sample_furniture("kitchen", np.random.default_rng(0))
