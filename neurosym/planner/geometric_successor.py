"""The successor every planner uses: a world model wrapped once in the scene's geometry.

A world model (the learned eRDTransformer or eRD-GNN, or the geometric
oracle's box model) predicts relations and, for a learned one, where each
segment's box centre goes.  This layer adds what a relation classifier
cannot know, in one place for best-first search, the baselines and the
oracle alike:

- **Feasibility.**  A skill the boxes and surfaces say cannot work is invalid
  (:mod:`neurosym.planner.geometry`), with the reason.
- **Boxes along the branch.**  A child's boxes are its parent's, moved by
  the model's predicted centre *change* over that one step (the pose head's
  absolute error on a part seen from one side reaches 15 cm; its change is
  nearly exact) where a movable segment moves across by at least
  :data:`MOTION_DEADBAND`, and the acted-on object's box is where the skill
  puts it.  A placed object keeps its placed box through later steps.
- **The discount.**  Relations the boxes contradict keep
  :data:`GEOMETRY_DISCOUNT` of their probability (contact only where the
  boxes are more than :data:`CONTACT_GAP` apart: partial views leave gaps of
  a few millimetres between boxes that touch), so the goal test asks the
  model and the boxes to agree; a model without relations of its own (the
  oracle) gets the boxes' relations.
- **The margin.**  A lateral relation the boxes show by less than
  :data:`LATERAL_MARGIN` keeps at most :data:`neurosym.grounding.BELIEF`: it
  may hold, but the goal test does not count on it, nor on its negation.
- **What carries a moved object.**  Where a skill put an object, the geometry
  knows what it rests on or in: the skill released it on that segment's seen
  surface, or lowered it in.  The relations between the two that the boxes
  show (:data:`CARRIER_RELATIONS`) get at least :data:`RESTING_BELIEF`, until
  a later step moves either of them.  A classifier reads a box just put on a
  tray as 0.2 "on" the tray now and then, and the search, not believing what
  its own plan did, ran out of budget ("no plan").
- **What a step leaves alone.**  Two segments that a step neither acts on,
  carries, stands against nor moves keep the relations they had before it.
  The model re-reads every pair after every step, and its reading of pairs
  nothing touched drifts over a long rollout, until a literal an early step
  made true no longer passes the goal test and the search ends "no plan".

``discount=False`` leaves the model's relations as it reads them.
"""

from __future__ import annotations

import numpy as np

from neurosym.grounding import BELIEF
from neurosym.lang.domain import Domain
from neurosym.planner.actions import ActionBatch
from neurosym.planner.box_relations import box_relations, touching
from neurosym.planner.geometry import Aim, SceneGeometry, SkillGeometry, skill_geometries
from neurosym.planner.placement import REASONS, Outcome, rested_boxes
from neurosym.planner.strays import without_strays
from neurosym.planner.successor import Prediction, SuccessorStats, Timer, WorldModel
from neurosym.relations import LATERAL, gap_between, lateral_offsets
from neurosym.scene import Scene

#: Share of a relation's probability kept where the predicted boxes contradict it.
GEOMETRY_DISCOUNT = 0.5
#: A predicted centre change shorter than this (metres) leaves the box where it was.
MOTION_DEADBAND = 0.01
#: Left/right/front/behind that the boxes show by less than this (metres) are not believed:
#: a placed object lands a centimetre or two from where it was aimed, and a box seen from
#: one side lacks its back.
LATERAL_MARGIN = 0.02
#: Boxes further apart than this (metres) contradict contact: partial views leave gaps of
#: a few millimetres between boxes that touch, an object on a tray is centimetres above
#: the table.
CONTACT_GAP = 0.02
#: The relations between a moved object and what it came to rest on or in.
CARRIER_RELATIONS = ("above", "below", "contact", "inside")
#: The least probability of such a relation that the boxes show.
RESTING_BELIEF = 0.9


