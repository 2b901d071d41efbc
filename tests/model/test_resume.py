"""train --resume: an interrupted run continues exactly as if it had not stopped."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
from safetensors.torch import load_file

import neurosym.model.train as training
from neurosym.cli import main
from neurosym.errors import NeurosymError
from neurosym.model.resume import RESUME_FILE
from neurosym.model.train import train


def settings(tiny_overrides: dict) -> dict:
    return dict(epochs=2, seed=2, batch_size=8, patience=5, model_overrides=tiny_overrides,
                threads=1, progress=False)


def interrupt_in_epoch(monkeypatch: pytest.MonkeyPatch, epoch: int) -> None:
    """Ctrl-C in the training pass of ``epoch`` (1-based), as a user or a pre-emption would."""
    real = training._run_epoch
    calls = {"train": 0}

    def run_epoch(*args, **kwargs):
        if len(args) > 4:  # a training pass (validation passes only model, loader, device, info)
            calls["train"] += 1
            if calls["train"] == epoch:
                raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(training, "_run_epoch", run_epoch)


def test_a_resumed_run_ends_where_an_uninterrupted_one_does(
    dataset_dir: Path, tiny_overrides: dict, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    whole = train(dataset_dir, "erdt", tmp_path / "whole", **settings(tiny_overrides))

    with monkeypatch.context() as patch:
        interrupt_in_epoch(patch, 2)
        with pytest.raises(KeyboardInterrupt):
            train(dataset_dir, "erdt", tmp_path / "cut", **settings(tiny_overrides))
    rows = list(csv.DictReader((tmp_path / "cut" / "log.csv").open()))
    assert [r["epoch"] for r in rows] == ["1"]

    resumed = train(dataset_dir, "erdt", tmp_path / "cut", resume=True, **settings(tiny_overrides))
    assert resumed["epochs_run"] == 2
    assert resumed["final"]["train_loss"] == whole["final"]["train_loss"]
    assert resumed["final"]["val_loss"] == whole["final"]["val_loss"]
    assert resumed["best_epoch"] == whole["best_epoch"]
    same = load_file(str(tmp_path / "whole" / "model.safetensors"))
    again = load_file(str(tmp_path / "cut" / "model.safetensors"))
    assert all((same[k] == again[k]).all() for k in same)
    rows = list(csv.DictReader((tmp_path / "cut" / "log.csv").open()))
    assert [r["epoch"] for r in rows] == ["1", "2"]


def test_resume_refuses_other_settings_and_a_finished_run(
    dataset_dir: Path, tiny_overrides: dict, tmp_path: Path
) -> None:
    one = dict(settings(tiny_overrides), epochs=1)
    train(dataset_dir, "erdt", tmp_path / "run", **one)
    assert (tmp_path / "run" / RESUME_FILE).is_file()
    with pytest.raises(NeurosymError, match="already finished"):
        train(dataset_dir, "erdt", tmp_path / "run", resume=True, **one)
    with pytest.raises(NeurosymError, match=r"lr: the run has 0\.001, this command 0\.002"):
        train(dataset_dir, "erdt", tmp_path / "run", resume=True, **dict(one, lr=0.002))


def test_resume_without_a_state_is_a_clear_cli_error(
    dataset_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    status = main(["train", "--data", str(dataset_dir), "--out", str(tmp_path / "none"),
                   "--resume", "--quiet", "--model-json", json.dumps({"width": 16})])
    assert status == 2
    assert "no training state here" in capsys.readouterr().err
