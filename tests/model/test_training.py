"""Training: a tiny model fits a few transitions; a run folder has everything it promises."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
import torch
from torch.utils.data import default_collate

from neurosym.errors import NeurosymError
from neurosym.model import load_model
from neurosym.model.data import WindowDataset, load_episodes
from neurosym.model.factory import build_model
from neurosym.model.train import Objective, model_config_for, positive_weights, train


@pytest.mark.parametrize("arch", ["erdt", "gnn"])
def test_tiny_model_overfits_a_few_transitions(
    dataset_dir: Path, tiny_overrides: dict, arch: str
) -> None:
    torch.manual_seed(0)
    manifest, episodes = load_episodes(dataset_dir)
    chosen = np.arange(2)
    model = build_model(model_config_for(manifest, episodes, arch, tiny_overrides))
    objective = Objective(model, *positive_weights(episodes, chosen))
    windows = WindowDataset(episodes, chosen, max_ids=8, random_ids=True)
    batch = default_collate([windows[i] for i in range(len(windows))])
    steps = 200
    optimiser = torch.optim.Adam(model.parameters(), lr=5e-3)
    schedule = torch.optim.lr_scheduler.OneCycleLR(optimiser, 5e-3, total_steps=steps)
    first = None
    for _ in range(steps):
        parts = objective(batch)
        optimiser.zero_grad()
        parts["loss"].backward()
        optimiser.step()
        schedule.step()
        first = first if first is not None else float(parts["loss"].detach())
    with torch.no_grad():
        final = {k: float(v) for k, v in objective(batch).items()}
    assert final["loss"] < 0.01 * first
    assert final["obs_relations"] < 0.15 and final["roll_relations"] < 0.15
    assert final["obs_movable"] < 0.01 and final["roll_pose"] < 1.0


def test_train_writes_checkpoint_log_curves_and_metrics(
    dataset_dir: Path, tiny_overrides: dict, tmp_path: Path
) -> None:
    kwargs = dict(epochs=3, seed=1, batch_size=8, patience=5, model_overrides=tiny_overrides,
                  threads=1, progress=False)
    metrics = train(dataset_dir, "erdt", tmp_path / "run", **kwargs)
    run = tmp_path / "run"
    for name in ("model.safetensors", "config.json", "log.csv", "curves.png", "metrics.json"):
        assert (run / name).is_file(), name
    rows = list(csv.DictReader((run / "log.csv").open()))
    assert [int(r["epoch"]) for r in rows] == [1, 2, 3]
    assert {"train_loss", "val_loss", "val_roll_relations", "val_consistency"} <= set(rows[0])
    assert json.loads((run / "metrics.json").read_text()) == metrics
    assert metrics["epochs_run"] == 3 and 1 <= metrics["best_epoch"] <= 3
    assert set(metrics["evaluation"]["groups"]) >= {"all", "objects:heldout"}
    record = json.loads((run / "config.json").read_text())
    assert record["training"]["episodes_val"] == 1
    manifest = json.loads((dataset_dir / "manifest.json").read_text())
    assert record["training"]["data"] == dataset_dir.name  # no path of this machine
    assert record["training"]["collection"] == manifest["settings"]
    assert record["model"]["param_high"]["push"] == [0.1, 0.1]  # manifest's param_bounds
    assert record["model"]["support_skills"] == ["pick_place"]
    model = load_model(run, expected_relations=tuple(record["relations"]))
    assert model.config.width == tiny_overrides["width"]

    again = train(dataset_dir, "erdt", tmp_path / "again", **kwargs)
    assert again["final"]["train_loss"] == metrics["final"]["train_loss"]
    assert again["final"]["val_loss"] == metrics["final"]["val_loss"]


def test_training_stops_early_without_improvement(
    dataset_dir: Path, tiny_overrides: dict, tmp_path: Path
) -> None:
    metrics = train(dataset_dir, "gnn", tmp_path / "run", epochs=20, seed=0, lr=0.0,
                    patience=2, model_overrides=tiny_overrides, threads=1, progress=False)
    assert metrics["stopped_early"] and metrics["epochs_run"] == 3 and metrics["best_epoch"] == 1


def test_zero_epochs_is_refused(dataset_dir: Path, tmp_path: Path) -> None:
    with pytest.raises(NeurosymError, match="at least one epoch"):
        train(dataset_dir, "erdt", tmp_path / "run", epochs=0, progress=False)
