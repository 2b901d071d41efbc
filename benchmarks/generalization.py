"""Generalisation splits: relation F1 of the shipped models on worlds they never saw.

Collects small datasets, one per split, each from its own seed (noise model on, as
`neurosym collect` does by default), and evaluates four models on every episode of
each, with `neurosym evaluate-model`'s metrics (`neurosym.model.evaluate`): the shipped
default eRDTransformer (neurosym/models/default, `make model`) and the eRD-GNN trained
on the same diverse, noisy worlds (benchmarks/models/gnn_diverse, `make model-gnn`),
and the first shipped model and its GNN, trained on clean renders of the original
worlds (benchmarks/models/erdt_original and gnn, `make model-original`), plus any
`--compare` models.  The splits are relative to what `make model` trains on
(`TRAIN_ENVS`, the `train` camera range, the extended library's training objects):

| split | furniture | camera | objects |
| --- | --- | --- | --- |
| original worlds | shelf, table, drawer | default | classic, training split |
| in distribution | the training families | train | extended, training split |
| held-out family | the held-out family | train | extended, training split |
| held-out camera | the training families | heldout | extended, training split |
| held-out objects | the training families | train | extended, held-out split |
| all three | the held-out family | heldout | extended, held-out split |

"Original worlds" is what the first model was trained on (and the worlds of the
project's planning benchmark); half of the `train` range is that camera.  Each split's
command line is printed, so a dataset can be made again with `neurosym collect`; a
folder that already holds a split's data is reused.  Also times one noisy observation
at 320x240 and at 640x480 (the camera ranges' extremes) to show what larger images cost
a collection.

    .venv/bin/python benchmarks/generalization.py [--episodes 400] [--steps 3]
        [--workers 2] [--heldout-family proc_desk] [--out data/generalization-train]
        [--compare NAME=DIR ...]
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
#: The families `make model` collects (the Makefile's TRAIN_ENVS).
TRAIN_ENVS = ("shelf", "table", "drawer", "proc_shelf", "proc_cabinet", "proc_table", "proc_boards")
MODELS = {
    "erdt (default)": default_model_dir(),
    "gnn (diverse)": Path("benchmarks/models/gnn_diverse"),
    "erdt (original)": Path("benchmarks/models/erdt_original"),
    "gnn (original)": Path("benchmarks/models/gnn"),
}


@dataclass(frozen=True)
class Split:
    name: str
    envs: str  # "original", "train" or "held"
    camera: str
    objects: str  # "train" or "heldout"
    library: str
    seed: int  # the split's own seed, used for no other data


SPLITS = (
    Split("original worlds", "original", "default", "train", "classic", 1400),
    Split("in distribution", "train", "train", "train", "extended", 1401),
    Split("held-out family", "held", "train", "train", "extended", 1402),
    Split("held-out camera", "train", "heldout", "train", "extended", 1403),
    Split("held-out objects", "train", "train", "heldout", "extended", 1404),
    Split("all three", "held", "heldout", "heldout", "extended", 1405),
)


def settings_of(split: Split, args: argparse.Namespace) -> CollectSettings:
    envs = {"original": ORIGINAL, "train": TRAIN_ENVS, "held": (args.heldout_family,)}
    base = CollectSettings(
        envs=envs[split.envs],
        episodes=args.episodes,
        steps=args.steps,
        seed=split.seed,
        episodes_per_shard=25,
        noise=True,
        camera=split.camera,
        object_split=split.objects,
        object_library=split.library,
    )
    return replace(base, heldout_family=args.heldout_family) if split.envs == "held" else base


def folder_of(split: Split, root: Path) -> Path:
    return root / split.name.replace(" ", "_").replace("-", "")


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
    confusion = steps["0"]["confusion"]
    row["positives_t0"] = {r: c["tp"] + c["fn"] for r, c in confusion.items()}
    return row


def cell(v: float | None) -> str:
    return "-" if v is None else f"{v:.3f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=400)
    parser.add_argument("--steps", type=int, default=3)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--heldout-family", default="proc_desk")
    parser.add_argument("--out", default="data/generalization-train")
    parser.add_argument(
        "--compare",
        action="append",
        default=[],
        metavar="NAME=DIR",
        help="another model to evaluate beside the shipped ones (repeatable)",
    )
    args = parser.parse_args()
    named = dict(MODELS)
    for item in args.compare:
        name, _, path = item.partition("=")
        named[name] = Path(path)
    root = Path(args.out)
    load = os.getloadavg()
    print(f"{os.cpu_count()} cores, load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    cost = render_cost()
    print(
        "one noisy observation: "
        + ", ".join(f"{k} {v * 1000:.0f} ms" for k, v in cost.items())
        + f" (x{cost['640x480'] / cost['320x240']:.2f})"
    )
    models = {name: load_model(path, expected_relations=RELATIONS) for name, path in named.items()}
    results: dict = {"render_seconds": cost, "splits": {}}
    for split in SPLITS:
        folder = folder_of(split, root)
        settings = settings_of(split, args)
        print(f"\n## {split.name}\n{command_of(settings, folder, args.workers)}", flush=True)
        manifest = collect(folder, settings, workers=args.workers, progress=False)
        run = manifest["last_run"]
        rate = run["transitions"] / run["seconds"] if run["seconds"] else float("nan")
        print(f"collected {run['transitions']} transitions, {run['seconds']:.0f} s ({rate:.1f}/s)")
        man, episodes = load_episodes(folder)
        entry = {"command": command_of(settings, folder, args.workers), "rate": rate}
        for name, model in models.items():
            metrics = evaluate_episodes(model, man, episodes)
            slug = name.replace(" ", "_").replace("(", "").replace(")", "")
            (folder / f"metrics_{slug}.json").write_text(json.dumps(metrics, indent=1))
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
        for name in models:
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
        for name in models:
            f1 = entry[name]["f1_t0"]
            print(f"| {split} | {name} | " + " | ".join(cell(f1[r]) for r in RELATIONS) + " |")
    print("\n| split | pairs at t | " + " | ".join(f"{r} positives" for r in RELATIONS) + " |")
    print("| --- | --- | " + " | ".join("---" for _ in RELATIONS) + " |")
    for split, entry in results["splits"].items():
        first = entry[next(iter(models))]
        counts = " | ".join(str(first["positives_t0"][r]) for r in RELATIONS)
        print(f"| {split} | {first['pairs_t0']} | {counts} |")


if __name__ == "__main__":
    main()
