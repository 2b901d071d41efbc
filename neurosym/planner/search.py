"""Best-first search over skill choices in a predicted state space.

A node is a predicted state.  Expanding it enumerates the allowed discrete
choices, samples K parameter vectors for each, and sends all children of one
skill through the successor in one batched call.  Nodes are ordered by path
cost plus a weighted heuristic (the best disjunct's sum of -log p over goal
literals); the goal is tested when a child is generated, so a one-step plan
costs one expansion.  Expansion is partial (as in Partial Expansion A*): the
choices that act on an object of a goal literal not yet holding are tried
first, and the node goes back into the frontier, at its own priority, for the
rest (moves that clear the way or shift what the goal already has).  Such a
move cannot bring a literal closer by itself, so its children rank no better
than their parent (one that frees a blocked goal object ranks the same); a
plan whose every step serves the goal never pays for them.  Every budget
(expanded nodes, depth, wall clock) holds, and the same seed gives the same
plan.
"""

from __future__ import annotations

import heapq
import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, replace

import numpy as np

from neurosym.errors import NeurosymError
from neurosym.grounding import BELIEF
from neurosym.lang.domain import Domain
from neurosym.lang.goal import Goal
from neurosym.planner.actions import ActionBatch
from neurosym.planner.avoid import Avoid
from neurosym.planner.budget import (
    Budget,
    Exhausted,
    fewest_moves,
    resolve_budget,
    unmet_literals,
)
from neurosym.planner.choices import Choice, ChoiceGenerator
from neurosym.planner.geometric_successor import GeometricSuccessor
from neurosym.planner.geometry import Aim
from neurosym.planner.placement import REASONS, Outcome
from neurosym.planner.proposals import refit
from neurosym.planner.replay import reaching
from neurosym.planner.scoring import Scores, score_prediction
from neurosym.planner.successor import Prediction, SuccessorStats
from neurosym.planner.tree import Node, Rejection, SearchTree
from neurosym.relations import CONVERSE, LATERAL
from neurosym.scene import Scene

#: Proposals drawn per parameter vector kept (see ``BestFirstSearch._params``).
OVERSAMPLE = 4
#: Rejected proposals kept as examples per expansion, for the tree (one per reason first).
REJECTION_EXAMPLES = 4


