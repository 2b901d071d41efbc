"""Checkpoints round-trip exactly and refuse what does not fit, with one clear paragraph."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch

from neurosym.errors import NeurosymError
from neurosym.model import ModelConfig, build_model, load_model, save_checkpoint
from neurosym.model.checkpoint import CONFIG_FILE, WEIGHTS_FILE, read_checkpoint_config

SIZES = {"width": 32, "id_dim": 8, "point_width": 32, "points_per_segment": 32,
         "decoder_hidden": 32, "encoder_layers": 1, "dynamics_layers": 1, "gnn_rounds": 1}


def outputs(model) -> tuple[torch.Tensor, ...]:
    g = torch.Generator().manual_seed(0)
    points = 0.05 * torch.randn(2, 4, 32, 3, generator=g)
    centroid = torch.rand(2, 4, 3, generator=g)
    mask = torch.tensor([[True] * 4, [True, True, True, False]])
    with torch.no_grad():
        latent = model.encode(points, centroid, mask)
        moved = model.dynamics("push", latent, mask, torch.tensor([1, 2]), torch.tensor([-1, -1]),
                               torch.tensor([[0.05, 0.0], [0.0, -0.05]]))
        decoded = model.decode(moved, mask)
    return latent, moved, decoded.relations, decoded.centre, decoded.movable


@pytest.mark.parametrize("arch", ["erdt", "gnn"])
def test_round_trip_gives_the_same_outputs(tmp_path: Path, arch: str) -> None:
    torch.manual_seed(0)
    model = build_model(ModelConfig(arch=arch, domain="shelf", **SIZES)).eval()
    with torch.no_grad():  # leave the zero-initialised dynamics output so it is exercised
        for p in model.parameters():
            p.add_(0.01)
    save_checkpoint(model, tmp_path / "ckpt", {"data": "somewhere"})
    loaded = load_model(tmp_path / "ckpt", expected_relations=model.config.relations)
    for a, b in zip(outputs(model), outputs(loaded), strict=True):
        torch.testing.assert_close(a, b, rtol=0, atol=0)
    config, training = read_checkpoint_config(tmp_path / "ckpt")
    assert config == model.config and training == {"data": "somewhere"}
    record = json.loads((tmp_path / "ckpt" / CONFIG_FILE).read_text())
    assert record["architecture"] == arch and record["domain"] == "shelf"
    assert record["model"]["param_low"]["pick_place"] == [-0.5, 0.2, 0.0]


def test_relation_mismatch_names_file_and_both_lists(tmp_path: Path) -> None:
    save_checkpoint(build_model(ModelConfig(**SIZES)), tmp_path)
    expected = ("left", "right", "on")
    with pytest.raises(NeurosymError) as info:
        load_model(tmp_path, expected_relations=expected)
    message = str(info.value)
    assert str(tmp_path / CONFIG_FILE) in message
    assert "[left, right, front, behind, above, below, contact, inside]" in message
    assert "[left, right, on]" in message and "\n" not in message


def test_missing_folder_or_weights_is_an_error(tmp_path: Path) -> None:
    with pytest.raises(NeurosymError, match="no model configuration here"):
        load_model(tmp_path / "nothing")
    save_checkpoint(build_model(ModelConfig(**SIZES)), tmp_path)
    (tmp_path / WEIGHTS_FILE).unlink()
    with pytest.raises(NeurosymError, match="no weights file"):
        load_model(tmp_path)


def test_garbage_weights_are_an_error(tmp_path: Path) -> None:
    save_checkpoint(build_model(ModelConfig(**SIZES)), tmp_path)
    (tmp_path / WEIGHTS_FILE).write_bytes(b"\x00" * 100)
    with pytest.raises(NeurosymError, match="not a readable safetensors file"):
        load_model(tmp_path)


@pytest.mark.parametrize(
    "text, match",
    [
        ("{not json", "the model configuration is not valid JSON"),
        ('{"format": "something-else"}', "not a neurosym model configuration"),
        ('{"format": "neurosym-model", "version": 99}', "format version 99"),
    ],
)
def test_garbage_config_is_an_error(tmp_path: Path, text: str, match: str) -> None:
    save_checkpoint(build_model(ModelConfig(**SIZES)), tmp_path)
    (tmp_path / CONFIG_FILE).write_text(text)
    with pytest.raises(NeurosymError, match=match):
        load_model(tmp_path)


def test_weights_that_do_not_fit_the_config_are_an_error(tmp_path: Path) -> None:
    save_checkpoint(build_model(ModelConfig(**SIZES)), tmp_path)
    record = json.loads((tmp_path / CONFIG_FILE).read_text())
    record["model"]["width"] = 64
    (tmp_path / CONFIG_FILE).write_text(json.dumps(record))
    with pytest.raises(NeurosymError, match="do not fit the erdt model"):
        load_model(tmp_path)


def test_invalid_config_values_are_an_error(tmp_path: Path) -> None:
    save_checkpoint(build_model(ModelConfig(**SIZES)), tmp_path)
    record = json.loads((tmp_path / CONFIG_FILE).read_text())
    record["model"]["arch"] = "mlp"
    record["model"]["param_low"]["push"] = [0.0]
    (tmp_path / CONFIG_FILE).write_text(json.dumps(record))
    with pytest.raises(NeurosymError, match="arch is 'mlp'.*skill 'push' has parameters"):
        load_model(tmp_path)


def test_config_json_round_trip() -> None:
    config = ModelConfig(arch="gnn", skills={"push": ("dx", "dy")}, param_low={"push": (-1, -1)},
                         param_high={"push": (1, 1)}, support_skills=())
    assert ModelConfig.from_json(config.to_json()) == config
    with pytest.raises(NeurosymError, match="unknown field"):
        ModelConfig.from_json('{"colour": "red"}')
