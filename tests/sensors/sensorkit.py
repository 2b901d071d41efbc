"""Builders for the sensor tests: a hand-made RGB-D frame and the from-rgbd command line.

The synthetic frame is a 64 x 48 camera looking straight down from 1 m at a
floor-level slab (id 1, depth 1.0 m) with a box on it (id 2, depth 0.9 m),
so every expected point can be read off the numbers here.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from neurosym.sensors.rgbd import Intrinsics, RGBDFrame, SegmentName

W, H = 64, 48
INTRINSICS = Intrinsics(fx=60.0, fy=60.0, cx=31.5, cy=23.5, width=W, height=H)
#: Camera 1 m above the world origin looking down: camera x = world x, camera y = world -y.
LOOKING_DOWN = np.array(
    [[1.0, 0.0, 0.0, 0.0], [0.0, -1.0, 0.0, 0.0], [0.0, 0.0, -1.0, 1.0], [0.0, 0.0, 0.0, 1.0]]
)
NAMES = (SegmentName(1, "slab", "environment"), SegmentName(2, "block", "object"))


def synthetic_frame() -> RGBDFrame:
    depth = np.zeros((H, W))
    mask = np.zeros((H, W), np.int64)
    depth[4:44, 4:60], mask[4:44, 4:60] = 1.0, 1
    depth[18:30, 24:40], mask[18:30, 24:40] = 0.9, 2
    rgb = np.zeros((H, W, 3), np.uint8)
    rgb[mask == 1], rgb[mask == 2] = (120, 90, 60), (200, 20, 20)
    return RGBDFrame(depth, mask, INTRINSICS, LOOKING_DOWN.copy(), rgb)


def rgbd_argv(paths: dict[str, Path], out: Path, *extra: str) -> list[str]:
    """``neurosym scene from-rgbd`` arguments for the files of :func:`save_frame`."""
    argv = ["scene", "from-rgbd", "--out", str(out)]
    for key in ("depth", "mask", "intrinsics", "extrinsics", "names", "rgb"):
        if key in paths:
            argv += [f"--{key}", str(paths[key])]
    return argv + list(extra)
