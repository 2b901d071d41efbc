"""A skill's geometry: which parameters to try, whether they can work, where the object goes.

A learned model predicts what a skill does to the relations, not whether
the robot can do it at all; that is decided on the boxes and surfaces of the
predicted state (:mod:`neurosym.planner.placement`,
:mod:`neurosym.planner.surfaces`).  Each skill the planner knows has one
:class:`SkillGeometry` here that proposes parameters, judges them and gives
the moved object's box.  It reads the parameters by the names the domain
declares, so a domain whose skill lacks them is refused once, up front.
Every planner and successor goes through these objects and nowhere else.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from neurosym.errors import NeurosymError
from neurosym.lang.domain import Domain, Skill
from neurosym.planner.containers import flat_bottomed
from neurosym.planner.free_space import FreeSpace
from neurosym.planner.hidden_reach import hidden_reach
from neurosym.planner.placement import Hosts, Outcome, place_batch, push_batch
from neurosym.planner.proposals import Sides, place_proposals, push_proposals
from neurosym.planner.surfaces import FLAT_SUPPORT_FRACTION, SUPPORT_FRACTION, Surfaces
from neurosym.relations import settle_batch
from neurosym.scene import Scene

#: Times a uniform release is landed again on the top it meets (:meth:`PlaceGeometry.land`).
LANDINGS = 4


@dataclass(frozen=True)
class SceneGeometry:
    """What the geometry knows of one observed scene, shared by every state planned from it.

    ``hosts`` says which parts may enclose or take in an object, ``surfaces``
    where the observed points show a surface, ``free`` where the furniture's
    points are, ``movable`` (S,) which segments a skill can move at all,
    ``reach`` (S, 2) how much wider along x and y than its box an object may
    be, each side, where other segments hid part of it (half what
    :func:`~neurosym.planner.hidden_reach.hidden_reach` finds over both
    sides: the skill centres the real object), ``rest_share`` (S,) the share of
    each object's footprint that must lie over seen surface for it to rest
    there (:data:`~neurosym.planner.surfaces.SUPPORT_FRACTION`, less for what
    stands on a flat bottom); all are fixed for the scene and travel with the
    segments' predicted boxes.
    """

    hosts: Hosts
    surfaces: Surfaces
    free: FreeSpace
    movable: np.ndarray
    reach: np.ndarray
    rest_share: np.ndarray

    @classmethod
    def of(cls, scene: Scene, domain: Domain, movable: np.ndarray) -> SceneGeometry:
        movable = np.asarray(movable, bool)
        hosts = Hosts.of(scene, domain, movable)
        surfaces, free = Surfaces.of(scene, movable), FreeSpace.of(scene, movable)
        reach = hidden_reach(scene, movable, surfaces.view, free).sum(axis=2) / 2.0
        flat = flat_bottomed(scene, domain)
        rest_share = np.where(flat, FLAT_SUPPORT_FRACTION, SUPPORT_FRACTION)
        return cls(hosts, surfaces, free, movable, reach, rest_share)


@dataclass(frozen=True)
class Aim:
    """What proposals aim at: the support chosen, the segments the goal names with the
    object, and the goal's lateral literals about it (:data:`~neurosym.planner.proposals.Sides`)."""

    support: int
    references: tuple[int, ...] = ()
    sides: Sides = ()


class SkillGeometry(ABC):
    """One skill's proposals, feasibility and resulting box; see the module docstring."""

    #: The parameters this geometry reads, by name.
    needs: tuple[str, ...] = ()

    def __init__(self, skill: Skill, domain: Domain) -> None:
        missing = [n for n in self.needs if n not in skill.param_names]
        if missing:
            where = domain.path or f"domain {domain.name!r}"
            raise NeurosymError(
                f"{where}: skill {skill.name} declares parameters "
                f"({' '.join(skill.param_names) or 'none'}), but the planner's {skill.name} "
                f"reads {', '.join(self.needs)} by name (missing: {', '.join(missing)})."
            )
        self.skill = skill
        self.columns = [skill.param_names.index(n) for n in self.needs]

    def values(self, params: np.ndarray) -> list[np.ndarray]:
        """The needed parameters' columns of (B, D) parameters, in :attr:`needs` order."""
        q = np.asarray(params, np.float64)
        return [q[:, c] for c in self.columns]

    @abstractmethod
    def propose(
        self,
        lo: np.ndarray,
        hi: np.ndarray,
        target: int,
        aim: Aim,
        n: int,
        rng: np.random.Generator,
        uniform_fraction: float,
        scene: SceneGeometry,
    ) -> np.ndarray:
        """(n, D) parameters for ``target`` in the state with boxes ``lo``/``hi`` (S, 3)."""

    @abstractmethod
    def judge(
        self,
        lo: np.ndarray,
        hi: np.ndarray,
        o: np.ndarray,
        params: np.ndarray,
        scene: SceneGeometry,
    ) -> Outcome:
        """Per row of (B, S, 3) boxes, object ``o`` (B,) and ``params`` (B, D): see Outcome."""

    def land(
        self,
        lo: np.ndarray,
        hi: np.ndarray,
        o: np.ndarray,
        params: np.ndarray,
        scene: SceneGeometry,
    ) -> np.ndarray:
        """(B,) the support each row's parameters land on (-1: none), fixing ``params`` in place.

        For parameters not aimed at a support (uniform samples); skills
        without a support name none.
        """
        return np.full(len(o), -1)


