"""The shipped default model on a small shipped sample of held-out simulator data."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from neurosym.model.checkpoint import load_model
from neurosym.model.data import load_episodes
from neurosym.model.evaluate import evaluate_episodes
from neurosym.relations import RELATIONS
from neurosym.resources import default_model_dir

SAMPLE = Path(__file__).resolve().parents[1] / "fixtures" / "heldout_sample"


def test_default_model_beats_the_base_rate_predictor_on_held_out_objects():
    model = load_model(default_model_dir(), expected_relations=RELATIONS)
    manifest, episodes = load_episodes(SAMPLE)
    assert np.all(episodes.heldout)
    metrics = evaluate_episodes(model, manifest, episodes)
    now = metrics["groups"]["all"]["0"]
    # The trivial predictor says "true" for every pair: F1 = 2p / (1 + p) at base rate p.
    base = []
    for r in manifest.relations:
        c = now["confusion"][r]
        p = (c["tp"] + c["fn"]) / now["pairs"]
        base.append(2 * p / (1 + p))
    assert now["macro_f1"] > float(np.mean(base)) + 0.4
    assert now["macro_f1"] > 0.9
    assert now["movable_accuracy"] > 0.95
    after = metrics["groups"]["all"]["3"]
    assert after["macro_f1"] > 0.8  # three predicted steps without new observations


def test_evaluate_model_json_is_one_object_with_every_group(tmp_path, capsys):
    from neurosym.cli import main

    out = tmp_path / "metrics.json"
    argv = ["evaluate-model", default_model_dir(), "--data", SAMPLE, "--json", "--out", out]
    assert main([str(a) for a in argv]) == 0
    shown = json.loads(capsys.readouterr().out)
    assert shown["format"] == "neurosym.model-metrics/1"
    assert shown["groups"]["all"]["0"]["macro_f1"] > 0.9
    assert json.loads(out.read_text())["groups"].keys() == shown["groups"].keys()
