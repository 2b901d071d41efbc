"""neurosym: neuro-symbolic task planning for robot manipulation.

A goal written in a small relational language is grounded on a segmented
partial-view point cloud by learned relational classifiers, and a best-first
search over skills in a learned latent dynamics model finds a plan.

The Python API (docs/python.md) is loaded on first use, not on ``import
neurosym``: its planner brings in torch, whose import alone takes seconds, and
a program that only reads a scene or compiles a goal should not pay for it.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

__version__ = "0.1.0"

#: Public name -> the module that defines it (imported when the name is first used).
_LAZY = {
    "Planner": "neurosym.api",
    "Solution": "neurosym.api",
    "check": "neurosym.api",
    "compile_goal": "neurosym.api",
    "load_scene": "neurosym.scene",
    "Scene": "neurosym.scene",
    "Plan": "neurosym.plan",
    "load_plan": "neurosym.plan",
    "Goal": "neurosym.lang.goal",
    "Domain": "neurosym.lang.domain",
    "load_domain": "neurosym.lang.domain",
    "NeurosymError": "neurosym.errors",
}

__all__ = [  # the names of _LAZY, spelled out for tools that read __all__ without running it
    "Domain",
    "Goal",
    "NeurosymError",
    "Plan",
    "Planner",
    "Scene",
    "Solution",
    "__version__",
    "check",
    "compile_goal",
    "load_domain",
    "load_plan",
    "load_scene",
]

if TYPE_CHECKING:
    from neurosym.api import Planner, Solution, check, compile_goal
    from neurosym.errors import NeurosymError
    from neurosym.lang.domain import Domain, load_domain
    from neurosym.lang.goal import Goal
    from neurosym.plan import Plan, load_plan
    from neurosym.scene import Scene, load_scene


def __getattr__(name: str) -> object:
    if name not in _LAZY:
        raise AttributeError(f"module 'neurosym' has no attribute {name!r}")
    value = getattr(importlib.import_module(_LAZY[name]), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
