"""The object libraries: boxes, chip boxes, cans and meshes, each split train / held-out.

The held-out split exists to measure generalisation, so it differs from the
training split in two ways a model could overfit to: shape *parameters*
(flat boxes, tall cans) and whole *meshes*.  Two libraries share that rule:

- ``classic``, the one the first shipped model was trained on (and still the
  default, so its data stays reproducible): boxes, chip boxes, cans and 44
  vetted meshes, held out by a fixed list of mesh ids.
- ``extended``: the classic shapes plus primitive variations (elongated bars,
  thin plates, tall bottles, small and large cubes), each with a training and
  a held-out parameter band (:data:`BANDS`), and every usable mesh of
  pybullet_data's ``random_urdfs`` (:func:`mesh_split` decides its split from
  a hash of its folder name).  Nothing it holds out is in the classic
  training split either, so a model trained on either library meets the
  extended held-out set unseen.

Every object fits a parallel gripper across its narrower side
(:data:`GRASP_WIDTH`); the skills hold objects with an idealised constraint,
so the bound is what keeps the data honest about a real hand.  Sampling is
pure numpy; nothing here touches the engine.
"""

from __future__ import annotations

import functools
import hashlib
import os
from dataclasses import dataclass

import numpy as np
import pybullet_data

from neurosym.sim.errors import FamilyError

SPLITS: tuple[str, ...] = ("train", "heldout", "all")
LIBRARIES: tuple[str, ...] = ("classic", "extended")
SHAPES: tuple[str, ...] = ("box", "chip", "cylinder", "mesh")
#: Name stem per shape; meshes are named after their library entry.
STEMS = {"box": "box", "chip": "chips", "cylinder": "can"}
#: Narrower footprint side (metres) a parallel gripper can close on: a 2 cm
#: block to the 14 cm opening of a Robotiq 2F-140.
GRASP_WIDTH = (0.02, 0.14)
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
#: The classic library's meshes, in the order its sampler indexes them.
CLASSIC_MESHES: tuple[str, ...] = tuple(MESHES)
#: Folders of pybullet_data's random_urdfs (000 to 999), all in the extended library.
RANDOM_URDFS = 1000
#: Share of random_urdfs meshes the hash rule holds out.
HELDOUT_SHARE = 0.2


def mesh_split(folder: str) -> str:
    """The split of a random_urdfs folder (``"042"``): fixed for the classic meshes, else hashed.

    A mesh is held out when the first byte of the SHA-256 of its folder name
    is below ``HELDOUT_SHARE * 256``: deterministic, independent of the order
    or number of meshes, and the same on every machine.  The classic meshes
    keep the split the first shipped model was trained with, so no mesh it saw in
    training is ever held out.
    """
    key = f"mesh_{folder}"
    if key in CLASSIC_MESHES:
        return MESHES[key].split
    first = hashlib.sha256(folder.encode()).digest()[0]
    return "heldout" if first < HELDOUT_SHARE * 256 else "train"


for _i in range(RANDOM_URDFS):
    _folder = f"{_i:03d}"
    if f"mesh_{_folder}" not in MESHES:
        MESHES[f"mesh_{_folder}"] = MeshEntry(
            f"mesh_{_folder}", f"random_urdfs/{_folder}/{_folder}.obj", mesh_split(_folder)
        )

#: Primitive variations of the extended library: the parameter each split draws, by band.
#: ``bar``: long / short footprint side; ``plate``: long / short side of a 1-1.8 cm slab;
#: ``bottle``: height / diameter; ``small`` and ``large``: a cube's side (metres).
BANDS: dict[str, dict[str, tuple[float, float]]] = {
    "bar": {"train": (2.0, 3.0), "heldout": (3.3, 4.5)},
    "plate": {"train": (1.0, 1.4), "heldout": (1.6, 2.2)},
    "bottle": {"train": (2.6, 3.2), "heldout": (3.5, 4.2)},
    "small": {"train": (0.03, 0.038), "heldout": (0.02, 0.027)},
    "large": {"train": (0.1, 0.115), "heldout": (0.125, 0.14)},
}
#: What the extended library draws, with which probability.
EXTENDED_KINDS: dict[str, float] = {
    "box": 0.15,
    "chip": 0.05,
    "cylinder": 0.1,
    "bar": 0.1,
    "plate": 0.1,
    "bottle": 0.1,
    "small": 0.05,
    "large": 0.05,
    "mesh": 0.3,
}
#: Engine shape and name stem of each primitive variation.
VARIATION_SHAPES = {
    "bar": ("box", "bar"),
    "plate": ("box", "plate"),
    "bottle": ("cylinder", "bottle"),
    "small": ("box", "cube"),
    "large": ("box", "cube"),
}
#: Extended meshes whose smallest extent is below this share of their largest are slivers.
MIN_MESH_RATIO = 0.2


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


def mesh_scale_range(key: str) -> tuple[float, float] | None:
    """Scales at which a mesh is a usable extended-library object, or None if there are none.

    Usable means finite vertices, not a sliver (:data:`MIN_MESH_RATIO`), a
    largest extent in :data:`MESH_EXTENT` and a narrower footprint side the
    gripper can close on (:data:`GRASP_WIDTH`).  Some random_urdfs files hold
    NaN vertices; those and the slivers are skipped.
    """
    verts = mesh_vertices(key)
    if len(verts) < 4 or not np.all(np.isfinite(verts)):
        return None
    ext = verts.max(axis=0) - verts.min(axis=0)
    if float(ext.min()) < MIN_MESH_RATIO * float(ext.max()):
        return None
    longest, grip = float(ext.max()), float(ext[:2].min())
    lo = max(MESH_EXTENT[0] / longest, GRASP_WIDTH[0] / grip)
    hi = min(MESH_EXTENT[1] / longest, GRASP_WIDTH[1] / grip)
    return (lo, hi) if lo <= hi else None


