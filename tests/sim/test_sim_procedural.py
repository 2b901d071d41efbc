"""Procedural furniture: valid scenes per family, the name scheme, segmentation, pose, labels."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from simkit import thing

from neurosym.relations import RELATIONS
from neurosym.sim.furniture import FAMILIES, FAMILY_SPECS, ORIGINAL_FAMILIES, sample_furniture
from neurosym.sim.labels import compute_labels
from neurosym.sim.parts import MIN_FRONT_Y, BoxPiece, PartSpec, Surface, posed, rotation
from neurosym.sim.procedural import REACH_X, REACH_Y, YAW_DEG
from neurosym.sim.scenes import generate_world
from neurosym.sim.state import SimState
from neurosym.sim.world import World

PROCEDURAL = tuple(f for f in FAMILIES if FAMILY_SPECS[f].procedural)
SEEDS = range(4)
#: ``<furniture>_<part>[_<index>]`` per family (docs/furniture.md).
SCHEME = {
    "proc_shelf": r"shelf_(layer_\d|frame|side_left|side_right|back)",
    "proc_cabinet": r"cabinet_(body|drawer_\d)",
    "proc_table": r"table_(top|tray_\d|bin_\d|crate_\d|basin)",
    "proc_desk": r"desk_(top|basin)",
    "proc_boards": r"(stack_board_\d|wall_panel|wall_board_\d)",
}
TYPES = ("support", "container", "frame")


def parts(family: str, seed: int) -> tuple[PartSpec, ...]:
    return sample_furniture(family, np.random.default_rng(seed))


def test_registry_keeps_the_originals_first_and_registers_five_procedural_families() -> None:
    assert FAMILIES[:3] == ORIGINAL_FAMILIES
    assert set(PROCEDURAL) == set(SCHEME)
    assert all(not FAMILY_SPECS[f].procedural for f in ORIGINAL_FAMILIES)


@pytest.mark.parametrize("family", PROCEDURAL)
def test_parts_follow_the_name_scheme_types_pose_and_segment_bound(family: str) -> None:
    for seed in range(12):
        specs = parts(family, seed)
        names = [pt.name for pt in specs]
        assert len(set(names)) == len(names)
        assert all(re.fullmatch(SCHEME[family], n) for n in names), names
        assert all(pt.type in TYPES for pt in specs)
        assert 1 <= len(specs) <= FAMILY_SPECS[family].segments
        assert any(pt.surfaces for pt in specs)  # somewhere to put objects
        yaws = {pt.yaw for pt in specs}
        assert len(yaws) == 1 and abs(yaws.pop()) <= math.radians(YAW_DEG) + 1e-6
        lo = np.min([pt.bounds()[0] for pt in specs], axis=0)
        hi = np.max([pt.bounds()[1] for pt in specs], axis=0)
        assert lo[1] >= MIN_FRONT_Y - 1e-5 and hi[1] <= REACH_Y + 1e-5
        assert -REACH_X - 0.05 <= lo[0] and hi[0] <= REACH_X + 0.05
        assert lo[2] >= -1e-6 and hi[2] < 1.3


@pytest.mark.parametrize("family", PROCEDURAL)
def test_indices_count_from_zero_without_gaps(family: str) -> None:
    for seed in range(12):
        stems: dict[str, list[int]] = {}
        for pt in parts(family, seed):
            m = re.fullmatch(r"(.*)_(\d)", pt.name)
            if m:
                stems.setdefault(m.group(1), []).append(int(m.group(2)))
        assert all(sorted(v) == list(range(len(v))) for v in stems.values())


def test_segmentation_granularity_varies_over_seeds() -> None:
    walls = set()
    for seed in range(40):
        names = {pt.name for pt in parts("proc_shelf", seed)}
        layers = sum(n.startswith("shelf_layer_") for n in names)
        assert 2 <= layers <= 4
        if "shelf_frame" in names:
            walls.add("frame")
            frame = next(pt for pt in parts("proc_shelf", seed) if pt.name == "shelf_frame")
            assert len(frame.rects()) == 3  # one component per wall
        elif "shelf_side_left" in names:
            walls.add("separate")
            assert "shelf_side_right" in names and ("shelf_back" in names or layers == 4)
        else:
            walls.add("absent")
    assert walls == {"frame", "separate", "absent"}


def test_cabinet_drawers_are_containers_in_front_of_the_body_lower_ones_further_out() -> None:
    for seed in range(12):
        specs = {pt.name: pt for pt in parts("proc_cabinet", seed)}
        body = specs.pop("cabinet_body")
        assert 1 <= len(specs) <= 3 and all(pt.type == "container" for pt in specs.values())
        # in the cabinet's own frame the drawers reach out toward the robot (-y)
        fronts = [pt.position[2] for pt in specs.values()]
        assert fronts == sorted(fronts)  # numbered from the bottom
        centre = np.asarray(body.position[:2])
        outs = []
        for name in sorted(specs):
            d = np.asarray(specs[name].position[:2]) - centre
            local_y = -math.sin(body.yaw) * d[0] + math.cos(body.yaw) * d[1]
            outs.append(local_y)
        assert all(y < 0 for y in outs) and outs == sorted(outs)


def test_desk_draws_every_top_that_is_not_a_box() -> None:
    seen = set()
    for seed in range(40):
        specs = {pt.name: pt for pt in parts("proc_desk", seed)}
        top = specs["desk_top"]
        n = len(top.rects())
        assert n == len(top.pieces)  # boards and legs: one component each
        if "desk_basin" in specs:
            seen.add("basin")
            assert specs["desk_basin"].type == "container"
        boards = sum(pc.half_extents[2] < 0.03 for pc in top.pieces)
        seen.add({2: "two boards", 3: "three boards", 4: "four boards", 1: "one board"}[boards])
    assert {"basin", "two boards", "three boards", "four boards", "one board"} <= seen


def test_some_tables_have_a_basin_sunk_flush_into_their_top_and_nothing_over_it() -> None:
    sunk = 0
    for seed in range(40):
        specs = {pt.name: pt for pt in parts("proc_table", seed)}
        if "table_basin" not in specs:
            assert len(specs["table_top"].pieces) == 5  # one board and four legs
            continue
        sunk += 1
        basin, top = specs.pop("table_basin"), specs.pop("table_top")
        assert basin.type == "container" and len(top.pieces) == 8  # four boards round it
        np.testing.assert_allclose(basin.bounds()[1][2], top.bounds()[1][2], atol=1e-5)
        (hole,) = basin.rects()
        for item in specs.values():  # trays, bins and crates stand clear of the hole
            (rect,) = item.rects()
            gap = np.abs(rotation(-hole.yaw) @ (rect.centre - hole.centre)) - hole.half - rect.half
            assert np.any(gap > 0.03), (seed, item.name)
    assert 5 <= sunk <= 20


@pytest.mark.parametrize("family", PROCEDURAL)
def test_same_seed_same_furniture_other_seed_other_furniture(family: str) -> None:
    assert parts(family, 5) == parts(family, 5)
    assert parts(family, 5) != parts(family, 6)


@pytest.mark.parametrize("family", PROCEDURAL)
@pytest.mark.parametrize("seed", SEEDS)
def test_generated_worlds_settle_with_objects_on_or_in_the_furniture(
    family: str, seed: int
) -> None:
    with generate_world(family, seed) as world:
        assert world.objects()
        assert world.settle(240).settled
        labels = compute_labels(world)
        env = [b.name for b in world.parts()]
        for obj in world.objects():
            lo, _ = world.box(obj.name)
            assert lo[2] > 0.01, f"{obj.name} fell to the floor"
            carried = [
                e
                for e in env
                if labels.holds("contact", obj.name, e)
                and (labels.holds("above", obj.name, e) or labels.holds("inside", obj.name, e))
            ]
            assert carried, f"{obj.name} rests on nothing: {labels.true_literals()}"


def test_sim_record_round_trips_turned_parts_and_components() -> None:
    with generate_world("proc_desk", 3) as world:
        state = world.sim_state()
    again = SimState.from_json(state.to_json())
    assert again == state
    assert any(pt.yaw != 0.0 for pt in again.parts)
    with World.from_sim_state(again) as rebuilt:
        for body in rebuilt.parts():
            lo, hi = rebuilt.bc.getAABB(body.id)
            want_lo, want_hi = body.spec.bounds()
            np.testing.assert_allclose(lo, want_lo, atol=1e-4)
            np.testing.assert_allclose(hi, want_hi, atol=1e-4)


def test_records_of_unturned_furniture_carry_no_new_keys() -> None:
    with generate_world("shelf", 0) as world:
        text = world.sim_state().to_json()
    assert '"yaw"' not in text and '"components"' not in text


def _l_top(yaw: float = 0.0) -> PartSpec:
    """An L of two boards at z 0.38-0.4: a front arm 0.8 x 0.2 and a right arm 0.3 x 0.3."""
    pieces = (
        BoxPiece((0.4, 0.1, 0.01), (0.0, -0.15, 0.0)),
        BoxPiece((0.15, 0.15, 0.01), (0.25, 0.1, 0.0)),
    )
    part = PartSpec(
        "desk_top",
        "support",
        (0.0, 0.0, 0.39),
        pieces,
        (0.5, 0.4, 0.3, 1.0),
        (Surface((-0.38, -0.23), (0.38, -0.07), 0.4, 0.3),),
        components=((0,), (1,)),
    )
    return posed((part,), 0.0, 0.7, yaw)[0]


def _world_with(top: PartSpec, spots: dict[str, tuple[float, float, float]]) -> World:
    world = World()
    world.add_part(top)
    for name, (x, y, z) in spots.items():
        world.add_object(thing(name, (0.05, 0.05, 0.05), (x, y, z)))
    world.settle(240)
    return world


def test_an_object_in_the_notch_of_an_l_is_neither_above_nor_inside_it() -> None:
    # notch: x in [-0.4, 0.1], y in [0.65, 0.95] (world); under it the floor
    with _world_with(_l_top(), {"on_arm": (0.25, 0.8, 0.4), "in_notch": (-0.15, 0.85, 0.0)}) as w:
        labels = compute_labels(w)
        assert labels.holds("on", "on_arm", "desk_top")
        # the L's box alone would put it below the top (and the shelf-frame rule inside it)
        for rel in ("above", "below", "inside", "contact"):
            assert not labels.holds(rel, "in_notch", "desk_top"), rel
        assert not labels.relations[0, labels.names.index("in_notch"), RELATIONS.index("above")]


def test_a_turned_part_is_judged_by_its_turned_footprint() -> None:
    yaw = math.radians(30.0)
    top = _l_top(yaw)
    # a point just beyond the turned front arm's far end but inside its world box
    arm = top.rects()[0]
    turn = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    beyond = arm.corners()[1] + turn @ (-0.1, -0.07)  # in front of the arm's front-right corner
    lo, hi = top.bounds()
    assert lo[0] < beyond[0] < hi[0] and lo[1] < beyond[1] < hi[1]
    with _world_with(top, {"beside": (beyond[0], beyond[1], 0.0)}) as w:
        labels = compute_labels(w)
        assert not labels.holds("inside", "beside", "desk_top")
        assert not labels.holds("below", "beside", "desk_top")


def test_original_families_keep_their_labels() -> None:
    """Plain parts skip the component pass: the labels are relation_tensor's as before."""
    from neurosym.relations import relation_tensor
    from neurosym.sim.labels import body_boxes, contact_matrix

    with generate_world("shelf", 2) as world:
        boxes = body_boxes(world)
        want = relation_tensor(boxes, contact=contact_matrix(world, boxes))
        np.testing.assert_array_equal(compute_labels(world).relations, want)
