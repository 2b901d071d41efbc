"""Scenes, planner runs and format checks for the planner tests (imported as ``plankit``).

The scenes are hand-made boxes on a table, sampled as point sets (the eight
corners plus points on the faces, so that each segment's box is exactly the
one written here), in metres and the world frame (+x right, +y away from the
robot, +z up):

* ``table``: environment, x -0.4..0.4, y 0.3..0.9, z 0..TABLE_TOP (legs included);
* ``tray``: environment, a 2 cm slab on the table's right half;
* ``red_box`` (6 cm cube) and ``green_box`` (5 cm cube) on the table;
* ``blue_box`` (5 cm cube): on the table in the flat scene, on ``red_box`` in the
  stacked scene.

The JSON schemas below are the documented shape of ``plan.json`` (DESIGN.md's
"Plan file") and of the search tree JSON (:meth:`SearchTree.to_json`), checked
with :func:`schema_errors`, a small validator of the JSON-Schema subset they use
(``type``, ``required``, ``properties``, ``additionalProperties``, ``items``,
``enum``, ``minimum``, ``maximum``), so the tests need no extra dependency.
"""

from __future__ import annotations

import time

import numpy as np

from neurosym.lang.domain import Domain, default_domain
from neurosym.lang.goal import Goal, compile_goal
from neurosym.planner.actions import ActionBatch
from neurosym.planner.geometric_successor import GeometricSuccessor
from neurosym.planner.oracle import BoxModel
from neurosym.planner.scoring import score_prediction
from neurosym.planner.search import BestFirstSearch, SearchConfig, SearchResult
from neurosym.planner.successor import Prediction
from neurosym.planner.tree import TREE_FORMAT
from neurosym.relations import RELATIONS
from neurosym.scene import Scene, validate

TABLE_TOP = 0.4
OBJECTS = ("red_box", "blue_box", "green_box")

#: name -> (kind, type, lo, hi)
_TABLE = ("environment", "support", (-0.4, 0.3, 0.0), (0.4, 0.9, TABLE_TOP))
_TRAY = ("environment", "support", (0.1, 0.5, TABLE_TOP), (0.34, 0.74, TABLE_TOP + 0.02))
_RED = ("object", "box", (-0.25, 0.45, TABLE_TOP), (-0.19, 0.51, TABLE_TOP + 0.06))
_GREEN = ("object", "box", (0.2, 0.35, TABLE_TOP), (0.25, 0.40, TABLE_TOP + 0.05))
_BLUE_ON_TABLE = ("object", "box", (-0.1, 0.7, TABLE_TOP), (-0.05, 0.75, TABLE_TOP + 0.05))
_BLUE_ON_RED = (
    "object", "box", (-0.245, 0.455, TABLE_TOP + 0.06), (-0.195, 0.505, TABLE_TOP + 0.11)
)  # fmt: skip

#: 1 step: red_box is clear and moves onto the tray.
ONE_STEP = "on(red_box, tray)"
#: The same goal in the stacked scene takes 2 steps: blue_box must leave red_box first.
CLEAR_FIRST = "on(red_box, tray)"
#: 3 steps in the stacked scene: blue away, red onto the tray, blue back onto red.
THREE_STEP = "on(red_box, tray) and on(blue_box, red_box)"
#: No state satisfies it; a search can only run out of budget.
IMPOSSIBLE = "on(red_box, blue_box) and on(blue_box, red_box)"