class GeometricSuccessor:
    """A world model with the scene's geometry; see the module docstring."""

    def __init__(self, model: WorldModel, domain: Domain, discount: bool = True) -> None:
        self.model = model
        self.domain = domain
        self.name = model.name
        self.discount = discount
        self.skills: dict[str, SkillGeometry] = skill_geometries(domain)
        self.contact = domain.relations.index("contact") if "contact" in domain.relations else None
        self.lateral = tuple(r for r in domain.relations if r in LATERAL)
        self.lateral_index = [domain.relations.index(r) for r in self.lateral]
        self.carrier_index = [
            domain.relations.index(r) for r in CARRIER_RELATIONS if r in domain.relations
        ]
        self.stats = SuccessorStats()

    def initial(self, scene: Scene) -> Prediction:
        """The observed scene: its boxes (objects reaching down to what carries them, without
        stray patches), and the model's reading of it (B = 1)."""
        with Timer(self.stats, "encode_seconds"):
            out = self.model.encode(scene)
            known = scene.movable()
            movable = out.movable[0] >= BELIEF if known is None else known
            scene = without_strays(scene, movable)
            geometry = SceneGeometry.of(scene, self.domain, movable)
            boxes = scene.boxes()
            lo = rested_boxes(boxes.lo, boxes.hi, movable, geometry.hosts)
            pred = Prediction(
                out.states,
                out.relations,
                out.movable.astype(np.float32),
                lo[None],
                boxes.hi[None].astype(np.float64),
                np.ones(1, bool),
                anchor=None if out.centre is None else out.centre.astype(np.float64),
                scene=geometry,
            )
            self._relate(pred)
            return pred

    def propose(
        self,
        pred: Prediction,
        index: int,
        skill: str,
        target: int,
        aim: Aim,
        n: int,
        rng: np.random.Generator,
        uniform_fraction: float,
    ) -> np.ndarray:
        """(n, D) parameters for ``skill`` on ``target`` in state ``index``.

        Skills without geometry get uniform samples within the domain's bounds.
        """
        geometry = self.skills.get(skill)
        if geometry is None:
            low, high = self.domain.skills[skill].bounds
            return rng.uniform(low, high, size=(n, len(low)))
        lo, hi = pred.lo[index], pred.hi[index]
        return geometry.propose(lo, hi, target, aim, n, rng, uniform_fraction, pred.scene)

    def judge(self, parent: Prediction, rows: np.ndarray, actions: ActionBatch) -> Outcome | None:
        """Whether each action can work on its row's state; None for skills without geometry.

        At a root that carries steps to avoid, those are turned down as ``tried``.
        """
        geometry = self.skills.get(actions.skill)
        if geometry is None:
            return None
        o = np.asarray(actions.target, int)
        outcome = geometry.judge(parent.lo[rows], parent.hi[rows], o, actions.params, parent.scene)
        if parent.avoid:
            outcome.reason[outcome.works & parent.avoid.matches(actions)] = REASONS.index("tried")
        return outcome

    def land(self, parent: Prediction, rows: np.ndarray, actions: ActionBatch) -> np.ndarray:
        """(B,) the supports uniform parameters land on, their heights set to land there."""
        geometry = self.skills.get(actions.skill)
        if geometry is None:
            return np.full(len(actions), -1)
        o = np.asarray(actions.target, int)
        return geometry.land(parent.lo[rows], parent.hi[rows], o, actions.params, parent.scene)

    def successors(
        self,
        parent: Prediction,
        index: int | np.ndarray,
        actions: ActionBatch,
        outcome: Outcome | None = None,
    ) -> Prediction:
        """Predictions after each action applied to state ``index`` of ``parent``.

        ``outcome`` is the geometry's verdict on these actions when the caller
        already judged them (the search does, to pick workable proposals).
        """
        with Timer(self.stats, "step_seconds", len(actions)):
            rows = np.broadcast_to(np.asarray(index), (len(actions),)).copy()
            if outcome is None:
                outcome = self.judge(parent, rows, actions)
            out = self.model.step(_take(parent.states, rows), actions)
            lo, hi = parent.lo[rows].copy(), parent.hi[rows].copy()
            anchor = None
            if out.centre is not None and parent.anchor is not None:
                anchor = out.centre.astype(np.float64)
                shift = _motion(anchor - parent.anchor[rows], parent.scene.movable)
                lo += shift
                hi += shift
            valid = np.ones(len(actions), bool)
            resting = None if parent.resting is None else parent.resting[rows]
            moved = np.any(lo != parent.lo[rows], axis=-1)
            if outcome is not None:
                valid = outcome.works.copy()
                i = np.flatnonzero(valid)
                o = np.asarray(actions.target, int)[i]
                if self.discount:  # only the kept relations below ask what a step disturbed
                    moved[i] |= _disturbed(parent, rows[i], o)
                lo[i, o], hi[i, o] = outcome.lo[i], outcome.hi[i]
                resting = _rest(parent.resting_known()[rows], i, o, outcome.carrier[i])
            pred = Prediction(
                out.states,
                out.relations,
                out.movable.astype(np.float32),
                lo,
                hi,
                valid,
                anchor=anchor,
                scene=parent.scene,
                resting=resting,
            )
            self._relate(pred)
            if self.discount:
                # What a step did not disturb keeps its relations: the model's reading of
                # them drifts over a long rollout, and the segments have not moved.
                kept = ~(moved[:, :, None] | moved[:, None, :])
                pred.relations = np.where(kept[..., None], parent.relations[rows],
                                          pred.relations)  # fmt: skip
            return pred

    def _relate(self, pred: Prediction) -> None:
        """Relations from the boxes for a model without its own, else the discount.

        A classifier that is right 95 % of the time per pair is wrong somewhere
        in most multi-step plans, and a plan is only as good as its last
        state's relations; where the boxes disagree with it, the relation keeps
        :data:`GEOMETRY_DISCOUNT` of its probability, and search still ranks
        by the model.
        """
        fixed = ~pred.scene.movable
        holds = box_relations(pred.lo, pred.hi, self.domain.relations, fixed)
        if pred.relations is None:
            pred.relations = holds.astype(np.float32)
            return
        if not self.discount:
            return
        if self.contact is not None:
            # Partial views leave gaps of a few millimetres between boxes that touch, so
            # contact is contradicted only by a clear gap.
            holds[..., self.contact] = touching(pred.lo, pred.hi, CONTACT_GAP, fixed)
        relations = np.where(holds, pred.relations, pred.relations * GEOMETRY_DISCOUNT)
        if self.lateral:
            # Shown by a hair: neither the relation nor its negation is counted on.
            k = self.lateral_index
            sure = lateral_offsets(pred.lo, pred.hi, self.lateral, LATERAL_MARGIN)
            marginal = holds[..., k] & ~sure
            capped = np.minimum(relations[..., k], BELIEF)
            relations[..., k] = np.where(marginal, capped, relations[..., k])
        if pred.resting is not None and self.carrier_index:
            b, o = np.nonzero(pred.resting >= 0)
            c = pred.resting[b, o]
            k = np.array(self.carrier_index)[None, :]
            for a, d in ((o, c), (c, o)):  # both ways: "below" is the carrier's
                at = (b[:, None], a[:, None], d[:, None], k)
                relations[at] = np.where(holds[at], np.maximum(relations[at], RESTING_BELIEF),
                                         relations[at])  # fmt: skip
        pred.relations = relations


