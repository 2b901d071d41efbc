"""Object memory: segments that left the view, kept and moved by predicted dynamics.

:mod:`~neurosym.memory.store` holds the memory and its update rules,
:mod:`~neurosym.memory.files` its ``.npz`` file, :mod:`~neurosym.memory.motion`
the successor's predicted motion of executed actions.  Nothing here imports
the simulator.
"""

from __future__ import annotations

from neurosym.memory.files import MemoryFileError, load_memory, save_memory
from neurosym.memory.motion import predicted_motion
from neurosym.memory.store import ObjectMemory, Remembered, describe_step, observed_only

__all__ = [
    "MemoryFileError",
    "ObjectMemory",
    "Remembered",
    "describe_step",
    "load_memory",
    "observed_only",
    "predicted_motion",
    "save_memory",
]
