"""Planners and successors by name, as the command line and benchmarks select them."""

from __future__ import annotations

from neurosym.errors import NeurosymError
from neurosym.lang.domain import Domain
from neurosym.planner.baselines import GreedyCEM, RandomShooting
from neurosym.planner.geometric_successor import GeometricSuccessor
from neurosym.planner.oracle import BoxModel
from neurosym.planner.search import BestFirstSearch

PLANNERS = {"best-first": BestFirstSearch, "cem": GreedyCEM, "random": RandomShooting}


def make_successor(model: str | None, domain: Domain) -> GeometricSuccessor:
    """``oracle`` for the geometric oracle, else a model directory (None: the shipped one).

    Either world model is wrapped once in the scene's geometry.
    """
    if model == "oracle":
        return GeometricSuccessor(BoxModel(), domain)
    from neurosym.planner.latent import LearnedModel

    return GeometricSuccessor(LearnedModel.load(model, domain), domain)


def planner_class(name: str):
    if name not in PLANNERS:
        raise NeurosymError(f"unknown planner {name!r}; expected one of {', '.join(PLANNERS)}.")
    return PLANNERS[name]
