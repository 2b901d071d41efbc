"""Locations of the files shipped with the package.

Grammars and domains live at the repository root (``grammar/``, ``domains/``)
so that they are easy to find and edit; the package reaches them through
symlinks that setuptools resolves when it builds a wheel, so the same paths
work from a checkout, an editable install and a regular install.
"""

from __future__ import annotations

from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent


def grammar_path(name: str) -> Path:
    """Path of a Lark grammar shipped with neurosym, e.g. ``goal.lark``."""
    return PACKAGE_DIR / "grammar" / name


def domain_path(name: str = "tabletop") -> Path:
    """Path of a shipped domain file, by its stem (``tabletop``)."""
    return PACKAGE_DIR / "domains" / f"{name}.pddl"


def default_model_dir() -> Path:
    """Directory of the shipped default model (config JSON + safetensors)."""
    return PACKAGE_DIR / "models" / "default"