def _disturbed(parent: Prediction, rows: np.ndarray, o: np.ndarray) -> np.ndarray:
    """(B, S) the segments a step on object ``o`` of state ``rows`` may move: ``o``, what
    its box touched before the step (what it carried, or stood against), and what rested
    on it."""
    lo, hi = parent.lo[rows], parent.hi[rows]
    b = np.arange(len(rows))
    gap = gap_between(lo[b, o][:, None], hi[b, o][:, None], lo, hi)
    near = (gap <= CONTACT_GAP) & parent.scene.movable[None, :]
    near |= parent.resting_known()[rows] == o[:, None]
    near[b, o] = True
    return near


def _rest(resting: np.ndarray, rows: np.ndarray, o: np.ndarray, carrier: np.ndarray) -> np.ndarray:
    """(B, S) what each object rests on after rows ``rows`` moved object ``o`` onto or into
    ``carrier`` (-1 where not known).

    What rested on the moved object may have gone with it or fallen: it is
    forgotten.
    """
    resting = resting.copy()
    moved = o[:, None]
    resting[rows] = np.where(resting[rows] == moved, -1, resting[rows])
    resting[rows, o] = carrier
    return resting


def _motion(change: np.ndarray, movable: np.ndarray) -> np.ndarray:
    """(B, S, 3) the part of a predicted centre change that moves a box.

    Furniture does not move, and a change below :data:`MOTION_DEADBAND` is
    the pose head's noise, not motion: carried along a branch, such noise
    would add up step by step and drift every box.  So is a change of height:
    the box that a step gives the object it acts on replaces the predicted one,
    and what it does not act on is pushed aside, across.  Of the changes above
    the deadband of objects a step does not touch, most are the model's
    sinking of 1-3 cm (after a push, a can in a bin sinks a centimetre, and its
    box then stands on the table: "on the table" holds for the boxes as well).
    """
    change = np.where(np.isfinite(change), change, 0.0)
    change[..., 2] = 0.0
    moving = (np.linalg.norm(change, axis=-1) >= MOTION_DEADBAND) & movable[None, :]
    return np.where(moving[..., None], change, 0.0)


def _take(states, rows: np.ndarray):
    """The model states of ``rows`` (numpy arrays, torch tensors and batches alike)."""
    if isinstance(states, np.ndarray):
        return states[rows]
    return states.select(rows)