@functools.cache
def meshes(split: str, library: str = "classic") -> tuple[str, ...]:
    """Mesh keys of a library's split, in a fixed order (extended: usable ones only)."""
    _check_split(split)
    _check_library(library)
    keys = CLASSIC_MESHES if library == "classic" else tuple(MESHES)
    chosen = tuple(k for k in keys if split == "all" or MESHES[k].split == split)
    if library == "extended":
        chosen = tuple(k for k in chosen if mesh_scale_range(k) is not None)
    return chosen


def _check_split(split: str) -> None:
    if split not in SPLITS:
        raise FamilyError(f"unknown object split {split!r}; use one of {', '.join(SPLITS)}.")


def _check_library(library: str) -> None:
    if library not in LIBRARIES:
        raise FamilyError(
            f"unknown object library {library!r}; use one of {', '.join(LIBRARIES)}."
        )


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


def _variation_size(rng: np.random.Generator, kind: str, split: str) -> tuple[float, ...]:
    """Full extent of a primitive variation drawn from its ``split`` band (:data:`BANDS`)."""
    value = rng.uniform(*BANDS[kind][split])
    if kind == "bar":
        short = rng.uniform(0.03, min(0.045, 0.17 / value))
        return _r(short * value), _r(short), _r(rng.uniform(0.03, 0.06))
    if kind == "plate":
        short = rng.uniform(0.06, min(0.1, 0.18 / value))
        return _r(short * value), _r(short), _r(rng.uniform(0.01, 0.018))
    if kind == "bottle":
        diameter = rng.uniform(0.035, min(0.055, 0.2 / value))
        return _r(diameter), _r(diameter), _r(diameter * value)
    return _r(value), _r(value), _r(value)  # a small or large cube


def _appearance(rng: np.random.Generator) -> tuple[str, tuple[float, ...], float, float]:
    colour_name = str(rng.choice(list(PALETTE)))
    rgb = np.clip(np.asarray(PALETTE[colour_name]) + rng.uniform(-0.05, 0.05, size=3), 0.0, 1.0)
    colour = (_r(rgb[0]), _r(rgb[1]), _r(rgb[2]), 1.0)
    return colour_name, colour, _r(rng.uniform(*MASS)), _r(rng.uniform(*FRICTION))


def sample_object(
    rng: np.random.Generator, split: str = "train", library: str = "classic"
) -> ObjectSpec:
    """A random object of the split, named by colour and shape (``red_box``).

    The name is not yet unique; :func:`unique_name` adds a suffix for duplicates.
    """
    _check_split(split)
    _check_library(library)
    which = _pick_split(rng, split)
    if library == "extended":
        return _sample_extended(rng, which)
    shape = str(rng.choice(SHAPES, p=(0.3, 0.15, 0.25, 0.3)))
    if shape == "chip" and which == "heldout":
        shape = "box"  # chip boxes have no held-out variant: give the draw to flat boxes
    colour_name, colour, mass, friction = _appearance(rng)
    mesh = scale = None
    if shape == "box":
        size = _box_size(rng, which)
    elif shape == "chip":
        size = _chip_size(rng)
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


def _chip_size(rng: np.random.Generator) -> tuple[float, float, float]:
    return (
        _r(rng.uniform(0.06, 0.1)),
        _r(rng.uniform(0.02, 0.035)),
        _r(rng.uniform(0.1, 0.15)),
    )


def _sample_extended(rng: np.random.Generator, which: str) -> ObjectSpec:
    kinds = tuple(EXTENDED_KINDS)
    kind = str(rng.choice(kinds, p=tuple(EXTENDED_KINDS.values())))
    if kind == "chip" and which == "heldout":
        kind = "box"  # as in the classic library
    colour_name, colour, mass, friction = _appearance(rng)
    if kind == "mesh":
        keys = meshes(which, "extended")
        mesh = str(keys[int(rng.integers(len(keys)))])
        lo, hi = mesh_bounds(mesh)
        scale = _r(rng.uniform(*mesh_scale_range(mesh)))
        ext = (hi - lo) * scale
        size = (_r(ext[0]), _r(ext[1]), _r(ext[2]))
        return ObjectSpec(mesh, "mesh", size, mass, friction, colour, which, mesh=mesh, scale=scale)
    if kind in VARIATION_SHAPES:
        shape, stem = VARIATION_SHAPES[kind]
        size = _variation_size(rng, kind, which)
    elif kind == "chip":
        shape, stem, size = "chip", STEMS["chip"], _chip_size(rng)
    elif kind == "box":
        shape, stem, size = "box", STEMS["box"], _box_size(rng, which)
    else:
        shape, stem, size = "cylinder", STEMS["cylinder"], _can_size(rng, which)
    return ObjectSpec(f"{colour_name}_{stem}", shape, size, mass, friction, colour, which)


def unique_name(base: str, taken: set[str] | frozenset[str]) -> str:
    """``base``, or ``base_2``, ``base_3``... whichever is free."""
    if base not in taken:
        return base
    k = 2
    while f"{base}_{k}" in taken:
        k += 1
    return f"{base}_{k}"
