"""The learned world model: a trained eRDTransformer or eRD-GNN as a plain model adapter.

The scene is encoded once; every expansion then runs the skill's dynamics
and the decoders on a batch of latents in one call.  Boxes, feasibility and
the geometry discount are the planner's
(:mod:`neurosym.planner.geometric_successor`), not the model's.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np
import torch

from neurosym.errors import NeurosymError
from neurosym.lang.domain import Domain
from neurosym.model.checkpoint import load_model
from neurosym.model.inference import LatentState, encode_scene
from neurosym.planner.actions import ActionBatch
from neurosym.planner.successor import ModelStep
from neurosym.resources import default_model_dir
from neurosym.scene import Scene


def resolve_model_dir(model: str | os.PathLike | None) -> str:
    """The model directory to use; None means the shipped default model."""
    path = default_model_dir() if model is None else model
    if not os.path.isfile(os.path.join(path, "config.json")):
        hint = "" if model is not None else " (no default model is installed with this copy)"
        raise NeurosymError(
            f"{path}: not a model directory{hint}; expected config.json and weights from "
            "'neurosym train', or pass --model oracle for the geometric oracle."
        )
    return str(path)


@dataclass
class LatentBatch:
    """B latent states (B, S, H) of one encoded observation, which they share."""

    context: LatentState
    latents: torch.Tensor
    known_movable: np.ndarray | None

    def select(self, rows: np.ndarray) -> LatentBatch:
        return LatentBatch(self.context, self.latents[torch.as_tensor(rows)], self.known_movable)

    @staticmethod
    def concat(batches: list[LatentBatch]) -> LatentBatch:
        latents = torch.cat([b.latents for b in batches])
        return LatentBatch(batches[0].context, latents, batches[0].known_movable)


class LearnedModel:
    """A trained eRDTransformer or eRD-GNN as a plain world model (see the module docstring).

    Where the scene says which segments are movable (its ``kind`` key) that
    is taken as fact, and the model's movability head is used only where it
    does not.  The encoded observation travels in the states it returns, so
    one instance serves any number of scenes.
    """

    def __init__(self, model, name: str = "model") -> None:
        self.model = model
        self.name = name

    @classmethod
    def load(cls, model: str | os.PathLike | None, domain: Domain) -> LearnedModel:
        path = resolve_model_dir(model)
        net = load_model(path, expected_relations=domain.relations)
        where = domain.path or f"domain {domain.name!r}"
        unknown = sorted(set(domain.skills) - set(net.config.skills))
        if unknown:
            raise NeurosymError(
                f"{path}: the model has no dynamics for skill(s) {', '.join(unknown)} of {where}; "
                f"it knows {', '.join(sorted(net.config.skills))}."
            )
        for name, skill in domain.skills.items():
            trained = tuple(net.config.skills[name])
            if skill.param_names != trained:
                raise NeurosymError(
                    f"{where}: skill {name} declares parameters ({' '.join(skill.param_names)}), "
                    f"but the model in {path} was trained with ({' '.join(trained)}); the "
                    "parameters must match in name and order."
                )
        return cls(net, f"model:{net.config.arch}")

    def _read(self, batch: LatentBatch) -> ModelStep:
        s = batch.context
        movable = s.movable_probs(batch.latents).numpy()
        if batch.known_movable is not None:
            movable = np.broadcast_to(batch.known_movable, movable.shape).astype(np.float32)
        return ModelStep(
            batch,
            s.relation_probs(batch.latents).numpy(),
            movable,
            s.centres(batch.latents).numpy(),
        )

    def encode(self, scene: Scene) -> ModelStep:
        state = encode_scene(self.model, scene)
        known = scene.movable()
        known = None if known is None else known.astype(np.float32)
        return self._read(LatentBatch(state, state.root, known))

    def step(self, states: LatentBatch, actions: ActionBatch) -> ModelStep:
        nxt = states.context.successors(
            actions.skill, states.latents, actions.target, actions.support, actions.params
        )
        return self._read(LatentBatch(states.context, nxt, states.known_movable))


def model_probabilities(
    scene: Scene, domain: Domain, model: str | None
) -> tuple[np.ndarray, np.ndarray]:
    """Relation (S, S, R) and movable (S,) probabilities the model gives the scene.

    The model's own, as ``neurosym check --grounding model`` reports them: not
    discounted where the boxes disagree, which is the planner's business.
    """
    out = LearnedModel.load(model, domain).encode(scene)
    return out.relations[0].astype(np.float64), out.movable[0].astype(np.float64)
