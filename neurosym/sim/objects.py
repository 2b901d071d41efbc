"""The object library: boxes, chip boxes, cans and vetted meshes, split train / held-out.

The held-out split exists to measure generalisation, so it differs from the
training split in two ways a model could overfit to: shape *parameters*
(flat boxes, tall cans) and whole *meshes* (a fixed list of mesh ids).
Sampling is pure numpy; nothing here touches the engine.
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass

import numpy as np
import pybullet_data

from neurosym.sim.errors import FamilyError

SPLITS: tuple[str, ...] = ("train", "heldout", "all")
SHAPES: tuple[str, ...] = ("box", "chip", "cylinder", "mesh")
#: Name stem per shape; meshes are named after their library entry.
STEMS = {"box": "box", "chip": "chips", "cylinder": "can"}
#: Cans taller than this (height / diameter) are held out; training cans stay
#: below it by FAMILY_GAP, so that the two families do not blur into each other.
TALL_CAN_ASPECT = 1.5
#: Boxes flatter than this (height / smaller footprint side) are held out (same gap).
FLAT_BOX_RATIO = 0.5
#: Relative gap between a training family and its held-out neighbour.
FAMILY_GAP = 0.1
#: Range of a mesh's largest extent after scaling (metres).
MESH_EXTENT = (0.05, 0.13)
MASS = (0.05, 0.4)
FRICTION = (0.5, 1.0)

PALETTE: dict[str, tuple[float, float, float]] = {
    "red": (0.85, 0.12, 0.1),
    "green": (0.15, 0.7, 0.2),
    "blue": (0.12, 0.25, 0.85),
    "yellow": (0.95, 0.85, 0.1),
    "orange": (0.95, 0.5, 0.05),
    "purple": (0.55, 0.2, 0.7),
    "cyan": (0.1, 0.75, 0.8),
    "pink": (0.95, 0.45, 0.65),
    "white": (0.92, 0.92, 0.9),
    "black": (0.12, 0.12, 0.12),
}


@dataclass(frozen=True)
class MeshEntry:
    """A mesh of pybullet_data usable as an object (vetted to load in a few ms)."""

    name: str
    file: str
    split: str

    @property
    def path(self) -> str:
        return os.path.join(pybullet_data.getDataPath(), self.file)


# random_urdfs ids whose meshes load fast (< 40 kB) and are not slivers
# (smallest extent >= 0.35 of the largest); the held-out ones are a fixed subset.
_TRAIN_IDS = (
    3,
    4,
    8,
    10,
    12,
    17,
    18,
    19,
    22,
    28,
    30,
    31,
    35,
    37,
    40,
    42,
    43,
    44,
    46,
    49,
    53,
    55,
    56,
    62,
    65,
    67,
    71,
    73,
    79,
    82,
    87,
    94,
)
_HELDOUT_IDS = (13, 29, 41, 50, 63, 77, 92, 95)

MESHES: dict[str, MeshEntry] = {
    "duck": MeshEntry("duck", "duck_vhacd.obj", "train"),
    "lego": MeshEntry("lego", "lego/lego_vhacd.obj", "train"),
    "mug": MeshEntry("mug", "objects/mug_col.obj", "heldout"),
    "teddy": MeshEntry("teddy", "teddy2_VHACD_CHs.obj", "heldout"),
}
for _i in _TRAIN_IDS + _HELDOUT_IDS:
    _split = "heldout" if _i in _HELDOUT_IDS else "train"
    MESHES[f"mesh_{_i:03d}"] = MeshEntry(
        f"mesh_{_i:03d}", f"random_urdfs/{_i:03d}/{_i:03d}.obj", _split
    )


@dataclass(frozen=True)
class ObjectSpec:
    """One movable object: what it is and where it is.

    ``size`` is the full extent of the shape in its own frame (for a can
    ``(2r, 2r, h)``, for a mesh the scaled extent of its vertices).  ``mesh``
    is a key of :data:`MESHES`, never a file path, so a scene from outside
    cannot make the engine open arbitrary files.
    """

    name: str
    shape: str
    size: tuple[float, float, float]
    mass: float
    friction: float
    colour: tuple[float, float, float, float]
    split: str
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    orientation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    mesh: str | None = None
    scale: float | None = None


@functools.cache
def mesh_vertices(key: str) -> np.ndarray:
    """Unscaled vertices (V, 3) of a library mesh, read from its .obj (all of its parts)."""
    with open(MESHES[key].path) as fh:
        rows = [line.split()[1:4] for line in fh if line.startswith("v ")]
    verts = np.asarray(rows, float)
    verts.setflags(write=False)
    return verts


def mesh_bounds(key: str) -> tuple[np.ndarray, np.ndarray]:
    """Unscaled vertex bounds (lo, hi) of a library mesh."""
    v = mesh_vertices(key)
    return v.min(axis=0), v.max(axis=0)


def meshes(split: str) -> tuple[str, ...]:
    """Library mesh keys of a split, in a fixed order."""
    _check_split(split)
    return tuple(k for k, m in MESHES.items() if split == "all" or m.split == split)


def _check_split(split: str) -> None:
    if split not in SPLITS:
        raise FamilyError(f"unknown object split {split!r}; use one of {', '.join(SPLITS)}.")


def _r(x: float) -> float:
    return float(round(float(x), 5))


def _pick_split(rng: np.random.Generator, split: str) -> str:
    return split if split != "all" else ("heldout" if rng.random() < 0.25 else "train")


def _box_size(rng: np.random.Generator, split: str) -> tuple[float, float, float]:
    x, y = rng.uniform(0.04, 0.1, size=2) if split == "train" else rng.uniform(0.07, 0.12, size=2)
    side = min(x, y)
    if split == "train":
        z = rng.uniform(max(0.04, (1 + FAMILY_GAP) * FLAT_BOX_RATIO * side), 0.12)
    else:
        z = rng.uniform(0.025, (1 - FAMILY_GAP) * FLAT_BOX_RATIO * side)
    return _r(x), _r(y), _r(z)


def _can_size(rng: np.random.Generator, split: str) -> tuple[float, float, float]:
    if split == "train":
        aspect = rng.uniform(0.5, (1 - FAMILY_GAP) * TALL_CAN_ASPECT)
    else:
        aspect = rng.uniform((1 + FAMILY_GAP) * TALL_CAN_ASPECT, 2.5)
    r_lo, r_hi = max(0.02, 0.03 / (2 * aspect)), min(0.045, 0.15 / (2 * aspect))
    r = rng.uniform(r_lo, r_hi)
    return _r(2 * r), _r(2 * r), _r(2 * r * aspect)


def sample_object(rng: np.random.Generator, split: str = "train") -> ObjectSpec:
    """A random object of the split, named by colour and shape (``red_box``).

    The name is not yet unique; :func:`unique_name` adds a suffix for duplicates.
    """
    _check_split(split)
    which = _pick_split(rng, split)
    shape = str(rng.choice(SHAPES, p=(0.3, 0.15, 0.25, 0.3)))
    if shape == "chip" and which == "heldout":
        shape = "box"  # chip boxes have no held-out variant: give the draw to flat boxes
    colour_name = str(rng.choice(list(PALETTE)))
    rgb = np.clip(np.asarray(PALETTE[colour_name]) + rng.uniform(-0.05, 0.05, size=3), 0.0, 1.0)
    colour = (_r(rgb[0]), _r(rgb[1]), _r(rgb[2]), 1.0)
    mass, friction = _r(rng.uniform(*MASS)), _r(rng.uniform(*FRICTION))
    mesh = scale = None
    if shape == "box":
        size = _box_size(rng, which)
    elif shape == "chip":
        size = (
            _r(rng.uniform(0.06, 0.1)),
            _r(rng.uniform(0.02, 0.035)),
            _r(rng.uniform(0.1, 0.15)),
        )
    elif shape == "cylinder":
        size = _can_size(rng, which)
    else:
        keys = meshes(which)
        mesh = str(keys[int(rng.integers(len(keys)))])
        lo, hi = mesh_bounds(mesh)
        scale = _r(rng.uniform(*MESH_EXTENT) / float(np.max(hi - lo)))
        ext = (hi - lo) * scale
        size = (_r(ext[0]), _r(ext[1]), _r(ext[2]))
    name = mesh if mesh is not None else f"{colour_name}_{STEMS[shape]}"
    return ObjectSpec(name, shape, size, mass, friction, colour, which, mesh=mesh, scale=scale)


def unique_name(base: str, taken: set[str] | frozenset[str]) -> str:
    """``base``, or ``base_2``, ``base_3``... whichever is free."""
    if base not in taken:
        return base
    k = 2
    while f"{base}_{k}" in taken:
        k += 1
    return f"{base}_{k}"
