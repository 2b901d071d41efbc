"""Learned models: eRDTransformer, the eRD-GNN baseline, training, checkpoints, evaluation.

The public entry points: :func:`build_model` and :class:`ModelConfig` to make
a model, :func:`~neurosym.model.train.train` to fit one to a transition
dataset, :func:`load_model`/:func:`save_checkpoint` for checkpoints, and
:func:`encode_scene` -> :class:`LatentState` for planning.
"""

from __future__ import annotations

from neurosym.model.base import LatentModel
from neurosym.model.checkpoint import load_model, save_checkpoint
from neurosym.model.config import ModelConfig
from neurosym.model.factory import build_model, parameter_count
from neurosym.model.heads import Decoded
from neurosym.model.inference import LatentState, encode_input, encode_scene

__all__ = [
    "Decoded",
    "LatentModel",
    "LatentState",
    "ModelConfig",
    "build_model",
    "encode_input",
    "encode_scene",
    "load_model",
    "parameter_count",
    "save_checkpoint",
]
