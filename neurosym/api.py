"""The Python API: load a domain and a model once, then plan, compile and check.

``neurosym solve`` and a Python program share this one pipeline (scene in,
goal compiled with the model's movability where the scene has no ``kind``,
search, plan out), so what the command prints is what a program gets.
Loading the learned model is the slow part (torch's import alone takes
seconds), so a :class:`Planner` does it once in its constructor and every
:meth:`Planner.solve` afterwards only compiles the goal and searches.

Goals are accepted in three forms: a path to a goal file (``str`` or
``os.PathLike``), goal text, or a compiled :class:`~neurosym.lang.goal.Goal`.
A string is taken as goal text when it contains ``(`` and names no existing
file (every relation and every s-expression has one), else as a path, so a
mistyped file name is reported as a missing file, not as a syntax error.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass

import numpy as np

from neurosym.checking import GROUNDINGS, CheckResult, check_goal
from neurosym.closed_loop import movability
from neurosym.errors import NeurosymError
from neurosym.lang.domain import Domain, default_domain, load_domain
from neurosym.lang.goal import Goal, load_goal
from neurosym.lang.goal import compile_goal as compile_goal_text
from neurosym.plan import Plan
from neurosym.planner.export import edge_on_note, goal_text, to_plan
from neurosym.planner.registry import PLANNERS, make_successor, planner_class
from neurosym.planner.search import SearchConfig
from neurosym.planner.successor import Successor
from neurosym.planner.threads import use_planning_threads
from neurosym.planner.tree import SearchTree
from neurosym.scene import Scene, limit_points, load_scene

#: What a scene argument may be: a scene file's path or a loaded scene.
SceneLike = Scene | str | os.PathLike
#: What a goal argument may be: a goal file's path, goal text or a compiled goal.
GoalLike = Goal | str | os.PathLike


@dataclass(frozen=True)
class Solution:
    """Everything one search produced: the plan, and what it was planned for and how.

    :meth:`Planner.solve` returns only ``plan``; the command line also writes
    the tree and reports on the scene and goal it planned with.  ``scene`` is
    the scene as planned, after thinning; ``notes`` says what was thinned, and
    where the plan rests things on a top the camera sees edge-on
    (:func:`neurosym.planner.export.edge_on_note`).
    """

    scene: Scene
    goal: Goal
    plan: Plan
    tree: SearchTree
    notes: tuple[str, ...] = ()


def as_scene(scene: SceneLike) -> Scene:
    """A loaded scene, reading it from its file where ``scene`` is a path."""
    if isinstance(scene, Scene):
        return scene
    if isinstance(scene, (str, os.PathLike)):
        return load_scene(scene)
    raise NeurosymError(
        f"a scene is a Scene or the path of a scene .npz file, got {type(scene).__name__}."
    )


def as_domain(domain: Domain | str | os.PathLike | None) -> Domain:
    """The domain itself, the one a domain file declares, or (None) the shipped one."""
    if domain is None:
        return default_domain()
    if isinstance(domain, Domain):
        return domain
    if isinstance(domain, (str, os.PathLike)):
        return load_domain(domain)
    raise NeurosymError(
        f"a domain is a Domain or the path of a domain file, got {type(domain).__name__}."
    )


def _is_goal_text(goal: str) -> bool:
    return "(" in goal and not os.path.isfile(goal)


def _same_scene(goal: Goal, scene: Scene) -> Goal:
    """A compiled goal refers to segments by index: it is only valid on its own scene's names."""
    if goal.names != scene.names:
        raise NeurosymError(
            f"the goal was compiled for a scene with segments {', '.join(goal.names)}, but "
            f"{scene.path or 'this scene'} has {', '.join(scene.names)}; compile it on this scene."
        )
    return goal


def compile_goal(
    goal: GoalLike,
    scene: SceneLike,
    domain: Domain | str | os.PathLike | None = None,
    *,
    movable: np.ndarray | None = None,
) -> Goal:
    """The ground goal (DNF of literals over the scene's segments) that ``goal`` states.

    ``movable`` (S,) flags which segments are movable where the scene has no
    ``kind`` key; :class:`Planner` passes its model's prediction.
    """
    scene, domain = as_scene(scene), as_domain(domain)
    if isinstance(goal, Goal):
        return _same_scene(goal, scene)
    if isinstance(goal, str) and _is_goal_text(goal):
        return compile_goal_text(goal, scene, domain, movable=movable)
    if isinstance(goal, (str, os.PathLike)):
        return load_goal(goal, scene, domain, movable=movable)
    raise NeurosymError(
        f"a goal is goal text, the path of a goal file or a compiled Goal, "
        f"got {type(goal).__name__}."
    )


