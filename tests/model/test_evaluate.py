"""Evaluation metrics: exact on a perfect predictor, padding never counts."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from neurosym.model import ModelConfig, build_model
from neurosym.model.data import load_episodes
from neurosym.model.evaluate import MetricAccumulator, evaluate, format_report
from neurosym.model.heads import Decoded, pair_mask
from neurosym.relations import RELATIONS


def labelled_batch(seed: int = 0):
    g = torch.Generator().manual_seed(seed)
    b, s, r = 4, 5, len(RELATIONS)
    mask = torch.ones(b, s, dtype=torch.bool)
    mask[1, 3:] = False
    relations = (torch.rand(b, s, s, r, generator=g) < 0.3) & pair_mask(mask)[..., None]
    relations[..., RELATIONS.index("inside")] = False  # a relation with no positives at all
    movable = torch.rand(b, s, generator=g) < 0.5
    centre = torch.rand(b, s, 3, generator=g)
    groups = {"all": torch.ones(b, dtype=torch.bool), "env:a": torch.tensor([1, 1, 0, 0]).bool()}
    return groups, relations, movable, centre, mask


def perfect(relations, movable, centre) -> Decoded:
    logits = torch.where(relations, 10.0, -10.0)
    return Decoded(logits, torch.where(movable, 10.0, -10.0), centre.clone())


def test_perfect_predictor_scores_one() -> None:
    groups, relations, movable, centre, mask = labelled_batch()
    acc = MetricAccumulator(RELATIONS)
    for step in range(2):
        acc.add(groups, step, perfect(relations, movable, centre), relations, movable, centre, mask)
    result = acc.result()
    for group in ("all", "env:a"):
        for step in ("0", "1"):
            m = result["groups"][group][step]
            assert m["macro_f1"] == 1.0
            assert m["f1"]["inside"] is None and m["precision"]["inside"] is None
            assert all(m["f1"][r] == 1.0 for r in RELATIONS if r != "inside")
            assert m["pose_error_mean"] == 0.0 and m["movable_accuracy"] == 1.0
    assert result["groups"]["all"]["0"]["segments"] == 18
    assert result["groups"]["all"]["0"]["pairs"] == 3 * 20 + 6


def test_padding_and_self_pairs_never_count() -> None:
    groups, relations, movable, centre, mask = labelled_batch()
    decoded = perfect(relations, movable, centre)
    wrong = ~pair_mask(mask)[..., None].expand_as(relations)
    decoded.relations[wrong] = 10.0  # confidently wrong everywhere it must not be scored
    decoded.centre[~mask] = 100.0
    acc = MetricAccumulator(RELATIONS)
    acc.add(groups, 0, decoded, relations, movable, centre, mask)
    m = acc.result()["groups"]["all"]["0"]
    assert m["macro_f1"] == 1.0 and m["pose_error_mean"] == 0.0


def test_predicting_nothing_has_zero_recall() -> None:
    groups, relations, movable, centre, mask = labelled_batch()
    decoded = Decoded(torch.full(relations.shape, -10.0), torch.zeros(movable.shape), centre)
    acc = MetricAccumulator(RELATIONS)
    acc.add(groups, 0, decoded, relations, movable, centre, mask)
    m = acc.result()["groups"]["all"]["0"]
    assert m["recall"]["left"] == 0.0 and m["precision"]["left"] is None
    assert m["f1"]["left"] == 0.0 and m["macro_f1"] == 0.0


def test_evaluate_reports_every_split_and_step(dataset_dir: Path) -> None:
    torch.manual_seed(0)
    manifest, _ = load_episodes(dataset_dir)
    config = ModelConfig(skills=manifest.skills, width=32, id_dim=8, point_width=32,
                         decoder_hidden=32, points_per_segment=32, encoder_layers=1,
                         dynamics_layers=1)
    result = evaluate(build_model(config), dataset_dir)
    groups = result["groups"]
    assert set(groups) == {"all", "env:table", "objects:train", "objects:heldout"}
    assert list(groups["all"]) == ["0", "1", "2", "3"]
    # 6 episodes x 3 windows; 4 boxes + table present in each first observation
    assert groups["all"]["0"]["segments"] == 18 * 5
    assert groups["all"]["3"]["segments"] == 6 * 5  # only windows starting at t=0 last 3 steps
    assert 0.0 <= groups["all"]["0"]["movable_accuracy"] <= 1.0
    table = format_report(result)
    assert table.splitlines()[0].split()[:3] == ["group", "step", "macroF1"]
    assert len(table.splitlines()) == 2 + 4 * 4
    assert np.isfinite(groups["objects:heldout"]["1"]["pose_error_median"])
