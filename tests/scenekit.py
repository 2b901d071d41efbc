"""Scenes made from the shipped examples for tests that need an unusual one (``scenekit``)."""

from __future__ import annotations

import numpy as np

from neurosym.scene import Scene


def tiled(scene: Scene, points: int) -> Scene:
    """``scene``'s points repeated, jittered by 1 mm, until it has ``points`` points.

    A stand-in for a dense depth camera or a fused map: the same segments and
    boxes, far more points than the planner needs.
    """
    reps = -(-points // len(scene.points))
    pts = np.tile(scene.points, (reps, 1))[:points]
    pts += np.random.default_rng(0).normal(0.0, 0.001, pts.shape).astype(np.float32)
    rgb = np.tile(scene.rgb, (reps, 1))[:points] if scene.rgb is not None else None
    seg = np.tile(scene.segment, reps)[:points]
    return Scene(pts, seg, scene.names, rgb, scene.kind, scene.types, scene.extra, "big.npz")
