"""Data-collection throughput: transitions per second with 1 and with 2 worker processes.

Runs ``neurosym.sim.collect.collect`` twice with the same settings into temporary
folders (all three families and the CLI's defaults: 4 skills per episode, 128
points per segment, the sensor noise model on) and prints the rate of each, the
speed-up of the second, and how long a 20,000-transition dataset would take at
each rate.  Worker start-up (spawned processes import the package) counts, as it
does for a real run.  The machine's load average is printed first: other work on
it slows both runs.

    .venv/bin/python benchmarks/collect_throughput.py [--transitions 400] [--workers 1,2]
        [--no-noise]
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile
import time

from neurosym.sim.collect import CollectSettings, collect

TARGET = 20_000


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--transitions", type=int, default=400)
    parser.add_argument("--steps", type=int, default=4, help="skills per episode")
    parser.add_argument("--points", type=int, default=128)
    parser.add_argument("--episodes-per-shard", type=int, default=10)
    parser.add_argument("--workers", default="1,2", help="comma-separated worker counts")
    parser.add_argument("--seed", type=int, default=0)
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
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    print(
        f"{episodes} episodes x {args.steps} steps = {episodes * args.steps} transitions, "
        f"{settings.shards} shards, {args.points} points, noise {'on' if args.noise else 'off'}; "
        f"{os.cpu_count()} cores, "
        f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}"
    )
    rates = {}
    for workers in (int(w) for w in args.workers.split(",")):
        with tempfile.TemporaryDirectory(prefix="collect_bench_") as out:
            start = time.perf_counter()
            manifest = collect(out, settings, workers=workers, progress=False)
            seconds = time.perf_counter() - start
        rates[workers] = manifest["transitions"] / seconds
        print(
            f"  {workers} worker(s): {manifest['transitions']} transitions in {seconds:6.1f} s"
            f" = {rates[workers]:6.1f} transitions/s; {TARGET:,} transitions would take "
            f"{TARGET / rates[workers] / 60:5.1f} min"
        )
    base = min(rates)
    for workers, rate in rates.items():
        if workers != base:
            print(f"  speed-up of {workers} workers over {base}: {rate / rates[base]:.2f}x")


if __name__ == "__main__":
    main()
