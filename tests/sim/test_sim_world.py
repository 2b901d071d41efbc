"""World lifetime, lookup errors and the exact per-body boxes."""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pytest
from simkit import TABLE_TOP, thing

from neurosym.errors import NeurosymError
from neurosym.sim.errors import SkillError
from neurosym.sim.objects import MESHES, ObjectSpec, mesh_bounds
from neurosym.sim.world import World


def test_worlds_are_independent_clients_and_close_cleanly() -> None:
    with World() as a, World() as b:
        assert a.bc._client != b.bc._client
        a.add_object(thing("cube", (0.05, 0.05, 0.05), (0.0, 0.5, 0.2)))
        assert b.names == ()
        a.step(10)
    assert a.closed and b.closed
    a.close()  # closing twice is harmless


def test_unknown_name_is_a_user_error_with_a_suggestion(table_world: World) -> None:
    with pytest.raises(SkillError, match="Did you mean table") as err:
        table_world.body("tabel")
    assert isinstance(err.value, NeurosymError)


def test_segment_order_is_parts_then_objects(table_world: World) -> None:
    table_world.add_object(thing("cube", (0.05, 0.05, 0.05), (0.0, 0.5, TABLE_TOP)))
    assert table_world.names == ("table", "cube")
    assert [b.kind for b in table_world.bodies] == ["environment", "object"]


def test_box_of_a_yawed_can_is_exact_where_the_engine_aabb_is_not(table_world: World) -> None:
    r, h = 0.03, 0.1
    spec = thing("can", (2 * r, 2 * r, h), (0.0, 0.6, TABLE_TOP), shape="cylinder", yaw=math.pi / 4)
    body = table_world.add_object(spec)
    lo, hi = table_world.box("can")
    np.testing.assert_allclose(hi[:2] - lo[:2], [2 * r, 2 * r], atol=1e-6)
    engine_lo, engine_hi = table_world.bc.getAABB(body.id)
    assert engine_hi[0] - engine_lo[0] > 2 * r * 1.3  # why the project does not use getAABB


def test_box_of_a_rotated_mesh_matches_its_vertices(table_world: World) -> None:
    lo, hi = mesh_bounds("duck")
    scale = 0.1 / float(np.max(hi - lo))
    orn = p.getQuaternionFromEuler((0.4, -0.3, 1.1))
    spec = ObjectSpec(
        "duck",
        "mesh",
        tuple((hi - lo) * scale),
        0.1,
        0.6,
        (1, 1, 0, 1),
        "train",
        (0.0, 0.6, 1.0),
        tuple(orn),
        mesh="duck",
        scale=scale,
    )
    table_world.add_object(spec)
    box_lo, box_hi = table_world.box("duck")
    verts = np.loadtxt(
        [ln[2:] for ln in open(MESHES["duck"].path) if ln.startswith("v ")], usecols=(0, 1, 2)
    )
    local = (verts - (lo + hi) / 2) * scale
    rot = np.asarray(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
    world_pts = local @ rot.T + np.array([0.0, 0.6, 1.0])
    np.testing.assert_allclose(box_lo, world_pts.min(axis=0), atol=1e-9)
    np.testing.assert_allclose(box_hi, world_pts.max(axis=0), atol=1e-9)


def test_settle_is_bounded_and_reports_rest(table_world: World) -> None:
    table_world.add_object(thing("cube", (0.05, 0.05, 0.05), (0.0, 0.6, TABLE_TOP + 0.05)))
    result = table_world.settle(max_steps=400)
    assert result.settled and result.steps <= 400
    assert table_world.box("cube")[0][2] == pytest.approx(TABLE_TOP, abs=0.002)


def test_remove_object_refuses_environment_parts(table_world: World) -> None:
    with pytest.raises(SkillError, match="environment"):
        table_world.remove_object("table")
