"""Baseline planners on the same successor interface as best-first search.

``GreedyCEM`` is the paper's planner: at every step, for each discrete choice,
a cross-entropy search over the continuous parameters (about 200 samples, 2
iterations), then the single best action is committed.  ``RandomShooting``
rolls out whole random action sequences in batch and keeps the best.  Both
exist to measure what best-first search buys for the same model.
"""

from __future__ import annotations

import time

import numpy as np

from neurosym.planner.actions import ActionBatch
from neurosym.planner.budget import Exhausted
from neurosym.planner.choices import Choice
from neurosym.planner.scoring import score_prediction
from neurosym.planner.search import Clock, Planner, SearchResult
from neurosym.planner.successor import Prediction
from neurosym.planner.tree import Node


class _Baseline(Planner):
    """What the baselines share: tree bookkeeping, scoring and the result."""

    #: Successor states evaluated so far (an instance's own count once it adds to it).
    evaluated: int = 0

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

    def _step(self, pred, index, batch: ActionBatch, clock: Clock):
        self.evaluated += len(batch)
        start = time.perf_counter()
        out = self.successor.successors(pred, index, batch)
        clock.record(len(batch), time.perf_counter() - start)
        return out

    def _batch(self, pred: Prediction, rows: np.ndarray, skill: str, targets, params):
        """Uniform parameters as actions, each placement landed on what it falls onto.

        The samples choose the surface by their height and the spot on it by
        (x, y); the support they land on is the one the geometry names
        (:meth:`GeometricSuccessor.land`), the same rule best-first aims by.
        """
        batch = ActionBatch(skill, np.asarray(targets), np.full(len(targets), -1), params)
        batch.support = self.successor.land(pred, np.asarray(rows), batch)
        return batch

    def _result(self, end: Node, clock: Clock) -> SearchResult:
        path = self.tree.path(end.id)
        self.tree.plan = path
        for i in path[:-1]:
            self.tree.nodes[i].expanded = True
        stats = self._stats(clock, len(path) - 1, self.evaluated)
        exhausted = None
        if not end.goal:
            reason = "time" if clock.affordable() <= 0 else "depth"
            exhausted = Exhausted(reason, self.budget, clock.elapsed(), len(path) - 1)
            stats["exhausted"] = exhausted.as_json()
        return SearchResult(
            end.goal, [self.tree.nodes[i] for i in path[1:]], self.tree, stats, exhausted
        )


def _unsupported(choices: list[Choice]) -> list[Choice]:
    """One choice per (skill, object): uniform samples pick their own support."""
    return list(dict.fromkeys(Choice(c.skill, c.target, -1) for c in choices))


class GreedyCEM(_Baseline):
    name = "cem"

    def run(self) -> SearchResult:
        cfg = self.config
        clock = Clock()
        pred, scores = self._start(clock)
        node = self._node(None, None, pred, 0, scores)
        n, n_elite = cfg.cem_samples, max(2, int(cfg.cem_samples * cfg.cem_elite))
        while not node.goal and node.depth < self.budget.depth and clock.affordable() > 0:
            pred, index = node.ref
            allowed = self.choices.allowed(
                pred.relations[index], pred.movable[index], cfg.threshold
            )
            best = None  # (score, child prediction, position, batch)
            out_of_time = False
            for choice in _unsupported(allowed):
                skill = self.domain.skills[choice.skill]
                low, high = skill.bounds
                params = self.rng.uniform(low, high, size=(n, len(low)))
                targets = np.full(n, choice.target)
                for it in range(cfg.cem_iterations):
                    if clock.affordable() < n:  # a batch that would overrun the time limit
                        out_of_time = True
                        break
                    batch = self._batch(pred, np.full(n, index), choice.skill, targets, params)
                    child = self._step(pred, index, batch, clock)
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
                if out_of_time:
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
        clock = Clock()
        root_pred, root_scores = self._start(clock)
        root = self._node(None, None, root_pred, 0, root_scores)
        if root.goal:
            return self._result(root, clock)
        candidates = _unsupported(self.choices.candidates(root_pred.movable[0]))
        m = cfg.shooting_sequences
        pred, rows = root_pred, np.zeros(m, int)
        # A sequence stays alive while every step was valid and allowed by its
        # precondition in the state the sequence had reached.
        alive = np.ones(m, bool)
        history: list[tuple] = []  # per depth: (prediction, per-sequence action, scores)
        best_seq, best_key = None, None
        for depth in range(self.budget.depth):
            if not candidates or clock.affordable() <= 0:
                break
            allowed = np.stack(
                [
                    self.choices.precondition_probability(c, pred.relations, pred.movable)[rows]
                    >= cfg.threshold
                    for c in candidates
                ],
                axis=1,
            )
            alive &= allowed.any(axis=1)
            picks = np.argmax(np.where(allowed, self.rng.random(allowed.shape), -1.0), axis=1)
            children, actions = [], [None] * m
            order = np.zeros(m, int)
            offset = 0
            for skill_name in sorted({candidates[p].skill for p in picks[alive]}):
                members = np.flatnonzero(
                    alive & np.array([candidates[p].skill == skill_name for p in picks])
                )
                skill = self.domain.skills[skill_name]
                low, high = skill.bounds
                params = self.rng.uniform(low, high, size=(len(members), len(low)))
                for start in range(0, len(members), cfg.chunk):
                    part = members[start : start + cfg.chunk]
                    affordable = clock.affordable()
                    if affordable < len(part):  # the rest would overrun the time limit
                        alive[members[start + affordable :]] = False
                        part = part[:affordable]
                    if not len(part):
                        break
                    targets = np.array([candidates[picks[i]].target for i in part])
                    chunk = params[start : start + len(part)]
                    batch = self._batch(pred, rows[part], skill_name, targets, chunk)
                    children.append(self._step(pred, rows[part], batch, clock))
                    for k, i in enumerate(part):
                        actions[i] = batch.action(k)
                        order[i] = offset + k
                    offset += len(part)
            if not children:
                break
            merged = Prediction.concat(children)
            scores = self._score(merged)
            history.append((merged, actions, order, scores))
            for i in np.flatnonzero(alive):
                j = order[i]
                if not merged.valid[j]:
                    alive[i] = False
                    continue
                key = (bool(scores.reached[j]), float(scores.score[j]), -depth)
                if best_key is None or key > best_key:
                    best_key, best_seq = key, (depth, i)
            if (best_key is not None and best_key[0]) or not alive.any():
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
