"""Best-first search over skill choices in a predicted state space.

A node is a predicted state.  Expanding it enumerates the allowed discrete
choices, samples K parameter vectors for each, and sends all children of one
skill through the successor in one batched call.  Nodes are ordered by path
cost plus a weighted heuristic (the best disjunct's sum of -log p over goal
literals); the goal is tested when a child is generated, so a one-step plan
costs one expansion.  Every budget (expanded nodes, depth, wall clock) holds,
and the same seed gives the same plan.
"""

from __future__ import annotations

import heapq
import time
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from neurosym.errors import NeurosymError
from neurosym.lang.domain import Domain
from neurosym.lang.goal import Goal
from neurosym.planner.actions import ActionBatch
from neurosym.planner.choices import Choice, ChoiceGenerator
from neurosym.planner.containers import known_containers, may_contain
from neurosym.planner.placement import Hosts, place_batch, push_batch
from neurosym.planner.proposals import place_proposals, push_proposals, refit
from neurosym.planner.scoring import score_prediction
from neurosym.planner.successor import Prediction, Successor
from neurosym.planner.tree import Node, SearchTree
from neurosym.scene import Scene

#: Proposals drawn per parameter vector kept (see ``BestFirstSearch._params``).
OVERSAMPLE = 4


@dataclass(frozen=True)
class SearchConfig:
    max_nodes: int = 200
    max_depth: int = 4
    time_limit: float = 10.0
    samples: int = 16
    seed: int = 0
    heuristic_weight: float = 1.0
    threshold: float = 0.7
    refine: int = 0
    uniform_fraction: float = 0.25
    chunk: int = 256
    step_cost: float = 1.0
    cem_samples: int = 200
    cem_iterations: int = 2
    cem_elite: float = 0.1
    shooting_sequences: int = 1000
    focus: bool = True

    def __post_init__(self) -> None:
        """Settings come from the command line: reject what no search can run with."""
        for name in ("max_nodes", "max_depth", "refine"):
            _check_int(self, name, 0)
        for name in ("samples", "chunk", "cem_samples", "cem_iterations", "shooting_sequences"):
            _check_int(self, name, 1)
        if not self.time_limit >= 0:  # also rejects NaN
            raise NeurosymError(
                f"search setting time_limit must be >= 0 seconds, got {self.time_limit!r}."
            )
        if not 0 < self.threshold <= 1:
            raise NeurosymError(
                f"search setting threshold must be in (0, 1], got {self.threshold!r}."
            )
        for name in ("uniform_fraction", "cem_elite"):
            if not 0 <= getattr(self, name) <= 1:
                raise NeurosymError(
                    f"search setting {name} must be in [0, 1], got {getattr(self, name)!r}."
                )


def _check_int(config: SearchConfig, name: str, low: int) -> None:
    value = getattr(config, name)
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < low:
        raise NeurosymError(f"search setting {name} must be an integer >= {low}, got {value!r}.")


@dataclass
class SearchResult:
    found: bool
    plan: list[Node]
    tree: SearchTree
    stats: dict


class Clock:
    """The wall-clock budget, with an estimate of what one successor state costs."""

    def __init__(self, limit: float) -> None:
        self.start = time.perf_counter()
        self.limit = limit
        self.per_state = 0.0

    def elapsed(self) -> float:
        return time.perf_counter() - self.start

    def affordable(self) -> int:
        """How many successor states still fit in the budget (unbounded before any call)."""
        left = self.limit - self.elapsed()
        if left <= 0:
            return 0
        if self.per_state <= 0:
            return 1 << 30
        return int(left / self.per_state)

    def record(self, states: int, seconds: float) -> None:
        rate = seconds / max(states, 1)
        self.per_state = (
            rate if self.per_state == 0 else max(rate, 0.5 * self.per_state + 0.5 * rate)
        )


def goal_references(goal: Goal, target: int) -> list[int]:
    """Segments named together with ``target`` in a goal literal (push aims at them)."""
    refs = {a for lit in goal.literals if target in lit.args for a in lit.args if a != target}
    return sorted(refs)


class Planner(ABC):
    """What every planner holds: the problem, its budget, a seeded generator and a tree.

    One instance plans one goal on one scene; ``run()`` returns the result.
    """

    name = "planner"

    def __init__(
        self,
        successor: Successor,
        scene: Scene,
        goal: Goal,
        domain: Domain,
        config: SearchConfig,
    ) -> None:
        self.successor, self.scene, self.goal, self.domain = successor, scene, goal, domain
        self.config = config
        self.rng = np.random.default_rng(config.seed)
        self.choices = ChoiceGenerator(scene, domain, goal)
        self.tree = SearchTree(
            scene.names,
            tuple(lit.text for lit in goal.literals),
            {name: skill.param_names for name, skill in domain.skills.items()},
        )

    @abstractmethod
    def run(self) -> SearchResult:
        """Plan within the budget; the best partial plan when it runs out."""


