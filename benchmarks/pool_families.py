"""The new task families pooled over several fresh seeds: each verdict with more tasks behind it.

One run of ``benchmarks/planning_families.py`` has 10 tasks per plan length, so
one failed plan puts a row at 0.90 and a target of 0.95 cannot be told from
chance.  This reads the result files of several such runs (each seed made
once and run once, perhaps by different checkouts) and reports, per family
and k, both directions of the planner's verdict on all of them together, and
the found plans that reached the goal for k <= 4 and k >= 5 with their 95 %
Wilson intervals.  It runs nothing.

    .venv/bin/python benchmarks/pool_families.py RUNS [RUNS ...]

RUNS is a folder ``planning_families.py --out`` wrote (``FAMILY_nN_sSEED/results/CONFIG/``).
"""

from __future__ import annotations

import argparse
import sys
from collections import defaultdict
from pathlib import Path

from neurosym.bench.evaluate import TaskResult
from neurosym.bench.report import (
    false_no_plan,
    success_rate,
    success_table,
    summarize,
    verdict_table,
)
from neurosym.errors import NeurosymError
from neurosym.jsonfile import read_json


def read_runs(folders: list[Path]) -> dict[tuple[str, str], list[TaskResult]]:
    """Results per (family, configuration), every seed's together."""
    pooled: dict[tuple[str, str], list[TaskResult]] = defaultdict(list)
    for folder in folders:
        runs = sorted(folder.glob("*_n*_s*/results/*/task_*.json"))
        if not runs:
            raise NeurosymError(
                f"{folder}: no results of benchmarks/planning_families.py "
                "(FAMILY_nN_sSEED/results/CONFIG/task_*.json) are here."
            )
        for path in runs:
            family = path.parents[2].name.rsplit("_n", 1)[0]
            config = path.parent.name.replace("_", " ")
            result = TaskResult.from_json(read_json(path, "benchmark result"), str(path))
            pooled[(family, config)].append(result)
    return pooled


def seeds_of(folders: list[Path]) -> list[str]:
    names = {p.name.rsplit("_s", 1)[-1] for f in folders for p in f.glob("*_n*_s*")}
    return sorted(names, key=int)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path, help="planning_families.py --out folders")
    args = ap.parse_args()
    pooled = read_runs(args.runs)
    print(f"seeds {', '.join(seeds_of(args.runs))}\n")
    for family in sorted({f for f, _ in pooled}):
        configs = sorted((c for f, c in pooled if f == family), key=lambda c: c != "open loop")
        summaries = [summarize(f"{family}, {c}", pooled[(family, c)]) for c in configs]
        print(f"### {family.replace('_', ' ')}\n\n{success_table(summaries)}\n")
        print(f"{verdict_table(summaries)}\n")
    open_loop = [r for (_, c), rs in pooled.items() if c == "open loop" for r in rs]
    for name, keep in (("k <= 4", lambda k: k <= 4), ("k >= 5", lambda k: k >= 5)):
        rows = [r for r in open_loop if keep(r.k)]
        if not rows:
            continue
        found = success_rate([r for r in rows if r.found])
        false = false_no_plan(rows)
        print(
            f"open loop, {name}: found plans that reached the goal {found.cell()} "
            f"({found.successes}/{found.n}); false no plan {false.successes}/{false.n} "
            f"({false.rate:.1%})"
        )


if __name__ == "__main__":
    try:
        main()
    except NeurosymError as exc:
        print(f"pool_families.py: {exc}", file=sys.stderr)
        sys.exit(2)