def box_points(lo, hi, n: int, rng: np.random.Generator) -> np.ndarray:
    """The box's 8 corners and ``n`` points on its faces."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    corners = np.array(np.meshgrid(*zip(lo, hi, strict=True), indexing="ij")).reshape(3, -1).T
    pts = rng.uniform(lo, hi, size=(n, 3))
    axis, side = rng.integers(0, 3, size=n), rng.integers(0, 2, size=n)
    pts[np.arange(n), axis] = np.where(side == 1, hi[axis], lo[axis])
    return np.concatenate([corners, pts])


def make_scene(segments: dict[str, tuple], points_per_segment: int = 40) -> Scene:
    """A validated scene from ``name -> (kind, type, lo, hi)``."""
    rng = np.random.default_rng(0)
    pts, seg = [], []
    for i, (_, _, lo, hi) in enumerate(segments.values()):
        p = box_points(lo, hi, points_per_segment, rng)
        pts.append(p)
        seg.append(np.full(len(p), i))
    data = {
        "points": np.concatenate(pts).astype(np.float32),
        "segment": np.concatenate(seg).astype(np.int32),
        "names": np.array(list(segments), dtype=np.str_),
        "kind": np.array([s[0] for s in segments.values()], dtype=np.str_),
        "types": np.array([s[1] for s in segments.values()], dtype=np.str_),
    }
    return validate(data, "scene.npz")


def flat_scene() -> Scene:
    """Every box on the table, nothing stacked."""
    return make_scene(
        {"table": _TABLE, "tray": _TRAY, "red_box": _RED, "blue_box": _BLUE_ON_TABLE,
         "green_box": _GREEN}
    )  # fmt: skip


def stacked_scene() -> Scene:
    """blue_box rests on red_box."""
    return make_scene(
        {"table": _TABLE, "tray": _TRAY, "red_box": _RED, "blue_box": _BLUE_ON_RED,
         "green_box": _GREEN}
    )  # fmt: skip


def domain() -> Domain:
    return default_domain()


def goal(text: str, scene: Scene) -> Goal:
    return compile_goal(text, scene, domain())


def solve(
    scene: Scene, text: str, planner=BestFirstSearch, successor=None, avoid=None, **settings
) -> tuple[SearchResult, float]:
    """Run a planner; returns the result and the wall-clock seconds of ``run()``."""
    d = domain()
    successor = successor or oracle()
    search = planner(successor, scene, goal(text, scene), d, SearchConfig(**settings), avoid)
    start = time.perf_counter()
    result = search.run()
    return result, time.perf_counter() - start


def replay(scene: Scene, plan) -> tuple[Prediction, list[bool]]:
    """Apply the plan's actions one by one with a fresh oracle: final state, step validity."""
    successor = oracle()
    pred = successor.initial(scene)
    valid = []
    for node in plan:
        a = node.action
        batch = ActionBatch(
            a.skill, np.array([a.target]), np.array([a.support]), np.array([a.params], float)
        )
        pred = successor.successors(pred, 0, batch)
        valid.append(bool(pred.valid[0]))
    return pred, valid


def goal_holds(scene: Scene, text: str, pred: Prediction, threshold: float = 0.5) -> bool:
    return bool(score_prediction(goal(text, scene), domain(), pred, threshold).reached[0])


def on_matrix(relations: np.ndarray) -> np.ndarray:
    """(S, S) bool ``on(a, b)`` = above and contact, from one state's relation tensor."""
    above, contact = RELATIONS.index("above"), RELATIONS.index("contact")
    return (relations[:, :, above] >= 0.5) & (relations[:, :, contact] >= 0.5)


def oracle() -> GeometricSuccessor:
    """The geometric oracle on the default domain, as ``--model oracle`` builds it."""
    return GeometricSuccessor(BoxModel(), domain())


class SoftOracle(GeometricSuccessor):
    """The oracle with graded probabilities: a true relation 0.9, a false one 0.1.

    Goal scores then rank partial progress (a conjunction with one of two
    literals achieved scores higher than one with none), which the exact 0/1
    oracle cannot show.
    """

    def __init__(self) -> None:
        super().__init__(BoxModel(), domain())
        self.name = "soft-oracle"

    def _relate(self, pred: Prediction) -> None:
        super()._relate(pred)
        pred.relations = (0.1 + 0.8 * pred.relations).astype(np.float32)


class SlowOracle(GeometricSuccessor):
    """The oracle at a fixed, known cost per state (a stand-in for a big model on a busy GPU).

    Budget tests with it do not depend on how fast the test machine happens to be.
    """

    def __init__(self, seconds_per_state: float = 5e-4) -> None:
        super().__init__(BoxModel(), domain())
        self.name = "slow-oracle"
        self.seconds_per_state = seconds_per_state

    def successors(self, parent, index, actions, outcome=None):
        time.sleep(self.seconds_per_state * len(actions))
        return super().successors(parent, index, actions, outcome)


# -- JSON schemas ---------------------------------------------------------------------

_NUMBER = {"type": "number"}
_PROBABILITY = {"type": "number", "minimum": 0, "maximum": 1}
_COUNT = {"type": "integer", "minimum": 0}
_PARAMS = {"type": "object", "additionalProperties": _NUMBER}

#: plan.json as DESIGN.md shows it.  ``support`` is the one key a step may add
#: (the segment the planner chose to place onto); everything else is exactly
#: DESIGN.md's, and ``stats`` holds at least its three counters.
PLAN_SCHEMA = {
    "type": "object",
    "required": ["goal", "found", "steps", "stats"],
    "additionalProperties": False,
    "properties": {
        "goal": {"type": "string"},
        "found": {"type": "boolean"},
        "steps": {
            "type": "array",
            "items": {
                "type": "object",
                "required": ["skill", "object", "params", "predicted"],
                "additionalProperties": False,
                "properties": {
                    "skill": {"type": "string"},
                    "object": {"type": "string"},
                    "support": {"type": "string"},
                    "params": _PARAMS,
                    "predicted": {"type": "object", "additionalProperties": _PROBABILITY},
                },
            },
        },
        "stats": {
            "type": "object",
            "required": ["expanded", "generated", "seconds"],
            "properties": {
                "expanded": _COUNT,
                "generated": _COUNT,
                "seconds": {"type": "number", "minimum": 0},
            },
        },
    },
}

