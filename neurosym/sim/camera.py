"""A randomised partial-view depth camera and its deprojection to world points.

The camera stands behind and above the robot, looking down at the furniture,
so that lower shelf layers, drawer interiors and objects behind others are
partly or wholly hidden: the partial views the planner has to live with.
Rendering uses the engine's CPU TinyRenderer (no display, about 20 ms at
320x240); its depth buffer is deprojected through the inverse of the same
view and projection matrices.  :func:`pinhole` states the same camera as a
real one is calibrated (OpenCV intrinsics, camera-to-world extrinsics), and
:func:`sensor_frame` hands a view over as a robot's RGB-D frame would come.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pybullet as p

from neurosym.sensors.cleaning import Cleaning, clean_segments
from neurosym.sensors.rgbd import Intrinsics, RGBDFrame, SegmentName, backproject
from neurosym.sim.errors import FamilyError
from neurosym.sim.noise import SensorNoise, corrupt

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

    ``pixels`` counts every segment body's visible pixels (points kept after
    cleaning, for a noisy render), also those of bodies too small to count as
    observed.
    """

    points: np.ndarray  # float32 (N, 3)
    body: np.ndarray  # int32 (N,) engine body id of each point
    rgb: np.ndarray  # uint8 (N, 3)
    pixels: dict[int, int]
    camera: CameraSpec


def _r(x: float) -> float:
    return float(round(float(x), 6))


@dataclass(frozen=True)
class CameraRange:
    """Where an episode's camera may be, what it sees with, and which poses it must avoid.

    The eye is drawn one of two ways.  With ``eye`` set it lies in a box of
    ``eye_jitter`` metres per axis around that fixed position: the original
    narrow camera, kept as the ``default`` preset so that the data the shipped
    model was trained on stays reproducible (it draws exactly the numbers it
    always drew).  Without it the eye orbits the furniture as a robot's head or
    wrist camera would: ``height`` metres above the floor, ``distance`` metres
    from the furniture's centre in the floor plane, at an azimuth within
    ``yaw`` degrees of straight in front (the robot's side, -y).

    Either way the camera looks at the furniture's centre turned by up to
    ``aim_jitter`` degrees in yaw and pitch (well inside half the field of
    view, so the furniture stays in the picture), with a vertical field of
    view drawn from ``fov`` and an image size from ``resolutions``.  A fixed
    choice (equal bounds, one resolution) draws nothing.  ``avoid`` names a
    range whose (height, |yaw|) box an orbiting eye must stay out of: that is
    how the held-out range is kept disjoint from the training one.  ``mix``
    makes the range a union: each draw first picks one of its members, with
    equal odds, and draws from it (the training range mixes the original
    camera with an orbiting one, so a model trained on it still sees the
    scenes of the original camera the way they were always seen).
    """

    name: str
    eye: tuple[float, float, float] | None = None
    eye_jitter: float = 0.0
    height: tuple[float, float] = (0.4, 1.2)
    distance: tuple[float, float] = (0.5, 1.5)
    yaw: float = 35.0
    aim_jitter: float = 5.0
    fov: tuple[float, float] = (40.0, 70.0)
    resolutions: tuple[tuple[int, int], ...] = ((320, 240), (400, 300), (480, 360), (640, 480))
    avoid: CameraRange | None = None
    mix: tuple[CameraRange, ...] = ()

    def holds(self, height: float, yaw: float) -> bool:
        """Whether an orbiting eye at ``height`` metres and azimuth ``yaw`` degrees is in range."""
        return (
            self.height[0] <= height <= self.height[1]
            and abs(yaw) <= self.yaw
            and not (self.avoid is not None and self.avoid.holds(height, yaw))
        )


#: The original narrow camera (see the module constants), the library's and collector's default.
DEFAULT_CAMERA = CameraRange(
    "default",
    eye=CAMERA_EYE,
    eye_jitter=CAMERA_JITTER,
    aim_jitter=AIM_JITTER_DEG,
    fov=(FOV_DEG, FOV_DEG),
    resolutions=((WIDTH, HEIGHT),),
)
#: An orbiting robot's head or wrist camera, 0.55-1.2 m high, |yaw| <= 25 degrees.
WIDE_CAMERA = CameraRange("wide", height=(0.55, 1.2), yaw=25.0)
#: What the shipped model is trained on: half the episodes the original camera (1.05-1.45 m
#: high, 0.85-1.25 m in front, within 13 degrees of straight ahead), half the orbiting one.
TRAIN_CAMERA = CameraRange("train", mix=(DEFAULT_CAMERA, WIDE_CAMERA))
#: Held-out range: the whole span (height 0.4-1.2 m, |yaw| <= 35 degrees) minus the orbiting
#: training box, so every held-out eye is below 0.55 m or more than 25 degrees aside; the
#: original camera is neither, so the range is disjoint from all of ``train``.
HELDOUT_CAMERA = CameraRange("heldout", height=(0.4, 1.2), yaw=35.0, avoid=WIDE_CAMERA)
CAMERA_RANGES: dict[str, CameraRange] = {
    r.name: r for r in (DEFAULT_CAMERA, WIDE_CAMERA, TRAIN_CAMERA, HELDOUT_CAMERA)
}
#: Orbit draws before giving up on a range whose ``avoid`` leaves (almost) nothing.
ORBIT_TRIES = 1000


