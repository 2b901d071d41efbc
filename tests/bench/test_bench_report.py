"""Benchmark summaries: both directions of the planner's verdict, per plan length."""

from __future__ import annotations

from neurosym.bench.evaluate import TaskResult
from neurosym.bench.report import summarize, verdict_table


def result(k: int, found: bool, success: bool, partial: bool | None = None) -> TaskResult:
    category = "success" if success else ("goal_failed" if found else "no_plan")
    return TaskResult(
        f"t{k}{found}{success}{partial}", k, "shelf", "f", {}, found, success, category,
        planning_seconds=0.1 * k, partial_success=partial,
    )  # fmt: skip


def test_found_plans_and_false_no_plans_are_counted_per_plan_length():
    results = [
        result(1, True, True),
        result(1, True, False),
        result(1, False, False, partial=True),  # "no plan", yet the partial plan worked
        result(1, False, False, partial=False),
        result(2, True, True),
    ]
    s = summarize("erdt", results)
    assert (s.found_by_k[1].successes, s.found_by_k[1].n) == (1, 2)
    assert (s.false_no_plan_by_k[1].successes, s.false_no_plan_by_k[1].n) == (1, 4)
    assert (s.false_no_plan_by_k[2].successes, s.false_no_plan_by_k[2].n) == (0, 1)
    table = verdict_table([s])
    assert "found 1/2 reached (0.50); false no plan 1/4" in table
    assert s.as_json()["false_no_plan_by_k"]["1"]["successes"] == 1
