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
from neurosym.planner.box_relations import box_relations
from neurosym.planner.placement import Hosts, place_batch, push_batch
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


#: Share of a relation's probability kept where the predicted boxes contradict it.
GEOMETRY_DISCOUNT = 0.5

class LatentSuccessor:
    name = "model"

    def __init__(
        self,
        model,
        domain: Domain,
        check_geometry: bool = True,
    ) -> None:
        self.model = model
        self.domain = domain
        self.check_geometry = check_geometry
        self.checked = np.array([r != "contact" for r in domain.relations])
        self.stats = SuccessorStats()
        self.state: LatentState | None = None
        self.size: np.ndarray | None = None
        self.observed_centre: np.ndarray | None = None
        self.root_centre: np.ndarray | None = None
        self.known_movable: np.ndarray | None = None
        self.hosts: Hosts | None = None

    @classmethod
    def load(
        cls,
        model: str | None,
        domain: Domain,
        check_geometry: bool = True,
    ) -> LatentSuccessor:
        path = resolve_model_dir(model)
        net = load_model(path, expected_relations=domain.relations)
        unknown = sorted(set(domain.skills) - set(net.config.skills))
        if unknown:
            raise NeurosymError(
                f"{path}: the model has no dynamics for skill(s) {', '.join(unknown)} of domain "
                f"{domain.name!r}; it knows {', '.join(sorted(net.config.skills))}."
            )
        instance = cls(net, domain, check_geometry)
        instance.name = f"model:{net.config.arch}"
        return instance

    def _predict(self, latents: torch.Tensor) -> Prediction:
        s = self.state
        rel = s.relation_probs(latents).numpy()
        movable = s.movable_probs(latents).numpy()
        if self.known_movable is not None:
            movable = np.broadcast_to(self.known_movable, movable.shape).astype(np.float32)
        # Anchored at the observation: the pose head's error on a part seen from one side
        # (a cabinet's height, say) is up to 0.15 m, but it is nearly the same before and
        # after a skill, so its predicted change is what moves the observed box.
        # A segment without points keeps the head's absolute guess.
        predicted = s.centres(latents).numpy().astype(np.float64)
        anchored = self.observed_centre + (predicted - self.root_centre)
        centre = np.where(np.isnan(self.observed_centre), predicted, anchored)
        lo, hi = centre - self.size / 2.0, centre + self.size / 2.0
        return Prediction(latents, rel, movable, lo, hi, np.ones(len(latents), bool))

    def initial(self, scene: Scene) -> Prediction:
        with Timer(self.stats, "encode_seconds"):
            self.state = encode_scene(self.model, scene)
            boxes = scene.boxes()
            self.size = (boxes.hi - boxes.lo)[None]
            self.observed_centre = boxes.centre[None]
            self.root_centre = self.state.centres(self.state.root).numpy().astype(np.float64)
            movable = scene.movable()
            self.known_movable = None if movable is None else movable.astype(np.float32)
            root = self._predict(self.state.root)
            guess = root.movable[0] >= 0.5 if movable is None else movable
            self.hosts = Hosts.of(scene, self.domain, guess)
            self._agree_with_boxes(root)
            return root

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
            self._check_skill(parent, rows.numpy(), actions, pred)
            self._agree_with_boxes(pred)
            return pred

    def _agree_with_boxes(self, pred: Prediction) -> None:
        """Discount relations that the predicted boxes contradict.

        A classifier that is right 95 % of the time per pair is wrong somewhere in
        most multi-step plans, and a plan is only as good as its last state's
        relations.  The boxes (observed, moved by the predicted pose change, and
        exact for a placement) ground the same relations geometrically
        (:mod:`neurosym.planner.box_relations`); where they disagree, the
        relation keeps :data:`GEOMETRY_DISCOUNT` of its probability, so the goal
        test (p >= 0.7) asks both to agree, and search still ranks by the model.
        Contact is left to the model: a gap of a few millimetres between two
        partially seen boxes says little.
        """
        if not self.check_geometry:
            return
        holds = box_relations(pred.lo, pred.hi, self.domain.relations)
        keep = holds | ~self.checked[None, None, None, :]
        pred.relations = np.where(keep, pred.relations, pred.relations * GEOMETRY_DISCOUNT)

    def _check_skill(
        self, parent: Prediction, rows: np.ndarray, actions: ActionBatch, pred: Prediction
    ) -> None:
        """Rule out skills that cannot work and put the moved box where the skill puts it.

        The model predicts what a skill does, not whether the robot can do it; a
        placement into occupied space, behind an object on a shelf layer, in
        mid-air or overhanging its support, or a push without room for the
        pusher or off the support's edge fails in physics whatever the model
        says, so the boxes' geometry rules it out first
        (:mod:`neurosym.planner.placement`).  Other skills are left to the model.
        """
        if actions.skill not in ("pick_place", "push"):
            return
        o = np.asarray(actions.target, int)
        lo, hi = parent.lo[rows], parent.hi[rows]
        q = np.asarray(actions.params, float)
        if actions.skill == "pick_place":
            works, new_lo, new_hi = place_batch(lo, hi, o, q[:, 0], q[:, 1], q[:, 2], self.hosts)
        else:
            works, new_lo, new_hi = push_batch(lo, hi, o, q[:, 0], q[:, 1], self.hosts)
        i = np.flatnonzero(works)
        pred.valid &= works
        pred.lo[i, o[i]], pred.hi[i, o[i]] = new_lo[i], new_hi[i]


def model_probabilities(
    scene: Scene, domain: Domain, model: str | None
) -> tuple[np.ndarray, np.ndarray]:
    """Relation (S, S, R) and movable (S,) probabilities the model gives the scene.

    The model's own, as ``neurosym check --grounding model`` reports them: not
    discounted where the boxes disagree, which is the planner's business.
    """
    successor = LatentSuccessor.load(model, domain, check_geometry=False)
    pred = successor.initial(scene)
    return pred.relations[0].astype(np.float64), pred.movable[0].astype(np.float64)
