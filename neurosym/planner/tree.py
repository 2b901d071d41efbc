"""The search tree: every node the planner generated, with why it was generated.

Nodes keep what docs/formats.md lists (parent, action, depth, cost, goal score,
per-literal probabilities) so that a user can see *why* a plan was chosen or
why none was found.  JSON is the lossless export; DOT and HTML render it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from neurosym.errors import NeurosymError
from neurosym.jsonfile import read_json
from neurosym.planner.actions import Action

TREE_FORMAT = "neurosym-search-tree/1"


@dataclass(frozen=True)
class Rejection:
    """One proposal the geometry turned down at an expansion, kept so a user can see why.

    ``reason`` is a short identifier of the check that failed ("occupied", "corridor",
    "overhang", ...); the renderers show any string.
    """

    skill: str
    target: int
    support: int
    params: tuple[float, ...]
    reason: str


@dataclass
class Node:
    id: int
    parent: int | None
    action: Action | None
    depth: int
    cost: float
    score: float
    literals: np.ndarray
    heuristic: float
    priority: float
    goal: bool = False
    expanded: bool = False
    # Proposals the geometry rejected at this node's expansion: reason -> count, and a few
    # examples with their parameters (the why behind a placement the search passed over).
    rejected: dict[str, int] = field(default_factory=dict)
    rejected_examples: list[Rejection] = field(default_factory=list)
    ref: Any = field(default=None, repr=False, compare=False)  # (Prediction, index)


@dataclass
class SearchTree:
    """Nodes by id (root 0), the goal's literal texts, segment names and skill parameters."""

    names: tuple[str, ...]
    literal_texts: tuple[str, ...]
    param_names: dict[str, tuple[str, ...]]
    nodes: list[Node] = field(default_factory=list)
    plan: list[int] = field(default_factory=list)

    def path(self, node_id: int) -> list[int]:
        out = []
        current: int | None = node_id
        while current is not None:
            out.append(current)
            current = self.nodes[current].parent
        return out[::-1]

    def children(self, node_id: int) -> list[int]:
        return [n.id for n in self.nodes if n.parent == node_id]

    def describe(self, node: Node) -> str:
        if node.action is None:
            return "start"
        return node.action.describe(self.names, self.param_names[node.action.skill])

    def _call(self, skill: str, target: int, support: int, params: tuple[float, ...]) -> dict:
        return {
            "skill": skill,
            "object": self.names[target],
            "support": self.names[support] if support >= 0 else None,
            "params": dict(zip(self.param_names[skill], params, strict=True)),
        }

    def _rejected_json(self, n: Node) -> dict:
        examples = [
            {**self._call(r.skill, r.target, r.support, r.params), "reason": r.reason}
            for r in n.rejected_examples
        ]
        return {"counts": dict(n.rejected), "examples": examples}

    def to_json(self) -> dict:
        def action(a: Action | None) -> dict | None:
            if a is None:
                return None
            return self._call(a.skill, a.target, a.support, a.params)

        def node(n: Node) -> dict:
            out = {
                "id": n.id,
                "parent": n.parent,
                "action": action(n.action),
                "depth": n.depth,
                "cost": n.cost,
                "score": n.score,
                "heuristic": n.heuristic,
                "priority": n.priority,
                "goal": n.goal,
                "expanded": n.expanded,
                "literals": [float(p) for p in n.literals],
            }
            if n.rejected or n.rejected_examples:
                out["rejected"] = self._rejected_json(n)
            return out

        return {
            "format": TREE_FORMAT,
            "names": list(self.names),
            "literals": list(self.literal_texts),
            "param_names": {k: list(v) for k, v in self.param_names.items()},
            "plan": self.plan,
            "nodes": [node(n) for n in self.nodes],
        }


class _Malformed(ValueError):
    """A part of a tree file that is not what :meth:`SearchTree.to_json` writes."""


def _read_call(
    raw: dict, index: dict[str, int], param_names: dict[str, tuple[str, ...]]
) -> tuple[str, int, int, tuple[float, ...]]:
    """A skill call (skill, object, support, params by name) back to indices and a tuple."""
    skill = raw["skill"]
    if skill not in param_names:
        raise _Malformed(f"skill {skill!r} is not among param_names ({', '.join(param_names)})")
    for key in ("object", "support"):
        if raw[key] is not None and raw[key] not in index:
            raise _Malformed(f"{key} {raw[key]!r} is not one of the tree's names")
    if raw["object"] is None:
        raise _Malformed("a skill call needs an object")
    params = raw["params"]
    if not isinstance(params, dict) or set(params) != set(param_names[skill]):
        raise _Malformed(
            f"{skill} needs params {', '.join(param_names[skill])}, got {params!r}"
        )
    values = tuple(float(params[k]) for k in param_names[skill])
    if not all(np.isfinite(values)):
        raise _Malformed(f"{skill} params must be finite numbers, got {params!r}")
    support = index[raw["support"]] if raw["support"] is not None else -1
    return skill, index[raw["object"]], support, values


