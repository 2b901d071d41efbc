"""Evaluation metrics: exact on a perfect predictor, padding never counts."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from neurosym.errors import NeurosymError
from neurosym.model import ModelConfig, build_model
from neurosym.model.checkpoint import load_model
from neurosym.model.data import load_episodes
from neurosym.model.evaluate import (
    PAIR_CLASSES,
    MetricAccumulator,
    evaluate,
    evaluate_episodes,
    format_pair_classes,
    format_report,
    pair_classes,
)
from neurosym.model.heads import Decoded, pair_mask
from neurosym.relations import RELATIONS
from neurosym.resources import default_model_dir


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


SAMPLE = Path(__file__).resolve().parents[1] / "fixtures" / "heldout_sample"


def test_pair_classes_split_the_pairs_by_true_kind() -> None:
    groups, relations, movable, centre, mask = labelled_batch()
    acc = MetricAccumulator(RELATIONS)
    acc.add(groups, 0, perfect(relations, movable, centre), relations, movable, centre, mask)
    m = acc.result()["groups"]["all"]["0"]
    classes = m["pair_classes"]
    assert list(classes) == list(PAIR_CLASSES)
    assert sum(c["pairs"] for c in classes.values()) == m["pairs"]
    pm = pair_mask(mask)
    kinds = pair_classes(movable)
    for name, c in classes.items():
        assert c["pairs"] == int((pm & kinds[name]).sum())
        assert c["macro_f1"] in (1.0, None)


def test_a_model_wrong_only_about_furniture_pairs_shows_it_in_that_class() -> None:
    groups, relations, movable, centre, mask = labelled_batch(1)
    decoded = perfect(relations, movable, centre)
    env_env = (~movable[:, :, None] & ~movable[:, None, :])[..., None].expand_as(relations)
    decoded.relations[env_env] = -decoded.relations[env_env]  # every furniture pair flipped
    acc = MetricAccumulator(RELATIONS)
    acc.add(groups, 0, decoded, relations, movable, centre, mask)
    m = acc.result()["groups"]["all"]["0"]
    classes = m["pair_classes"]
    assert classes["object-object"]["macro_f1"] == 1.0
    assert classes["object-environment"]["macro_f1"] == 1.0
    assert classes["environment-environment"]["macro_f1"] == 0.0
    assert 0.0 < m["macro_f1"] < 1.0
    left = RELATIONS.index("left")
    flipped = (env_env[..., left] & pair_mask(mask)).sum()
    c = classes["environment-environment"]["confusion"]["left"]
    assert c["fp"] + c["fn"] == int(flipped) and c["tp"] == 0


def test_the_report_tables_pair_classes_at_every_step(dataset_dir: Path) -> None:
    torch.manual_seed(0)
    manifest, _ = load_episodes(dataset_dir)
    config = ModelConfig(skills=manifest.skills, width=32, id_dim=8, point_width=32,
                         decoder_hidden=32, points_per_segment=32, encoder_layers=1,
                         dynamics_layers=1)
    result = evaluate(build_model(config), dataset_dir)
    table = format_pair_classes(result).splitlines()
    assert table[0] == "F1 by pair class (all)"
    assert table[1].split()[:4] == ["pair", "class", "step", "pairs"]
    assert len(table) == 3 + 3 * 4  # title, header, rule; 3 classes x steps 0-3
    assert {ln.split()[0] for ln in table[3:]} == set(PAIR_CLASSES)
    assert result["world"] == {
        "camera": "default",
        "objects": "mixed",
        "library": "classic",
        "heldout_family": None,
    }


def test_the_shipped_model_by_pair_class_on_real_simulator_data() -> None:
    model = load_model(default_model_dir(), expected_relations=RELATIONS)
    manifest, episodes = load_episodes(SAMPLE)
    result = evaluate_episodes(model, manifest, episodes)
    now = result["groups"]["all"]["0"]
    classes = now["pair_classes"]
    assert sum(c["pairs"] for c in classes.values()) == now["pairs"]
    assert all(c["pairs"] > 0 for c in classes.values())
    inside = classes["object-object"]["confusion"]["inside"]
    assert inside["tp"] + inside["fn"] == 0  # objects are never inside objects here
    # in its own worlds the model knows the furniture; sparse object-object contacts are hardest
    assert classes["environment-environment"]["macro_f1"] > 0.9
    assert classes["object-environment"]["macro_f1"] > 0.9
    assert classes["object-object"]["f1"]["left"] > 0.8
    for r in RELATIONS:  # the classes' counts add up to the whole
        total = now["confusion"][r]
        for key in ("tp", "fp", "fn"):
            assert sum(c["confusion"][r][key] for c in classes.values()) == total[key]


def test_a_heldout_family_is_reported_apart(dataset_dir: Path, tmp_path: Path) -> None:
    folder = tmp_path / "marked"
    folder.mkdir()
    for f in dataset_dir.iterdir():
        (folder / f.name).write_bytes(f.read_bytes())
    raw = json.loads((folder / "manifest.json").read_text())
    raw["settings"] = {"heldout_family": "table", "camera": "heldout"}
    (folder / "manifest.json").write_text(json.dumps(raw))
    torch.manual_seed(0)
    manifest, _ = load_episodes(folder)
    config = ModelConfig(skills=manifest.skills, width=32, id_dim=8, point_width=32,
                         decoder_hidden=32, points_per_segment=32, encoder_layers=1,
                         dynamics_layers=1)
    result = evaluate(build_model(config), folder)
    groups = result["groups"]
    assert "family:heldout" in groups and "family:train" not in groups  # every episode: table
    assert groups["family:heldout"] == groups["env:table"]
    assert result["world"]["camera"] == "heldout" and result["world"]["heldout_family"] == "table"
    raw["settings"]["heldout_family"] = "kitchen"
    (folder / "manifest.json").write_text(json.dumps(raw))
    with pytest.raises(NeurosymError, match="heldout_family is 'kitchen'"):
        evaluate(build_model(config), folder)
