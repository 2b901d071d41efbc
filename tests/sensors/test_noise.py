"""The simulator's sensor realism: each error at its documented rate, cleaned like a real frame,
reproducible, and switched on for ``neurosym collect`` only where asked."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
from sensorkit import synthetic_frame

from neurosym.cli import build_parser
from neurosym.errors import NeurosymError
from neurosym.lang.domain import default_domain
from neurosym.sensors.cleaning import clean_segments
from neurosym.sensors.rgbd import backproject
from neurosym.sim.camera import render
from neurosym.sim.collect import CollectSettings, _resume, collect_episode
from neurosym.sim.noise import SensorNoise, corrupt, discontinuities
from neurosym.sim.scenes import generate_world, scene_from_world

QUIET = SensorNoise(
    sigma_base=0.0, sigma_quadratic=0.0, dropout=0.0, edge_dropout=0.0, mask_edge=0.0,
    spurious_rate=0.0,
)  # fmt: skip


def test_depth_noise_follows_the_kinect_model() -> None:
    noise = SensorNoise()
    assert noise.sigma(np.array(0.4)) == pytest.approx(0.0012)
    assert noise.sigma(np.array(1.4)) == pytest.approx(0.0031)
    depth = np.full((200, 200), 1.5)
    only_depth = SensorNoise(dropout=0.0, edge_dropout=0.0, mask_edge=0.0, spurious_rate=0.0)
    z, _ = corrupt(depth, np.zeros((200, 200)), only_depth, np.random.default_rng(0))
    assert np.std(z - 1.5) == pytest.approx(float(noise.sigma(np.array(1.5))), rel=0.05)


def test_pixels_drop_at_random_and_mostly_at_discontinuities() -> None:
    depth = np.full((100, 100), 1.0)
    depth[:, 50:] = 1.2  # a 20 cm step between columns 49 and 50
    edges = discontinuities(depth, SensorNoise().edge_jump)
    assert edges.sum() == 200 and edges[:, 49:51].all()
    z, _ = corrupt(depth, np.zeros((100, 100)), SensorNoise(), np.random.default_rng(0))
    dropped = z == 0
    assert dropped[~edges].mean() == pytest.approx(0.02, abs=0.006)
    assert dropped[edges].mean() == pytest.approx(0.51, abs=0.1)  # 0.5 there, plus the random 2 %


def test_mask_edges_move_by_a_pixel_and_only_there() -> None:
    frame = synthetic_frame()
    label = np.where(frame.mask > 0, frame.mask, -1)
    ragged = SensorNoise(mask_edge=0.5, spurious_rate=0.0)
    _, lab = corrupt(frame.depth, label, ragged, np.random.default_rng(0))
    changed = lab != label
    padded = np.pad(label, 1, mode="edge")
    boundary = np.zeros_like(changed)
    for dr, dc in ((0, 1), (2, 1), (1, 0), (1, 2)):
        boundary |= padded[dr : dr + label.shape[0], dc : dc + label.shape[1]] != label
    assert changed.any() and not (changed & ~boundary).any()


def test_spurious_blobs_are_removed_by_the_shared_cleaning() -> None:
    frame = synthetic_frame()
    label = np.where(frame.mask > 0, frame.mask, -1)
    blobs = replace(QUIET, spurious_rate=6.0)
    z, lab = corrupt(frame.depth, label, blobs, np.random.default_rng(3))
    valid = (lab >= 0) & (z > 0)
    points = backproject(z, frame.intrinsics, frame.camera_to_world, valid)
    stray = (lab[valid] == 2) & (points[:, 2] < 0.05)  # claimed by the block, lying on the slab
    assert stray.sum() >= 5
    cleaned = clean_segments(points, lab[valid])
    block = cleaned.points[cleaned.label == 2]
    assert len(block) > 150 and (block[:, 2] > 0.05).all()


def test_noisy_render_is_reproducible_close_to_the_clean_view_and_needs_a_generator() -> None:
    with generate_world("table", 0, "train", 3) as world:
        clean = scene_from_world(world)
        noisy = [
            scene_from_world(
                world, render(world, noise=SensorNoise(), rng=np.random.default_rng(7))
            )
            for _ in range(2)
        ]
        with pytest.raises(ValueError, match="rng"):
            render(world, noise=SensorNoise())
    np.testing.assert_array_equal(noisy[0].points, noisy[1].points)
    assert noisy[0].names == clean.names and (noisy[0].observed == clean.observed).all()
    kept = len(noisy[0].points) / len(clean.points)
    assert 0.8 < kept < 0.97
    a, b = clean.boxes(), noisy[0].boxes()
    big = clean.point_counts > 1000
    assert np.abs(a.centre[big] - b.centre[big]).max() < 0.02
    assert not np.array_equal(np.sort(noisy[0].points[:, 2]), np.sort(clean.points[:, 2]))


def test_collect_switch_library_off_cli_on_and_the_same_skills_either_way() -> None:
    assert CollectSettings().noise is False
    parser = build_parser()
    assert parser.parse_args(["collect", "--episodes", "1", "--out", "d"]).noise is True
    assert (
        parser.parse_args(["collect", "--episodes", "1", "--out", "d", "--no-noise"]).noise is False
    )
    domain = default_domain()
    episodes = [
        collect_episode("table", 5, False, CollectSettings(steps=1, points=16, noise=n), domain)
        for n in (False, True)
    ]
    for key in ("skill", "target", "params", "relations"):
        np.testing.assert_array_equal(episodes[0][key], episodes[1][key])
    assert not np.array_equal(episodes[0]["points"], episodes[1]["points"])


def test_datasets_from_before_the_switch_resume_as_clean(tmp_path) -> None:
    old = CollectSettings(episodes=2)
    settings = {k: list(v) if isinstance(v, tuple) else v for k, v in old.__dict__.items()}
    del settings["noise"]
    manifest = {"settings": settings, "shards": []}
    (tmp_path / "manifest.json").write_text(json.dumps(manifest))
    assert _resume(tmp_path, old) == []
    with pytest.raises(NeurosymError, match="other settings"):
        _resume(tmp_path, CollectSettings(episodes=2, noise=True))
