"""The learned successor: a trained eRDTransformer or eRD-GNN behind the planner's interface.

The scene is encoded once; every expansion then runs the skill's dynamics
and the decoders on a batch of latents in one call.  Where the scene says
which segments are movable (its ``kind`` key) that is taken as fact, and
the model's movability head is used only where it does not.
"""

from __future__ import annotations

import os

import numpy as np
import torch

from neurosym.errors import NeurosymError
from neurosym.lang.domain import Domain
from neurosym.model.checkpoint import load_model
from neurosym.model.inference import LatentState, encode_scene
from neurosym.planner.actions import ActionBatch
from neurosym.planner.oracle import placement_free
from neurosym.planner.successor import Prediction, SuccessorStats, Timer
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


#: Torch threads while planning.  A search's batches are a few hundred states, and
#: torch's CPU threads spin-wait for each other: with a second job on a 2-core
#: machine, 2 threads measured 10x slower than 1 (benchmarks/RESULTS.md).
PLANNING_THREADS = 1


class LatentSuccessor:
    name = "model"

    def __init__(self, model, domain: Domain, threads: int | None = PLANNING_THREADS) -> None:
        self.model = model
        self.domain = domain
        self.stats = SuccessorStats()
        self.state: LatentState | None = None
        self.size: np.ndarray | None = None
        self.known_movable: np.ndarray | None = None
        if threads:
            torch.set_num_threads(threads)

    @classmethod
    def load(
        cls, model: str | None, domain: Domain, threads: int | None = PLANNING_THREADS
    ) -> LatentSuccessor:
        path = resolve_model_dir(model)
        net = load_model(path, expected_relations=domain.relations)
        unknown = sorted(set(domain.skills) - set(net.config.skills))
        if unknown:
            raise NeurosymError(
                f"{path}: the model has no dynamics for skill(s) {', '.join(unknown)} of domain "
                f"{domain.name!r}; it knows {', '.join(sorted(net.config.skills))}."
            )
        instance = cls(net, domain, threads)
        instance.name = f"model:{net.config.arch}"
        return instance

    def _predict(self, latents: torch.Tensor) -> Prediction:
        s = self.state
        rel = s.relation_probs(latents).numpy()
        movable = s.movable_probs(latents).numpy()
        if self.known_movable is not None:
            movable = np.broadcast_to(self.known_movable, movable.shape).astype(np.float32)
        centre = s.centres(latents).numpy().astype(np.float64)
        lo, hi = centre - self.size / 2.0, centre + self.size / 2.0
        return Prediction(latents, rel, movable, lo, hi, np.ones(len(latents), bool))

    def initial(self, scene: Scene) -> Prediction:
        with Timer(self.stats, "encode_seconds"):
            self.state = encode_scene(self.model, scene)
            boxes = scene.boxes()
            self.size = (boxes.hi - boxes.lo)[None]
            movable = scene.movable()
            self.known_movable = None if movable is None else movable.astype(np.float32)
            return self._predict(self.state.root)

    def successors(
        self, parent: Prediction, index: int | np.ndarray, actions: ActionBatch
    ) -> Prediction:
        with Timer(self.stats, "step_seconds", len(actions)):
            rows = torch.as_tensor(np.broadcast_to(np.asarray(index), (len(actions),)).copy())
            latents = parent.states[rows]
            nxt = self.state.successors(
                actions.skill, latents, actions.target, actions.support, actions.params
            )
            pred = self._predict(nxt)
            if actions.skill == "pick_place":
                pred.valid = self._free(parent, rows.numpy(), actions)
            return pred

    def _free(self, parent: Prediction, rows: np.ndarray, actions: ActionBatch) -> np.ndarray:
        """(B,) false where the placement is blocked (see :func:`placement_free`).

        The model predicts what a placement does, not whether the gripper can get
        there; a placement into occupied space, or behind an object on a shelf
        layer, fails in physics whatever the model says, so the boxes' geometry
        rules it out first.
        """
        walls = ~(self.known_movable.astype(bool)) if self.known_movable is not None else None
        free = np.ones(len(actions), bool)
        for i in range(len(actions)):
            x, y, z = (float(v) for v in actions.params[i][:3])
            lo, hi = parent.lo[rows[i]], parent.hi[rows[i]]
            free[i] = placement_free(lo, hi, int(actions.target[i]), x, y, z, walls)
        return free


def model_probabilities(
    scene: Scene, domain: Domain, model: str | None
) -> tuple[np.ndarray, np.ndarray]:
    """Relation (S, S, R) and movable (S,) probabilities the model gives the scene."""
    successor = LatentSuccessor.load(model, domain)
    pred = successor.initial(scene)
    return pred.relations[0].astype(np.float64), pred.movable[0].astype(np.float64)
