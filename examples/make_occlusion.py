"""Regenerate ``examples/occlusion/``: a scene in which the plan itself hides an object.

A table with a wide crate across its middle; a small red box rests on a
flat blue box at the front left.  The goal ``behind(red_box, crate) and
right(blue_box, red_box)`` needs two steps in this order (the blue box is
not clear while the red box rests on it): the first puts the red box behind
the crate, out of the camera's view; the second places the blue box relative
to where the red box now is.  Replanning after the first step therefore
needs the object memory.  The script tries a few layouts and keeps the first
for which ``neurosym run`` on the oracle reaches the goal with memory and
fails without it, and writes ``scene.npz``, ``goal.g`` and ``README.md``.

    .venv/bin/python examples/make_occlusion.py
"""

from __future__ import annotations

from pathlib import Path

from neurosym.closed_loop import LoopConfig, run_closed_loop
from neurosym.lang.domain import default_domain
from neurosym.planner.registry import make_successor
from neurosym.planner.search import SearchConfig
from neurosym.scene import save_scene
from neurosym.sim.camera import CameraSpec
from neurosym.sim.executor import SimExecutor
from neurosym.sim.furniture import BoxPiece, PartSpec, Surface
from neurosym.sim.objects import ObjectSpec
from neurosym.sim.scenes import observe
from neurosym.sim.world import World

HERE = Path(__file__).resolve().parent / "occlusion"
GOAL = "behind(red_box, crate) and right(blue_box, red_box)"
TABLE_TOP = 0.4
#: (crate width, blue box x, search seed) layouts, tried in order.
LAYOUTS = tuple((w, x, s) for w in (0.5, 0.56, 0.44) for x in (-0.33, -0.3) for s in range(3))


def _box(name: str, size: tuple, bottom: tuple, colour: tuple, mass: float) -> ObjectSpec:
    x, y, z = bottom
    return ObjectSpec(name, "box", size, mass, 0.7, colour, "train", (x, y, z + size[2] / 2 + 1e-3))


def build(crate_width: float, blue_x: float) -> World:
    world = World(camera=CameraSpec((0.0, -0.4, 1.2), (0.0, 0.6, 0.3)))
    surface = Surface((-0.38, 0.32), (0.38, 0.88), TABLE_TOP, 0.35)
    table = PartSpec(
        "table",
        "support",
        (0.0, 0.6, TABLE_TOP / 2),
        (BoxPiece((0.4, 0.3, TABLE_TOP / 2), (0.0, 0.0, 0.0)),),
        (0.55, 0.4, 0.3, 1.0),
        (surface,),
    )
    world.add_part(table)
    world.add_object(
        _box("crate", (crate_width, 0.06, 0.3), (0.0, 0.55, TABLE_TOP), (0.3, 0.6, 0.3, 1), 3.0)
    )
    world.add_object(
        _box("blue_box", (0.12, 0.12, 0.04), (blue_x, 0.40, TABLE_TOP), (0.1, 0.2, 0.9, 1), 0.3)
    )
    world.add_object(
        _box(
            "red_box",
            (0.05, 0.05, 0.05),
            (blue_x, 0.40, TABLE_TOP + 0.041),
            (0.9, 0.1, 0.1, 1),
            0.1,
        )
    )
    world.settle()
    return world


def reached(scene, memory: bool, seed: int) -> tuple[bool, bool]:
    """Whether the loop reaches the goal, and whether the red box left the view on the way."""
    domain = default_domain()
    search = SearchConfig(seed=seed)
    config = LoopConfig(max_steps=4, time_limit=120.0, memory=memory, search=search)
    with SimExecutor.from_scene(scene) as executor:
        successor = make_successor("oracle", domain)
        episode = run_closed_loop(executor, GOAL, domain, successor, config)
    lost = any("red_box" in step.unobserved for step in episode.steps)
    return bool(episode.reached), lost


def main() -> None:
    for crate_width, blue_x, seed in LAYOUTS:
        with build(crate_width, blue_x) as world:
            scene, _ = observe(world)
        if scene.unobserved_names:
            continue
        with_memory, lost = reached(scene, True, seed)
        without, _ = reached(scene, False, seed)
        print(
            f"crate {crate_width} m, blue box at x={blue_x}, seed {seed}: memory {with_memory}, "
            f"no memory {without}, red box hidden on the way {lost}"
        )
        if with_memory and lost and not without:
            HERE.mkdir(exist_ok=True)
            save_scene(scene, HERE / "scene.npz")
            (HERE / "goal.g").write_text(
                f"# occlusion example (examples/make_occlusion.py; planner seed {seed})\n{GOAL}\n"
            )
            (HERE / "README.md").write_text(
                "The first step hides `red_box` behind the crate; the second needs to know where "
                "it went: `neurosym run examples/occlusion/scene.npz examples/occlusion/goal.g "
                f"--model oracle --seed {seed}` reaches the goal with the object memory and fails "
                "with `--memory off`. Made by `examples/make_occlusion.py`.\n"
            )
            print(f"wrote {HERE}")
            return
    raise SystemExit("no layout gave an example that needs the memory")


if __name__ == "__main__":
    main()
