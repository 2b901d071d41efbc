"""``neurosym show``: a picture of a scene."""

from __future__ import annotations

import argparse

from neurosym.scene import load_scene
from neurosym.viz import render_scene


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("show", help="draw a scene's points coloured by segment to a PNG")
    p.add_argument("scene", help="scene .npz file")
    p.add_argument("--out", required=True, help="PNG file to write")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    scene = load_scene(args.scene)
    render_scene(scene, args.out)
    print(f"wrote {args.out}")
    return 0
