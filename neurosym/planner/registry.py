"""Planners and successors by name, as the command line and benchmarks select them."""

from __future__ import annotations

from neurosym.errors import NeurosymError
from neurosym.lang.domain import Domain
from neurosym.planner.baselines import GreedyCEM, RandomShooting
from neurosym.planner.oracle import OracleSuccessor
from neurosym.planner.search import BestFirstSearch
from neurosym.planner.successor import Successor

PLANNERS = {"best-first": BestFirstSearch, "cem": GreedyCEM, "random": RandomShooting}


def make_successor(model: str | None, domain: Domain) -> Successor:
    """``oracle`` for the geometric oracle, else a model directory (None: the shipped one)."""
    if model == "oracle":
        return OracleSuccessor(domain.relations, domain)
    from neurosym.planner.latent import LatentSuccessor

    return LatentSuccessor.load(model, domain)


def planner_class(name: str):
    if name not in PLANNERS:
        raise NeurosymError(f"unknown planner {name!r}; expected one of {', '.join(PLANNERS)}.")
    return PLANNERS[name]
