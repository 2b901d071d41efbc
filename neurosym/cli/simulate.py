"""``neurosym execute``: run a plan in the simulator, the project's plan validator.

The simulator is imported only when one of these runs, so the planning
commands start fast and work where pybullet is not wanted.
"""

from __future__ import annotations

import argparse

from neurosym.errors import NeurosymError
from neurosym.lang.domain import Domain, default_domain, load_domain
from neurosym.lang.goal import Goal, load_goal
from neurosym.outputs import check_outputs
from neurosym.plan import Plan, load_plan, plan_file
from neurosym.relations import one_direction
from neurosym.scene import Scene, load_scene, save_scene


def register(sub: argparse._SubParsersAction) -> None:
    ex = sub.add_parser(
        "execute",
        help="run a plan in the simulator and report what changed",
        description="Rebuild SCENE's world from its 'sim' key, run PLAN's steps in physics and "
        "print the relations that changed. With --goal: exit 0 when the goal holds afterwards, "
        "1 when not; without: 0 when every step completed. 2 on bad input.",
    )
    ex.add_argument("scene", help="scene .npz written by the simulator (with a 'sim' key)")
    ex.add_argument("plan", help="plan.json (PLAN.json:N runs the first N steps)")
    ex.add_argument("--goal", help="goal file to check on the world afterwards")
    ex.add_argument("--domain", help="domain file (default: the shipped tabletop domain)")
    ex.add_argument("--out", help="write the observation after the plan here")
    ex.set_defaults(handler=run_execute)


def _fact(literal: str) -> tuple[str, str, str]:
    """``rel(a, b)`` (the simulator's report form) as (rel, a, b); names have no ', ' or ')'."""
    relation, _, rest = literal.partition("(")
    a, _, b = rest.rstrip(")").partition(", ")
    return relation, a, b


def report_execution(
    scene: Scene, plan: Plan, goal: Goal | None, domain: Domain
) -> tuple[bool, Scene]:
    """Execute and print step results, changed relations and goal literals; True if fine."""
    from neurosym.sim.execute import execute_plan, goal_achieved

    execution = execute_plan(scene, plan)
    for k, (step, result) in enumerate(zip(plan.steps, execution.results, strict=False), 1):
        status = "ok" if result.ok else f"FAILED: {result.reason}"
        print(
            f"step {k}: {step.skill}({step.object}) {status} "
            f"(tracking error {result.error * 100:.1f} cm)"
        )
    if len(execution.results) < len(plan.steps):
        print(
            f"stopped after step {len(execution.results)}; "
            f"{len(plan.steps) - len(execution.results)} step(s) not run"
        )
    gained, lost = execution.changed()
    for heading, literals in (("relations now true", gained), ("relations now false", lost)):
        listed = one_direction(_fact(text) for text in literals)
        print(f"{heading}:" + ("" if listed else " none"))
        for r, a, b in listed:
            print(f"  {r}({a}, {b})")
    if goal is None:
        return execution.completed, execution.scene
    holds, truth = goal_achieved(goal, domain, execution.after)
    for lit, value in zip(goal.literals, truth, strict=True):
        print(f"  {'holds' if value else 'FAILS'}  {lit.text}")
    print("goal achieved in simulation" if holds else "goal NOT achieved in simulation")
    return holds, execution.scene


def run_execute(args: argparse.Namespace) -> int:
    from neurosym.sim.scenes import world_from_scene

    check_outputs([args.scene, plan_file(args.plan), args.goal, args.domain], {"--out": args.out})
    scene = load_scene(args.scene)
    world_from_scene(scene).close()  # a scene without a usable 'sim' key fails here, cleanly
    domain = load_domain(args.domain) if args.domain else default_domain()
    plan = load_plan(args.plan, domain, scene.names)
    movable = scene.movable()
    for k, step in enumerate(plan.steps, 1):
        if movable is not None and not movable[scene.index(step.object)]:
            raise NeurosymError(
                f"{plan_file(args.plan)}: step {k}: {step.object!r} is part of the environment "
                f"in {args.scene} (its 'kind' key); skills move objects only."
            )
    goal = load_goal(args.goal, scene, domain) if args.goal else None
    ok, after = report_execution(scene, plan, goal, domain)
    if args.out:
        save_scene(after, args.out)
    return 0 if ok else 1
