"""``neurosym solve``: plan for a goal on a scene; ``neurosym tree``: read a search tree."""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys
import time
from pathlib import Path

from neurosym.api import Planner, Solution
from neurosym.atomic import write_text
from neurosym.closed_loop import movability, require_seen
from neurosym.errors import NeurosymError
from neurosym.jsonfile import read_json
from neurosym.lang.domain import Domain, default_domain, load_domain
from neurosym.lang.goal import Goal, load_goal
from neurosym.memory import (
    ObjectMemory,
    load_memory,
    observed_only,
    predicted_motion,
    save_memory,
)
from neurosym.outputs import check_outputs
from neurosym.plan import Plan, PlanStep, load_plan, plan_file, save_plan
from neurosym.planner.budget import (
    DEPTH_SLACK,
    MIN_DEPTH,
    MIN_NODES,
    MIN_SECONDS,
    NODES_PER_STEP,
    SECONDS_PER_STEP,
)
from neurosym.planner.export import DOT_DEPTH, DOT_TOP, summary, to_dot, to_html
from neurosym.planner.registry import PLANNERS
from neurosym.planner.search import SearchConfig
from neurosym.planner.successor import Successor
from neurosym.planner.tree import tree_from_json
from neurosym.scene import Scene, limit_points, load_scene


def _count(text: str) -> int:
    """A whole number >= 0 for a command-line option (argparse reports anything else)."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {text!r}")
    return value


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "solve",
        help="find a sequence of skills that achieves a goal on a scene",
        description="Plan for GOAL on SCENE. Exit status 0 when a plan is found, 1 when the "
        "budget ran out (the best partial plan is still written), 2 on bad input.",
    )
    p.add_argument("scene", help="scene .npz file")
    p.add_argument("goal", help="goal-language file")
    p.add_argument("--domain", help="domain file (default: the shipped tabletop domain)")
    p.add_argument("--model", help="model directory, or 'oracle' (default: the shipped model)")
    p.add_argument(
        "--planner", choices=sorted(PLANNERS), default="best-first", help="search algorithm"
    )
    p.add_argument("--out", help="write plan.json here")
    p.add_argument("--tree", help="write the search tree as JSON here")
    p.add_argument("--html", help="write the search tree as a self-contained HTML page here")
    p.add_argument("--dot", help="write the search tree as Graphviz DOT here")
    p.add_argument(
        "--dot-depth",
        type=_count,
        default=DOT_DEPTH,
        help="DOT: draw nodes down to this depth (the plan branch always; a large number: all)",
    )
    p.add_argument(
        "--dot-top",
        type=_count,
        default=DOT_TOP,
        help="DOT: best-scoring children drawn per node (0: the plan branch only)",
    )
    d = SearchConfig()
    p.add_argument(
        "--max-nodes",
        type=int,
        default=d.max_nodes,
        help=f"nodes to expand at most (default: {NODES_PER_STEP} per step of depth, "
        f"at least {MIN_NODES})",
    )
    p.add_argument(
        "--max-depth",
        type=int,
        default=d.max_depth,
        help="steps in a plan at most (default: the goal's literals that do not hold yet "
        f"+ {DEPTH_SLACK}, at least {MIN_DEPTH})",
    )
    p.add_argument(
        "--time-limit",
        type=float,
        default=d.time_limit,
        help="seconds for planning at most: encoding the scene and the search; start-up "
        "(imports, reading the files, loading the model) comes on top and is reported as "
        f"stats.startup_seconds (default: {SECONDS_PER_STEP:g} s per step of depth, at least "
        f"{MIN_SECONDS:g} s)",
    )
    p.add_argument("--samples", type=int, default=d.samples, help="parameter samples per choice")
    p.add_argument("--refine", type=int, default=d.refine, help="cross-entropy iterations")
    p.add_argument("--threshold", type=float, default=d.threshold, help="literal holds at p >=")
    p.add_argument("--seed", type=int, default=d.seed, help="random seed of the sampling")
    p.add_argument(
        "--memory",
        help="object memory .npz (created if missing): objects out of view are planned with "
        "where the memory predicts them; the memory is updated and saved",
    )
    p.add_argument(
        "--executed",
        help="PLAN.json[:STEPS]: the steps executed since the memory's last observation, whose "
        "predicted motion moves the objects out of view (needs --memory)",
    )
    p.add_argument(
        "--failed",
        metavar="OBJECT[,OBJECT...]",
        help="objects of --executed steps that failed (fell, stuck on the way): the memory "
        "does not move them to the step's target, and forgets those the view does not show",
    )
    p.add_argument("--execute", action="store_true", help="run the plan in the simulator")
    p.add_argument("--verbose", action="store_true", help="print planning statistics")
    p.add_argument(
        "--json",
        action="store_true",
        help='print only one JSON object: {"format": "neurosym.solve/1", "goal", "found", '
        '"steps", "stats"} (the keys of plan.json), plus "executed": {"goal_achieved"} '
        "with --execute, whose report then goes to stderr",
    )
    p.set_defaults(handler=run_solve)

    t = sub.add_parser("tree", help="print a search tree's best branch and open nodes")
    t.add_argument("tree", help="tree JSON written by 'neurosym solve --tree'")
    t.add_argument("--top", type=int, default=5, help="unexpanded nodes to list")
    t.add_argument(
        "--json",
        action="store_true",
        help='print only one JSON object: {"format": "neurosym.tree-summary/1", "literals", '
        '"plan" (the plan branch\'s nodes), "frontier" (the TOP best unexpanded nodes), '
        '"unexpanded", "nodes", "expanded", "rejected" (counts by reason)}; nodes as in '
        "the tree file",
    )
    t.set_defaults(handler=run_tree)


def format_plan(plan: Plan) -> str:
    """The plan as a table: one row per step, the goal literals' predicted probabilities."""
    if not plan.steps:
        return "the goal already holds: nothing to do" if plan.found else "no step found"
    rows = []
    for k, step in enumerate(plan.steps, start=1):
        params = " ".join(f"{n}={v:+.3f}" for n, v in step.params.items())
        probs = "  ".join(f"{t}: {p:.2f}" for t, p in step.predicted.items())
        rows.append((str(k), step.skill, step.object, step.support or "-", params, probs))
    head = ("step", "skill", "object", "support", "parameters", "predicted goal literals")
    widths = [max(len(r[i]) for r in [head, *rows]) for i in range(5)]
    lines = []
    for r in [head, *rows]:
        lines.append(
            "  ".join(c.ljust(w) for c, w in zip(r[:5], widths, strict=True)) + "  " + r[5]
        )
    return "\n".join(lines)


