"""Baseline planners on the same successor interface as best-first search.

``GreedyCEM`` is the paper's planner: at every step, for each discrete choice,
a cross-entropy search over the continuous parameters (about 200 samples, 2
iterations), then the single best action is committed.  ``RandomShooting``
rolls out whole random action sequences in batch and keeps the best.  Both
exist to measure what best-first search buys for the same model.
"""

from __future__ import annotations

import numpy as np

from neurosym.lang.domain import Domain
from neurosym.lang.goal import Goal
from neurosym.planner.actions import ActionBatch
from neurosym.planner.choices import ChoiceGenerator
from neurosym.planner.scoring import score_prediction
from neurosym.planner.search import Clock, SearchConfig, SearchResult
from neurosym.planner.successor import Prediction, Successor
from neurosym.planner.tree import Node, SearchTree
from neurosym.scene import Scene


class _Baseline:
    """What the baselines share: tree bookkeeping, scoring and the result."""

    def __init__(
        self, successor: Successor, scene: Scene, goal: Goal, domain: Domain, config: SearchConfig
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
        self.evaluated = 0

    def _score(self, pred):
        return score_prediction(self.goal, self.domain, pred, self.config.threshold)

    def _node(self, parent: Node | None, action, pred, i: int, scores) -> Node:
        node = Node(
            id=len(self.tree.nodes),
            parent=None if parent is None else parent.id,
            action=action,
            depth=0 if parent is None else parent.depth + 1,
            cost=0.0 if parent is None else parent.cost + self.config.step_cost,
            score=float(scores.score[i]),
            literals=scores.literals[i].astype(np.float64),
            heuristic=float(scores.heuristic[i]),
            priority=float(scores.heuristic[i]),
            goal=bool(scores.reached[i]),
            expanded=False,
            ref=(pred, i),
        )
        self.tree.nodes.append(node)
        return node

    def _step(self, pred, index, batch: ActionBatch):
        self.evaluated += len(batch)
        return self.successor.successors(pred, index, batch)

    def _result(self, end: Node, clock: Clock) -> SearchResult:
        path = self.tree.path(end.id)
        self.tree.plan = path
        for i in path[:-1]:
            self.tree.nodes[i].expanded = True
        stats = {
            "expanded": len(path) - 1,
            "generated": self.evaluated,
            "seconds": round(clock.elapsed(), 4),
            **self.successor.stats.as_json(),
        }
        return SearchResult(end.goal, [self.tree.nodes[i] for i in path[1:]], self.tree, stats)


class GreedyCEM(_Baseline):
    name = "cem"

    def run(self) -> SearchResult:
        cfg = self.config
        clock = Clock(cfg.time_limit)
        pred = self.successor.initial(self.scene)
        node = self._node(None, None, pred, 0, self._score(pred))
        n, n_elite = cfg.cem_samples, max(2, int(cfg.cem_samples * cfg.cem_elite))
        while not node.goal and node.depth < cfg.max_depth and clock.affordable() > 0:
            pred, index = node.ref
            allowed = self.choices.allowed(
                pred.relations[index], pred.movable[index], cfg.threshold
            )
            best = None  # (score, child prediction, position, batch)
            for choice in allowed:
                skill = self.domain.skills[choice.skill]
                low, high = skill.bounds
                params = self.rng.uniform(low, high, size=(n, len(low)))
                for it in range(cfg.cem_iterations):
                    batch = ActionBatch(
                        choice.skill,
                        np.full(n, choice.target),
                        np.full(n, choice.support),
                        params,
                    )
                    child = self._step(pred, index, batch)
                    scores = self._score(child)
                    ranked = np.where(child.valid, scores.score, -1.0)
                    j = int(np.argmax(ranked))
                    if child.valid[j] and (best is None or ranked[j] > best[0]):
                        best = (float(ranked[j]), child, j, batch, scores)
                    if it + 1 < cfg.cem_iterations:
                        elite = params[np.argsort(-ranked, kind="stable")[:n_elite]]
                        mean = elite.mean(axis=0)
                        std = np.maximum(elite.std(axis=0), 0.02 * (high - low))
                        params = np.clip(self.rng.normal(mean, std, (n, len(low))), low, high)
                if clock.affordable() <= 0:
                    break
            if best is None:
                break
            _, child, j, batch, scores = best
            node = self._node(node, batch.action(j), child, j, scores)
        return self._result(node, clock)


class RandomShooting(_Baseline):
    name = "random"

    def run(self) -> SearchResult:
        cfg = self.config
        clock = Clock(cfg.time_limit)
        root_pred = self.successor.initial(self.scene)
        root = self._node(None, None, root_pred, 0, self._score(root_pred))
        if root.goal:
            return self._result(root, clock)
        allowed = self.choices.allowed(root_pred.relations[0], root_pred.movable[0], cfg.threshold)
        m = cfg.shooting_sequences
        pred, rows = root_pred, np.zeros(m, int)
        history: list[tuple] = []  # per depth: (prediction, per-sequence action, scores)
        best_seq, best_key = None, None
        for depth in range(cfg.max_depth):
            if not allowed or clock.affordable() <= 0:
                break
            picks = self.rng.integers(0, len(allowed), size=m)
            children, actions = [], [None] * m
            order = np.zeros(m, int)
            offset = 0
            for skill_name in sorted({allowed[p].skill for p in picks}):
                members = np.flatnonzero([allowed[p].skill == skill_name for p in picks])
                low, high = self.domain.skills[skill_name].bounds
                batch = ActionBatch(
                    skill_name,
                    np.array([allowed[picks[i]].target for i in members]),
                    np.array([allowed[picks[i]].support for i in members]),
                    self.rng.uniform(low, high, size=(len(members), len(low))),
                )
                children.append((self._step(pred, rows[members], batch), members, batch))
                for k, i in enumerate(members):
                    actions[i] = batch.action(k)
                    order[i] = offset + k
                offset += len(members)
            merged = Prediction.concat([c[0] for c in children])
            scores = self._score(merged)
            history.append((merged, actions, order, scores))
            for i in range(m):
                j = order[i]
                if not merged.valid[j]:
                    continue
                key = (bool(scores.reached[j]), float(scores.score[j]), -depth)
                if best_key is None or key > best_key:
                    best_key, best_seq = key, (depth, i)
            if best_key is not None and best_key[0]:
                break
            pred, rows = merged, order
        if best_seq is None:
            return self._result(root, clock)
        depth, i = best_seq
        node = root
        for d in range(depth + 1):
            merged, actions, order, scores = history[d]
            node = self._node(node, actions[i], merged, order[i], scores)
        return self._result(node, clock)
