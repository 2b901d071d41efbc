"""User errors of the simulator side: a bad ``sim`` record, a bad skill call."""

from __future__ import annotations

from neurosym.errors import NeurosymError


class SimStateError(NeurosymError):
    """A ``sim`` record (a scene's recreation key) that cannot rebuild a world."""


class SkillError(NeurosymError):
    """A skill asked of an object the world does not have, or with unusable parameters."""


class FamilyError(NeurosymError):
    """An environment family or object split that the simulator does not know."""