def remember(
    args: argparse.Namespace, scene: Scene, successor: Successor, domain: Domain
) -> tuple[ObjectMemory, Scene]:
    """Take the observation into the memory file's memory; the scene to plan on.

    The executed steps are rolled out by the successor on what the memory
    believed before them; a repeated command does not apply them twice.
    """
    memory = load_memory(args.memory) if os.path.exists(args.memory) else ObjectMemory()
    known = tuple(dict.fromkeys((*memory.entries, *scene.names)))  # what a step may name
    executed = load_plan(args.executed, domain, known).steps if args.executed else ()
    failed = failed_objects(args.failed, executed, args.executed)
    if memory.already_took_in(executed, scene):
        print(f"{args.memory}: already holds this observation; not applied again", file=sys.stderr)
    else:
        motion = predicted_motion(successor, memory.belief(), executed, domain)
        memory.update(executed, motion, scene, failed=failed)
    augmented = memory.augment(scene)
    movable = movability(augmented, successor)
    require_seen(load_goal(args.goal, augmented, domain, movable=movable), memory, failed)
    return memory, observed_only(augmented)


def failed_objects(
    names: str | None, executed: tuple[PlanStep, ...], source: str | None
) -> tuple[str, ...]:
    """``--failed``'s object names, each the object of an executed step."""
    if not names:
        return ()
    failed = tuple(n.strip() for n in names.split(",") if n.strip())
    moved = list(dict.fromkeys(step.object for step in executed))
    stray = [n for n in failed if n not in moved]
    if stray:
        steps = f"its steps move {', '.join(moved)}" if moved else "it has no steps"
        raise NeurosymError(
            f"--failed names {', '.join(stray)}, which no executed step of {source} moves; "
            f"{steps}."
        )
    return failed


