"""What the planner's learned successor costs beyond the model: box checks and agreement.

``benchmarks/successor_throughput.py`` times the model alone.  The planner's
``LatentSuccessor`` also judges every candidate skill on boxes
(``neurosym.planner.placement``) and grounds each predicted state's boxes to
discount relations they contradict (``neurosym.planner.box_relations``).
This times the three on the same batch of placements on a shipped example
scene, in one process: the model alone, with the box checks, and with both.

    .venv/bin/python benchmarks/planner_successor.py [--scene examples/table/scene.npz]
        [--batch 256] [--threads 1]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch
from successor_throughput import rate

from neurosym.lang.domain import default_domain
from neurosym.planner.actions import ActionBatch
from neurosym.planner.latent import LatentSuccessor
from neurosym.planner.proposals import place_proposals
from neurosym.planner.threads import use_planning_threads
from neurosym.scene import load_scene

ROOT = Path(__file__).resolve().parent.parent


def placements(scene, root, domain, batch: int, rng: np.random.Generator) -> ActionBatch:
    """``batch`` placements of random objects onto random parts, aimed as the search aims."""
    movable = np.flatnonzero(scene.movable())
    parts = np.flatnonzero(~scene.movable())
    skill = domain.skills["pick_place"]
    targets = rng.choice(movable, size=batch)
    supports = rng.choice(parts, size=batch)
    lo, hi = root.lo[0], root.hi[0]
    pairs = zip(targets, supports, strict=True)
    params = np.concatenate([place_proposals(skill, lo, hi, t, s, 1, rng, 0.25) for t, s in pairs])
    return ActionBatch("pick_place", targets, supports, params)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", type=Path, default=ROOT / "examples/table/scene.npz")
    ap.add_argument("--batch", type=int, default=256)
    ap.add_argument("--threads", type=int, default=1, help="the planner's default is 1")
    ap.add_argument("--seconds", type=float, default=1.0, help="per timed run")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    domain = default_domain()
    scene = load_scene(args.scene)
    use_planning_threads(args.threads)
    full = LatentSuccessor.load(None, domain)
    checks_only = LatentSuccessor.load(None, domain, check_geometry=False)
    root = full.initial(scene)
    checks_only.initial(scene)
    batch = placements(scene, root, domain, args.batch, np.random.default_rng(0))
    state = full.state
    latents = root.states[np.zeros(args.batch, int)]

    @torch.inference_mode()
    def model_only() -> None:
        moved = state.successors(batch.skill, latents, batch.target, batch.support, batch.params)
        state.relation_probs(moved)

    figures = {
        "model alone": rate(model_only, args.batch, args.seconds, args.repeats),
        "+ box checks": rate(
            lambda: checks_only.successors(root, 0, batch), args.batch, args.seconds, args.repeats
        ),
        "+ box checks + agreement": rate(
            lambda: full.successors(root, 0, batch), args.batch, args.seconds, args.repeats
        ),
    }
    valid = full.successors(root, 0, batch).valid.mean()
    print(
        f"{args.scene.relative_to(ROOT) if args.scene.is_relative_to(ROOT) else args.scene}: "
        f"{scene.num_segments} segments, batch {args.batch} placements "
        f"({valid:.0%} pass the box checks), {torch.get_num_threads()} thread(s)"
    )
    base = figures["model alone"]
    for name, value in figures.items():
        print(f"{name:<26}: {value:9,.0f} successor states/s  ({value / base:.2f}x the model)")


if __name__ == "__main__":
    main()
