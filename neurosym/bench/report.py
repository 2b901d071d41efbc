"""Benchmark results as numbers, tables and a bar chart.

Task sets are small (tens of tasks per plan length), so a success rate is
reported with its 95 % Wilson score interval, which stays inside [0, 1] and
is honest at 0 % and 100 %, where the normal approximation claims no
uncertainty at all.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from neurosym.atomic import atomic_output
from neurosym.bench.evaluate import CATEGORIES, TaskResult

#: Normal quantile of a two-sided 95 % interval.
Z95 = 1.959964


def wilson(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion; (0, 1) when there are no trials."""
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    # At 0 % and 100 % the interval touches the bound exactly, not to within rounding.
    lo = 0.0 if successes == 0 else max(0.0, centre - half)
    hi = 1.0 if successes == n else min(1.0, centre + half)
    return lo, hi


@dataclass(frozen=True)
class Rate:
    successes: int
    n: int

    @property
    def rate(self) -> float:
        return self.successes / self.n if self.n else float("nan")

    @property
    def interval(self) -> tuple[float, float]:
        return wilson(self.successes, self.n)

    def as_json(self) -> dict:
        lo, hi = self.interval
        return {
            "successes": self.successes,
            "n": self.n,
            "rate": round(self.rate, 4) if self.n else None,
            "ci95": [round(lo, 4), round(hi, 4)],
        }

    def cell(self) -> str:
        """``0.90 [0.70, 0.97]`` for a table, ``–`` when there were no tasks."""
        if not self.n:
            return "–"
        lo, hi = self.interval
        return f"{self.rate:.2f} [{lo:.2f}, {hi:.2f}]"


def success_rate(results: list[TaskResult]) -> Rate:
    """Of ``results``, those that reached the goal in physics."""
    return Rate(sum(r.success for r in results), len(results))


def _percentile(values: list[float], q: float) -> float | None:
    return round(float(np.percentile(values, q)), 4) if values else None


@dataclass(frozen=True)
class Summary:
    """The numbers of one configuration on one task set."""

    label: str
    config: dict
    overall: Rate
    by_k: dict[int, Rate]
    by_env: dict[str, Rate]
    planning_median: float | None
    planning_p90: float | None
    evaluations_median: float | None
    evaluations_mean: float | None
    categories: dict[str, int]
    failed_predicates: dict[str, int]
    skill_failures: int
    errors: dict[str, str]
    found_by_k: dict[int, Rate]
    false_no_plan_by_k: dict[int, Rate]
    planning_median_by_k: dict[int, float | None]

    def as_json(self) -> dict:
        return {
            "label": self.label,
            "config": self.config,
            "overall": self.overall.as_json(),
            "by_k": {str(k): r.as_json() for k, r in self.by_k.items()},
            "by_env": {e: r.as_json() for e, r in self.by_env.items()},
            "planning_seconds": {"median": self.planning_median, "p90": self.planning_p90},
            "successor_evaluations": {
                "median": self.evaluations_median,
                "mean": self.evaluations_mean,
            },
            "categories": self.categories,
            "failed_predicates": self.failed_predicates,
            "skill_failures": self.skill_failures,
            "errors": self.errors,
            "found_plans_succeed_by_k": {str(k): r.as_json() for k, r in self.found_by_k.items()},
            "false_no_plan_by_k": {str(k): r.as_json() for k, r in self.false_no_plan_by_k.items()},
            "planning_median_by_k": {str(k): v for k, v in self.planning_median_by_k.items()},
        }


def summarize(label: str, results: list[TaskResult]) -> Summary:
    """Success by plan length and environment, planning cost and what went wrong."""
    ks = sorted({r.k for r in results})
    envs = sorted({r.env for r in results})
    seconds = [r.planning_seconds for r in results]
    evals = [r.successor_evaluations / max(r.plans, 1) for r in results]
    categories = Counter(r.category for r in results)
    predicates = Counter(lit.split("(", 1)[0] for r in results for lit in r.failed_literals)
    return Summary(
        label=label,
        config=results[0].config if results else {},
        overall=success_rate(results),
        by_k={k: success_rate([r for r in results if r.k == k]) for k in ks},
        by_env={e: success_rate([r for r in results if r.env == e]) for e in envs},
        planning_median=_percentile(seconds, 50),
        planning_p90=_percentile(seconds, 90),
        evaluations_median=_percentile(evals, 50),
        evaluations_mean=round(float(np.mean(evals)), 1) if evals else None,
        categories={c: categories.get(c, 0) for c in CATEGORIES},
        failed_predicates=dict(sorted(predicates.items())),
        skill_failures=sum(len(r.skill_failures) for r in results),
        errors={r.id: r.error for r in results if r.category == "error"},
        found_by_k={k: success_rate([r for r in results if r.k == k and r.found]) for k in ks},
        false_no_plan_by_k={k: false_no_plan([r for r in results if r.k == k]) for k in ks},
        planning_median_by_k={
            k: _percentile([r.planning_seconds for r in results if r.k == k], 50) for k in ks
        },
    )


def false_no_plan(results: list[TaskResult]) -> Rate:
    """Of all tasks, those reported "no plan" whose best partial plan reached the goal."""
    return Rate(sum(bool(r.partial_success) for r in results if not r.found), len(results))


