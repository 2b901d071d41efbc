"""Successor states per second: dynamics + relation decoder on a batch of candidate actions.

Search scores every candidate by rolling the latent state one skill forward
and decoding its relations.  This measures that hot path at batch 256 for a
scene of 8 segments, with the scene's point features cached (how the planner
runs) and with the point encoder re-run for every batch (what caching
saves), on 2 threads like the project's reference machine.

    python benchmarks/successor_throughput.py [--arch erdt|gnn] [--batch 256] [--threads 2]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from neurosym.model import ModelConfig, build_model, encode_input, parameter_count
from neurosym.model.checkpoint import load_model
from neurosym.model.data import ModelInput


def synthetic_scene(segments: int, points: int, seed: int = 0) -> ModelInput:
    """Box-shaped segments spread over a table: enough to exercise the encoder."""
    rng = np.random.default_rng(seed)
    size = rng.uniform(0.03, 0.3, size=(segments, 1, 3))
    local = (rng.uniform(-0.5, 0.5, size=(segments, points, 3)) * size).astype(np.float32)
    centroid = rng.uniform([-0.4, 0.3, 0.0], [0.4, 0.9, 0.6], size=(segments, 3))
    return ModelInput.from_arrays(local, centroid, np.ones(segments, bool))


def rate(fn, batch: int, seconds: float, repeats: int) -> float:
    """States per second of ``fn`` (one call = ``batch`` states): the best of ``repeats``
    timed runs after a warm-up, since other work on the machine can only slow a run down."""
    deadline = time.perf_counter() + seconds
    while time.perf_counter() < deadline:  # oneDNN picks and caches kernels on first calls
        fn()
    best = 0.0
    for _ in range(repeats):
        calls, start = 0, time.perf_counter()
        while time.perf_counter() - start < seconds:
            fn()
            calls += 1
        best = max(best, calls * batch / (time.perf_counter() - start))
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arch", choices=("erdt", "gnn"), default="erdt")
    parser.add_argument("--batch", type=int, default=256)
    parser.add_argument("--segments", type=int, default=8)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--seconds", type=float, default=1.0, help="per timed run")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument(
        "--model", help="a trained model directory (e.g. neurosym/models/default) instead of "
        "a freshly initialised model of --arch's default size",
    )
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)

    if args.model:
        model = load_model(args.model).eval()
        config = model.config
    else:
        config = ModelConfig(arch=args.arch)
        model = build_model(config).eval()
    scene = synthetic_scene(args.segments, config.points_per_segment)
    state = encode_input(model, scene)
    b, skill = args.batch, "pick_place"
    rng = np.random.default_rng(0)
    low, high = np.array(config.param_low[skill]), np.array(config.param_high[skill])
    params = torch.as_tensor(rng.uniform(low, high, size=(b, len(low))), dtype=torch.float32)
    targets = torch.as_tensor(rng.integers(1, args.segments, size=b))
    supports = torch.as_tensor(rng.integers(-1, args.segments, size=b))
    roots = state.root.expand(b, -1, -1)

    def cached() -> None:
        state.relation_probs(state.successors(skill, roots, targets, supports, params))

    batched_scene = ModelInput(
        scene.local.expand(b, -1, -1, -1),
        scene.centroid.expand(b, -1, -1),
        scene.mask.expand(b, -1),
    )

    @torch.inference_mode()
    def uncached() -> None:
        mask = batched_scene.mask
        latent = model.encode(batched_scene.local, batched_scene.centroid, mask)
        moved = model.dynamics(skill, latent, mask, targets, supports, params)
        torch.sigmoid(model.decoder.relation_logits(moved, mask))

    fast = rate(cached, b, args.seconds, args.repeats)
    slow = rate(uncached, b, args.seconds, args.repeats)
    print(f"model {args.arch}: {parameter_count(model):,} parameters, "
          f"{args.segments} segments, batch {b}, {torch.get_num_threads()} threads")
    print(f"cached point features : {fast:10,.0f} successor states/s")
    print(f"point encoder re-run  : {slow:10,.0f} successor states/s")
    print(f"ratio                 : {fast / slow:10.1f}x")


if __name__ == "__main__":
    main()
