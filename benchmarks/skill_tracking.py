"""How well the simulated skills do what they are told, and what a transition costs.

Runs random skills (half pushes, half pick-and-place onto free spots) in
worlds of all three families with a fixed seed, and prints the tracking error
of each skill (achieved minus commanded parameters), success rates, and the
time of each stage of a data-collection transition: skill (with settling),
render, scene conversion, labels.

    .venv/bin/python benchmarks/skill_tracking.py [--skills 200] [--seed 0]
"""

from __future__ import annotations

import argparse
import math
import re
import time
from collections import defaultdict

import numpy as np

from neurosym.sim.camera import render
from neurosym.sim.furniture import FAMILIES
from neurosym.sim.labels import compute_labels
from neurosym.sim.proposals import random_pick_place, random_push
from neurosym.sim.scenes import generate_world, scene_from_world

SKILLS_PER_EPISODE = 5


def percentile_line(label: str, values: list[float], unit: str, scale: float = 1.0) -> str:
    if not values:
        return f"  {label:<34} (none)"
    v = np.asarray(values) * scale
    return (
        f"  {label:<34} median {np.median(v):7.2f} {unit}   p90 {np.percentile(v, 90):7.2f} {unit}"
        f"   (n={len(v)})"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skills", type=int, default=200, help="number of skills to run")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    rng = np.random.default_rng(args.seed)
    errors: dict[str, list[float]] = defaultdict(list)
    ok_count: dict[str, int] = defaultdict(int)
    tried: dict[str, int] = defaultdict(int)
    reasons: dict[str, int] = defaultdict(int)
    times: dict[str, list[float]] = defaultdict(list)
    done, episode = 0, 0
    while done < args.skills:
        family = FAMILIES[episode % len(FAMILIES)]
        t0 = time.perf_counter()
        world = generate_world(family, args.seed * 100_000 + episode)
        times["episode generation"].append(time.perf_counter() - t0)
        episode += 1
        with world:
            for k in range(SKILLS_PER_EPISODE):
                if done >= args.skills:
                    break
                propose = random_push if k % 2 == 0 else random_pick_place
                proposal = propose(world, rng)
                if proposal is None:
                    reasons[f"{propose.__name__}: no proposal"] += 1
                    continue
                before = world.pose(proposal.object)[1]
                t0 = time.perf_counter()
                result = proposal.execute(world)
                t1 = time.perf_counter()
                if result.skill == "pick_place" and result.ok:
                    after = world.pose(proposal.object)[1]
                    turn = 2 * math.acos(min(1.0, abs(float(np.dot(before, after)))))
                    errors["pick_place turn"].append(math.degrees(turn))
                obs = render(world)
                t2 = time.perf_counter()
                scene_from_world(world, obs)
                t3 = time.perf_counter()
                compute_labels(world, obs)
                t4 = time.perf_counter()
                times["skill (incl. settle)"].append(t1 - t0)
                times["render"].append(t2 - t1)
                times["scene conversion"].append(t3 - t2)
                times["labels"].append(t4 - t3)
                times["transition"].append(t4 - t0)
                times[f"{result.skill} skill"].append(t1 - t0)
                done += 1
                tried[result.skill] += 1
                if result.ok:
                    ok_count[result.skill] += 1
                    errors[result.skill].append(result.error)
                else:
                    why = re.sub(r"-?\d+\.\d+", "#", result.reason.replace(proposal.object, "<o>"))
                    reasons[f"{result.skill}: {why}"] += 1

    print(f"{done} skills in {episode} episodes, seed {args.seed}\n")
    print("tracking error (successful skills)")
    print(percentile_line("pick_place bottom-centre error", errors["pick_place"], "cm", 100))
    print(percentile_line("pick_place orientation change", errors["pick_place turn"], "deg"))
    print(percentile_line("push displacement error", errors["push"], "cm", 100))
    print("\nsuccess rate")
    for skill in ("pick_place", "push"):
        n = tried[skill]
        rate = ok_count[skill] / n if n else float("nan")
        print(f"  {skill:<12} {ok_count[skill]}/{n} = {rate:.0%}")
    if reasons:
        print("  failures / skipped:")
        for why, n in sorted(reasons.items(), key=lambda kv: -kv[1]):
            print(f"    {n:4d}  {why}")
    print("\ntime per stage (one core)")
    for stage in (
        "pick_place skill",
        "push skill",
        "skill (incl. settle)",
        "render",
        "scene conversion",
        "labels",
        "transition",
        "episode generation",
    ):
        v = np.asarray(times[stage]) * 1000
        if len(v):
            print(
                f"  {stage:<22} mean {v.mean():6.1f} ms   median {np.median(v):6.1f} ms"
                f"   p90 {np.percentile(v, 90):6.1f} ms"
            )
    per_transition = np.mean(times["transition"]) + np.sum(times["episode generation"]) / done
    print(
        f"\n  {1000 * per_transition:.1f} ms per transition with episode generation amortised "
        f"({SKILLS_PER_EPISODE} skills per episode): {2 / per_transition:.0f} transitions/s "
        "with 2 workers on 2 cores"
    )


if __name__ == "__main__":
    main()
