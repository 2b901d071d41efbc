"""Generalisation splits: relation F1 of the shipped models on worlds they never saw.

Collects five small datasets, one per split, each from its own seed (noise model on,
as `neurosym collect` does by default), and evaluates the shipped default
eRDTransformer (neurosym/models/default) and the eRD-GNN baseline
(benchmarks/models/gnn) on every episode of each, with `neurosym evaluate-model`'s
metrics (`neurosym.model.evaluate`):

| split | furniture | camera | objects |
| --- | --- | --- | --- |
| in distribution | shelf, table, drawer | default | classic, training split |
| held-out family | the held-out family | default | classic, training split |
| held-out camera | shelf, table, drawer | heldout | classic, training split |
| held-out objects | shelf, table, drawer | default | extended, held-out split |
| all three | the held-out family | heldout | extended, held-out split |

"In distribution" is the shipped models' own training distribution (the original
families, the narrow default camera, the classic training objects).  Each split's
command line is printed, so a dataset can be made again with `neurosym collect`.
Also times one noisy observation at 320x240 and at 640x480 (the camera ranges' extremes)
to show what larger images cost a collection.

    .venv/bin/python benchmarks/generalization.py [--episodes 150] [--steps 3]
        [--workers 2] [--seed 1300] [--heldout-family proc_desk] [--out data/generalization]
"""

from __future__ import annotations

import argparse
import json
import os
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from neurosym.model.checkpoint import load_model
from neurosym.model.data import load_episodes
from neurosym.model.evaluate import PAIR_CLASSES, evaluate_episodes
from neurosym.relations import RELATIONS
from neurosym.resources import default_model_dir
from neurosym.sim.camera import CameraSpec
from neurosym.sim.collect import CollectSettings, collect
from neurosym.sim.noise import SensorNoise
from neurosym.sim.scenes import generate_world, observe

ORIGINAL = ("shelf", "table", "drawer")
MODELS = {"erdt (default)": default_model_dir(), "gnn": Path("benchmarks/models/gnn")}


@dataclass(frozen=True)
class Split:
    name: str
    held_family: bool
    camera: str
    held_objects: bool


SPLITS = (
    Split("in distribution", False, "default", False),
    Split("held-out family", True, "default", False),
    Split("held-out camera", False, "heldout", False),
    Split("held-out objects", False, "default", True),
    Split("all three", True, "heldout", True),
)


def settings_of(split: Split, args: argparse.Namespace, seed: int) -> CollectSettings:
    base = CollectSettings(
        envs=(args.heldout_family,) if split.held_family else ORIGINAL,
        episodes=args.episodes,
        steps=args.steps,
        seed=seed,
        episodes_per_shard=25,
        noise=True,
        camera=split.camera,
        object_split="heldout" if split.held_objects else "train",
        object_library="extended" if split.held_objects else "classic",
    )
    return replace(base, heldout_family=args.heldout_family) if split.held_family else base


def command_of(s: CollectSettings, out: Path, workers: int) -> str:
    family = f" --heldout-family {s.heldout_family}" if s.heldout_family else ""
    return (
        f"neurosym collect --env {','.join(s.envs)} --episodes {s.episodes} --steps {s.steps} "
        f"--seed {s.seed} --episodes-per-shard {s.episodes_per_shard} --camera {s.camera} "
        f"--objects {s.object_split} --library {s.object_library}{family} "
        f"--workers {workers} --out {out}"
    )


def render_cost(repeats: int = 10) -> dict[str, float]:
    """Seconds per noisy observation (render, noise, cleaning, labels) at two image sizes."""
    out = {}
    with generate_world("table", 5, num_objects=5) as world:
        base = world.camera
        for w, h in ((320, 240), (640, 480)):
            world.camera = CameraSpec(base.eye, base.target, fov=55.0, width=w, height=h)
            rng = np.random.default_rng(0)
            observe(world, SensorNoise(), rng)  # warm-up
            start = time.perf_counter()
            for _ in range(repeats):
                observe(world, SensorNoise(), rng)
            out[f"{w}x{h}"] = (time.perf_counter() - start) / repeats
    return out


