"""What declared types tell the geometry (neurosym.planner.containers)."""

from __future__ import annotations

import dataclasses

import numpy as np
from surfacekit import TOP, cube, scene

from neurosym.lang.domain import parse_domain
from neurosym.planner.containers import flat_bottomed, frames, known_containers, may_contain

DOMAIN = parse_domain("""(define (domain crates)
  (:types support container frame - environment  box mesh - movable  crate - box)
  (:relations above contact)
  (:skill push :object (?o) :parameters ((dx -0.1 0.1)) :doc "push it"))
""")


def typed(*types: str):
    """A scene of one small cube per declared type, in order."""
    parts = {f"s{i}": ("environment" if t in ("support", "container", "frame") else "object", t,
                       cube((0.1 * i, 0.4, TOP), (0.1 * i + 0.04, 0.44, TOP + 0.04)))
             for i, t in enumerate(types)}  # fmt: skip
    return scene(parts)


def test_a_subtype_of_box_stands_on_a_flat_bottom_and_a_mesh_does_not():
    s = typed("support", "crate", "box", "mesh", "")
    assert flat_bottomed(s, DOMAIN).tolist() == [False, True, True, False, False]


def test_without_types_nothing_is_known():
    s = dataclasses.replace(typed("container", "frame", "box"), types=None)
    for known in (flat_bottomed, frames, known_containers):
        assert not known(s, DOMAIN).any()
    assert may_contain(s, DOMAIN).all()


def test_containers_and_frames_as_declared():
    s = typed("container", "frame", "support", "box", "")
    assert known_containers(s, DOMAIN).tolist() == [True, False, False, False, False]
    assert frames(s, DOMAIN).tolist() == [False, True, False, False, False]
    assert may_contain(s, DOMAIN).tolist() == [True, False, False, False, True]


def test_a_domain_without_the_types_declares_none():
    bare = parse_domain("""(define (domain bare)
      (:relations above contact)
      (:skill push :object (?o) :parameters ((dx -0.1 0.1)) :doc "push it"))
    """)
    s = typed("box", "frame")
    assert not flat_bottomed(s, bare).any() and not frames(s, bare).any()
    assert np.all(may_contain(s, bare))