def camera_range(name: str) -> CameraRange:
    """The preset called ``name``; a :class:`FamilyError` naming the presets otherwise."""
    if name not in CAMERA_RANGES:
        raise FamilyError(f"unknown camera range {name!r}; use one of {', '.join(CAMERA_RANGES)}.")
    return CAMERA_RANGES[name]


def _orbit_eye(rng: np.random.Generator, look_at: np.ndarray, span: CameraRange) -> np.ndarray:
    for _ in range(ORBIT_TRIES):
        height = rng.uniform(*span.height)
        yaw = rng.uniform(-span.yaw, span.yaw)
        if span.holds(height, yaw):
            distance = rng.uniform(*span.distance)
            a = math.radians(yaw)
            return np.array(
                [look_at[0] + distance * math.sin(a), look_at[1] - distance * math.cos(a), height]
            )
    raise ValueError(f"camera range {span.name!r} leaves no pose outside the range it avoids.")


def _draw(rng: np.random.Generator, bounds: tuple[float, float]) -> float:
    return bounds[0] if bounds[0] == bounds[1] else float(rng.uniform(*bounds))


def sample_camera(
    rng: np.random.Generator, look_at: np.ndarray, span: CameraRange = DEFAULT_CAMERA
) -> CameraSpec:
    """A camera of ``span`` aimed at ``look_at`` give or take its aim jitter."""
    if span.mix:
        return sample_camera(rng, look_at, span.mix[int(rng.integers(len(span.mix)))])
    if span.eye is not None:
        eye = np.asarray(span.eye) + rng.uniform(-span.eye_jitter, span.eye_jitter, size=3)
    else:
        eye = _orbit_eye(rng, np.asarray(look_at, float), span)
    d = np.asarray(look_at, float) - eye
    dist = float(np.linalg.norm(d))
    yaw = math.atan2(d[1], d[0]) + math.radians(rng.uniform(-span.aim_jitter, span.aim_jitter))
    pitch = math.asin(d[2] / dist) + math.radians(rng.uniform(-span.aim_jitter, span.aim_jitter))
    direction = np.array(
        [math.cos(pitch) * math.cos(yaw), math.cos(pitch) * math.sin(yaw), math.sin(pitch)]
    )
    target = eye + dist * direction
    fov = _draw(rng, span.fov)
    k = int(rng.integers(len(span.resolutions))) if len(span.resolutions) > 1 else 0
    width, height = span.resolutions[k]
    return CameraSpec(
        (_r(eye[0]), _r(eye[1]), _r(eye[2])),
        (_r(target[0]), _r(target[1]), _r(target[2])),
        fov=_r(fov),
        width=width,
        height=height,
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


def pinhole(camera: CameraSpec) -> tuple[Intrinsics, np.ndarray]:
    """The camera as a real one is calibrated: OpenCV intrinsics and a camera-to-world matrix.

    Read off the projection and view matrices, with TinyRenderer's pixel
    convention (see :func:`deproject`) folded into the principal point, so
    that :func:`neurosym.sensors.rgbd.backproject` of :func:`metric_depth`
    gives the points :func:`deproject` does.
    """
    w, h = camera.width, camera.height
    proj = np.asarray(camera.projection_matrix()).reshape(4, 4, order="F")
    view = np.asarray(camera.view_matrix()).reshape(4, 4, order="F")
    intrinsics = Intrinsics(
        fx=float(proj[0, 0] * w / 2),
        fy=float(proj[1, 1] * h / 2),
        cx=float((1.0 - proj[0, 2]) * w / 2),
        cy=float((1.0 + proj[1, 2]) * h / 2 - 1.0),
        width=w,
        height=h,
    )
    # OpenGL's camera looks along -z with y up; OpenCV's along +z with y down.
    camera_to_world = np.linalg.inv(view) @ np.diag([1.0, -1.0, -1.0, 1.0])
    return intrinsics, camera_to_world


def metric_depth(buffer: np.ndarray, camera: CameraSpec) -> np.ndarray:
    """Metres along the optical axis from an OpenGL depth buffer; 0 where nothing was drawn."""
    near, far = camera.near, camera.far
    z = far * near / (far - (far - near) * np.asarray(buffer, np.float64))
    z[buffer >= 1.0] = 0.0
    return z


def render_images(world: World, camera: CameraSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The raw images: depth buffer (H, W) in [0, 1], engine body ids (H, W), RGBA (H, W, 4)."""
    _, _, rgba, depth, seg = world.bc.getCameraImage(
        camera.width,
        camera.height,
        camera.view_matrix(),
        camera.projection_matrix(),
        renderer=p.ER_TINY_RENDERER,
    )
    shape = (camera.height, camera.width)
    return (
        np.asarray(depth, np.float64).reshape(shape),
        np.asarray(seg, np.int64).reshape(shape),
        np.asarray(rgba, np.uint8).reshape(*shape, 4),
    )


def _segment_pixels(world: World, seg: np.ndarray) -> np.ndarray:
    """(H, W) bool: the pixel shows a segment body (not the background or a helper body)."""
    ids = sorted(world.segment_ids())
    is_segment = np.zeros(max(int(seg.max()), ids[-1]) + 2, bool)
    is_segment[ids] = True
    return is_segment[seg]  # background (-1) lands on the last, False entry


def _observation(
    body: np.ndarray, points: np.ndarray, rgb: np.ndarray, camera: CameraSpec
) -> Observation:
    ids, counts = np.unique(body, return_counts=True)
    pixels = {int(i): int(c) for i, c in zip(ids, counts, strict=True)}
    return Observation(points, body, rgb, pixels, camera)


def render(
    world: World,
    camera: CameraSpec | None = None,
    noise: SensorNoise | None = None,
    rng: np.random.Generator | None = None,
) -> Observation:
    """Render the world's camera and keep the points that fall on segment bodies.

    With ``noise`` (which needs ``rng``) the depth and segmentation are
    corrupted as a real sensor's would be (:mod:`neurosym.sim.noise`),
    back-projected through :func:`pinhole` and cleaned per segment exactly
    as ``neurosym scene from-rgbd`` cleans a robot's frame; ``pixels`` then
    counts the points that survive cleaning, and too-small segments are left
    to :func:`neurosym.sim.scenes.scene_from_world`'s MIN_VISIBLE_POINTS rule.
    """
    cam = camera or world.camera
    depth, seg, rgba = render_images(world, cam)
    keep = _segment_pixels(world, seg)
    if noise is not None:
        if rng is None:
            raise ValueError("a noisy render needs rng, the generator the noise is drawn from")
        z, label = corrupt(metric_depth(depth, cam), np.where(keep, seg, -1), noise, rng)
        valid = (label >= 0) & (z > 0)
        intrinsics, camera_to_world = pinhole(cam)
        points = backproject(z, intrinsics, camera_to_world, valid)
        cleaned = clean_segments(points, label[valid], rgba[valid][:, :3], Cleaning(min_points=0))
        return _observation(cleaned.label.astype(np.int32), cleaned.points, cleaned.rgb, cam)
    pts = deproject(depth, cam, keep).astype(np.float32)
    return _observation(seg[keep].astype(np.int32), pts, rgba[keep][:, :3].copy(), cam)


def sensor_frame(
    world: World, camera: CameraSpec | None = None
) -> tuple[RGBDFrame, tuple[SegmentName, ...]]:
    """The view as a robot's camera and segmenter hand it over, with its names file.

    Mask id ``i + 1`` is the world's segment ``i`` (0 is background), each
    named and kinded as in the simulator's scene, so ``from-rgbd`` of the
    frame gives back that scene's segments in its order.
    """
    cam = camera or world.camera
    depth, seg, rgba = render_images(world, cam)
    index = np.zeros(max(int(seg.max()), *world.segment_ids()) + 2, np.int64)
    for i, body in enumerate(world.bodies):
        index[body.id] = i + 1
    mask = np.where(_segment_pixels(world, seg), index[seg], 0)
    intrinsics, camera_to_world = pinhole(cam)
    frame = RGBDFrame(
        metric_depth(depth, cam), mask, intrinsics, camera_to_world, rgba[:, :, :3].copy()
    )
    names = tuple(SegmentName(i + 1, b.name, b.kind) for i, b in enumerate(world.bodies))
    return frame, names
