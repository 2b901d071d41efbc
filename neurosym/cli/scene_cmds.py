"""``neurosym scene ...``: make, convert and export scene files."""

from __future__ import annotations

import argparse

from neurosym.scene import save_scene

FAMILIES = ("shelf", "table", "drawer")


def register(sub: argparse._SubParsersAction) -> None:
    scene = sub.add_parser("scene", help="make or convert scene files")
    scene_sub = scene.add_subparsers(dest="scene_command", metavar="SUBCOMMAND", required=True)
    new = scene_sub.add_parser("new", help="generate a random simulator scene")
    new.add_argument("--env", choices=FAMILIES, required=True, help="environment family")
    new.add_argument("--objects", type=int, default=None, help="number of objects (default 2-6)")
    new.add_argument(
        "--split", choices=("train", "heldout"), default="train", help="object library to draw from"
    )
    new.add_argument("--seed", type=int, default=0)
    new.add_argument("--out", required=True, help="scene .npz to write")
    new.set_defaults(handler=run_scene_new)


def run_scene_new(args: argparse.Namespace) -> int:
    from neurosym.sim.scenes import generate_world, observe

    with generate_world(args.env, args.seed, args.split, args.objects) as world:
        scene, labels = observe(world)
    save_scene(scene, args.out)
    hidden = ", ".join(labels.hidden()) or "none"
    print(
        f"wrote {args.out}: {args.env}, {scene.num_segments} segments "
        f"({', '.join(scene.names)}); unobserved: {hidden}"
    )
    return 0
