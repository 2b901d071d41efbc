"""Builders of hand-made worlds for the simulator tests.

Most tests build their furniture and objects explicitly, in metres and the
world frame (+x right, +y away from the robot, +z up), so that the expected
relation or skill outcome can be read off the numbers in the test.
"""

from __future__ import annotations

import pybullet as p

from neurosym.sim.furniture import BoxPiece, PartSpec, Surface
from neurosym.sim.objects import ObjectSpec

#: A 0.8 x 0.6 table top (as one slab) whose top is at TABLE_TOP, centred at (0, 0.6).
TABLE_TOP = 0.4


def slab(name: str, lo: tuple, hi: tuple, type_: str = "support", room: float = 0.3) -> PartSpec:
    """A one-box environment part with its top as a surface."""
    centre = tuple((a + b) / 2 for a, b in zip(lo, hi, strict=True))
    half = tuple((b - a) / 2 for a, b in zip(lo, hi, strict=True))
    surface = Surface((lo[0] + 0.02, lo[1] + 0.02), (hi[0] - 0.02, hi[1] - 0.02), hi[2], room)
    return PartSpec(
        name, type_, centre, (BoxPiece(half, (0.0, 0.0, 0.0)),), (0.5, 0.4, 0.3, 1.0), (surface,)
    )


def thing(
    name: str,
    size: tuple[float, float, float],
    bottom_centre: tuple[float, float, float],
    shape: str = "box",
    yaw: float = 0.0,
    mass: float = 0.2,
    friction: float = 0.7,
) -> ObjectSpec:
    """An object resting (1 mm above) at a bottom-centre."""
    x, y, z = bottom_centre
    orn = p.getQuaternionFromEuler((0.0, 0.0, yaw))
    return ObjectSpec(
        name,
        shape,
        size,
        mass,
        friction,
        (0.9, 0.1, 0.1, 1.0),
        "train",
        (x, y, z + size[2] / 2 + 0.001),
        tuple(orn),
    )
