"""Assertions for unit-testing predicates on scenes from pytest.

    from neurosym.testing import assert_holds
    assert_holds("scene.npz", "on(red_box, shelf_bottom) and not contact(can, red_box)")

A failure raises ``AssertionError`` whose message is the same table that
``neurosym check`` prints, so the literal at fault and its value are in the
test report without a debugger.
"""

from __future__ import annotations

import os

from neurosym.checking import CheckResult, check_goal, format_table
from neurosym.lang.domain import Domain, default_domain
from neurosym.lang.goal import compile_goal
from neurosym.scene import Scene, load_scene


def evaluate(
    scene: Scene | str | os.PathLike,
    goal: str,
    domain: Domain | None = None,
    grounding: str = "geometric",
    model: str | None = None,
) -> CheckResult:
    """Every literal of ``goal`` (goal-language text) evaluated on ``scene``."""
    scene = scene if isinstance(scene, Scene) else load_scene(scene)
    domain = domain or default_domain()
    compiled = compile_goal(goal, scene, domain)
    return check_goal(scene, compiled, domain, grounding, model)


def _expect(
    holds: bool,
    scene: Scene | str | os.PathLike,
    goal: str,
    domain: Domain | None,
    grounding: str,
    model: str | None,
) -> CheckResult:
    result = evaluate(scene, goal, domain, grounding, model)
    if result.holds != holds:
        table = format_table(result, probabilities=grounding == "model")
        wanted = "to hold" if holds else "not to hold"
        raise AssertionError(f"expected {goal!r} {wanted} ({grounding} grounding):\n{table}")
    return result


def assert_holds(
    scene: Scene | str | os.PathLike,
    goal: str,
    domain: Domain | None = None,
    grounding: str = "geometric",
    model: str | None = None,
) -> CheckResult:
    """Fail unless ``goal`` holds on ``scene``; returns the rows for further checks."""
    return _expect(True, scene, goal, domain, grounding, model)


def assert_fails(
    scene: Scene | str | os.PathLike,
    goal: str,
    domain: Domain | None = None,
    grounding: str = "geometric",
    model: str | None = None,
) -> CheckResult:
    """Fail if ``goal`` holds on ``scene`` (for negative predicate tests)."""
    return _expect(False, scene, goal, domain, grounding, model)
