"""Build a model from its configuration, whichever the architecture."""

from __future__ import annotations

from neurosym.model.base import LatentModel
from neurosym.model.config import ModelConfig
from neurosym.model.erdt import ERDTransformer
from neurosym.model.gnn import ERDGNN

MODELS: dict[str, type[LatentModel]] = {"erdt": ERDTransformer, "gnn": ERDGNN}


def build_model(config: ModelConfig) -> LatentModel:
    return MODELS[config.arch](config)


def parameter_count(model: LatentModel) -> int:
    return sum(p.numel() for p in model.parameters())
