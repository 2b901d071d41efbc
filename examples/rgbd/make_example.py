"""Regenerate the RGB-D example: a simulator view handed over as a robot's camera would.

Writes ``depth.png`` (16-bit, millimetres), ``mask.png`` (instance ids, 0 =
background), ``rgb.png``, ``intrinsics.json``, ``extrinsics.json``
(camera-to-world), ``names.txt`` (``id name kind``) and ``goal.g`` (one
pick-and-place away),
then converts them with ``neurosym scene from-rgbd`` into ``scene.npz`` and
checks that ``neurosym solve ... --model oracle`` finds a plan on it.  The
first seed from FIRST_SEED on whose objects are all in view and whose goal
the oracle solves is used.

    .venv/bin/python examples/rgbd/make_example.py
"""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

from neurosym.cli import main
from neurosym.relations import RELATIONS, relation_tensor
from neurosym.sensors.rgbd import save_frame
from neurosym.sim.camera import sensor_frame
from neurosym.sim.scenes import generate_world, observe

HERE = Path(__file__).resolve().parent
FAMILY, FIRST_SEED, OBJECTS, SEED_TRIES = "table", 0, 3, 50


def convert_command(folder: Path) -> list[str]:
    """The from-rgbd command line of the docs, for the files in ``folder``."""
    return [
        "scene", "from-rgbd",
        "--depth", str(folder / "depth.png"),
        "--mask", str(folder / "mask.png"),
        "--intrinsics", str(folder / "intrinsics.json"),
        "--extrinsics", str(folder / "extrinsics.json"),
        "--names", str(folder / "names.txt"),
        "--rgb", str(folder / "rgb.png"),
        "--out", str(folder / "scene.npz"),
    ]  # fmt: skip


def _goal(seed: int) -> str | None:
    """Write the frame of ``seed`` and return a goal for it, or None if the view will not do."""
    with generate_world(FAMILY, seed, "train", OBJECTS) as world:
        scene, labels = observe(world)
        if scene.unobserved_names or len(world.objects()) < OBJECTS:
            return None
        frame, names = sensor_frame(world)
    rel = relation_tensor(scene.boxes())
    above, contact = RELATIONS.index("above"), RELATIONS.index("contact")
    first = next(i for i, k in enumerate(scene.kind) if k == "object")
    for s, kind in enumerate(scene.kind):
        on_now = rel[first, s, above] and rel[first, s, contact]
        if kind == "environment" and scene.types[s] == "support" and not on_now:
            save_frame(HERE, frame, names)
            return f"on({scene.names[first]}, {scene.names[s]})"
    return None


def _solves(goal: str, seed: int) -> bool:
    (HERE / "goal.g").write_text(
        f"# rgbd example (examples/rgbd/make_example.py, seed {seed})\n{goal}\n"
    )
    with contextlib.redirect_stdout(io.StringIO()):
        if main(convert_command(HERE)) != 0:
            return False
        return (
            main(["solve", str(HERE / "scene.npz"), str(HERE / "goal.g"), "--model", "oracle"]) == 0
        )


if __name__ == "__main__":
    for seed in range(FIRST_SEED, FIRST_SEED + SEED_TRIES):
        goal = _goal(seed)
        if goal is not None and _solves(goal, seed):
            print(f"{FAMILY}: seed {seed}, goal {goal}")
            break
    else:
        raise SystemExit(f"no usable seed in {SEED_TRIES} tries")
