"""Scenes of furniture as point clouds, for the tests of surfaces and free space."""

from __future__ import annotations

import numpy as np

from neurosym.scene import Scene, validate

TOP = 0.4
#: Where a camera in front of and above the furniture is, as a calibration gives it.
EYE = (0.0, -0.6, 1.2)


def grid(x0, x1, y0, y1, z, step=0.01, keep=None) -> np.ndarray:
    """Points on a horizontal rectangle, ``keep(x, y)`` choosing which (None: all)."""
    xs, ys = np.meshgrid(np.arange(x0, x1 + 1e-9, step), np.arange(y0, y1 + 1e-9, step))
    pts = np.column_stack([xs.ravel(), ys.ravel(), np.full(xs.size, z)])
    return pts if keep is None else pts[keep(pts[:, 0], pts[:, 1])]


def cube(lo, hi, step=0.01) -> np.ndarray:
    """Points on a box's top and its front face (what a camera in front sees of it)."""
    top = grid(lo[0], hi[0], lo[1], hi[1], hi[2], step)
    xs, zs = np.meshgrid(np.arange(lo[0], hi[0] + 1e-9, step), np.arange(lo[2], hi[2], step))
    front = np.column_stack([xs.ravel(), np.full(xs.size, lo[1]), zs.ravel()])
    return np.concatenate([top, front])


def scene(parts: dict[str, tuple[str, str, np.ndarray]], eye=EYE) -> Scene:
    points = np.concatenate([p for _, _, p in parts.values()])
    segment = np.concatenate([np.full(len(p), i) for i, (_, _, p) in enumerate(parts.values())])
    data = {
        "points": points.astype(np.float32),
        "segment": segment.astype(np.int32),
        "names": np.array(list(parts), dtype=np.str_),
        "kind": np.array([k for k, _, _ in parts.values()], dtype=np.str_),
        "types": np.array([t for _, t, _ in parts.values()], dtype=np.str_),
    }
    if eye is not None:
        pose = np.eye(4)
        pose[:3, 3] = eye
        data["camera_to_world"] = pose
    return validate(data, "scene.npz")


def legs(x0, x1, y0, y1) -> np.ndarray:
    """A table's legs as a few vertical point columns (they only make the box reach the floor)."""
    zs = np.arange(0.0, TOP, 0.02)
    cols = [(x, y) for x in (x0, x1) for y in (y0, y1)]
    return np.concatenate([np.column_stack([np.full(len(zs), x), np.full(len(zs), y), zs])
                           for x, y in cols])  # fmt: skip
