"""Evaluate a goal's literals on one scene: the engine of ``neurosym check`` and
:mod:`neurosym.testing`.

Grounding is either *geometric* (the definitions of docs/formats.md on the boxes of each
segment's points: exact, but blind to what the camera cannot see) or *model*
(the learned relational classifiers, which is what the planner believes).
Comparing the two on a scene is how a user unit-tests predicates.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from neurosym.errors import NeurosymError
from neurosym.grounding import BELIEF, goal_holds, goal_score, literal_probabilities
from neurosym.lang.domain import Domain
from neurosym.lang.goal import Goal
from neurosym.relations import relation_tensor
from neurosym.scene import Scene

GROUNDINGS = ("geometric", "model")


@dataclass(frozen=True)
class LiteralResult:
    """One row of a check: the atom's value and whether the literal wanted it true.

    ``value`` is the atom's (``on(a, b)``'s), not the literal's: for ``not
    on(a, b)`` a value of 0 passes.
    """

    literal: str
    value: float
    expected: bool
    passed: bool

    @property
    def atom(self) -> str:
        """The literal without its ``not``."""
        return self.literal if self.expected else self.literal.removeprefix("not ")

    def as_json(self) -> dict:
        return {
            "literal": self.literal,
            "atom": self.atom,
            "value": self.value,
            "expected": self.expected,
            "pass": self.passed,
        }


@dataclass(frozen=True)
class Alternative:
    """One disjunct of the goal (an ``or``'s branch): its rows, whether it holds, its score."""

    rows: tuple[int, ...]  # positions in CheckResult.rows
    holds: bool
    score: float


@dataclass(frozen=True)
class CheckResult:
    """Every literal's row, and per alternative whether it holds.

    ``chosen`` is the alternative reported as the goal's: the best-scoring one
    that holds, else the closest (best score, then most literals passing).
    """

    rows: tuple[LiteralResult, ...]
    holds: bool
    score: float
    alternatives: tuple[Alternative, ...] = ()
    chosen: int = 0

    def as_json(self) -> dict:
        """``neurosym check --json``'s object (the command's help describes it)."""
        return {
            "format": "neurosym.check/1",
            "holds": self.holds,
            "score": self.score,
            "literals": [r.as_json() for r in self.rows],
            "alternatives": [
                {
                    "literals": list(a.rows),
                    "holds": a.holds,
                    "score": a.score,
                    "chosen": k == self.chosen,
                }
                for k, a in enumerate(self.alternatives)
            ],
        }


def geometric_probabilities(scene: Scene, domain: Domain) -> tuple[np.ndarray, np.ndarray]:
    """0/1 relation tensor (S, S, R) in the domain's order and movable (S,) from the scene."""
    movable = scene.movable()
    if movable is None:
        raise NeurosymError(
            f"{scene.path}: geometric grounding needs the scene's 'kind' key to know which "
            "segments are movable; add it, or use --grounding model."
        )
    rel = relation_tensor(scene.boxes(), relations=domain.relations)
    return rel.astype(np.float64), movable.astype(np.float64)


def check_goal(
    scene: Scene,
    goal: Goal,
    domain: Domain,
    grounding: str = "geometric",
    model_dir: str | None = None,
) -> CheckResult:
    """Evaluate every literal of ``goal``; the goal holds when some disjunct fully holds."""
    if grounding == "geometric":
        rel, movable = geometric_probabilities(scene, domain)
    elif grounding == "model":
        from neurosym.planner.latent import model_probabilities

        rel, movable = model_probabilities(scene, domain, model_dir)
    else:
        raise NeurosymError(f"unknown grounding {grounding!r}; expected one of {GROUNDINGS}.")
    probs = np.asarray(literal_probabilities(goal, domain, rel, movable), dtype=np.float64)
    rows = []
    for lit, p in zip(goal.literals, probs, strict=True):
        atom = float(p) if lit.positive else 1.0 - float(p)
        rows.append(LiteralResult(lit.text, atom, lit.positive, float(p) >= BELIEF))
    score = float(goal_score(goal, probs))
    holds = bool(goal_holds(goal, probs))
    alternatives = []
    for indices in goal.disjunct_indices:
        alt_score = float(np.prod([probs[i] for i in indices]))
        alt_holds = all(rows[i].passed for i in indices)
        alternatives.append(Alternative(tuple(indices), alt_holds, alt_score))

    def closeness(k: int) -> tuple:
        a = alternatives[k]
        return (a.holds, a.score, sum(rows[i].passed for i in a.rows) / len(a.rows))

    chosen = max(range(len(alternatives)), key=closeness)
    return CheckResult(tuple(rows), holds, score, tuple(alternatives), chosen)


def format_table(result: CheckResult, probabilities: bool) -> str:
    """A plain-text table; ``probabilities`` shows values as numbers, else true/false.

    A ``not`` row shows the atom's value and then the literal's
    (``true → not: false``), so neither reads as the other.  A goal with
    several alternatives gets one block per alternative, the chosen one marked.
    """

    def shown(v: float) -> str:
        return f"{v:.3f}" if probabilities else str(v >= BELIEF).lower()

    def row_text(r: LiteralResult) -> tuple[str, str, str]:
        value = shown(r.value) if r.expected else f"{shown(r.value)} → not: {shown(1 - r.value)}"
        return r.literal, value, "pass" if r.passed else "FAIL"

    alternatives = result.alternatives or (
        Alternative(tuple(range(len(result.rows))), result.holds, result.score),
    )
    table = [row_text(r) for r in result.rows]
    widths = [max(len(t[c]) for t in [("literal", "value", ""), *table]) for c in (0, 1)]

    def line(cells: tuple[str, str, str], indent: str) -> str:
        return f"{indent}{cells[0]:<{widths[0]}}  {cells[1]:<{widths[1]}}  {cells[2]}".rstrip()

    verdict = "goal holds" if result.holds else "goal does not hold"
    if len(alternatives) == 1:
        lines = [line(("literal", "value", "result"), "")]
        lines += [line(t, "") for t in table]
        failed = sum(not r.passed for r in result.rows)
        lines.append(f"{len(result.rows) - failed} passed, {failed} failed: {verdict}")
        return "\n".join(lines)
    lines = [line(("literal", "value", "result"), "  ")]
    for k, alt in enumerate(alternatives):
        passed = sum(result.rows[i].passed for i in alt.rows)
        state = "holds" if alt.holds else f"{passed} of {len(alt.rows)} pass"
        mark = ("  <- chosen" if alt.holds else "  <- closest") if k == result.chosen else ""
        spare = result.holds and k != result.chosen  # another alternative already holds
        lines.append(f"alternative {k + 1} of {len(alternatives)}: {state}{mark}")
        for i in alt.rows:
            cells = table[i]
            if spare and not result.rows[i].passed:
                cells = (cells[0], cells[1], "unmet (not needed)")
            lines.append(line(cells, "  "))
    which = "alternative" if result.holds else "closest: alternative"
    lines.append(f"{verdict} ({which} {result.chosen + 1})")
    return "\n".join(lines)
