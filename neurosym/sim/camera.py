"""A randomised partial-view depth camera and its deprojection to world points.

The camera stands behind and above the robot, looking down at the furniture,
so that lower shelf layers, drawer interiors and objects behind others are
partly or wholly hidden: the partial views the planner has to live with.
Rendering uses the engine's CPU TinyRenderer (no display, about 20 ms at
320x240); its depth buffer is deprojected through the inverse of the same
view and projection matrices.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pybullet as p

if TYPE_CHECKING:
    from neurosym.sim.world import World

#: Nominal camera position (metres); each episode moves it by up to CAMERA_JITTER per axis.
CAMERA_EYE = (0.0, -0.45, 1.25)
CAMERA_JITTER = 0.2
#: The aim is turned by up to this much (degrees) in yaw and in pitch from the furniture centre.
AIM_JITTER_DEG = 10.0
WIDTH, HEIGHT = 320, 240
#: Vertical field of view (degrees).
FOV_DEG = 60.0
NEAR, FAR = 0.05, 5.0


@dataclass(frozen=True)
class CameraSpec:
    """A pinhole camera: eye, look-at target, up vector, vertical fov, image size, clip planes."""

    eye: tuple[float, float, float]
    target: tuple[float, float, float]
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    fov: float = FOV_DEG
    width: int = WIDTH
    height: int = HEIGHT
    near: float = NEAR
    far: float = FAR

    def view_matrix(self) -> list[float]:
        return list(p.computeViewMatrix(self.eye, self.target, self.up))

    def projection_matrix(self) -> list[float]:
        return list(
            p.computeProjectionMatrixFOV(self.fov, self.width / self.height, self.near, self.far)
        )


@dataclass(frozen=True)
class Observation:
    """One rendered view: world points of segment bodies, their body ids and colours.

    ``pixels`` counts every segment body's visible pixels, also those of
    bodies too small to count as observed.
    """

    points: np.ndarray  # float32 (N, 3)
    body: np.ndarray  # int32 (N,) engine body id of each point
    rgb: np.ndarray  # uint8 (N, 3)
    pixels: dict[int, int]
    camera: CameraSpec


def _r(x: float) -> float:
    return float(round(float(x), 6))


def sample_camera(rng: np.random.Generator, look_at: np.ndarray) -> CameraSpec:
    """A camera near CAMERA_EYE aimed at ``look_at`` give or take AIM_JITTER_DEG."""
    eye = np.asarray(CAMERA_EYE) + rng.uniform(-CAMERA_JITTER, CAMERA_JITTER, size=3)
    d = np.asarray(look_at, float) - eye
    dist = float(np.linalg.norm(d))
    yaw = math.atan2(d[1], d[0]) + math.radians(rng.uniform(-AIM_JITTER_DEG, AIM_JITTER_DEG))
    pitch = math.asin(d[2] / dist) + math.radians(rng.uniform(-AIM_JITTER_DEG, AIM_JITTER_DEG))
    direction = np.array(
        [math.cos(pitch) * math.cos(yaw), math.cos(pitch) * math.sin(yaw), math.sin(pitch)]
    )
    target = eye + dist * direction
    return CameraSpec(
        (_r(eye[0]), _r(eye[1]), _r(eye[2])), (_r(target[0]), _r(target[1]), _r(target[2]))
    )


def deproject(depth: np.ndarray, camera: CameraSpec, mask: np.ndarray | None = None) -> np.ndarray:
    """World points of an OpenGL depth buffer (H, W, values in [0, 1]).

    Returns (H, W, 3) for the whole image, or (M, 3) for the pixels of
    ``mask`` in row-major order (deprojecting only those is most of a
    render's saving when the floor fills the view).
    """
    h, w = depth.shape
    view = np.asarray(camera.view_matrix()).reshape(4, 4, order="F")
    proj = np.asarray(camera.projection_matrix()).reshape(4, 4, order="F")
    inv = np.linalg.inv(proj @ view)
    rows, cols = np.nonzero(mask) if mask is not None else np.indices((h, w)).reshape(2, -1)
    # TinyRenderer samples each pixel at its corner, counting rows from the
    # bottom: image row r (top first) is NDC y = 1 - 2 (r + 1) / h and column
    # c is NDC x = 2 c / w - 1.  Pixel centres would put points half a pixel
    # off, about 3 mm at a metre and a half.
    ndc = np.stack(
        [
            2.0 * cols / w - 1.0,
            1.0 - 2.0 * (rows + 1.0) / h,
            2.0 * depth[rows, cols] - 1.0,
            np.ones(len(rows)),
        ],
        axis=-1,
    )
    world = ndc @ inv.T
    pts = world[:, :3] / world[:, 3:4]
    return pts if mask is not None else pts.reshape(h, w, 3)


def render(world: World, camera: CameraSpec | None = None) -> Observation:
    """Render the world's camera and keep the points that fall on segment bodies."""
    cam = camera or world.camera
    _, _, rgba, depth, seg = world.bc.getCameraImage(
        cam.width,
        cam.height,
        cam.view_matrix(),
        cam.projection_matrix(),
        renderer=p.ER_TINY_RENDERER,
    )
    seg = np.asarray(seg, np.int64).reshape(cam.height, cam.width)
    ids = sorted(world.segment_ids())
    is_segment = np.zeros(max(int(seg.max()), ids[-1]) + 2, bool)
    is_segment[ids] = True
    keep = is_segment[seg]  # background (-1) lands on the last, False entry
    depth = np.asarray(depth, np.float64).reshape(cam.height, cam.width)
    rgba = np.asarray(rgba, np.uint8).reshape(cam.height, cam.width, 4)
    pts = deproject(depth, cam, keep).astype(np.float32)
    body = seg[keep].astype(np.int32)
    ids, counts = np.unique(body, return_counts=True)
    pixels = {int(i): int(c) for i, c in zip(ids, counts, strict=True)}
    return Observation(pts, body, rgba[keep][:, :3].copy(), pixels, cam)