def verdict_table(summaries: list[Summary]) -> str:
    """Markdown: per plan length, both directions of the planner's verdict and plan time.

    "found, reached" is how often a plan reported found reaches the goal in
    physics; "false no plan" how often, of all tasks, the planner said "no plan"
    while its best partial plan would have reached the goal.
    """
    ks = sorted({k for s in summaries for k in s.by_k})
    head = "| configuration | " + " | ".join(f"k = {k}" for k in ks) + " |"
    lines = [head, "|---" * (len(ks) + 1) + "|"]
    for s in summaries:
        cells = []
        for k in ks:
            found, false, t = s.found_by_k.get(k), s.false_no_plan_by_k.get(k), None
            t = s.planning_median_by_k.get(k)
            if found is None:
                cells.append("–")
                continue
            rate = f"{found.rate:.2f}" if found.n else "–"
            timing = f"{t:.2f} s" if t is not None else "–"
            cells.append(
                f"found {found.successes}/{found.n} reached ({rate}); false no plan "
                f"{false.successes}/{false.n}; median {timing}"
            )
        lines.append(f"| {s.label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def success_table(summaries: list[Summary]) -> str:
    """Markdown: one row per configuration, success [95 % CI] per plan length, as Table I."""
    ks = sorted({k for s in summaries for k in s.by_k})
    head = ["configuration", *[f"{k} step{'s' if k > 1 else ''}" for k in ks], "all"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for s in summaries:
        cells = [s.by_k.get(k, Rate(0, 0)).cell() for k in ks]
        lines.append(f"| {s.label} | " + " | ".join([*cells, s.overall.cell()]) + " |")
    return "\n".join(lines)


def detail_table(summaries: list[Summary]) -> str:
    """Markdown: per configuration, success by environment, planning cost, failure categories."""
    envs = sorted({e for s in summaries for e in s.by_env})
    failures = [c for c in CATEGORIES if c != "success"]
    head = [
        "configuration",
        *envs,
        "planning s / task (median / p90)",
        "successor evals / plan (median)",
        *[c.replace("_", " ") for c in failures],
    ]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for s in summaries:
        timing = f"{_num(s.planning_median)} / {_num(s.planning_p90)}"
        cells = [
            *[s.by_env.get(e, Rate(0, 0)).cell() for e in envs],
            timing,
            _num(s.evaluations_median, 0),
            *[str(s.categories.get(c, 0)) for c in failures],
        ]
        lines.append(f"| {s.label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _num(v: float | None, digits: int = 2) -> str:
    return "–" if v is None else f"{v:.{digits}f}"


def format_summary(s: Summary) -> str:
    """The terminal report of ``neurosym eval``."""
    out = [f"{s.label}: {s.overall.successes}/{s.overall.n} tasks solved ({s.overall.cell()})"]
    for k, r in s.by_k.items():
        out.append(f"  k={k:<2} {r.successes:>3}/{r.n:<3} {r.cell()}")
    for e, r in s.by_env.items():
        out.append(f"  {e:<6} {r.successes:>3}/{r.n:<3} {r.cell()}")
    out.append(
        f"  planning time per task: median {_num(s.planning_median)} s, "
        f"p90 {_num(s.planning_p90)} s; successor evaluations per plan: "
        f"median {_num(s.evaluations_median, 0)}"
    )
    fails = ", ".join(f"{c.replace('_', ' ')} {n}" for c, n in s.categories.items() if n)
    out.append(f"  outcomes: {fails or 'none'}")
    if s.failed_predicates:
        preds = ", ".join(f"{p} {n}" for p, n in s.failed_predicates.items())
        out.append(f"  literals failing in physics, by predicate: {preds}")
    if s.skill_failures:
        out.append(f"  skills that failed in physics: {s.skill_failures}")
    for task_id, error in list(s.errors.items())[:3]:
        out.append(f"  ERROR (a bug in the planner or successor) on {task_id}: {error}")
    if len(s.errors) > 3:
        out.append(f"  ... and {len(s.errors) - 3} more errors (see the per-task results)")
    return "\n".join(out)


def plot_success(summaries: list[Summary], path: str | Path, title: str = "") -> None:
    """Bar chart: one group per configuration, one bar per plan length, Wilson error bars."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ks = sorted({k for s in summaries for k in s.by_k})
    width = 0.8 / max(len(ks), 1)
    fig, ax = plt.subplots(figsize=(max(4.0, 1.6 * len(summaries) + 1.5), 3.6))
    x = np.arange(len(summaries))
    for j, k in enumerate(ks):
        rates = [s.by_k.get(k, Rate(0, 0)) for s in summaries]
        heights = [r.rate if r.n else 0.0 for r in rates]
        pairs = list(zip(heights, rates, strict=True))
        lows = [max(0.0, h - r.interval[0]) if r.n else 0.0 for h, r in pairs]
        highs = [max(0.0, r.interval[1] - h) if r.n else 0.0 for h, r in pairs]
        ax.bar(
            x + (j - (len(ks) - 1) / 2) * width,
            heights,
            width,
            yerr=[lows, highs],
            capsize=2,
            label=f"{k} step{'s' if k > 1 else ''}",
        )
    ax.set_xticks(x, [s.label for s in summaries], rotation=20, ha="right", fontsize=8)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("planning success (95 % CI)")
    if title:
        ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7, ncol=len(ks), loc="upper center", bbox_to_anchor=(0.5, -0.35))
    fig.tight_layout()
    with atomic_output(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)