def _read_rejected(
    raw: object, index: dict[str, int], param_names: dict[str, tuple[str, ...]]
) -> tuple[dict[str, int], list[Rejection]]:
    """A node's ``rejected`` entry (absent: nothing rejected), checked like the rest."""
    if raw is None:
        return {}, []
    if not isinstance(raw, dict) or set(raw) != {"counts", "examples"}:
        raise _Malformed("'rejected' must be an object with 'counts' and 'examples'")
    counts = raw["counts"]
    if not isinstance(counts, dict) or not all(
        isinstance(k, str) and type(v) is int and v >= 0 for k, v in counts.items()
    ):
        raise _Malformed("rejected 'counts' must map reasons to whole numbers >= 0")
    examples = raw["examples"]
    if not isinstance(examples, list):
        raise _Malformed("rejected 'examples' must be a list")
    out = []
    for e in examples:
        if not isinstance(e, dict) or not isinstance(e.get("reason"), str):
            raise _Malformed("each rejected example needs a 'reason' string")
        skill, target, support, params = _read_call(e, index, param_names)
        out.append(Rejection(skill, target, support, params, e["reason"]))
    return dict(counts), out


def tree_from_json(data: dict, path: str = "<tree>") -> SearchTree:
    """Load a tree written by :meth:`SearchTree.to_json`, with clear errors for other files."""
    if not isinstance(data, dict) or data.get("format") != TREE_FORMAT:
        raise NeurosymError(f"{path}: not a neurosym search tree (expected format {TREE_FORMAT}).")
    try:
        names = tuple(data["names"])
        index = {n: i for i, n in enumerate(names)}
        param_names = {k: tuple(v) for k, v in data["param_names"].items()}
        tree = SearchTree(names, tuple(data["literals"]), param_names, plan=list(data["plan"]))
        for raw in data["nodes"]:
            a = raw["action"]
            act = None
            if a is not None:
                skill, target, support, params = _read_call(a, index, param_names)
                act = Action(skill, target, support, params)
            counts, examples = _read_rejected(raw.get("rejected"), index, param_names)
            tree.nodes.append(
                Node(
                    int(raw["id"]),
                    raw["parent"],
                    act,
                    int(raw["depth"]),
                    float(raw["cost"]),
                    float(raw["score"]),
                    np.array(raw["literals"], float),
                    float(raw["heuristic"]),
                    float(raw["priority"]),
                    bool(raw["goal"]),
                    bool(raw["expanded"]),
                    counts,
                    examples,
                )
            )
    except _Malformed as exc:
        raise NeurosymError(f"{path}: malformed search tree: {exc}.") from None
    except (KeyError, TypeError, ValueError, AttributeError, OverflowError) as exc:
        raise NeurosymError(
            f"{path}: malformed search tree ({type(exc).__name__}: {exc})."
        ) from None
    if any(n.id != i for i, n in enumerate(tree.nodes)):
        raise NeurosymError(f"{path}: node ids must be 0, 1, 2, ... in order.")
    for n in tree.nodes:
        p = n.parent
        if p is not None and (type(p) is not int or not 0 <= p < n.id):
            raise NeurosymError(
                f"{path}: node {n.id} has parent {p!r}; expected null or an earlier node's id."
            )
        if n.literals.shape != (len(tree.literal_texts),):
            raise NeurosymError(
                f"{path}: node {n.id} has {n.literals.size} literal probabilities; expected "
                f"{len(tree.literal_texts)}, one per goal literal."
            )
    bad = [i for i in tree.plan if type(i) is not int or not 0 <= i < len(tree.nodes)]
    if bad:
        raise NeurosymError(f"{path}: 'plan' lists {bad[0]!r}, which is not a node id.")
    return tree


def load_tree(path: str) -> SearchTree:
    """Read a tree file (untrusted: size, encoding and nesting are checked before decoding)."""
    return tree_from_json(read_json(path, "search tree"), path)