#: The search tree JSON (``SearchTree.to_json``): every node with parent, action,
#: depth, cost, goal score and per-literal probabilities (DESIGN.md "Search tree").
#: Proposals the geometry rejected at a node's expansion (only where there were some).
_REJECTED = {
    "type": "object",
    "required": ["counts", "examples"],
    "additionalProperties": False,
    "properties": {
        "counts": {"type": "object", "additionalProperties": _COUNT},
        "examples": {
            "type": "array",
            "items": {
                "type": "object",
                "required": ["skill", "object", "support", "params", "reason"],
                "additionalProperties": False,
                "properties": {
                    "skill": {"type": "string"},
                    "object": {"type": "string"},
                    "support": {"type": ["string", "null"]},
                    "params": _PARAMS,
                    "reason": {"type": "string"},
                },
            },
        },
    },
}

TREE_SCHEMA = {
    "type": "object",
    "required": ["format", "names", "literals", "param_names", "plan", "nodes"],
    "additionalProperties": False,
    "properties": {
        "format": {"enum": [TREE_FORMAT]},
        "names": {"type": "array", "items": {"type": "string"}},
        "literals": {"type": "array", "items": {"type": "string"}},
        "param_names": {
            "type": "object",
            "additionalProperties": {"type": "array", "items": {"type": "string"}},
        },
        "plan": {"type": "array", "items": _COUNT},
        "nodes": {
            "type": "array",
            "items": {
                "type": "object",
                "required": [
                    "id",
                    "parent",
                    "action",
                    "depth",
                    "cost",
                    "score",
                    "heuristic",
                    "priority",
                    "goal",
                    "expanded",
                    "literals",
                ],
                "additionalProperties": False,
                "properties": {
                    "id": _COUNT,
                    "parent": {"type": ["integer", "null"], "minimum": 0},
                    "action": {
                        "type": ["object", "null"],
                        "required": ["skill", "object", "support", "params"],
                        "additionalProperties": False,
                        "properties": {
                            "skill": {"type": "string"},
                            "object": {"type": "string"},
                            "support": {"type": ["string", "null"]},
                            "params": _PARAMS,
                        },
                    },
                    "depth": _COUNT,
                    "cost": {"type": "number", "minimum": 0},
                    "score": _PROBABILITY,
                    "heuristic": {"type": "number", "minimum": 0},
                    "priority": _NUMBER,
                    "goal": {"type": "boolean"},
                    "expanded": {"type": "boolean"},
                    "literals": {"type": "array", "items": _PROBABILITY},
                    "rejected": _REJECTED,
                },
            },  # fmt: skip
        },
    },
}

_TYPES = {
    "object": lambda v: isinstance(v, dict),
    "array": lambda v: isinstance(v, list),
    "string": lambda v: isinstance(v, str),
    "boolean": lambda v: isinstance(v, bool),
    "null": lambda v: v is None,
    "integer": lambda v: isinstance(v, int) and not isinstance(v, bool),
    "number": lambda v: isinstance(v, int | float) and not isinstance(v, bool),
}


def schema_errors(value, schema: dict, where: str = "$") -> list[str]:
    """Every way ``value`` breaks ``schema`` (the JSON-Schema subset above), as paths."""
    errors: list[str] = []
    if "type" in schema:
        allowed = schema["type"] if isinstance(schema["type"], list) else [schema["type"]]
        if not any(_TYPES[t](value) for t in allowed):
            return [f"{where}: expected {' or '.join(allowed)}, got {type(value).__name__}"]
    if "enum" in schema and value not in schema["enum"]:
        errors.append(f"{where}: {value!r} is not one of {schema['enum']}")
    if _TYPES["number"](value):
        if "minimum" in schema and value < schema["minimum"]:
            errors.append(f"{where}: {value} < minimum {schema['minimum']}")
        if "maximum" in schema and value > schema["maximum"]:
            errors.append(f"{where}: {value} > maximum {schema['maximum']}")
    if isinstance(value, dict):
        props = schema.get("properties", {})
        for key in schema.get("required", []):
            if key not in value:
                errors.append(f"{where}: missing key {key!r}")
        extra = schema.get("additionalProperties", True)
        for key, item in value.items():
            if key in props:
                errors += schema_errors(item, props[key], f"{where}.{key}")
            elif extra is False:
                errors.append(f"{where}: unexpected key {key!r}")
            elif isinstance(extra, dict):
                errors += schema_errors(item, extra, f"{where}.{key}")
    if isinstance(value, list) and "items" in schema:
        for i, item in enumerate(value):
            errors += schema_errors(item, schema["items"], f"{where}[{i}]")
    return errors
