"""Continuous parameters for one discrete choice (skill, object, support).

Uniform samples inside the domain's bounds alone waste most of a batch: a
placement lands on the chosen support only if it falls over the support's
extent.  Informed proposals aim at what the goal talks about (the support's
top or inside; pushes toward or away from the objects named with the target)
and a share of uniform samples keeps the search complete.
"""

from __future__ import annotations

import numpy as np

from neurosym.lang.domain import Skill

#: Keep a placed object this far inside its support's edge (metres).
EDGE_MARGIN = 0.01
#: A support taller than this may be a container: placements also aim inside it.
CONTAINER_MIN_HEIGHT = 0.04
#: Height above a container's bottom at which an object is released into it.
CONTAINER_RELEASE = 0.015


def _uniform(skill: Skill, k: int, rng: np.random.Generator) -> np.ndarray:
    low, high = skill.bounds
    return rng.uniform(low, high, size=(k, len(low)))


def place_proposals(
    skill: Skill,
    lo: np.ndarray,
    hi: np.ndarray,
    target: int,
    support: int,
    k: int,
    rng: np.random.Generator,
    uniform_fraction: float,
    may_contain: bool = True,
    open_top: bool = False,
    cells: np.ndarray | None = None,
    cell: float = 0.0,
) -> np.ndarray:
    """(k, 3) bottom-centre targets (x, y, z) on the support's top or inside it.

    ``may_contain`` is false for supports known not to be containers (a
    table's box spans its legs, but nothing is put between them); ``open_top``
    is true for known containers, whose box top is a rim: an object released
    there drops in, so every sample aims inside.

    Most samples keep the object's footprint inside the support's; the
    ``uniform_fraction`` share spreads over the whole footprint, edges
    included, so that no reachable placement on the support is ruled out.
    ``cells`` (N, 2), the centres of the support's seen surface cells of side
    ``cell`` (:mod:`neurosym.planner.surfaces`), confine the aimed samples to where a
    surface was seen: an L-shaped desk's missing corner or a cut-out gets
    none of them.
    """
    n_wide = int(round(k * uniform_fraction))
    half = (hi[target, :2] - lo[target, :2]) / 2.0
    centre = (lo[support, :2] + hi[support, :2]) / 2.0
    s_lo, s_hi = lo[support, :2] + half + EDGE_MARGIN, hi[support, :2] - half - EDGE_MARGIN
    s_lo, s_hi = np.minimum(s_lo, centre), np.maximum(s_hi, centre)
    aimed = rng.uniform(s_lo, s_hi, size=(k - n_wide, 2))
    if cells is not None:
        fits = cells[np.all((cells >= s_lo) & (cells <= s_hi), axis=1)]
        if len(fits):
            picks = fits[rng.integers(0, len(fits), size=len(aimed))]
            aimed = np.clip(picks + rng.uniform(-cell / 2, cell / 2, size=aimed.shape), s_lo, s_hi)
    xy = np.concatenate([aimed, rng.uniform(lo[support, :2], hi[support, :2], size=(n_wide, 2))])
    z = np.full(k, hi[support, 2])
    if open_top:
        z[:] = lo[support, 2] + CONTAINER_RELEASE
    elif may_contain and hi[support, 2] - lo[support, 2] > CONTAINER_MIN_HEIGHT:
        into = rng.random(k) < 0.5
        z[into] = lo[support, 2] + CONTAINER_RELEASE
    low, high = skill.bounds
    return np.clip(np.column_stack([xy, z]), low, high)


def push_proposals(
    skill: Skill,
    lo: np.ndarray,
    hi: np.ndarray,
    target: int,
    references: list[int],
    k: int,
    rng: np.random.Generator,
    uniform_fraction: float,
) -> np.ndarray:
    """(k, 2) displacements toward/away from the goal's reference objects and along axes."""
    n_uniform = int(round(k * uniform_fraction))
    n_aimed = k - n_uniform
    centre = (lo + hi) / 2.0
    directions = [np.array(d, float) for d in ((1, 0), (-1, 0), (0, 1), (0, -1))]
    for r in references:
        d = centre[r, :2] - centre[target, :2]
        norm = np.linalg.norm(d)
        if norm > 1e-6:
            directions += [d / norm, -d / norm]
    low, high = skill.bounds
    reach = float(np.min(np.abs(np.concatenate([low, high]))))
    picks = rng.integers(0, len(directions), size=n_aimed)
    lengths = rng.uniform(0.25, 1.0, size=n_aimed) * reach
    aimed = np.array([directions[i] for i in picks]).reshape(-1, 2) * lengths[:, None]
    out = np.concatenate([aimed, _uniform(skill, n_uniform, rng)])
    return np.clip(out, low, high)


def refit(elite: np.ndarray, skill: Skill, k: int, rng: np.random.Generator) -> np.ndarray:
    """One cross-entropy step: k samples from a Gaussian fitted to the elite parameters."""
    low, high = skill.bounds
    mean = elite.mean(axis=0)
    std = np.maximum(elite.std(axis=0), 0.02 * (high - low))
    return np.clip(rng.normal(mean, std, size=(k, len(mean))), low, high)