@dataclass(frozen=True)
class SearchConfig:
    """Search settings.  ``max_depth``, ``max_nodes`` and ``time_limit`` left at None
    follow the goal (:mod:`neurosym.planner.budget`); ``time_cap`` bounds the time
    limit whatever it is (the closed loop's time left)."""

    max_nodes: int | None = None
    max_depth: int | None = None
    time_limit: float | None = None
    time_cap: float | None = None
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
    defer: bool = True

    def __post_init__(self) -> None:
        """Settings come from the command line: reject what no search can run with."""
        for name in ("max_nodes", "max_depth", "refine"):
            if name == "refine" or getattr(self, name) is not None:
                _check_int(self, name, 0)
        for name in ("samples", "chunk", "cem_samples", "cem_iterations", "shooting_sequences"):
            _check_int(self, name, 1)
        for name in ("time_limit", "time_cap"):
            value = getattr(self, name)
            if value is not None and not value >= 0:  # also rejects NaN
                raise NeurosymError(
                    f"search setting {name} must be >= 0 seconds, got {value!r}."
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
    """The plan (or the best partial plan), the tree, statistics and, when no plan was
    found, which budget ran out (:class:`neurosym.planner.budget.Exhausted`)."""

    found: bool
    plan: list[Node]
    tree: SearchTree
    stats: dict
    exhausted: Exhausted | None = None


class Clock:
    """The wall-clock budget, with an estimate of what one successor state costs.

    It starts before the scene is encoded, so the limit covers all of a
    search's work; the limit itself may be set once the goal's budget is known.
    """

    def __init__(self, limit: float = float("inf")) -> None:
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


def goal_aim(goal: Goal, target: int, support: int) -> Aim:
    """What proposals for ``target`` on ``support`` aim at: the segments named together
    with it in a goal literal (push aims at them), and per disjunct the relations its
    positive literals put it in beside another segment, turned to read from ``target``
    (``right(r, target)`` as ``("left", r)``)."""
    refs = {a for lit in goal.literals if target in lit.args for a in lit.args if a != target}
    sides = []
    for disjunct in goal.disjuncts:
        mine = []
        for lit in disjunct:
            if not lit.positive or lit.predicate not in LATERAL or target not in lit.args:
                continue
            a, b = lit.args
            if a == target and b != target:
                mine.append((lit.predicate, b))
            elif b == target:
                mine.append((CONVERSE[lit.predicate], a))
        sides.append(tuple(mine))
    return Aim(support, tuple(sorted(refs)), tuple(sides))


class Planner(ABC):
    """What every planner holds: the problem, its budget, a seeded generator and a tree.

    One instance plans one goal on one scene; ``run()`` returns the result.
    ``avoid`` names first steps the plan may not take (a closed loop's tried steps).
    ``root`` is the successor's reading of ``scene`` where the caller has made it
    already (a closed loop reads each view once); its encoding is then the
    caller's time, not the search's.
    """

    name = "planner"

    def __init__(
        self,
        successor: GeometricSuccessor,
        scene: Scene,
        goal: Goal,
        domain: Domain,
        config: SearchConfig,
        avoid: Avoid | None = None,
        root: Prediction | None = None,
    ) -> None:
        self.successor, self.scene, self.goal, self.domain = successor, scene, goal, domain
        self.config = config
        self.avoid = avoid
        self.root = root
        self.rng = np.random.default_rng(config.seed)
        self.choices = ChoiceGenerator(scene, domain, goal)
        self.budget = Budget(0, 0, 0.0)
        self.tree = SearchTree(
            scene.names,
            tuple(lit.text for lit in goal.literals),
            {name: skill.param_names for name, skill in domain.skills.items()},
        )

    def _start(self, clock: Clock) -> tuple[Prediction, Scores]:
        """Encode the scene, score it and set the budget (and the clock's limit) from it.

        The successor's statistics start afresh: one successor may serve many
        searches (the Python API's Planner, a benchmark's worker).
        """
        self.successor.stats = SuccessorStats()
        read = self.root if self.root is not None else self.successor.initial(self.scene)
        root = replace(read, avoid=self.avoid)
        scores = score_prediction(self.goal, self.domain, root, self.config.threshold)
        cfg = self.config
        unmet = unmet_literals(self.goal, scores.literals[0], cfg.threshold)
        self.budget = resolve_budget(cfg.max_depth, cfg.max_nodes, cfg.time_limit, unmet)
        if cfg.time_cap is not None and cfg.time_cap < self.budget.seconds:
            self.budget = replace(self.budget, seconds=float(cfg.time_cap))
        clock.limit = self.budget.seconds
        return root, scores

    def _stats(self, clock: Clock, expanded: int, generated: int) -> dict:
        stats = {
            "expanded": expanded,
            "generated": generated,
            "seconds": round(clock.elapsed(), 4),
            "budget": self.budget.as_json(),
            **self.successor.stats.as_json(),
        }
        stats["search_seconds"] = round(
            max(0.0, stats["seconds"] - stats["encoder_seconds"] - stats["successor_seconds"]), 4
        )
        return stats

    @abstractmethod
    def run(self) -> SearchResult:
        """Plan within the budget; the best partial plan when it runs out."""


class BestFirstSearch(Planner):
    """See the module docstring."""

    name = "best-first"

    def __init__(
        self,
        successor: GeometricSuccessor,
        scene: Scene,
        goal: Goal,
        domain: Domain,
        config: SearchConfig,
        avoid: Avoid | None = None,
        root: Prediction | None = None,
    ) -> None:
        super().__init__(successor, scene, goal, domain, config, avoid, root)
        self.seen: set[bytes] = set()
        self.scene_movable = np.zeros(scene.num_segments)
        self.generated = 0
        self.expanded = 0
        # Node id -> choices left for its second, deferred expansion.
        self.deferred: dict[int, list[Choice]] = {}

    def _key(self, pred: Prediction, i: int, literals: np.ndarray) -> bytes:
        """States with the same relations that meet the same goal literals (``literals``, the
        state's probabilities) are the same to the goal: keep the first, the best of its
        expansion.

        The relations are read at :data:`~neurosym.grounding.BELIEF` and the goal at
        its threshold, so a state whose literal reads 0.5 and one where it reads 0.99
        share their relations; keyed by those alone, the second, a goal, would be
        dropped as seen.
        """
        met = np.asarray(literals) >= self.config.threshold
        return np.packbits(pred.relations[i] >= BELIEF).tobytes() + np.packbits(met).tobytes()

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
        touching = pred.relations[index][:, :, contact] >= BELIEF
        movable = pred.movable[index] >= BELIEF
        frontier = set(chosen)
        for _ in range(2):
            frontier = {
                int(x) for g in frontier for x in np.flatnonzero(touching[:, g] & movable)
            } - chosen
            chosen |= frontier
        return chosen

    def _first_choices(self, node: Node, allowed: list[Choice]) -> list[Choice]:
        """The choices to expand ``node`` with now; the rest wait in :attr:`deferred`.

        First come the choices on an object of a goal literal that does not
        hold at the node.  Nothing waits when a literal that does not hold may
        change by moving anything (``clear``: whatever is on it), when no
        choice acts on such an object, or when deferral is off.
        """
        threshold = self.config.threshold
        unmet = [
            lit for lit, p in zip(self.goal.literals, node.literals, strict=True) if p < threshold
        ]
        if not self.config.defer or not all(
            self.domain.on_arguments_only(lit.predicate) for lit in unmet
        ):
            return allowed
        serving = {a for lit in unmet for a in lit.args}
        first = [c for c in allowed if c.target in serving]
        rest = [c for c in allowed if c.target not in serving]
        if first and rest:
            self.deferred[node.id] = rest
            return first
        return allowed

    def _blocked(self, pred: Prediction, scores) -> np.ndarray:
        """(B,) extra steps: goal objects that must move but no skill may act on yet."""
        extra = np.zeros(len(pred))
        for lit, col in zip(self.goal.literals, range(len(self.goal.literals)), strict=True):
            if not lit.args:
                continue
            target = lit.args[0]
            unmet = scores.literals[:, col] < self.config.threshold
            if not unmet.any() or self.scene_movable[target] < BELIEF:
                continue
            ready = self.choices.ready(target, pred.relations, pred.movable)
            extra += unmet & (ready < self.config.threshold)
        return extra

    def _add(self, parent: Node | None, action, pred: Prediction, i: int, scores, h: float) -> Node:
        depth = 0 if parent is None else parent.depth + 1
        cost = 0.0 if parent is None else parent.cost + self.config.step_cost
        node = Node(
            id=len(self.tree.nodes),
            parent=None if parent is None else parent.id,
            action=action,
            depth=depth,
            cost=cost,
            score=float(scores.score[i]),
            literals=scores.literals[i].astype(np.float64),
            heuristic=h,
            priority=cost + self.config.heuristic_weight * h,
            goal=bool(scores.reached[i]),
            ref=(pred, i),
        )
        self.tree.nodes.append(node)
        return node

    def _params(
        self, node: Node, choices: list[Choice], pred: Prediction, index: int, k: int
    ) -> tuple[np.ndarray, Outcome | None]:
        """(len(choices) * k, D) parameters, k per choice in order, workable ones first.

        All choices share one skill.  Proposals are drawn :data:`OVERSAMPLE`
        times over and judged by the geometry in one batch for the expansion,
        before any goes to the successor, so that a cluttered support still
        gets k workable placements instead of k mostly blocked ones; of the
        workable ones, those that leave room to their neighbours and to their
        carrier's edge (:attr:`Outcome.crowding`) come first.  The
        verdicts on the kept ones travel on (the expansion sends only the
        workable ones to the successor), and the rejections are recorded on
        the node.
        """
        skill = choices[0].skill
        n = k * OVERSAMPLE
        drawn = [
            self.successor.propose(
                pred,
                index,
                skill,
                c.target,
                goal_aim(self.goal, c.target, c.support),
                n,
                self.rng,
                self.config.uniform_fraction,
            )
            for c in choices
        ]
        params = np.concatenate(drawn)
        targets = np.repeat([c.target for c in choices], n)
        supports = np.repeat([c.support for c in choices], n)
        batch = ActionBatch(skill, targets, supports, params)
        outcome = self.successor.judge(pred, np.full(len(batch), index), batch)
        if outcome is None:
            keep = np.tile(np.arange(k), (len(choices), 1))
        else:
            self._record_rejections(node, batch, outcome)
            works = outcome.works.reshape(len(choices), n)
            crowding = outcome.crowding.reshape(len(choices), n)
            keep = np.lexsort((crowding, ~works), axis=1)[:, :k]
        picked = (np.arange(len(choices))[:, None] * n + keep).reshape(-1)
        return params[picked], None if outcome is None else outcome.take(picked)

    def _record_rejections(self, node: Node, batch: ActionBatch, outcome: Outcome) -> None:
        """Counts per reason over every proposal drawn, and a few examples (one per reason)."""
        codes = outcome.reason
        for code in np.unique(codes[codes > 0]):
            reason = REASONS[int(code)]
            node.rejected[reason] = node.rejected.get(reason, 0) + int(np.sum(codes == code))
            if len(node.rejected_examples) < REJECTION_EXAMPLES and not any(
                r.reason == reason for r in node.rejected_examples
            ):
                j = int(np.flatnonzero(codes == code)[0])
                a = batch.action(j)
                node.rejected_examples.append(
                    Rejection(a.skill, a.target, a.support, a.params, reason)
                )

    def _evaluate(
        self,
        pred: Prediction,
        index: int,
        batch: ActionBatch,
        outcome: Outcome | None,
        clock: Clock,
    ) -> tuple[Prediction, Scores] | None:
        """Run the successor on as much of ``batch`` as the clock allows."""
        n = min(len(batch), clock.affordable())
        if n <= 0:
            return None
        if n < len(batch):
            batch = batch.take(np.arange(n))
            outcome = None if outcome is None else outcome.take(np.arange(n))
        start = time.perf_counter()
        child = self.successor.successors(pred, index, batch, outcome)
        clock.record(len(batch), time.perf_counter() - start)
        return child, score_prediction(self.goal, self.domain, child, self.config.threshold)

    def expand(self, node: Node, clock: Clock) -> list[Node]:
        """Children of ``node``: from its first choices, or, once they are in, from the rest."""
        pred, index = node.ref
        self.expanded += 1
        if node.expanded:
            allowed = self.deferred.pop(node.id)
        else:
            node.expanded = True
            allowed = self._first_choices(
                node,
                self.choices.allowed(
                    pred.relations[index],
                    pred.movable[index],
                    self.config.threshold,
                    self._focus(pred, index),
                ),
            )
        k = self.config.samples
        by_skill: dict[str, list[Choice]] = {}
        for choice in allowed:
            by_skill.setdefault(choice.skill, []).append(choice)
        generated = []  # (score, order, action batch, prediction, position, scores, heuristic)
        for skill_name, choices in by_skill.items():
            params, outcome = self._params(node, choices, pred, index, k)
            batch = ActionBatch(
                skill_name,
                np.repeat([c.target for c in choices], k),
                np.repeat([c.support for c in choices], k),
                params,
            )
            for _ in range(self.config.refine):
                batch = self._refine(batch, choices, pred, index, clock)
                outcome = None
            if outcome is not None:
                # A row the geometry turned down could only make an invalid child: the
                # model never sees it (a third of the kept rows in cluttered scenes).
                workable = np.flatnonzero(outcome.works)
                batch, outcome = batch.take(workable), outcome.take(workable)
            out_of_time = False
            for start in range(0, len(batch), self.config.chunk):
                rows = np.arange(start, min(start + self.config.chunk, len(batch)))
                part = batch.take(rows)
                part_outcome = None if outcome is None else outcome.take(rows)
                result = self._evaluate(pred, index, part, part_outcome, clock)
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
            key = self._key(child_pred, j, scores.literals[j])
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
        result = self._evaluate(pred, index, batch, None, clock)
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

    def _shorten(self, end: Node, clock: Clock) -> tuple[Node, int]:
        """The plan ending at ``end`` without the steps it does not need, and how many.

        A plan is found when a child reaches the goal, so a step whose only use
        was to reach a state where a workable proposal happened to be drawn
        (a push aside before the placement that needed none) stays in it, and a
        closed loop replanning after that step gets the same detour again.  The
        plan is replayed from the root with each step left out in turn (same
        parameters; preconditions and geometry checked), all of them in one
        batch per step; the first that still reaches the goal is kept, and
        again until none does.  A plan that moves no more objects than the
        goal needs moved (:func:`fewest_moves`) has no step to spare and is
        not replayed.
        """
        actions = [self.tree.nodes[i].action for i in self.tree.path(end.id)[1:]]
        root = self.tree.nodes[0]
        needed = fewest_moves(
            self.goal,
            root.literals,
            self.config.threshold,
            root.ref[0].movable[0],
            self.domain,
            cap=len(actions),
        )
        if needed >= len(actions):
            return end, 0
        dropped = 0
        while len(actions) > 1 and clock.affordable() > len(actions) ** 2:
            unneeded = self._first_unneeded(actions)
            if unneeded is None:
                break
            actions.pop(unneeded)
            dropped += 1
        return (self._branch(actions), dropped) if dropped else (end, 0)

    def _branch(self, actions: list) -> Node:
        """The actions applied one by one from the root, added to the tree; the last node."""
        node, (pred, index) = self.tree.nodes[0], self.tree.nodes[0].ref
        for a in actions:
            child = self.successor.successors(pred, index, ActionBatch.of(a))
            scores = score_prediction(self.goal, self.domain, child, self.config.threshold)
            node = self._add(node, a, child, 0, scores, float(scores.heuristic[0]))
            pred, index = child, 0
        return node

    def _first_unneeded(self, actions: list) -> int | None:
        """The first step the plan reaches the goal without; None where each is needed."""
        plans = [actions[:i] + actions[i + 1 :] for i in range(len(actions))]
        root = self.tree.nodes[0].ref[0]
        ok = reaching(self.successor, self.choices, root, plans, self.config.threshold)
        return int(np.argmax(ok)) if ok.any() else None

    def run(self) -> SearchResult:
        clock = Clock()
        root_pred, root_scores = self._start(clock)
        budget = self.budget
        self.scene_movable = root_pred.movable[0]
        h = root_scores.heuristic + self._blocked(root_pred, root_scores)
        root = self._add(None, None, root_pred, 0, root_scores, float(h[0]))
        self.seen.add(self._key(root_pred, 0, root_scores.literals[0]))
        frontier: list[tuple[float, int]] = [(root.priority, root.id)]
        found: Node | None = root if root.goal else None
        at_limit = 0
        stop = "exhausted"
        while found is None and frontier:
            if self.expanded >= budget.nodes:
                stop = "nodes"
                break
            if clock.affordable() <= 0:
                stop = "time"
                break
            _, node_id = heapq.heappop(frontier)
            node = self.tree.nodes[node_id]
            if node.depth >= budget.depth:
                at_limit += 1
                continue
            children = self.expand(node, clock)
            goals = [c for c in children if c.goal]
            if goals:
                found = max(goals, key=lambda c: (c.score, -c.id))
                break
            for c in children:
                heapq.heappush(frontier, (c.priority, c.id))
            if node.id in self.deferred:
                heapq.heappush(frontier, (node.priority, node.id))
        if found is None and stop == "exhausted" and at_limit:
            stop = "depth"
        if found is None and stop == "exhausted" and clock.affordable() <= 0:
            stop = "time"  # the last expansion was cut short by the clock
        end = found or max(self.tree.nodes, key=lambda n: (n.score, -n.depth, -n.id))
        dropped = 0
        if found is not None:
            end, dropped = self._shorten(end, clock)
        path = self.tree.path(end.id)
        self.tree.plan = path
        stats = self._stats(clock, self.expanded, self.generated)
        stats["steps_dropped"] = dropped
        exhausted = None
        if found is None:
            exhausted = Exhausted(stop, budget, clock.elapsed(), self.expanded, at_limit)
            stats["exhausted"] = exhausted.as_json()
        return SearchResult(
            found is not None, [self.tree.nodes[i] for i in path[1:]], self.tree, stats, exhausted
        )

