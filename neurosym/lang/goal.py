"""Goals: the ``.g`` language, its compiler to ground literals, and its printer.

One import for the three steps a caller needs, each in its own module:
:mod:`~neurosym.lang.goal_parser` (text to formula, and the syntax rules),
:mod:`~neurosym.lang.goal_compile` (formula to :class:`Goal` over a scene) and
:mod:`~neurosym.lang.goal_print` (back to text).
"""

from __future__ import annotations

from neurosym.lang.goal_compile import (
    MAX_ATOMS,
    MAX_DISJUNCTS,
    SECTIONS,
    Goal,
    Literal,
    SceneInfo,
    compile_goal,
    load_goal,
    scene_info,
)
from neurosym.lang.goal_parser import goal_syntax, parse_goal
from neurosym.lang.goal_print import format_formula, format_goal

__all__ = [
    "MAX_ATOMS",
    "MAX_DISJUNCTS",
    "SECTIONS",
    "Goal",
    "Literal",
    "SceneInfo",
    "compile_goal",
    "format_formula",
    "format_goal",
    "goal_syntax",
    "load_goal",
    "parse_goal",
    "scene_info",
]
