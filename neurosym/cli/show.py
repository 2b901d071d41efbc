"""``neurosym show``: a picture of a scene, what the memory fills in, and a plan on it."""

from __future__ import annotations

import argparse

from neurosym.viz import FORMATS


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "show",
        help="draw a scene (and a plan on it) to a PNG, SVG or PDF",
        description="Draw SCENE from the front (as the robot sees it) and from above, in the "
        "scene's colours, with a legend. Segments the object memory filled in are drawn "
        "hatched where the memory predicts them. With --plan, each step's object box, its "
        "target box and the step number are drawn on both views. The format follows the "
        f"extension of --out ({', '.join(FORMATS)}).",
    )
    p.add_argument("scene", help="scene .npz file (an episode log's belief.npz included)")
    p.add_argument("--out", required=True, help=f"picture to write: {', '.join(FORMATS)}")
    p.add_argument("--plan", help="plan.json to draw on the scene (made for this scene)")
    p.add_argument(
        "--memory",
        help="object memory .npz: fill in the segments it remembers that SCENE does not show, "
        "at their predicted pose (the memory file is only read)",
    )
    p.add_argument("--domain", help="domain file the plan was made with (default: tabletop)")
    p.add_argument("--title", help="heading (default: the scene's file name)")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from neurosym.lang.domain import default_domain, load_domain
    from neurosym.outputs import check_outputs
    from neurosym.plan import load_plan, plan_file
    from neurosym.scene import load_scene
    from neurosym.viz import picture_format, render_scene

    picture_format(args.out)  # a wrong extension is reported before any work
    check_outputs(
        [args.scene, args.plan and plan_file(args.plan), args.memory, args.domain],
        {"--out": args.out},
    )
    scene = load_scene(args.scene)
    if args.memory:
        from neurosym.memory import load_memory

        scene = load_memory(args.memory).augment(scene)
    plan = None
    if args.plan:
        domain = load_domain(args.domain) if args.domain else default_domain()
        plan = load_plan(args.plan, domain, scene.names)
    render_scene(scene, args.out, title=args.title, plan=plan)
    print(f"wrote {args.out}")
    return 0
