"""Ground-truth relations in real physics, against hand-checked configurations."""

from __future__ import annotations

import numpy as np
from simkit import TABLE_TOP, slab, thing

from neurosym.relations import RELATIONS, relation_tensor
from neurosym.sim.camera import CameraSpec, render
from neurosym.sim.furniture import open_box
from neurosym.sim.labels import compute_labels, contact_matrix, newly_hidden
from neurosym.sim.world import World


def test_box_resting_on_a_shelf_layer_is_on_it_and_below_the_next() -> None:
    with World() as world:
        world.add_part(slab("shelf_bottom", (-0.4, 0.5, 0.08), (0.4, 0.8, 0.1)))
        world.add_part(slab("shelf_top", (-0.4, 0.5, 0.38), (0.4, 0.8, 0.4)))
        world.add_object(thing("red_box", (0.06, 0.06, 0.1), (0.0, 0.65, 0.1)))
        world.settle()
        labels = compute_labels(world)
        assert labels.holds("on", "red_box", "shelf_bottom")
        assert labels.holds("above", "red_box", "shelf_bottom")
        assert labels.holds("contact", "red_box", "shelf_bottom")
        assert labels.holds("below", "red_box", "shelf_top")
        assert not labels.holds("contact", "red_box", "shelf_top")
        assert not labels.holds("on", "shelf_bottom", "red_box")
        assert labels.holds("above", "shelf_top", "shelf_bottom")


def test_object_in_a_drawer_is_inside_it() -> None:
    with World() as world:
        world.add_part(
            open_box(
                "drawer",
                "container",
                (-0.15, 0.3, 0.3),
                (0.3, 0.3, 0.12),
                0.012,
                (0.4, 0.3, 0.2, 1.0),
            )
        )
        world.add_object(thing("can", (0.06, 0.06, 0.08), (0.0, 0.45, 0.312), shape="cylinder"))
        world.settle()
        labels = compute_labels(world)
        assert labels.holds("inside", "can", "drawer")
        assert labels.holds("contact", "can", "drawer")
        assert not labels.holds("inside", "drawer", "can")


def test_two_boxes_side_by_side_on_a_table_are_left_and_right(table_world: World) -> None:
    table_world.add_object(thing("a", (0.06, 0.06, 0.06), (-0.1, 0.6, TABLE_TOP)))
    table_world.add_object(thing("b", (0.06, 0.08, 0.1), (0.1, 0.62, TABLE_TOP)))
    table_world.settle()
    labels = compute_labels(table_world)
    assert labels.holds("left", "a", "b") and labels.holds("right", "b", "a")
    assert not labels.holds("left", "b", "a")
    assert not labels.holds("front", "a", "b") and not labels.holds("behind", "a", "b")
    assert not labels.holds("contact", "a", "b")
    assert labels.holds("on", "a", "table") and labels.holds("on", "b", "table")


def test_contact_follows_the_engine_distance(table_world: World) -> None:
    table_world.add_object(thing("a", (0.06, 0.06, 0.06), (0.0, 0.6, TABLE_TOP)))
    table_world.add_object(thing("near", (0.06, 0.06, 0.06), (0.063, 0.6, TABLE_TOP)))
    table_world.add_object(thing("far", (0.06, 0.06, 0.06), (-0.08, 0.6, TABLE_TOP)))
    contact = contact_matrix(table_world)
    i, near, far = (table_world.names.index(n) for n in ("a", "near", "far"))
    assert contact[i, near] and contact[near, i]
    assert not contact[i, far]


def test_labels_go_through_the_project_relation_definition(table_world: World) -> None:
    table_world.add_object(thing("a", (0.05, 0.05, 0.05), (0.0, 0.6, TABLE_TOP)))
    table_world.settle()
    labels = compute_labels(table_world)
    again = relation_tensor(labels.boxes, contact=labels.contact)
    np.testing.assert_array_equal(labels.relations, again)
    assert labels.relations.shape == (2, 2, len(RELATIONS))
    assert labels.kind == ("environment", "object") and labels.types == ("support", "box")
    np.testing.assert_allclose(labels.position[1], labels.boxes.centre[1])
    np.testing.assert_allclose(np.linalg.norm(labels.orientation, axis=1), 1.0, atol=1e-6)


def test_newly_hidden_flags_an_object_that_went_behind_a_wall(table_world: World) -> None:
    table_world.camera = CameraSpec((0.0, -0.4, 1.2), (0.0, 0.6, 0.3))
    table_world.add_object(thing("wall", (0.4, 0.05, 0.3), (0.0, 0.5, TABLE_TOP), mass=2.0))
    pebble = table_world.add_object(thing("pebble", (0.04, 0.04, 0.04), (0.3, 0.4, TABLE_TOP)))
    table_world.settle()
    before = compute_labels(table_world, render(table_world))
    table_world.bc.resetBasePositionAndOrientation(
        pebble.id, (0.0, 0.58, TABLE_TOP + 0.021), (0, 0, 0, 1)
    )
    table_world.settle()
    after = compute_labels(table_world, render(table_world))
    assert before.visible[before.names.index("pebble")]
    assert newly_hidden(before, after) == ("pebble",)
    assert after.hidden() == ("pebble",)
