"""``neurosym tasks`` and ``neurosym eval``: the planning-success benchmark (docs/benchmark.md).

The simulator and the planner are imported only when one of these runs, so
the other commands start fast.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
from pathlib import Path

from neurosym.cli.engine_args import RunSummary, add_ray_argument, open_engine
from neurosym.errors import NeurosymError
from neurosym.outputs import check_outputs

FAMILIES = ("shelf", "table", "drawer")
#: neurosym.sim.camera.CAMERA_RANGES and neurosym.sim.objects.LIBRARIES, named here so that
#: building the parser imports no simulator (a test keeps them equal).
CAMERAS = ("default", "wide", "train", "heldout")
LIBRARIES = ("classic", "extended")


def _ints(text: str) -> tuple[int, ...]:
    try:
        values = tuple(int(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated integers, got {text!r}"
        ) from None
    if not values:
        raise argparse.ArgumentTypeError("expected at least one plan length")
    return values


def _names(text: str) -> tuple[str, ...]:
    return tuple(v.strip() for v in text.split(",") if v.strip())


def register(sub: argparse._SubParsersAction) -> None:
    t = sub.add_parser(
        "tasks",
        help="make a benchmark task set in the simulator",
        description="Make k-step tasks (scene.npz, goal.g, witness.json, meta.json per task, "
        "tasks.json for the set): a fresh world, k random skills on different objects as a "
        "witness, and a goal of literals they made true; every witness is replayed from the "
        "saved files before the task is kept. The same settings give the same files; "
        "re-running finishes an interrupted set.",
    )
    t.add_argument("--k", type=_ints, default=(1, 2, 3, 4), help="plan lengths, e.g. 1,2,3,4")
    t.add_argument("--n", type=int, default=25, help="tasks per plan length")
    t.add_argument(
        "--env",
        type=_names,
        default=FAMILIES,
        help="comma-separated families (docs/furniture.md), e.g. shelf,table,drawer or "
        "proc_shelf,proc_cabinet,proc_table,proc_desk,proc_boards",
    )
    t.add_argument("--objects", choices=("heldout", "train"), default="heldout")
    t.add_argument(
        "--family",
        choices=("mixed", "one_support"),
        default="mixed",
        help="mixed: any skill and purposeful literal per step; one_support: every step puts "
        "its object on or into the same support",
    )
    t.add_argument(
        "--camera",
        choices=CAMERAS,
        default="default",
        help="camera range the worlds are seen from: default (the original narrow one), wide "
        "(an orbiting head or wrist camera), train (default and wide mixed: the shipped "
        "model's) or heldout (disjoint from train); docs/ARCHITECTURE.md has the numbers",
    )
    t.add_argument(
        "--library",
        choices=LIBRARIES,
        default="classic",
        help="object library: classic (the original objects; default) or extended (adds "
        "random_urdfs meshes, bars, thin plates, tall bottles, small and large cubes)",
    )
    t.add_argument(
        "--noise",
        action=argparse.BooleanOptionalAction,
        default=False,
        help="observe through the realistic sensor model (depth noise, dropped pixels, ragged "
        "masks, cleaned as from-rgbd cleans), in the task's scene and in eval's closed loop; "
        "--no-noise for exact views (default: off)",
    )
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--out", required=True, help="task-set folder")
    t.add_argument("--workers", type=int, default=1, help="processes (one per core)")
    add_ray_argument(t)
    t.add_argument("--quiet", action="store_true", help="no progress bar")
    t.set_defaults(handler=run_tasks)

    e = sub.add_parser(
        "eval",
        help="plan and execute every task of a task set, and report success",
        description="For each task: plan from the first observation, execute in the simulator "
        "(with --closed-loop, replan after every step), and check the goal on full geometry. "
        "One result file per task, so a rerun skips finished tasks; a summary JSON, a PNG "
        "chart and a table are written at the end.",
    )
    e.add_argument("tasks", help="task-set folder made by 'neurosym tasks'")
    e.add_argument("--model", help="model directory, or 'oracle' (default: the shipped model)")
    e.add_argument("--planner", choices=("best-first", "cem", "random"), default="best-first")
    e.add_argument(
        "--memory",
        choices=("on", "off"),
        default=None,
        help="object memory for hidden objects (closed loop only; default: on with "
        "--closed-loop, as in neurosym run: without it a loop stops when a step hides an "
        "object the goal names)",
    )
    e.add_argument("--closed-loop", action="store_true", help="replan after every step")
    e.add_argument("--workers", type=int, default=1, help="processes (one per core)")
    add_ray_argument(e)
    e.add_argument(
        "--time-limit",
        type=float,
        help="seconds per planning call (default: as 'neurosym solve', following the goal)",
    )
    e.add_argument(
        "--max-depth",
        type=int,
        help="steps per plan (default: as 'neurosym solve', following the goal)",
    )
    e.add_argument("--seed", type=int, default=0, help="planner seed")
    e.add_argument(
        "--out",
        help="summary JSON (default: TASKS/results/CONFIG.json); per-task results "
        "go to the folder of the same name without .json, the chart to .png",
    )
    e.add_argument("--quiet", action="store_true", help="no progress bar")
    e.add_argument(
        "--json",
        action="store_true",
        help="print only the summary JSON object (the one written to --out, "
        '"format": "neurosym.bench-summary/1") instead of the table',
    )
    e.set_defaults(handler=run_eval)


def _bar(quiet: bool, desc: str, unit: str):
    from tqdm import tqdm

    def make(total: int, initial: int = 0):
        return tqdm(total=total, initial=initial, desc=desc, unit=unit, disable=quiet)

    return make


def run_tasks(args: argparse.Namespace) -> int:
    from neurosym.bench.tasks import TaskSettings, generate_tasks

    check_outputs([], {}, folders={"--out": args.out})
    settings = TaskSettings(
        args.k,
        args.n,
        args.env,
        args.objects,
        args.seed,
        args.family,
        camera=args.camera,
        library=args.library,
        noise=args.noise,
    )
    with (
        open_engine(args.workers, args.ray) as engine,
        RunSummary(engine, "tasks", args.quiet) as run,
    ):
        bar = run.counting(_bar(args.quiet, "tasks", "task"))
        tasks = generate_tasks(args.out, settings, progress=bar, engine=engine)
    counts = {k: sum(t.k == k for t in tasks.tasks) for k in settings.ks}
    shown = ", ".join(f"{n} with k={k}" for k, n in counts.items())
    print(f"{len(tasks.tasks)} tasks in {tasks.folder} ({shown}); index {tasks.folder}/tasks.json")
    return 0


def machine() -> str:
    """The machine a result was measured on, for the record."""
    return f"{os.cpu_count()} CPU cores ({platform.machine()}), Python {platform.python_version()}"


def eval_command(tasks: Path, config) -> str:
    """The command that reproduces a configuration's results, for the record."""
    parts = ["neurosym eval", str(tasks), "--model", config.model or "(shipped)"]
    parts += ["--planner", config.planner, "--memory", "on" if config.memory else "off"]
    if config.closed_loop:
        parts.append("--closed-loop")
    if config.time_limit is not None:
        parts += ["--time-limit", f"{config.time_limit:g}"]
    if config.max_depth is not None:
        parts += ["--max-depth", str(config.max_depth)]
    parts += ["--seed", str(config.seed)]
    return " ".join(parts)


