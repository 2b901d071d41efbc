"""Planning success by plan length (the paper's Table I) for every configuration, on one task set.

Makes one task set (``neurosym tasks``) and evaluates on it, open loop:
eRDTransformer vs eRD-GNN vs the geometric oracle successor, each with
best-first search, greedy CEM and random shooting; then eRDTransformer +
best-first closed loop with the object memory on the same tasks, and object memory
on vs off on occlusion tasks (``neurosym.bench.occlusion``: goals that name an object the
camera has lost).  The eRD-GNN baseline is benchmarks/models/gnn_diverse (trained on
the default model's data, ``make model-gnn``); a configuration whose model directory
is missing is skipped with a note.
Writes the tables into the "## Planning success" section of
benchmarks/RESULTS.md (replacing that section only) with the
command, seed, machine and date, and the chart next to it.  Tasks and
per-task results live under ``--out``, so a rerun resumes.

    .venv/bin/python benchmarks/planning.py [--k 1,2,3,4] [--n 25] [--seed 2] [--erdt DIR]
        [--gnn DIR] [--successors erdt,gnn,oracle] [--planners best-first,cem,random]
        [--memory-tasks 60] [--workers 2]

The default seed, 2, names a task set no planner setting was tuned on (seeds
0 and 1 were used while developing the planner, see RESULTS.md).
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

from neurosym.bench.evaluate import EvalConfig, evaluate
from neurosym.bench.occlusion import (
    evaluate_memory,
    memory_conditions,
    occlusion_tasks,
    results_table,
)
from neurosym.bench.report import (
    Summary,
    detail_table,
    plot_success,
    success_table,
    summarize,
    verdict_table,
)
from neurosym.bench.tasks import TaskSettings, generate_tasks
from neurosym.closed_loop import LoopConfig
from neurosym.errors import NeurosymError
from neurosym.lang.domain import default_domain
from neurosym.model.checkpoint import read_checkpoint_config
from neurosym.planner.budget import resolve_budget
from neurosym.planner.registry import make_successor
from neurosym.planner.search import SearchConfig
from neurosym.resources import default_model_dir

HERE = Path(__file__).resolve().parent
SECTION = "## Planning success"
SUCCESSORS = {"erdt": "eRDTransformer", "gnn": "eRD-GNN", "oracle": "oracle"}
PLANNERS = ("best-first", "cem", "random")
#: Seconds a task costs beyond planning (loading, executing the plan in physics), for the bound.
TASK_OVERHEAD = 2.0


@dataclass(frozen=True)
class Run:
    """One configuration of the comparison: a name for the table and what to evaluate."""

    name: str
    key: str
    config: EvalConfig


def model_problem(path: Path, arch: str) -> str | None:
    """Why ``path`` cannot serve as the ``arch`` successor, or None if it can."""
    config = path / "config.json"
    if not config.is_file():
        return f"no model at {path} (no config.json)"
    try:
        found = read_checkpoint_config(path)[0].arch
    except NeurosymError as exc:
        return str(exc)
    if found != arch:
        return f"{path} is an {found!r} model, not {arch!r}"
    return None


def plan_runs(args: argparse.Namespace) -> tuple[list[Run], list[str]]:
    """The configurations to evaluate, and a note for each one skipped."""
    runs, notes = [], []
    for successor in args.successors:
        model = "oracle"
        if successor != "oracle":
            given = args.erdt if successor == "erdt" else args.gnn
            problem = model_problem(Path(given), successor)
            if problem:
                notes.append(f"{SUCCESSORS[successor]}: skipped, {problem}.")
                continue
            model = str(given)
        for planner in args.planners:
            config = EvalConfig(model=model, planner=planner, time_limit=args.time_limit)
            runs.append(
                Run(f"{SUCCESSORS[successor]} + {planner}", f"{successor}.{planner}", config)
            )
            if successor == "erdt" and planner == "best-first" and args.closed_loop:
                closed = replace(config, closed_loop=True, memory=True)
                label = "eRDTransformer + best-first, closed loop with memory"
                runs.append(Run(label, "erdt.closed-memory", closed))
    return runs, notes


def memory_rows(args: argparse.Namespace) -> tuple[str, float]:
    """Object memory on vs off on occlusion tasks, as a Markdown table, and its seconds."""
    start = time.perf_counter()
    domain = default_domain()
    families = tuple(args.env.split(","))
    tasks = occlusion_tasks(args.memory_tasks, args.memory_seed, args.objects, families, domain)
    successor = make_successor(str(args.erdt), domain)
    base = LoopConfig(max_steps=4, time_limit=60.0, search=SearchConfig(time_limit=5.0))
    results = evaluate_memory(tasks, successor, domain, memory_conditions(base))
    return results_table(results), time.perf_counter() - start


def machine() -> str:
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return (
        f"{os.cpu_count()} CPU cores ({platform.machine()}), Python {platform.python_version()}; "
        f"load average {load:.1f} when the run started"
    )


def section(
    summaries: list[Summary],
    notes: list[str],
    command: str,
    settings: TaskSettings,
    timing: str,
    chart: str,
    memory: tuple[str, float] | None,
    args: argparse.Namespace,
) -> str:
    envs = ", ".join(settings.envs)
    lines = [
        SECTION,
        "",
        "The paper's Table I: share of tasks whose goal holds on the world's full geometry after",
        "the plan, made from the first partial-view observation, was executed open loop in",
        "physics (closed loop, replanning after every step, where the row says so;",
        "docs/benchmark.md). Cells: success rate [95 % Wilson interval]. Tasks need k steps:",
        "k random purposeful skills on k different objects achieved the goal first.",
        "",
        f"- command: `{command}`",
        f"- task set: k = {', '.join(map(str, settings.ks))}; {settings.n} tasks per k, "
        f"environments {envs} (taking turns), {settings.split} objects, seed {settings.seed}",
        f"- machine: {machine()}",
        f"- date: {datetime.date.today().isoformat()}; {timing}",
        "",
        success_table(summaries),
        "",
        "By environment, planning cost and failures (no plan: the planner gave up; skill",
        "failed: a step failed in physics; goal failed: every step ran but a literal did not",
        "hold; error: the planner raised, a bug):",
        "",
        detail_table(summaries),
        "",
        "Both directions of the planner's verdict, open loop: plans reported found that reach",
        "the goal, and (of all tasks) \"no plan\" whose best partial plan reached it anyway:",
        "",
        verdict_table(summaries),
        "",
    ]
    lines += [f"- {note}" for note in notes]
    if notes:
        lines.append("")
    lines += [f"![planning success by plan length]({chart})", ""]
    if memory is not None:
        table, seconds = memory
        lines += [
            "Object memory on vs off (`neurosym.bench.occlusion`): a world with the same objects",
            "and environments, a 2-3 step witness in which a push or place hides an object, then",
            "a goal naming the hidden object; eRDTransformer + best-first, closed loop (at most",
            "4 steps), run three times per task: with the memory, with a memory that keeps lost",
            f"objects where last seen, and without memory; world seeds from {args.memory_seed}",
            f"({seconds / 60:.1f} min):",
            "",
            table,
            "",
        ]
    return "\n".join(lines)


def replace_section(path: Path, text: str, heading: str = SECTION) -> None:
    """Put ``text`` in place of the file's ``heading`` section (or append it)."""
    old = path.read_text(encoding="utf-8") if path.exists() else "# Benchmark results\n"
    lines = old.splitlines(keepends=True)
    start = next((i for i, ln in enumerate(lines) if ln.rstrip() == heading), None)
    if start is None:
        new = old.rstrip("\n") + "\n\n" + text
    else:
        end = next(
            (i for i in range(start + 1, len(lines)) if lines[i].startswith("## ")), len(lines)
        )
        rest = "".join(lines[end:])
        new = "".join(lines[:start]) + text + ("\n" + rest if rest else "")
    path.write_text(new, encoding="utf-8")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--k", type=lambda s: tuple(int(v) for v in s.split(",")), default=(1, 2, 3, 4))
    ap.add_argument("--n", type=int, default=25, help="tasks per plan length")
    ap.add_argument("--env", default="shelf,table,drawer")
    ap.add_argument("--objects", choices=("heldout", "train"), default="heldout")
    ap.add_argument("--seed", type=int, default=2, help="task set (and occlusion worlds) seed")
    ap.add_argument("--erdt", type=Path, default=default_model_dir(), help="eRDTransformer dir")
    ap.add_argument(
        "--gnn", type=Path, default=HERE / "models/gnn_diverse", help="eRD-GNN model dir"
    )
    ap.add_argument("--successors", type=lambda s: s.split(","), default=list(SUCCESSORS))
    ap.add_argument("--planners", type=lambda s: s.split(","), default=list(PLANNERS))
    ap.add_argument(
        "--time-limit", type=float, help="seconds per plan (default: the planner's, per goal)"
    )
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--no-closed-loop", dest="closed_loop", action="store_false",
                    help="skip eRDTransformer + best-first closed loop")
    ap.add_argument("--memory-tasks", type=int, default=60, help="occlusion tasks (0: skip)")
    ap.add_argument("--memory-seed", type=int, default=1000, help="first occlusion world seed")
    ap.add_argument("--out", type=Path, default=Path("runs/bench-planning"))
    ap.add_argument("--results", type=Path, default=HERE / "RESULTS.md")
    ap.add_argument("--quiet", action="store_true", help="no progress bars")
    args = ap.parse_args()
    bad = [s for s in args.successors if s not in SUCCESSORS]
    bad += [p for p in args.planners if p not in PLANNERS]
    if bad:
        sys.exit(f"unknown successor or planner {bad}; expected {list(SUCCESSORS)} / {PLANNERS}")

    start = time.perf_counter()
    runs, notes = plan_runs(args)
    for note in notes:
        print(note)
    if not runs:
        sys.exit("nothing to run: every configuration was skipped")
    n = args.n
    settings = TaskSettings(args.k, n, tuple(args.env.split(",")), args.objects, args.seed)
    limit = args.time_limit or resolve_budget(None, None, None, max(settings.ks)).seconds
    bound = len(runs) * len(settings.slots()) * (limit + TASK_OVERHEAD) / args.workers
    print(
        f"{len(runs)} configurations x {len(settings.slots())} tasks; at most about "
        f"{bound / 60:.0f} min if every plan used its {limit:g} s limit"
    )
    from tqdm import tqdm

    name = "tasks_k{}_n{}_{}_{}_s{}".format(
        "".join(map(str, settings.ks)), n, "-".join(settings.envs), settings.split, settings.seed
    )
    folder = args.out / name

    def progress(total: int, initial: int):
        return tqdm(total=total, initial=initial, desc="tasks", disable=args.quiet)

    tasks = generate_tasks(folder, settings, progress=progress)
    made = time.perf_counter()
    summaries, task_seconds = [], 0.0
    for run in runs:

        def make_bar(total: int, initial: int, desc: str = run.name):
            return tqdm(total=total, initial=initial, desc=desc, disable=args.quiet)

        results = evaluate(
            tasks, run.config, folder / "results" / run.key, args.workers, progress=make_bar
        )
        summaries.append(summarize(run.name, results))
        task_seconds += sum(r.seconds for r in results)
        print(f"{run.name}: {summaries[-1].overall.cell()}", flush=True)
    command = ".venv/bin/python benchmarks/planning.py " + " ".join(sys.argv[1:])
    chart = args.results.with_name("planning_success.png")
    plot_success(summaries, chart, title=f"{settings.split} objects, seed {settings.seed}")
    memory = None
    if args.memory_tasks > 0 and not model_problem(args.erdt, "erdt"):
        memory = memory_rows(args)
        print(memory[0], flush=True)
    timing = (
        f"this invocation {(time.perf_counter() - start) / 60:.1f} min wall-clock (task set "
        f"{(made - start) / 60:.1f} min, {args.workers} workers); the evaluations took "
        f"{task_seconds / 60:.1f} min of task time in all (per-task seconds summed, including "
        "results reused from an earlier run)"
    )
    text = section(summaries, notes, command.strip(), settings, timing, chart.name, memory, args)
    replace_section(args.results, text)
    print(text)


if __name__ == "__main__":
    main()