class PlaceGeometry(SkillGeometry):
    """pick_place: the object's bottom-centre is released at (x, y, z)."""

    needs = ("x", "y", "z")

    def __init__(self, skill: Skill, domain: Domain) -> None:
        super().__init__(skill, domain)
        if skill.support is None:
            where = domain.path or f"domain {domain.name!r}"
            raise NeurosymError(
                f"{where}: skill {skill.name} needs a support argument (?s - segment) for the "
                "planner to aim its placements."
            )

    def propose(self, lo, hi, target, aim, n, rng, uniform_fraction, scene):
        s = aim.support
        hosts = scene.hosts
        q = place_proposals(
            self.skill,
            lo,
            hi,
            target,
            s,
            n,
            rng,
            uniform_fraction,
            may_contain=bool(hosts.hosts[s]),
            open_top=bool(hosts.open_tops[s]),
            cells=scene.surfaces.aims(s, lo[s]) if scene.surfaces.mapped[s] else None,
            cell=float(scene.surfaces.cell[s]),
            sides=aim.sides,
        )
        out = np.zeros((n, len(self.skill.param_names)))
        out[:, self.columns] = q
        return out

    def judge(self, lo, hi, o, params, scene):
        x, y, z = self.values(params)
        return place_batch(
            lo, hi, o, x, y, z, scene.hosts, scene.surfaces, scene.free, scene.reach,
            scene.rest_share,
        )  # fmt: skip

    def land(self, lo, hi, o, params, scene):
        """A uniform height is almost never a release height (the skill reports a drop of
        more than 5 cm as a fall), so each release is moved to the top of what it lands on,
        or into it when it was lowered into it: samples choose the surface by their height
        and the spot on it by (x, y)."""
        x, y, z = self.values(params)
        h = scene.hosts
        for _ in range(LANDINGS):
            # Released at the top it landed on, the object meets any top a little higher
            # under its footprint (a tray's rim): land again until the release rests there.
            bottom, carrier = settle_batch(lo, hi, o, x, y, z, h.hosts, h.open_tops, h.topless)
            bottom = np.where(carrier >= 0, bottom, 0.0)
            if np.array_equal(bottom, z):
                break
            z = bottom
        params[:, self.columns[2]] = z
        return carrier


class PushGeometry(SkillGeometry):
    """push: the object slides by (dx, dy) on its support."""

    needs = ("dx", "dy")

    def propose(self, lo, hi, target, aim, n, rng, uniform_fraction, scene):
        q = push_proposals(
            self.skill, lo, hi, target, list(aim.references), n, rng, uniform_fraction
        )
        out = np.zeros((n, len(self.skill.param_names)))
        out[:, self.columns] = q
        return out

    def judge(self, lo, hi, o, params, scene):
        dx, dy = self.values(params)
        return push_batch(
            lo, hi, o, dx, dy, scene.hosts, scene.surfaces, scene.free, scene.rest_share
        )


#: The skills whose geometry the planner knows, by the domain's skill name.
GEOMETRIES: dict[str, type[SkillGeometry]] = {"pick_place": PlaceGeometry, "push": PushGeometry}


def skill_geometries(domain: Domain) -> dict[str, SkillGeometry]:
    """The geometry of each of the domain's skills the planner knows (others: model only)."""
    return {
        name: GEOMETRIES[name](skill, domain)
        for name, skill in domain.skills.items()
        if name in GEOMETRIES
    }