def run_eval(args: argparse.Namespace) -> int:
    from neurosym.atomic import write_text
    from neurosym.bench.evaluate import EvalConfig, evaluate
    from neurosym.bench.report import format_summary, plot_success, summarize
    from neurosym.bench.tasks import load_tasks

    tasks = load_tasks(args.tasks)
    config = EvalConfig(
        model=args.model,
        planner=args.planner,
        memory=args.closed_loop if args.memory is None else args.memory == "on",
        closed_loop=args.closed_loop,
        time_limit=args.time_limit,
        max_depth=args.max_depth,
        seed=args.seed,
    ).for_tasks(tasks)
    out = Path(args.out) if args.out else tasks.folder / "results" / f"{config.label}.json"
    if out.suffix != ".json":
        raise NeurosymError(f"--out {out}: the summary is JSON; give a path ending in .json.")
    check_outputs(
        [args.tasks],
        {"--out": out, "chart": out.with_suffix(".png")},
        folders={"results": out.with_suffix("")},
    )
    with (
        open_engine(args.workers, args.ray) as engine,
        RunSummary(engine, "tasks", args.quiet, "evaluated") as run,
    ):
        results = evaluate(
            tasks,
            config,
            out.with_suffix(""),
            progress=run.counting(_bar(args.quiet, "eval", "task")),
            engine=engine,
        )
    summary = summarize(config.label, results)
    record = {
        "format": "neurosym.bench-summary/1",
        **summary.as_json(),
        "tasks": str(tasks.folder),
        "task_settings": tasks.settings.as_json(),
        "results": str(out.with_suffix("")),
        "command": eval_command(tasks.folder, config),
        "machine": machine(),
        "date": datetime.date.today().isoformat(),
    }
    write_text(out, json.dumps(record, indent=1) + "\n")
    plot_success([summary], out.with_suffix(".png"), title=str(tasks.folder))
    if args.json:
        print(json.dumps(record, indent=1))
        return 0
    print(format_summary(summary))
    print(f"summary {out}, chart {out.with_suffix('.png')}")
    return 0
