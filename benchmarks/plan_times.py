"""Planning time per task of a task set, by plan length: `neurosym solve` without the simulator.

Times `neurosym.api.Planner.solve` (the shipped model unless --model, default flags,
one torch thread as the CLI uses) on every task of a `neurosym tasks` folder, after one
warm-up solve, and prints the median and 90th percentile per k and over all tasks with
the machine's load.  Run it from another checkout's root to compare code versions on
the same tasks in the same minute.

    .venv/bin/python benchmarks/plan_times.py TASKS [--model DIR]
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

from neurosym.api import Planner
from neurosym.bench.tasks import load_tasks


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("tasks", type=Path)
    ap.add_argument("--model", default=None, help="model directory (default: the shipped one)")
    args = ap.parse_args()
    tasks = load_tasks(args.tasks).tasks
    planner = Planner(model=args.model)
    planner.solve(tasks[0].scene_path, tasks[0].goal_path)  # warm-up: torch's first call
    seconds: dict[int, list[float]] = {}
    found = 0
    for task in tasks:
        start = time.perf_counter()
        plan = planner.solve(task.scene_path, task.goal_path)
        seconds.setdefault(task.k, []).append(time.perf_counter() - start)
        found += plan.found
    load = os.getloadavg()
    print(f"{os.cpu_count()} cores, load average {load[0]:.2f}; {found}/{len(tasks)} found")
    every = [s for k in sorted(seconds) for s in seconds[k]]
    for label, values in [*((f"k = {k}", seconds[k]) for k in sorted(seconds)), ("all", every)]:
        v = np.array(values)
        print(f"{label:>6}: median {np.median(v):.3f} s, p90 {np.percentile(v, 90):.3f} s")


if __name__ == "__main__":
    main()
