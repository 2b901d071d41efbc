"""Fixtures for the model tests: a tiny transition dataset in the documented format.

Labels come from :func:`neurosym.relations.relation_tensor` on the true boxes,
as the simulator's would, so a model that fits this data has learned the
real relation definitions on simple geometry.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from neurosym.relations import RELATIONS, Boxes, relation_tensor

TABLE_LO = np.array([-0.4, 0.3, 0.0])
TABLE_HI = np.array([0.4, 0.9, 0.3])
SKILLS = {"pick_place": ["x", "y", "z"], "push": ["dx", "dy"]}


def surface_points(lo: np.ndarray, hi: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """Points spread over a box's faces (a stand-in for a sampled partial view)."""
    pts = rng.uniform(lo, hi, size=(n, 3))
    axis = rng.integers(0, 3, size=n)
    side = rng.integers(0, 2, size=n)
    pts[np.arange(n), axis] = np.where(side == 1, hi[axis], lo[axis])
    return pts


def make_dataset(
    folder: Path,
    episodes: int = 6,
    steps: int = 3,
    segments: int = 5,
    padded: int = 6,
    points: int = 32,
    shards: int = 2,
    seed: int = 0,
) -> Path:
    """Write ``manifest.json`` and ``shard_*.npz``; segment 0 is the table, the rest boxes.

    The last episode is marked held out; one box is hidden from view in the
    second observation of every other episode, to exercise the object memory.
    """
    rng = np.random.default_rng(seed)
    folder.mkdir(parents=True, exist_ok=True)
    s, k, r = padded, steps, len(RELATIONS)
    arrays = {
        "points": np.zeros((episodes, k + 1, s, points, 3), np.float16),
        "observed": np.zeros((episodes, k + 1, s), bool),
        "valid": np.zeros((episodes, s), bool),
        "movable": np.zeros((episodes, s), bool),
        "relations": np.zeros((episodes, k + 1, s, s, r), bool),
        "centre": np.zeros((episodes, k + 1, s, 3), np.float32),
        "skill": np.zeros((episodes, k), np.int8),
        "target": np.zeros((episodes, k), np.int16),
        "support": np.full((episodes, k), -1, np.int16),
        "params": np.zeros((episodes, k, 3), np.float32),
        "achieved": np.zeros((episodes, k, 3), np.float32),
        "step_ok": np.ones((episodes, k), bool),
        "occluded": np.zeros((episodes, k), bool),
        "env": np.zeros(episodes, np.int8),
        "heldout": np.zeros(episodes, bool),
        "names": np.full((episodes, s), "", dtype="<U16"),
    }
    for e in range(episodes):
        lo = np.full((s, 3), np.nan)
        hi = np.full((s, 3), np.nan)
        lo[0], hi[0] = TABLE_LO, TABLE_HI
        for i in range(1, segments):
            size = rng.uniform(0.04, 0.08, size=3)
            xy = np.array([-0.3 + 0.6 * (i - 1) / max(1, segments - 2), rng.uniform(0.45, 0.75)])
            lo[i] = [xy[0] - size[0] / 2, xy[1] - size[1] / 2, TABLE_HI[2]]
            hi[i] = lo[i] + size
        arrays["valid"][e, :segments] = True
        arrays["movable"][e, 1:segments] = True
        arrays["names"][e, :segments] = ["table"] + [f"box_{i}" for i in range(1, segments)]
        arrays["heldout"][e] = e == episodes - 1
        for t in range(k + 1):
            boxes = Boxes(lo.copy(), hi.copy())
            arrays["relations"][e, t] = relation_tensor(boxes)
            arrays["centre"][e, t] = np.nan_to_num(boxes.centre)
            for i in range(segments):
                hidden = t == 1 and i == 1 and e % 2 == 1
                if not hidden:
                    arrays["points"][e, t, i] = surface_points(lo[i], hi[i], points, rng)
                    arrays["observed"][e, t, i] = True
            if t == k:
                break
            target = int(rng.integers(1, segments))
            size = hi[target] - lo[target]
            if rng.random() < 0.5:
                others = [j for j in range(segments) if j != target]
                support = int(rng.choice(others))
                x, y = (lo[support, :2] + hi[support, :2]) / 2 + rng.uniform(-0.01, 0.01, 2)
                z = hi[support, 2]
                lo[target] = [x - size[0] / 2, y - size[1] / 2, z]
                arrays["skill"][e, t] = 0
                arrays["support"][e, t] = support
                arrays["params"][e, t] = [x, y, z]
            else:
                d = rng.uniform(-0.1, 0.1, size=2)
                lo[target, :2] += d
                arrays["skill"][e, t] = 1
                arrays["params"][e, t, :2] = d
            hi[target] = lo[target] + size
            arrays["target"][e, t] = target
            arrays["achieved"][e, t] = arrays["params"][e, t]
    names = []
    for index, chunk in enumerate(np.array_split(np.arange(episodes), shards)):
        name = f"shard_{index:05d}.npz"
        np.savez_compressed(folder / name, **{key: v[chunk] for key, v in arrays.items()})
        names.append(name)
    manifest = {
        "relations": list(RELATIONS),
        "skills": SKILLS,
        "envs": ["table"],
        "S": s,
        "P": points,
        "K": k,
        "episodes": episodes,
        "settings": {"envs": ["table"], "episodes": episodes, "steps": k, "seed": seed},
        "param_bounds": {
            "pick_place": {"low": [-0.5, 0.2, 0.0], "high": [0.5, 1.0, 0.6]},
            "push": {"low": [-0.1, -0.1], "high": [0.1, 0.1]},
        },
        "shards": names,
    }
    (folder / "manifest.json").write_text(json.dumps(manifest, indent=2))
    return folder


@pytest.fixture(autouse=True)
def one_thread():
    """One thread: the tests' models are tiny, and on a busy machine two spinning threads
    are several times slower than one."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


@pytest.fixture(scope="session")
def dataset_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A small dataset shared by the tests that only read it."""
    return make_dataset(tmp_path_factory.mktemp("transitions"))


@pytest.fixture(scope="session")
def tiny_overrides() -> dict:
    """Model sizes that train to near-zero loss in seconds on two CPU cores."""
    return {
        "width": 48, "id_dim": 16, "point_width": 32, "heads": 4, "encoder_layers": 2,
        "dynamics_layers": 2, "decoder_hidden": 64, "gnn_rounds": 2, "max_ids": 8,
    }


@pytest.fixture(scope="session")
def dataset_factory():
    """:func:`make_dataset` itself, for tests that need a dataset of their own to damage."""
    return make_dataset
