"""``neurosym run``: the closed loop in the simulator, with or without the object memory.

The simulator is imported only when the command runs (it is the robot here);
the loop itself is :func:`neurosym.closed_loop.run_closed_loop`.
"""

from __future__ import annotations

import argparse

from neurosym.closed_loop import REPLAN_MODES, EpisodeLog, LoopConfig, run_closed_loop
from neurosym.errors import GoalError
from neurosym.lang.domain import default_domain, load_domain
from neurosym.lang.syntax import read_source
from neurosym.outputs import check_outputs
from neurosym.planner.registry import PLANNERS, make_successor
from neurosym.planner.search import SearchConfig
from neurosym.planner.threads import use_planning_threads
from neurosym.scene import load_scene


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "run",
        help="run the closed loop in the simulator: observe, plan, execute one step, repeat",
        description="Rebuild SCENE's world from its 'sim' key and work towards GOAL one step at "
        "a time: observe, plan (again when the new view needs it), execute a step in "
        "physics, update the object memory from the new view. Stops when the goal holds on the "
        "world's full geometry, or when the step or time budget ends. Exit status 0 when the "
        "goal holds at the end, 1 when not, 2 on bad input.",
    )
    p.add_argument("scene", help="scene .npz written by the simulator (with a 'sim' key)")
    p.add_argument("goal", help="goal-language file")
    p.add_argument("--max-steps", type=int, default=LoopConfig.max_steps, help="steps at most")
    p.add_argument(
        "--time-limit",
        type=float,
        default=LoopConfig.time_limit,
        help="seconds for the whole episode at most",
    )
    p.add_argument(
        "--replan",
        choices=REPLAN_MODES,
        default=LoopConfig.replan,
        help="plan again on each new view when the last step failed or the rest of the plan "
        "no longer reaches the goal from there (needed), after every step (each), or never",
    )
    p.add_argument(
        "--memory",
        choices=("on", "off"),
        default="on",
        help="keep objects that leave the view (on) or drop them from planning (off)",
    )
    p.add_argument("--model", help="model directory, or 'oracle' (default: the shipped model)")
    p.add_argument("--domain", help="domain file (default: the shipped tabletop domain)")
    p.add_argument("--planner", choices=sorted(PLANNERS), default="best-first")
    d = SearchConfig()
    p.add_argument(
        "--plan-time",
        type=float,
        default=d.time_limit,
        help="seconds per planning call (default: as 'neurosym solve', following the goal; "
        "never more than the episode has left)",
    )
    p.add_argument(
        "--max-nodes",
        type=int,
        default=d.max_nodes,
        help="nodes per planning call (default: as 'neurosym solve')",
    )
    p.add_argument(
        "--max-depth",
        type=int,
        default=d.max_depth,
        help="steps in a plan at most (default: as 'neurosym solve', following the goal)",
    )
    p.add_argument("--samples", type=int, default=d.samples, help="parameter samples per choice")
    p.add_argument("--seed", type=int, default=d.seed)
    p.add_argument("--log", help="write the episode (scenes, plans, trees, memory) to this folder")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from neurosym.sim.executor import SimExecutor

    check_outputs([args.scene, args.goal, args.domain], {}, folders={"--log": args.log})
    scene = load_scene(args.scene)
    domain = load_domain(args.domain) if args.domain else default_domain()
    source = read_source(args.goal, GoalError, "goal")
    search = SearchConfig(
        max_nodes=args.max_nodes,
        max_depth=args.max_depth,
        time_limit=args.plan_time,
        samples=args.samples,
        seed=args.seed,
    )
    config = LoopConfig(
        max_steps=args.max_steps,
        time_limit=args.time_limit,
        replan=args.replan,
        memory=args.memory == "on",
        planner=args.planner,
        search=search,
    )
    use_planning_threads()
    successor = make_successor(args.model, domain)
    log = EpisodeLog(args.log) if args.log else None
    with SimExecutor.from_scene(scene) as executor:
        episode = run_closed_loop(
            executor, source, domain, successor, config, goal_path=args.goal, log=log, report=print
        )
    print(f"goal: {episode.goal}")
    verdict = "REACHED" if episode.reached else "NOT reached"
    print(
        f"{verdict} after {len(episode.steps)} step(s) in {episode.seconds:.1f} s "
        f"(memory {args.memory}, replan {args.replan}): {episode.reason}"
    )
    if log is not None:
        print(f"episode log in {log.folder}")
    return 0 if episode.reached else 1
