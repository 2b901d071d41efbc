"""What a program gains by keeping a ``neurosym.Planner``: cold versus warm solves.

A ``neurosym solve`` process imports torch and loads the model before it
searches; a Python program that keeps one :class:`neurosym.Planner` pays that
once.  This times, in one run on one example: the whole command in a fresh
process, the Planner's construction, its first solve, and the median of the
warm solves after it (the issue's budget for a warm solve on examples/shelf:
0.2 s wall).

    .venv/bin/python benchmarks/api_solve.py [--example shelf] [--model oracle] [--repeats 10]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def fresh_process(scene: Path, goal: Path, model: str | None) -> float:
    """Seconds of wall clock for ``neurosym solve`` in a new interpreter."""
    cmd = [sys.executable, "-m", "neurosym", "solve", str(scene), str(goal)]
    if model:
        cmd += ["--model", model]
    start = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    return time.perf_counter() - start


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--example", default="shelf", help="a folder of examples/")
    ap.add_argument("--model", help="model directory or 'oracle' (default: the shipped model)")
    ap.add_argument("--repeats", type=int, default=10, help="warm solves to time")
    args = ap.parse_args()
    scene = ROOT / "examples" / args.example / "scene.npz"
    goal = ROOT / "examples" / args.example / "goal.g"

    cold_process = fresh_process(scene, goal, args.model)

    start = time.perf_counter()
    import neurosym

    planner = neurosym.Planner(model=args.model)
    construct = time.perf_counter() - start
    start = time.perf_counter()
    first = planner.solve(scene, goal)
    first_solve = time.perf_counter() - start
    warm = []
    for _ in range(args.repeats):
        start = time.perf_counter()
        plan = planner.solve(scene, goal)
        warm.append(time.perf_counter() - start)
        if plan.steps != first.steps:  # same seed, same plan: else the timing lies
            raise SystemExit("a warm solve returned another plan than the first")
    median = statistics.median(warm)

    print(f"example {args.example}, model {planner.successor.name}, plan found: {first.found}")
    print(f"cold: neurosym solve in a fresh process   {cold_process:6.3f} s")
    print(f"      Planner(...) construction           {construct:6.3f} s")
    print(f"      first Planner.solve                 {first_solve:6.3f} s")
    print(f"warm: Planner.solve, median of {args.repeats:<3d}       {median:6.3f} s "
          f"(min {min(warm):.3f}, max {max(warm):.3f})")
    print(f"fresh process / warm solve: {cold_process / median:.1f}x; "
          f"warm within 0.2 s: {'yes' if median <= 0.2 else 'NO'}")


if __name__ == "__main__":
    main()
