"""Continuous parameters for one discrete choice (skill, object, support).

Uniform samples inside the domain's bounds alone waste most of a batch: a
placement lands on the chosen support only if it falls over the support's
extent.  Informed proposals aim at what the goal talks about (the support's
top or inside, and the side of each segment the goal puts the object beside;
pushes toward or away from the objects named with the target) and a share of
uniform samples keeps the search complete.
"""

from __future__ import annotations

import numpy as np

from neurosym.lang.domain import Skill
from neurosym.relations import LATERAL

#: Keep a placed object this far inside its support's edge (metres).
EDGE_MARGIN = 0.01
#: A support taller than this may be a container: placements also aim inside it.
CONTAINER_MIN_HEIGHT = 0.04
#: Height above a container's bottom at which an object is released into it.
CONTAINER_RELEASE = 0.015
#: A placement aimed beside a segment keeps its box this far (metres) past the segment's
#: side: more than the 2 cm by which the planner's boxes must show a lateral relation
#: for it to be believed (:data:`neurosym.planner.geometric_successor.LATERAL_MARGIN`).
SIDE_CLEARANCE = 0.03
#: Every SIDE_STRIDE-th aimed placement goes where the goal's lateral literals would hold.
SIDE_STRIDE = 2

#: Where the goal puts an object beside others: per disjunct, (relation, reference) pairs
#: of :data:`neurosym.relations.LATERAL` such as ("left", r) for ``left(object, r)``.
Sides = tuple[tuple[tuple[str, int], ...], ...]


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
    sides: Sides = (),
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

    ``sides`` (:data:`Sides`) are the goal's lateral literals about the
    object: every :data:`SIDE_STRIDE`-th aimed sample (every other one) goes
    where one disjunct's would hold (:func:`side_region`), so that a plan's
    placements show them by a clear margin rather than by chance and a hair.
    They come first among equally roomy placements, as the search keeps them.
    They go only to the ``cells`` placements aim at: a rectangle that holds
    none of them (beyond the near edge of a top seen edge-on, say) is left out.
    """
    n_wide = int(round(k * uniform_fraction))
    half = (hi[target, :2] - lo[target, :2]) / 2.0
    centre = (lo[support, :2] + hi[support, :2]) / 2.0
    s_lo, s_hi = lo[support, :2] + half + EDGE_MARGIN, hi[support, :2] - half - EDGE_MARGIN
    s_lo, s_hi = np.minimum(s_lo, centre), np.maximum(s_hi, centre)
    aimed = _within(s_lo, s_hi, k - n_wide, cells, cell, rng)
    regions = [side_region(lo, hi, target, d, s_lo, s_hi) for d in sides]
    regions = [r for r in regions if r is not None and (cells is None or len(_in(cells, *r)))]
    if regions:
        rows = np.arange(0, len(aimed), SIDE_STRIDE)
        region = rng.integers(0, len(regions), size=len(rows))
        for j, (r_lo, r_hi) in enumerate(regions):
            mine = rows[region == j]
            aimed[mine] = _within(r_lo, r_hi, len(mine), cells, cell, rng)
    xy = np.concatenate([aimed, rng.uniform(lo[support, :2], hi[support, :2], size=(n_wide, 2))])
    z = np.full(k, hi[support, 2])
    if open_top:
        z[:] = lo[support, 2] + CONTAINER_RELEASE
    elif may_contain and hi[support, 2] - lo[support, 2] > CONTAINER_MIN_HEIGHT:
        into = rng.random(k) < 0.5
        z[into] = lo[support, 2] + CONTAINER_RELEASE
    low, high = skill.bounds
    return np.clip(np.column_stack([xy, z]), low, high)


def _in(cells: np.ndarray, r_lo: np.ndarray, r_hi: np.ndarray) -> np.ndarray:
    """The surface cell centres (N, 2) that lie in the rectangle [r_lo, r_hi]."""
    return cells[np.all((cells >= r_lo) & (cells <= r_hi), axis=1)]


def _within(
    r_lo: np.ndarray,
    r_hi: np.ndarray,
    n: int,
    cells: np.ndarray | None,
    cell: float,
    rng: np.random.Generator,
) -> np.ndarray:
    """(n, 2) points in the rectangle [r_lo, r_hi], on the seen surface ``cells`` in it if any."""
    points = rng.uniform(r_lo, r_hi, size=(n, 2))
    if cells is not None:
        fits = _in(cells, r_lo, r_hi)
        if len(fits):
            picks = fits[rng.integers(0, len(fits), size=n)]
            points = np.clip(picks + rng.uniform(-cell / 2, cell / 2, size=(n, 2)), r_lo, r_hi)
    return points


def side_region(
    lo: np.ndarray,
    hi: np.ndarray,
    target: int,
    sides: tuple[tuple[str, int], ...],
    s_lo: np.ndarray,
    s_hi: np.ndarray,
) -> tuple[np.ndarray, np.ndarray] | None:
    """The rectangle of centres in [s_lo, s_hi] where ``target``'s box lies beside each
    reference as ``sides`` says, or None where there is none (or no side is asked).

    ``("left", r)`` as :func:`neurosym.relations.lateral_offsets` defines it, with
    :data:`SIDE_CLEARANCE` to spare: the box's centre that far left of r's left side,
    and its right side that far left of r's centre; across the axis, within r's
    extent and no further from r's centre than the spare distance along it leaves
    (within 45 degrees, inside the relations' 60).
    """
    half = (hi[target, :2] - lo[target, :2]) / 2.0
    r_lo, r_hi = s_lo.copy(), s_hi.copy()
    for relation, ref in sides:
        axis, sign = LATERAL[relation]
        across = 1 - axis
        ref_half = (hi[ref, :2] - lo[ref, :2]) / 2.0
        ref_centre = (lo[ref, :2] + hi[ref, :2]) / 2.0
        along = max(ref_half[axis], half[axis]) + SIDE_CLEARANCE
        if sign < 0:
            r_hi[axis] = min(r_hi[axis], ref_centre[axis] - along)
        else:
            r_lo[axis] = max(r_lo[axis], ref_centre[axis] + along)
        spread = min(ref_half[across], along - SIDE_CLEARANCE)
        r_lo[across] = max(r_lo[across], ref_centre[across] - spread)
        r_hi[across] = min(r_hi[across], ref_centre[across] + spread)
    if not sides or np.any(r_lo > r_hi):
        return None
    return r_lo, r_hi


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