def plan_scene(args: argparse.Namespace) -> tuple[Scene, Goal, Plan, Solution]:
    """The Python API's pipeline (:class:`neurosym.api.Planner`) with the memory file around it."""
    if args.executed and not args.memory:
        raise NeurosymError("--executed says how remembered objects moved; it needs --memory.")
    if args.failed and not args.executed:
        raise NeurosymError("--failed names objects of --executed steps that failed; it needs "
                            "--executed.")  # fmt: skip
    scene, thinned = limit_points(load_scene(args.scene))  # reported before the model loads
    if thinned:
        print(thinned, file=sys.stderr)
    planner = Planner(
        args.domain,
        args.model,
        planner=args.planner,
        max_nodes=args.max_nodes,
        max_depth=args.max_depth,
        time_limit=args.time_limit,
        samples=args.samples,
        refine=args.refine,
        threshold=args.threshold,
        seed=args.seed,
    )
    memory = None
    if args.memory:
        memory, scene = remember(args, scene, planner.successor, planner.domain)
    goal = planner.compile(Path(args.goal), scene)  # a file, whatever its name looks like
    for note in goal.notes:
        print(note.render(), file=sys.stderr)
    planning_started = time.monotonic()
    solution = planner.search(scene, goal)
    for note in solution.notes:  # the scene was thinned above: these are about the plan
        print(note, file=sys.stderr)
    solution.plan.stats["startup_seconds"] = round(planning_started - args.started, 3)
    if memory is not None:
        save_memory(memory, args.memory)
    return scene, goal, solution.plan, solution


def run_solve(args: argparse.Namespace) -> int:
    check_outputs(
        [args.scene, args.goal, args.domain, args.executed and plan_file(args.executed)],
        {"--memory": args.memory, "--out": args.out, "--tree": args.tree, "--html": args.html,
         "--dot": args.dot},
    )
    scene, goal, plan, result = plan_scene(args)
    for path, text in (
        (args.tree, lambda: json.dumps(result.tree.to_json()) + "\n"),
        (args.html, lambda: to_html(result.tree, plan.goal)),
        (args.dot, lambda: to_dot(result.tree, args.dot_depth, args.dot_top)),
    ):
        if path:
            write_text(path, text())
    if args.out:
        save_plan(plan, args.out)
    if args.json:
        return solve_json(args, scene, goal, plan)
    verdict = "plan found"
    if not plan.found:
        why = plan.stats.get("exhausted", {}).get("message", "the budget ran out")
        verdict = f"no plan found: {why}; best partial plan"
    print(f"{verdict} for: {plan.goal}")
    print(format_plan(plan))
    s = plan.stats
    print(
        f"{s['expanded']} expanded, {s['generated']} generated in {s['seconds']:.2f} s "
        f"({s['planner']}, {s['successor']})"
    )
    if args.verbose:
        print(json.dumps(s, indent=2))
    if args.execute:
        holds = execute(args, scene, goal, plan)
        return 0 if plan.found and holds else 1
    return 0 if plan.found else 1


def execute(args: argparse.Namespace, scene: Scene, goal: Goal, plan: Plan) -> bool:
    """Run the plan in the simulator and report; whether the goal was achieved."""
    from neurosym.cli.simulate import report_execution

    domain = load_domain(args.domain) if args.domain else default_domain()
    if args.memory:  # the world has every segment, also those the memory never saw
        scene = load_scene(args.scene)
        goal = load_goal(args.goal, scene, domain)
    holds, _ = report_execution(scene, plan, goal, domain)
    return holds


def solve_json(args: argparse.Namespace, scene: Scene, goal: Goal, plan: Plan) -> int:
    """``solve --json``: stdout gets the JSON object only (an execution report goes to stderr)."""
    record = {"format": "neurosym.solve/1", **plan.as_json()}
    status = 0 if plan.found else 1
    if args.execute:
        with contextlib.redirect_stdout(sys.stderr):
            holds = execute(args, scene, goal, plan)
        record["executed"] = {"goal_achieved": holds}
        status = 0 if plan.found and holds else 1
    print(json.dumps(record, indent=2))
    return status


def tree_json(tree: dict, top: int) -> dict:
    """``tree --json``: what ``neurosym tree`` prints, from the tree file's own records."""
    nodes = tree["nodes"]
    on_plan = set(tree["plan"])
    frontier = sorted(
        (n for n in nodes if not n["expanded"] and n["id"] not in on_plan),
        key=lambda n: (n["priority"], n["id"]),
    )
    rejected: dict[str, int] = {}
    for n in nodes:
        for reason, count in n.get("rejected", {}).get("counts", {}).items():
            rejected[reason] = rejected.get(reason, 0) + count
    return {
        "format": "neurosym.tree-summary/1",
        "literals": tree["literals"],
        "plan": [nodes[i] for i in tree["plan"]],
        "frontier": frontier[:top],
        "unexpanded": len(frontier),
        "nodes": len(nodes),
        "expanded": sum(bool(n["expanded"]) for n in nodes),
        "rejected": rejected,
    }


def run_tree(args: argparse.Namespace) -> int:
    tree = tree_from_json(read_json(args.tree, "search tree"), args.tree)
    if args.json:
        print(json.dumps(tree_json(tree.to_json(), args.top), indent=2))
        return 0
    print(summary(tree, top=args.top))
    return 0
