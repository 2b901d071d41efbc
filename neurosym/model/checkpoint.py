"""Checkpoints: ``model.safetensors`` (weights, no pickle) and ``config.json`` (everything else).

``config.json`` makes a checkpoint self-describing: the architecture and sizes
to rebuild the network, the domain name, the relation order of the
classifier heads, each skill's parameters and bounds, and where the training
data came from.  A checkpoint read by the wrong domain would silently report
``left`` as ``right``, so :func:`load_model` checks the relation order.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file

from neurosym.atomic import atomic_output, write_text
from neurosym.errors import NeurosymError
from neurosym.jsonfile import read_json
from neurosym.model.base import LatentModel
from neurosym.model.config import ModelConfig
from neurosym.model.factory import build_model

WEIGHTS_FILE = "model.safetensors"
CONFIG_FILE = "config.json"
FORMAT = "neurosym-model"
FORMAT_VERSION = 1
#: Largest config.json read (bytes).
MAX_CONFIG_BYTES = 1024 * 1024
#: Largest weights file read: the largest model ModelConfig's bounds allow, in float32.
MAX_WEIGHTS_BYTES = 512 * 1024 * 1024


def save_checkpoint(
    model: LatentModel, directory: str | os.PathLike, training: dict | None = None
) -> Path:
    """Write weights and config into ``directory`` (created), each file atomically."""
    root = Path(directory)
    root.mkdir(parents=True, exist_ok=True)
    tensors = {k: v.detach().cpu().contiguous() for k, v in model.state_dict().items()}
    with atomic_output(root / WEIGHTS_FILE, suffix=".safetensors") as tmp:
        save_file(tensors, str(tmp), metadata={"format": FORMAT})
    record = {
        "format": FORMAT,
        "version": FORMAT_VERSION,
        "architecture": model.config.arch,
        "domain": model.config.domain,
        "relations": list(model.config.relations),
        "model": model.config.to_dict(),
        "training": training or {},
    }
    write_text(root / CONFIG_FILE, json.dumps(record, indent=2) + "\n")
    return root


def read_checkpoint_config(directory: str | os.PathLike) -> tuple[ModelConfig, dict]:
    """The model configuration and the training record of a checkpoint folder."""
    path = Path(directory) / CONFIG_FILE
    if not os.path.isfile(path):  # False, not OSError, for a name the system refuses
        raise NeurosymError(
            f"{path}: no model configuration here; a checkpoint folder holds "
            f"{CONFIG_FILE} and {WEIGHTS_FILE} as written by `neurosym train`."
        )
    record = read_json(path, "model configuration", cap=MAX_CONFIG_BYTES)
    if not isinstance(record, dict) or record.get("format") != FORMAT:
        raise NeurosymError(f"{path}: not a neurosym model configuration (format {FORMAT!r}).")
    if record.get("version") != FORMAT_VERSION:
        raise NeurosymError(
            f"{path}: checkpoint format version {record.get('version')!r}; "
            f"this neurosym reads version {FORMAT_VERSION}."
        )
    if not isinstance(record.get("model"), dict):
        raise NeurosymError(f"{path}: the 'model' entry is missing or not an object.")
    try:
        config = ModelConfig.from_dict(record["model"])
    except NeurosymError as exc:
        raise NeurosymError(f"{path}: {exc}") from None
    return config, record.get("training") or {}


def load_model(
    directory: str | os.PathLike,
    expected_relations: tuple[str, ...] | list[str] | None = None,
    device: str | torch.device = "cpu",
) -> LatentModel:
    """Rebuild a model from a checkpoint folder, in eval mode.

    ``expected_relations`` is the domain's ``:relations`` order; a checkpoint
    trained with another order is refused rather than mislabelled.
    """
    root = Path(directory)
    config, _ = read_checkpoint_config(root)
    if expected_relations is not None and tuple(expected_relations) != config.relations:
        raise NeurosymError(
            f"{root / CONFIG_FILE}: the model's relation heads are "
            f"[{', '.join(config.relations)}] but the domain expects "
            f"[{', '.join(expected_relations)}]; a model predicts only the relations it was "
            "trained on, in that order, so use the domain it was trained with or retrain it "
            "on data collected with this domain."
        )
    weights = root / WEIGHTS_FILE
    if not os.path.isfile(weights):
        raise NeurosymError(f"{weights}: the checkpoint has no weights file.")
    size = weights.stat().st_size
    if size > MAX_WEIGHTS_BYTES:
        raise NeurosymError(f"{weights}: {size} bytes, over the {MAX_WEIGHTS_BYTES}-byte cap.")
    try:
        state = load_file(str(weights))
    except (SafetensorError, OSError, ValueError) as exc:
        raise NeurosymError(f"{weights}: not a readable safetensors file ({exc}).") from None
    for name, tensor in state.items():
        if tensor.is_floating_point() and not torch.isfinite(tensor).all():
            raise NeurosymError(
                f"{weights}: tensor {name!r} holds NaN or inf; the weights are damaged (or "
                "training diverged), so the model's predictions would be meaningless."
            )
    model = build_model(config)
    try:
        model.load_state_dict(state, strict=True)
    except RuntimeError as exc:
        detail = " ".join(str(exc).split())[:400]
        raise NeurosymError(
            f"{weights}: the weights do not fit the {config.arch} model described in "
            f"{CONFIG_FILE} ({detail})."
        ) from None
    return model.to(device).eval()
