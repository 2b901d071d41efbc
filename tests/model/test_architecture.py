"""Shapes, padding and permutation behaviour of both architectures."""

from __future__ import annotations

import pytest
import torch

from neurosym.model import ModelConfig, build_model
from neurosym.model.heads import MASKED_LOGIT

ARCHS = ("erdt", "gnn")


def small(arch: str) -> torch.nn.Module:
    torch.manual_seed(0)
    config = ModelConfig(
        arch=arch, width=32, id_dim=8, point_width=32, heads=4, encoder_layers=2,
        dynamics_layers=1, decoder_hidden=32, gnn_rounds=2, points_per_segment=32, max_ids=12,
    )
    model = build_model(config).eval()
    # Untrained dynamics start at "nothing moves"; perturb them so the tests see real outputs.
    with torch.no_grad():
        for p in model.parameters():
            p.add_(0.05 * torch.randn_like(p))
    return model


def inputs(b: int, s: int, seed: int = 0) -> tuple[torch.Tensor, torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    points = 0.05 * torch.randn(b, s, 32, 3, generator=g)
    centroid = torch.rand(b, s, 3, generator=g)
    return points, centroid


def run(model, points, centroid, mask, ids, target, support, params):
    latent = model.encode(points, centroid, mask, ids)
    moved = model.dynamics("pick_place", latent, mask, target, support, params, ids)
    return latent, model.decode(latent, mask), moved, model.decode(moved, mask)


@pytest.mark.parametrize("arch", ARCHS)
def test_shapes_for_variable_segment_counts(arch: str) -> None:
    model = small(arch)
    b, s = 3, 6
    points, centroid = inputs(b, s)
    mask = torch.tensor([[True] * 6, [True] * 3 + [False] * 3, [True] * 1 + [False] * 5])
    params = torch.tensor([[0.1, 0.5, 0.3]] * b)
    with torch.no_grad():
        latent, decoded, moved, after = run(
            model, points, centroid, mask, None, torch.tensor([1, 2, 0]),
            torch.tensor([0, -1, -1]), params,
        )
    r = len(model.config.relations)
    assert latent.shape == moved.shape == (b, s, model.config.width)
    assert decoded.relations.shape == (b, s, s, r)
    assert decoded.movable.shape == (b, s) and decoded.centre.shape == (b, s, 3)
    assert torch.isfinite(after.relations).all()
    assert (latent[~mask] == 0).all() and (moved[~mask] == 0).all()
    assert (decoded.relations[1, 3:] == MASKED_LOGIT).all()
    assert (decoded.relations[0].diagonal(dim1=0, dim2=1) == MASKED_LOGIT).all()


@pytest.mark.parametrize("arch", ARCHS)
def test_padding_does_not_change_valid_outputs(arch: str) -> None:
    model = small(arch)
    points, centroid = inputs(2, 4)
    mask = torch.ones(2, 4, dtype=torch.bool)
    ids = torch.tensor([[3, 0, 7, 5], [1, 2, 9, 4]])
    target, support = torch.tensor([1, 3]), torch.tensor([0, -1])
    params = torch.tensor([[0.1, 0.5, 0.3], [-0.2, 0.7, 0.1]])
    junk_points, junk_centroid = inputs(2, 3, seed=1)
    with torch.no_grad():
        plain = run(model, points, centroid, mask, ids, target, support, params)
        padded = run(
            model,
            torch.cat([points, 10 * junk_points], 1),
            torch.cat([centroid, junk_centroid], 1),
            torch.cat([mask, torch.zeros(2, 3, dtype=torch.bool)], 1),
            torch.cat([ids, torch.tensor([[10, 11, 1], [0, 3, 5]])], 1),
            target, support, params,
        )
    for a, b in ((plain[0], padded[0][:, :4]), (plain[2], padded[2][:, :4])):
        torch.testing.assert_close(a, b, atol=1e-5, rtol=1e-5)
    for a, b in ((plain[1], padded[1]), (plain[3], padded[3])):
        torch.testing.assert_close(a.relations, b.relations[:, :4, :4], atol=1e-5, rtol=1e-5)
        torch.testing.assert_close(a.centre, b.centre[:, :4], atol=1e-5, rtol=1e-5)
        torch.testing.assert_close(a.movable, b.movable[:, :4], atol=1e-5, rtol=1e-5)


@pytest.mark.parametrize("arch", ARCHS)
def test_permuting_segments_with_their_ids_permutes_outputs(arch: str) -> None:
    model = small(arch)
    points, centroid = inputs(1, 5)
    mask = torch.ones(1, 5, dtype=torch.bool)
    ids = torch.tensor([[4, 1, 8, 0, 6]])
    perm = torch.tensor([2, 0, 4, 1, 3])  # new position i holds old segment perm[i]
    where = torch.argsort(perm)  # old segment j sits at new position where[j]
    target, support = torch.tensor([1]), torch.tensor([3])
    params = torch.tensor([[0.0, 0.6, 0.2]])
    with torch.no_grad():
        base = run(model, points, centroid, mask, ids, target, support, params)
        permuted = run(
            model, points[:, perm], centroid[:, perm], mask, ids[:, perm],
            where[target], where[support], params,
        )
    torch.testing.assert_close(permuted[0], base[0][:, perm], atol=1e-5, rtol=1e-5)
    torch.testing.assert_close(permuted[2], base[2][:, perm], atol=1e-5, rtol=1e-5)
    for a, b in ((base[1], permuted[1]), (base[3], permuted[3])):
        torch.testing.assert_close(b.relations, a.relations[:, perm][:, :, perm], atol=1e-5,
                                   rtol=1e-5)
        torch.testing.assert_close(b.centre, a.centre[:, perm], atol=1e-5, rtol=1e-5)


@pytest.mark.parametrize("arch", ARCHS)
def test_untrained_dynamics_predict_no_change(arch: str) -> None:
    torch.manual_seed(0)
    model = build_model(ModelConfig(arch=arch, width=32, id_dim=8, point_width=32,
                                    points_per_segment=32, decoder_hidden=32)).eval()
    latent = torch.randn(2, 3, 32)
    mask = torch.ones(2, 3, dtype=torch.bool)
    moved = model.dynamics("push", latent, mask, torch.tensor([0, 1]), torch.tensor([-1, -1]),
                           torch.zeros(2, 2))
    torch.testing.assert_close(moved, latent)


def test_unknown_skill_is_named() -> None:
    model = small("erdt")
    with pytest.raises(ValueError, match="unknown skill 'fly'.*pick_place, push"):
        model.dynamics("fly", torch.zeros(1, 2, 32), torch.ones(1, 2, dtype=torch.bool),
                       torch.tensor([0]), torch.tensor([-1]), torch.zeros(1, 3))


def test_fully_padded_sample_stays_finite() -> None:
    model = small("erdt")
    points, centroid = inputs(2, 3)
    mask = torch.tensor([[True, True, False], [False, False, False]])
    with torch.no_grad():
        latent = model.encode(points, centroid, mask)
    assert torch.isfinite(latent).all() and (latent[1] == 0).all()
