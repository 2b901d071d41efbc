"""Data-collection throughput: transitions per second on local processes and on local Ray.

Runs ``neurosym.sim.collect.collect`` with the same settings into temporary folders
(all three families and the CLI's defaults: 4 skills per episode, 128 points per
segment, the sensor noise model on) once per engine and round: 1 and 2 worker
processes, and (unless ``--no-ray``) an in-process Ray cluster with one CPU per core
(``neurosym collect --ray local``).  The engines take turns within each round, so
other work on the machine slows them alike; the mean rate of each is printed, the
speed-up of the pools over one worker and Ray's rate as a share of the pool with as
many workers as Ray has CPUs.  Worker start-up (spawned processes, or Ray's workers,
import the package) counts, as it does for a real run; Ray's own start-up (``ray.init``
and its shutdown) is timed and reported apart.  The machine's load average is printed
first and last.

    .venv/bin/python benchmarks/collect_throughput.py [--transitions 400] [--workers 1,2]
        [--rounds 3] [--no-ray] [--no-noise]
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import tempfile
import time

from neurosym.engines import Processes, RayCluster
from neurosym.sim.collect import CollectSettings, collect

TARGET = 20_000


def _load() -> str:
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    return f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}"


def _timed(settings: CollectSettings, engine) -> tuple[int, float]:
    with tempfile.TemporaryDirectory(prefix="collect_bench_") as out:
        start = time.perf_counter()
        manifest = collect(out, settings, progress=False, engine=engine)
        return manifest["transitions"], time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--transitions", type=int, default=400)
    parser.add_argument("--steps", type=int, default=4, help="skills per episode")
    parser.add_argument("--points", type=int, default=128)
    parser.add_argument("--episodes-per-shard", type=int, default=10)
    parser.add_argument("--workers", default="1,2", help="comma-separated worker counts")
    parser.add_argument("--rounds", type=int, default=3, help="turns of every engine")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--ray",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="a Ray row (local cluster, one CPU per core; needs neurosym[cluster])",
    )
    parser.add_argument(
        "--noise",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="sensor noise model, on by default as in `neurosym collect`",
    )
    args = parser.parse_args()
    episodes = max(1, math.ceil(args.transitions / args.steps))
    settings = CollectSettings(
        episodes=episodes,
        steps=args.steps,
        seed=args.seed,
        points=args.points,
        episodes_per_shard=args.episodes_per_shard,
        noise=args.noise,
    )
    print(
        f"{episodes} episodes x {args.steps} steps = {episodes * args.steps} transitions, "
        f"{settings.shards} shards, {args.points} points, noise {'on' if args.noise else 'off'}; "
        f"{os.cpu_count()} cores, {args.rounds} rounds, engines alternating; {_load()}"
    )
    counts = [int(w) for w in args.workers.split(",")]
    seconds: dict[str, list[float]] = {f"{w} worker(s)": [] for w in counts}
    ray_label, startups = f"ray local ({os.cpu_count()} CPUs)", []
    if args.ray:
        seconds[ray_label] = []
    made = 0
    for _ in range(args.rounds):
        for w in counts:
            made, took = _timed(settings, Processes(w))
            seconds[f"{w} worker(s)"].append(took)
        if args.ray:
            start = time.perf_counter()
            cluster = RayCluster("local")
            with cluster:
                made, took = _timed(settings, cluster)
                seconds[ray_label].append(took)
            startups.append(time.perf_counter() - start - took)
    rates = {}
    for label, times in seconds.items():
        rates[label] = [made / t for t in times]
        mean = statistics.mean(rates[label])
        spread = f"{min(rates[label]):.1f}-{max(rates[label]):.1f}"
        print(
            f"  {label:>20}: {mean:6.1f} transitions/s (rounds {spread}), "
            f"{statistics.mean(times):6.1f} s per run; {TARGET:,} transitions would take "
            f"{TARGET / mean / 60:5.1f} min"
        )
    means = {label: statistics.mean(r) for label, r in rates.items()}
    base = f"{min(counts)} worker(s)"
    for w in counts:
        if f"{w} worker(s)" != base:
            gain = means[f"{w} worker(s)"] / means[base]
            print(f"  speed-up of {w} workers over {min(counts)}: {gain:.2f}x")
    if args.ray:
        pool = f"{os.cpu_count()} worker(s)"
        if pool in means:
            per_round = [r / p for r, p in zip(rates[ray_label], rates[pool], strict=True)]
            print(
                f"  Ray / {pool}: {means[ray_label] / means[pool]:.2f} of the pool's rate "
                f"(per round {', '.join(f'{x:.2f}' for x in per_round)})"
            )
        print(
            f"  Ray start-up and shutdown (apart from the runs above): "
            f"{statistics.mean(startups):.1f} s mean ({min(startups):.1f}-{max(startups):.1f})"
        )
    print(f"  {_load()}")


if __name__ == "__main__":
    main()
