"""Per-segment point cleaning, shared by real frames and the simulator's noisy camera.

A depth camera's segment clouds carry flying pixels at silhouettes and
stray patches that a segmenter claims for the wrong instance.  The planner's
boxes come from a segment's extreme points, so one outlier a metre behind an
object stretches its box by a metre.  ``from-rgbd`` and the simulator's noisy
camera clean with this one function, so that a model trained on noisy
simulation sees clouds cleaned the way a robot's are.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from neurosym.extras import require

#: A segment with fewer points than this after cleaning carries too little shape to keep.
MIN_SEGMENT_POINTS = 15


@dataclass(frozen=True)
class Cleaning:
    """How segment clouds are cleaned.

    ``neighbours`` and ``std_ratio`` are open3d's statistical outlier
    removal: a point goes when its mean distance to its ``neighbours``
    nearest points exceeds the segment's mean by ``std_ratio`` standard
    deviations.  A patch of fewer than ``neighbours`` stray points far from
    the rest is removed whole, which is what a stray segmenter blob needs.
    Segments with at most ``neighbours`` points are too small for the
    statistics and are kept as they are (then judged by ``min_points``);
    ``neighbours=0`` turns outlier removal off.  The defaults are open3d's
    usual ones; they also shave about a pixel off every silhouette (4 % of a
    clean view's points) and can take a thin, sparse strip of a large part
    (a cabinet's plinth seen edge-on) for outliers.
    ``voxel`` (metres) thins the cleaned cloud to one averaged point per
    voxel; ``min_points`` drops segments left smaller than that.
    """

    neighbours: int = 20
    std_ratio: float = 2.0
    voxel: float | None = None
    min_points: int = MIN_SEGMENT_POINTS


@dataclass(frozen=True)
class Cleaned:
    """Cleaned points grouped by label (ascending), and what cleaning did per label."""

    points: np.ndarray  # float32 (M, 3)
    label: np.ndarray  # int64 (M,)
    rgb: np.ndarray | None  # uint8 (M, 3)
    before: dict[int, int]  # points of each input label before cleaning
    after: dict[int, int]  # points of each input label after outlier removal and thinning
    min_points: int

    @property
    def dropped(self) -> tuple[int, ...]:
        """Labels left with fewer than ``min_points`` points (none of theirs are kept)."""
        return tuple(k for k, n in self.after.items() if n < self.min_points)


def clean_segments(
    points: np.ndarray,
    label: np.ndarray,
    rgb: np.ndarray | None = None,
    settings: Cleaning | None = None,
) -> Cleaned:
    """Clean every label's cloud on its own (outliers are relative to their own segment)."""
    o3d = require("open3d")

    cfg = settings or Cleaning()
    label = np.asarray(label, np.int64)
    kept_pts, kept_lab, kept_rgb = [], [], []
    before: dict[int, int] = {}
    after: dict[int, int] = {}
    for lab in np.unique(label):
        own = label == lab
        pts = np.asarray(points[own], np.float64)
        cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
        if rgb is not None:
            cloud.colors = o3d.utility.Vector3dVector(rgb[own].astype(np.float64) / 255.0)
        if cfg.neighbours and len(pts) > cfg.neighbours:
            cloud, _ = cloud.remove_statistical_outlier(cfg.neighbours, cfg.std_ratio)
        if cfg.voxel is not None:
            cloud = cloud.voxel_down_sample(cfg.voxel)
        n = len(cloud.points)
        before[int(lab)], after[int(lab)] = len(pts), n
        if n < cfg.min_points:
            continue
        kept_pts.append(np.asarray(cloud.points, np.float32))
        kept_lab.append(np.full(n, lab, np.int64))
        if rgb is not None:
            colours = np.asarray(cloud.colors) * 255.0
            kept_rgb.append(np.clip(np.rint(colours), 0, 255).astype(np.uint8))
    if not kept_pts:
        empty_rgb = np.zeros((0, 3), np.uint8) if rgb is not None else None
        nothing = (np.zeros((0, 3), np.float32), np.zeros(0, np.int64), empty_rgb)
        return Cleaned(*nothing, before, after, cfg.min_points)
    return Cleaned(
        np.concatenate(kept_pts),
        np.concatenate(kept_lab),
        np.concatenate(kept_rgb) if rgb is not None else None,
        before,
        after,
        cfg.min_points,
    )
