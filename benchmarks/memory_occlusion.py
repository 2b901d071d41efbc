"""Planning with objects out of view: success with the object memory and without it.

Builds occlusion tasks in the simulator (neurosym.bench.occlusion): a world with
held-out objects, a 2-3 step witness in which an occluding push or place hides
an object, and a goal naming the hidden object (on / inside a support, or left
/ right of another object). Each task then runs the closed loop (replanning
when the new view needs it, as by default) three times in the same run: with
the memory, with a memory that keeps lost objects where they were last seen,
and without memory (a lost object is dropped). Success is judged on the world's full geometry.

    .venv/bin/python benchmarks/memory_occlusion.py [--tasks 60] [--seed 0] [--model oracle|DIR]
        [--replan needed|each]
"""

from __future__ import annotations

import argparse
import time

from neurosym.bench.evaluate import TaskResult
from neurosym.bench.occlusion import (
    FAMILIES,
    OcclusionTask,
    evaluate_memory,
    memory_conditions,
    occlusion_tasks,
    results_table,
)
from neurosym.closed_loop import REPLAN_MODES, LoopConfig
from neurosym.lang.domain import default_domain
from neurosym.planner.registry import make_successor
from neurosym.planner.search import SearchConfig
from neurosym.planner.threads import use_planning_threads


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", type=int, default=60, help="occlusion tasks to build")
    ap.add_argument("--seed", type=int, default=0, help="first world seed")
    ap.add_argument("--split", default="heldout", choices=("train", "heldout"))
    ap.add_argument("--families", default=",".join(FAMILIES), help="comma-separated families")
    ap.add_argument("--model", default="oracle", help="'oracle' or a model directory")
    ap.add_argument("--max-steps", type=int, default=4, help="closed-loop steps per task")
    ap.add_argument("--plan-time", type=float, default=5.0, help="seconds per planning call")
    ap.add_argument("--replan", choices=REPLAN_MODES, default=LoopConfig.replan)
    ap.add_argument("--verbose", action="store_true", help="print every task's outcome")
    args = ap.parse_args()

    domain = default_domain()
    start = time.perf_counter()
    families = tuple(f for f in args.families.split(",") if f)
    tasks = occlusion_tasks(args.tasks, args.seed, args.split, families, domain)
    built = time.perf_counter() - start
    print(f"{len(tasks)} tasks ({args.split} objects, {', '.join(families)}) in {built:.1f} s")
    use_planning_threads()
    successor = make_successor(args.model, domain)
    base = LoopConfig(
        max_steps=args.max_steps,
        time_limit=60.0,
        replan=args.replan,
        search=SearchConfig(time_limit=args.plan_time),
    )

    def progress(t: OcclusionTask, r: TaskResult) -> None:
        if args.verbose:
            print(
                f"  {t.family}/{t.world_seed} {t.goal:<40} {r.config['condition']:<18} "
                f"{'ok' if r.success else 'FAIL'} after {r.steps_executed} step(s): {r.reason}"
            )

    results = evaluate_memory(tasks, successor, domain, memory_conditions(base), progress)
    replan = f"replan {base.replan}, at most {args.max_steps} steps per task"
    print(f"successor {successor.name}, {replan}")
    print(results_table(results))
    print(f"total {time.perf_counter() - start:.1f} s")


if __name__ == "__main__":
    main()
