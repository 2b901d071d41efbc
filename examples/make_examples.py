"""Regenerate the shipped examples: one simulator scene per environment family.

Each example folder gets ``scene.npz`` (a partial view with its ``sim`` key),
``expect.g`` (literals that hold in it, for ``neurosym check``) and
``goal.g`` (a goal that needs one pick-and-place: true in no literal now).
Literals are kept only where the geometric grounding on the points and the
simulator's full-geometry labels agree, so the expectations are robust.

    .venv/bin/python examples/make_examples.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from neurosym.relations import RELATIONS, relation_tensor
from neurosym.scene import save_scene
from neurosym.sim.scenes import generate_world, observe

HERE = Path(__file__).resolve().parent
#: (family, first world seed, objects): the first seed from there on whose objects
#: are all in view and which allows a goal is used.
EXAMPLES = (("shelf", 0, 3), ("table", 0, 3), ("drawer", 0, 3))
SEED_TRIES = 200


def _on(rel: np.ndarray, a: int, b: int) -> bool:
    return bool(rel[a, b, RELATIONS.index("above")] and rel[a, b, RELATIONS.index("contact")])


def make(family: str, first_seed: int, objects: int) -> None:
    for seed in range(first_seed, first_seed + SEED_TRIES):
        if _try(family, seed, objects):
            return
    raise SystemExit(f"{family}: no usable seed in {SEED_TRIES} tries")


def _try(family: str, seed: int, objects: int) -> bool:
    with generate_world(family, seed, "train", objects) as world:
        scene, labels = observe(world)
        if scene.unobserved_names or len(world.objects()) < objects:
            return False
    seen = relation_tensor(scene.boxes())
    both = seen & labels.relations
    names = scene.names
    movable = [i for i, k in enumerate(scene.kind) if k == "object"]
    parts = [i for i, k in enumerate(scene.kind) if k == "environment"]
    expect, goal = [], []
    for o in movable:
        for s in range(len(names)):
            if s != o and _on(both, o, s):
                expect.append(f"on({names[o]}, {names[s]})")
    left = RELATIONS.index("left")
    pairs = [(a, b) for a in movable for b in movable if a != b and both[a, b, left]]
    if pairs:
        a, b = pairs[0]
        expect.append(f"left({names[a]}, {names[b]})")
    first = movable[0]
    resting = {s for s in range(len(names)) if _on(labels.relations, first, s)}
    if any(scene.types[s] == "container" for s in parts):
        # Prefer a container goal where there is one: the harder placement.
        parts = sorted(parts, key=lambda s: scene.types[s] != "container")
    inside = RELATIONS.index("inside")
    for s in parts:
        if scene.types[s] == "frame" or s in resting:
            continue
        relation = "inside" if scene.types[s] == "container" else "on"
        holds = labels.relations[first, s, inside] if relation == "inside" else s in resting
        clash = [o for o in movable if o != first and _on(labels.relations, o, first)]
        if not holds and not clash:
            expect.append(f"not {relation}({names[first]}, {names[s]})")
            goal.append(f"{relation}({names[first]}, {names[s]})")
            break
    if not goal or len(expect) < 3:
        return False
    folder = HERE / family
    folder.mkdir(exist_ok=True)
    save_scene(scene, folder / "scene.npz")
    header = f"# {family} example (examples/make_examples.py, seed {seed})\n"
    (folder / "expect.g").write_text(header + "\n".join(expect) + "\n")
    (folder / "goal.g").write_text(header + "\n".join(goal) + "\n")
    print(f"{family}: seed {seed}, {len(expect)} expectations, goal {goal}")
    return True


if __name__ == "__main__":
    for example in EXAMPLES:
        make(*example)
