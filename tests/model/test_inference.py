"""The planner's batched successor interface."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from neurosym.errors import NeurosymError
from neurosym.model import ModelConfig, build_model, encode_scene
from neurosym.model.data import ModelInput
from neurosym.model.inference import encode_input
from neurosym.scene import Scene


@pytest.fixture(scope="module")
def model():
    torch.manual_seed(0)
    config = ModelConfig(width=32, id_dim=8, point_width=32, decoder_hidden=32,
                         points_per_segment=16, encoder_layers=1, dynamics_layers=1, max_ids=6)
    net = build_model(config).eval()
    with torch.no_grad():
        for p in net.parameters():
            p.add_(0.05 * torch.randn_like(p))
    return net


def table_scene(segments: int = 4) -> Scene:
    rng = np.random.default_rng(0)
    centres = rng.uniform([-0.3, 0.4, 0.3], [0.3, 0.8, 0.4], size=(segments, 3))
    points = np.concatenate([rng.normal(c, 0.02, (12, 3)) for c in centres]).astype(np.float32)
    segment = np.repeat(np.arange(segments, dtype=np.int32), 12)
    return Scene(points, segment, tuple(f"s{i}" for i in range(segments)))


def test_batched_successors_equal_one_at_a_time(model) -> None:
    state = encode_scene(model, table_scene())
    assert state.latent.shape == (4, 32) and state.features.shape == (4, 32)
    b = 5
    targets = torch.tensor([0, 1, 2, 3, 1])
    supports = torch.tensor([-1, 0, 0, 2, -1])
    params = torch.rand(b, 3)
    batch = state.successors("pick_place", state.root.expand(b, -1, -1), targets, supports, params)
    for i in range(b):
        single = state.successors("pick_place", state.root, [int(targets[i])],
                                  [int(supports[i])], params[i : i + 1])
        torch.testing.assert_close(batch[i : i + 1], single, atol=1e-5, rtol=1e-5)
    probs = state.relation_probs(batch)
    assert probs.shape == (b, 4, 4, 8) and float(probs.max()) <= 1.0
    assert float(probs.diagonal(dim1=1, dim2=2).max()) < 1e-6
    assert state.movable_probs(batch).shape == (b, 4)
    assert state.centres(batch).shape == (b, 4, 3)
    torch.testing.assert_close(state.pose_change(state.root), torch.zeros(1, 4, 3))


def test_successors_of_successors_chain(model) -> None:
    state = encode_scene(model, table_scene())
    first = state.successors("push", state.root.expand(3, -1, -1), [0, 1, 2], [-1, -1, -1],
                             np.zeros((3, 2)) + 0.05)
    second = state.successors("push", first, [1, 1, 1], [-1, -1, -1], np.zeros((3, 2)))
    assert second.shape == first.shape and not torch.equal(first, second)


def test_mismatched_batch_is_refused(model) -> None:
    state = encode_scene(model, table_scene())
    with pytest.raises(ValueError, match="targets has 2 entries for a batch of 3"):
        state.successors("push", state.root.expand(3, -1, -1), [0, 1], [-1, -1, -1],
                         torch.zeros(3, 2))


def test_scene_larger_than_the_id_range_is_refused(model) -> None:
    data = ModelInput.from_arrays(np.zeros((7, 16, 3)), np.zeros((7, 3)), np.ones(7, bool))
    with pytest.raises(NeurosymError, match="7 segments but the model knows only 6"):
        encode_input(model, data)