def summary(metrics: dict, group: str = "all") -> dict:
    steps = metrics["groups"][group]
    row = {"macro_f1": {s: steps[s]["macro_f1"] for s in steps}}
    row["pair_classes"] = {
        c: {s: steps[s]["pair_classes"][c]["macro_f1"] for s in steps} for c in PAIR_CLASSES
    }
    row["f1_t0"] = steps["0"]["f1"]
    row["pairs_t0"] = steps["0"]["pairs"]
    return row


def cell(v: float | None) -> str:
    return "-" if v is None else f"{v:.3f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=150)
    parser.add_argument("--steps", type=int, default=3)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=1300, help="split k uses seed + k")
    parser.add_argument("--heldout-family", default="proc_desk")
    parser.add_argument("--out", default="data/generalization")
    args = parser.parse_args()
    root = Path(args.out)
    load = os.getloadavg()
    print(f"{os.cpu_count()} cores, load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    cost = render_cost()
    print(
        "one noisy observation: "
        + ", ".join(f"{k} {v * 1000:.0f} ms" for k, v in cost.items())
        + f" (x{cost['640x480'] / cost['320x240']:.2f})"
    )
    models = {name: load_model(path, expected_relations=RELATIONS) for name, path in MODELS.items()}
    results: dict = {"render_seconds": cost, "splits": {}}
    for k, split in enumerate(SPLITS):
        folder = root / split.name.replace(" ", "_").replace("-", "")
        settings = settings_of(split, args, args.seed + k)
        print(f"\n## {split.name}\n{command_of(settings, folder, args.workers)}", flush=True)
        manifest = collect(folder, settings, workers=args.workers, progress=False)
        run = manifest["last_run"]
        rate = run["transitions"] / run["seconds"] if run["seconds"] else float("nan")
        print(f"collected {run['transitions']} transitions, {run['seconds']:.0f} s ({rate:.1f}/s)")
        man, episodes = load_episodes(folder)
        entry = {"command": command_of(settings, folder, args.workers), "rate": rate}
        for name, model in models.items():
            metrics = evaluate_episodes(model, man, episodes)
            (folder / f"metrics_{name.split()[0]}.json").write_text(json.dumps(metrics, indent=1))
            entry[name] = summary(metrics)
            s = entry[name]
            print(
                f"{name:>15}: macro-F1 t0 {cell(s['macro_f1']['0'])}  t3 {cell(s['macro_f1']['3'])}"
                + "".join(f"  {c} {cell(s['pair_classes'][c]['0'])}" for c in PAIR_CLASSES),
                flush=True,
            )
        results["splits"][split.name] = entry
    (root / "results.json").write_text(json.dumps(results, indent=1))
    print("\n| split | model | macro-F1 t | +1 | +2 | +3 | obj-obj t | obj-env t | env-env t |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for split, entry in results["splits"].items():
        for name in MODELS:
            s = entry[name]
            m = s["macro_f1"]
            pcs = " | ".join(cell(s["pair_classes"][c]["0"]) for c in PAIR_CLASSES)
            print(
                f"| {split} | {name} | {cell(m['0'])} | {cell(m['1'])} | {cell(m['2'])} "
                f"| {cell(m['3'])} | {pcs} |"
            )
    print("\n| split | model | " + " | ".join(RELATIONS) + " |")
    print("| --- | --- | " + " | ".join("---" for _ in RELATIONS) + " |")
    for split, entry in results["splits"].items():
        for name in MODELS:
            f1 = entry[name]["f1_t0"]
            print(f"| {split} | {name} | " + " | ".join(cell(f1[r]) for r in RELATIONS) + " |")


if __name__ == "__main__":
    main()