class BestFirstSearch(Planner):
    """See the module docstring."""

    name = "best-first"

    def __init__(
        self,
        successor: Successor,
        scene: Scene,
        goal: Goal,
        domain: Domain,
        config: SearchConfig,
    ) -> None:
        super().__init__(successor, scene, goal, domain, config)
        self.seen: set[bytes] = set()
        self.scene_movable = np.zeros(scene.num_segments)
        self.may_contain = may_contain(scene, domain)
        self.open_tops = known_containers(scene, domain)
        self.hosts: Hosts | None = None
        self.generated = 0
        self.expanded = 0

    def _key(self, pred: Prediction, i: int) -> bytes:
        """States with the same relations are the same to the goal: keep the best one."""
        return np.packbits(pred.relations[i] >= 0.5).tobytes()

    def _focus(self, pred: Prediction, index: int) -> set[int] | None:
        """The goal's objects and, transitively, what rests on or against them."""
        if not self.config.focus:
            return None
        contact = (
            self.domain.relations.index("contact") if "contact" in self.domain.relations else None
        )
        chosen = {a for lit in self.goal.literals for a in lit.args}
        if contact is None:
            return chosen
        touching = pred.relations[index][:, :, contact] >= 0.5
        movable = pred.movable[index] >= 0.5
        frontier = set(chosen)
        for _ in range(2):
            frontier = {
                int(x) for g in frontier for x in np.flatnonzero(touching[:, g] & movable)
            } - chosen
            chosen |= frontier
        return chosen

    def _blocked(self, pred: Prediction, scores) -> np.ndarray:
        """(B,) extra steps: goal objects that must move but no skill may act on yet."""
        extra = np.zeros(len(pred))
        for lit, col in zip(self.goal.literals, range(len(self.goal.literals)), strict=True):
            if not lit.args:
                continue
            target = lit.args[0]
            unmet = scores.literals[:, col] < self.config.threshold
            if not unmet.any() or self.scene_movable[target] < 0.5:
                continue
            ready = self.choices.ready(target, pred.relations, pred.movable)
            extra += unmet & (ready < self.config.threshold)
        return extra

    def _add(self, parent: Node | None, action, pred: Prediction, i: int, scores, h: float) -> Node:
        j = i
        depth = 0 if parent is None else parent.depth + 1
        cost = 0.0 if parent is None else parent.cost + self.config.step_cost
        node = Node(
            id=len(self.tree.nodes),
            parent=None if parent is None else parent.id,
            action=action,
            depth=depth,
            cost=cost,
            score=float(scores.score[j]),
            literals=scores.literals[j].astype(np.float64),
            heuristic=h,
            priority=cost + self.config.heuristic_weight * h,
            goal=bool(scores.reached[j]),
            ref=(pred, i),
        )
        self.tree.nodes.append(node)
        return node

    def _params(self, choices: list[Choice], pred: Prediction, index: int, k: int) -> np.ndarray:
        """(len(choices) * k, D) parameters, k per choice in order, workable ones first.

        All choices share one skill.  Proposals are drawn :data:`OVERSAMPLE`
        times over and judged by the cheap box checks
        (:mod:`neurosym.planner.placement`), in one batch for the expansion,
        before any goes to the successor, so that a cluttered support still
        gets k workable placements instead of k mostly blocked ones.
        """
        skill = self.domain.skills[choices[0].skill]
        places = choices[0].support >= 0
        if not places and skill.param_names[:2] != ("dx", "dy"):
            low, high = skill.bounds
            return self.rng.uniform(low, high, size=(len(choices) * k, len(low)))
        lo, hi = pred.lo[index], pred.hi[index]
        frac, n = self.config.uniform_fraction, k * OVERSAMPLE
        drawn = []
        for c in choices:
            if places:
                drawn.append(
                    place_proposals(
                        skill,
                        lo,
                        hi,
                        c.target,
                        c.support,
                        n,
                        self.rng,
                        frac,
                        may_contain=bool(self.may_contain[c.support]),
                        open_top=bool(self.open_tops[c.support]),
                    )
                )
            else:
                refs = goal_references(self.goal, c.target)
                drawn.append(push_proposals(skill, lo, hi, c.target, refs, n, self.rng, frac))
        params = np.concatenate(drawn)
        targets = np.repeat([c.target for c in choices], n)
        works = self._workable(places, targets, lo, hi, params).reshape(len(choices), n)
        keep = np.argsort(~works, axis=1, kind="stable")[:, :k]
        picked = params.reshape(len(choices), n, -1)[np.arange(len(choices))[:, None], keep]
        return picked.reshape(len(choices) * k, -1)

    def _workable(
        self, places: bool, targets: np.ndarray, lo: np.ndarray, hi: np.ndarray, params: np.ndarray
    ) -> np.ndarray:
        """(n,) which of the parameter vectors (placements, or pushes) the box checks accept."""
        n = len(params)
        los, his = np.broadcast_to(lo, (n, *lo.shape)), np.broadcast_to(hi, (n, *hi.shape))
        if places:
            x, y, z = params[:, 0], params[:, 1], params[:, 2]
            return place_batch(los, his, targets, x, y, z, self.hosts)[0]
        return push_batch(los, his, targets, params[:, 0], params[:, 1], self.hosts)[0]

    def _evaluate(
        self, pred: Prediction, index: int, batch: ActionBatch, clock: Clock
    ) -> tuple[Prediction, object] | None:
        """Run the successor on as much of ``batch`` as the clock allows."""
        n = min(len(batch), clock.affordable())
        if n <= 0:
            return None
        if n < len(batch):
            batch = ActionBatch(batch.skill, batch.target[:n], batch.support[:n], batch.params[:n])
        start = time.perf_counter()
        child = self.successor.successors(pred, index, batch)
        clock.record(len(batch), time.perf_counter() - start)
        return child, score_prediction(self.goal, self.domain, child, self.config.threshold)

    def expand(self, node: Node, clock: Clock) -> list[Node]:
        pred, index = node.ref
        node.expanded = True
        self.expanded += 1
        allowed = self.choices.allowed(
            pred.relations[index],
            pred.movable[index],
            self.config.threshold,
            self._focus(pred, index),
        )
        k = self.config.samples
        by_skill: dict[str, list[Choice]] = {}
        for choice in allowed:
            by_skill.setdefault(choice.skill, []).append(choice)
        generated = []  # (score, order, action, prediction, position, heuristic)
        for skill_name, choices in by_skill.items():
            batch = ActionBatch(
                skill_name,
                np.repeat([c.target for c in choices], k),
                np.repeat([c.support for c in choices], k),
                self._params(choices, pred, index, k),
            )
            for _ in range(self.config.refine):
                batch = self._refine(batch, choices, pred, index, clock)
            out_of_time = False
            for start in range(0, len(batch), self.config.chunk):
                part = ActionBatch(
                    skill_name,
                    batch.target[start : start + self.config.chunk],
                    batch.support[start : start + self.config.chunk],
                    batch.params[start : start + self.config.chunk],
                )
                result = self._evaluate(pred, index, part, clock)
                if result is None:
                    out_of_time = True
                    break
                child_pred, scores = result
                h = scores.heuristic + self._blocked(child_pred, scores)
                for j in np.flatnonzero(child_pred.valid):
                    generated.append(
                        (-scores.score[j], len(generated), part, child_pred, int(j), scores, h[j])
                    )
            if out_of_time:
                break
        children: list[Node] = []
        for _, _, part, child_pred, j, scores, h in sorted(generated, key=lambda g: g[:2]):
            key = self._key(child_pred, j)
            if key in self.seen:
                continue
            self.seen.add(key)
            self.generated += 1
            children.append(self._add(node, part.action(j), child_pred, j, scores, float(h)))
        return children

    def _refine(
        self, batch: ActionBatch, choices: list[Choice], pred: Prediction, index: int, clock: Clock
    ) -> ActionBatch:
        """One cross-entropy iteration per choice: resample around the best quarter."""
        result = self._evaluate(pred, index, batch, clock)
        if result is None or len(result[0]) < len(batch):
            return batch
        _, scores = result
        k = self.config.samples
        skill = self.domain.skills[batch.skill]
        params = batch.params.copy()
        n_elite = max(2, k // 4)
        for c in range(len(choices)):
            block = slice(c * k, (c + 1) * k)
            order = np.argsort(-scores.score[block], kind="stable")[:n_elite]
            params[block] = refit(batch.params[block][order], skill, k, self.rng)
        return ActionBatch(batch.skill, batch.target, batch.support, params)

    def run(self) -> SearchResult:
        cfg = self.config
        clock = Clock(cfg.time_limit)
        root_pred = self.successor.initial(self.scene)
        self.scene_movable = root_pred.movable[0]
        self.hosts = Hosts.of(self.scene, self.domain, self.scene_movable >= 0.5)
        root_scores = score_prediction(self.goal, self.domain, root_pred, cfg.threshold)
        h = root_scores.heuristic + self._blocked(root_pred, root_scores)
        root = self._add(None, None, root_pred, 0, root_scores, float(h[0]))
        self.seen.add(self._key(root_pred, 0))
        frontier: list[tuple[float, int]] = [(root.priority, root.id)]
        found: Node | None = root if root.goal else None
        while found is None and frontier and self.expanded < cfg.max_nodes:
            if clock.affordable() <= 0:
                break
            _, node_id = heapq.heappop(frontier)
            node = self.tree.nodes[node_id]
            if node.depth >= cfg.max_depth:
                continue
            children = self.expand(node, clock)
            goals = [c for c in children if c.goal]
            if goals:
                found = max(goals, key=lambda c: (c.score, -c.id))
                break
            for c in children:
                heapq.heappush(frontier, (c.priority, c.id))
        end = found or max(self.tree.nodes, key=lambda n: (n.score, -n.depth, -n.id))
        path = self.tree.path(end.id)
        self.tree.plan = path
        stats = {
            "expanded": self.expanded,
            "generated": self.generated,
            "seconds": round(clock.elapsed(), 4),
            **self.successor.stats.as_json(),
        }
        stats["search_seconds"] = round(
            max(0.0, stats["seconds"] - stats["encoder_seconds"] - stats["successor_seconds"]), 4
        )
        return SearchResult(
            found is not None, [self.tree.nodes[i] for i in path[1:]], self.tree, stats
        )
