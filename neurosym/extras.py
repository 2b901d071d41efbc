"""Optional dependencies: imported where a command needs them, named when they are missing.

A core install (``pip install neurosym``) plans, checks and draws scenes; the
simulator (pybullet, extra ``sim``) and real-sensor input (open3d, extra
``sensors``) are extras, so their imports happen only inside the code that
uses them.  Where one is missing, the user gets the one line that installs it
instead of a ``ModuleNotFoundError`` traceback.
"""

from __future__ import annotations

import importlib
from types import ModuleType

from neurosym.errors import NeurosymError

#: Module -> (extra that installs it, what it is for).
EXTRAS = {
    "pybullet": ("sim", "the simulator"),
    "open3d": ("sensors", "sensor input and point-cloud files"),
}


class MissingExtraError(NeurosymError):
    """An optional dependency that the requested work needs is not installed."""


def require(module: str) -> ModuleType:
    """``import module``, or an error naming the extra to install."""
    extra, purpose = EXTRAS[module]
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise MissingExtraError(
            f"{purpose} needs the Python package {module!r}, which is not installed "
            f"({exc}); install it with: pip install 'neurosym[{extra}]'"
        ) from None