def check(
    scene: SceneLike,
    expectations: GoalLike,
    *,
    domain: Domain | str | os.PathLike | None = None,
    grounding: str = "geometric",
    model: str | None = None,
) -> CheckResult:
    """Evaluate each literal of ``expectations`` on ``scene`` (``neurosym check``).

    ``grounding`` is ``geometric`` (the relations' definitions on the points'
    boxes) or ``model`` (the learned classifiers of ``model``, None: shipped).
    ``result.holds`` says whether the expectations hold, ``result.rows`` has
    one row per literal.
    """
    if grounding not in GROUNDINGS:
        raise NeurosymError(f"unknown grounding {grounding!r}; expected one of {GROUNDINGS}.")
    scene, domain = as_scene(scene), as_domain(domain)
    goal = compile_goal(expectations, scene, domain)
    return check_goal(scene, goal, domain, grounding, model)


def search_config(settings: dict) -> SearchConfig:
    """Search settings by name, an unknown name being an error that lists the known ones."""
    known = [f.name for f in dataclasses.fields(SearchConfig)]
    unknown = sorted(set(settings) - set(known))
    if unknown:
        raise NeurosymError(
            f"unknown search setting(s) {', '.join(unknown)}; expected some of {', '.join(known)}."
        )
    return SearchConfig(**settings)


class Planner:
    """A domain and a successor model, loaded once, planning for any scene and goal.

    ``domain`` is a Domain, a domain file or None (the shipped tabletop
    domain); ``model`` a model directory, ``"oracle"`` (the geometric oracle)
    or None (the shipped model); ``planner`` one of ``best-first``, ``cem``,
    ``random``; ``search_settings`` are :class:`SearchConfig`'s fields
    (``max_nodes``, ``max_depth``, ``time_limit``: None follows the goal as
    ``neurosym solve`` does; ``seed=0``, ...).
    """

    def __init__(
        self,
        domain: Domain | str | os.PathLike | None = None,
        model: str | os.PathLike | None = None,
        *,
        planner: str = "best-first",
        **search_settings: object,
    ) -> None:
        self.domain = as_domain(domain)
        self.planner = planner
        self._planner_class = planner_class(planner)
        self.config = search_config(search_settings)
        model = None if model is None else os.fspath(model)
        if model != "oracle":  # only a learned model brings torch in
            use_planning_threads()
        self.successor: Successor = make_successor(model, self.domain)

    def search(self, scene: SceneLike, goal: GoalLike) -> Solution:
        """Plan for ``goal`` on ``scene``; the plan with its search tree, scene and goal.

        Segments denser than :data:`~neurosym.scene.PLANNING_POINTS_PER_SEGMENT`
        are thinned first, as ``neurosym solve`` and the closed loop do: the
        encoder samples 128 points of each segment anyway, and sampling
        millions would spend the time budget before the search starts.
        """
        scene, thinned = limit_points(as_scene(scene))
        goal = self.compile(goal, scene)
        result = self._planner_class(self.successor, scene, goal, self.domain, self.config).run()
        result.stats["planner"] = self.planner
        result.stats["successor"] = self.successor.name
        plan = to_plan(result.tree, result.plan, result.found, goal_text(goal), result.stats)
        notes = tuple(n for n in (thinned, edge_on_note(scene, plan)) if n)
        return Solution(scene, goal, plan, result.tree, notes)

    def solve(self, scene: SceneLike, goal: GoalLike) -> Plan:
        """A plan for ``goal`` on ``scene``: ``plan.found``, ``plan.steps``, ``plan.save(path)``.

        When the budget runs out first, ``plan.found`` is false and the steps
        are the best partial plan.
        """
        return self.search(scene, goal).plan

    def compile(self, goal: GoalLike, scene: SceneLike) -> Goal:
        """``goal`` compiled on ``scene``, with this model's movability where the scene has
        no ``kind`` key."""
        scene = as_scene(scene)
        if isinstance(goal, Goal):
            return _same_scene(goal, scene)
        return compile_goal(goal, scene, self.domain, movable=movability(scene, self.successor))


__all__ = ["PLANNERS", "Planner", "Solution", "check", "compile_goal", "load_scene"]
