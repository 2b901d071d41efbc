"""``neurosym collect`` and ``neurosym dataset stats``: making and inspecting training data."""

from __future__ import annotations

import argparse
import json

from neurosym.cli.engine_args import add_ray_argument, open_engine
from neurosym.errors import NeurosymError

#: The default families (the original three); every family is in neurosym.sim.furniture.FAMILIES.
ORIGINAL_FAMILIES = ("shelf", "table", "drawer")


def _envs(text: str) -> tuple[str, ...]:
    from neurosym.sim.furniture import FAMILIES  # the simulator only when --env is given

    envs = tuple(e.strip() for e in text.split(",") if e.strip())
    bad = [e for e in envs if e not in FAMILIES]
    if bad or not envs:
        raise argparse.ArgumentTypeError(
            f"expected a comma-separated list of {', '.join(FAMILIES)}, got {text!r}"
        )
    return envs


def register(sub: argparse._SubParsersAction) -> None:
    c = sub.add_parser(
        "collect",
        help="collect a transition dataset in the simulator",
        description="Run episodes of consecutive skills in physics and write shards of "
        "observations, labels and actions (docs/ARCHITECTURE.md). Re-running the same "
        "command resumes an interrupted collection.",
    )
    c.add_argument(
        "--env",
        type=_envs,
        default=ORIGINAL_FAMILIES,
        help="comma-separated families (docs/furniture.md): shelf, table, drawer (the "
        "default), proc_shelf, proc_cabinet, proc_table, proc_desk, proc_boards",
    )
    c.add_argument("--episodes", type=int, required=True)
    c.add_argument("--steps", type=int, default=4, help="skills per episode")
    c.add_argument("--out", required=True, help="dataset folder")
    c.add_argument("--workers", type=int, default=1, help="processes (one per core)")
    add_ray_argument(c)
    c.add_argument("--seed", type=int, default=0)
    c.add_argument("--points", type=int, default=128, help="points kept per segment")
    c.add_argument(
        "--heldout-fraction",
        type=float,
        default=0.2,
        help="share of episodes drawn from the held-out object library (with --objects mixed)",
    )
    c.add_argument(
        "--objects",
        default="mixed",
        help="object split of every episode: mixed (a --heldout-fraction of episodes draws "
        "held-out objects; default), train or heldout",
    )
    c.add_argument(
        "--library",
        default="classic",
        help="object library: classic (the original objects; default) or extended (adds "
        "random_urdfs meshes, bars, thin plates, tall bottles, small and large cubes)",
    )
    c.add_argument(
        "--camera",
        default="default",
        help="camera range: default (the original narrow one), wide (an orbiting head or wrist "
        "camera), train (default and wide mixed: what make model collects) or heldout "
        "(disjoint from train); docs/ARCHITECTURE.md has the numbers",
    )
    c.add_argument(
        "--heldout-family",
        default=None,
        metavar="NAME",
        help="furniture family held out of training: recorded in the manifest, its episodes "
        "reported apart by evaluate-model",
    )
    c.add_argument(
        "--occlusion-rate",
        type=float,
        default=0.15,
        help="share of steps that try to hide an object",
    )
    c.add_argument("--episodes-per-shard", type=int, default=25)
    c.add_argument(
        "--noise",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="render through the realistic sensor model (depth noise, dropped pixels, ragged "
        "masks, cleaned as from-rgbd cleans); --no-noise for exact views (default: on)",
    )
    c.add_argument("--quiet", action="store_true", help="no progress bar")
    c.set_defaults(handler=run_collect)

    d = sub.add_parser("dataset", help="inspect a transition dataset")
    dsub = d.add_subparsers(dest="dataset_command", metavar="SUBCOMMAND", required=True)
    s = dsub.add_parser("stats", help="transitions, relation base rates, occlusion events")
    s.add_argument("folder")
    s.add_argument("--json", action="store_true", help="print only the statistics as JSON")
    s.set_defaults(handler=run_stats)


def run_collect(args: argparse.Namespace) -> int:
    from neurosym.outputs import check_outputs
    from neurosym.sim.collect import CollectSettings, collect

    check_outputs([], {}, folders={"--out": args.out})

    for name in ("episodes", "steps", "workers", "points", "episodes_per_shard"):
        if getattr(args, name) < 1:
            raise NeurosymError(f"--{name.replace('_', '-')} must be at least 1.")
    settings = CollectSettings(
        envs=args.env,
        episodes=args.episodes,
        steps=args.steps,
        seed=args.seed,
        points=args.points,
        episodes_per_shard=args.episodes_per_shard,
        heldout_fraction=args.heldout_fraction,
        occlusion_rate=args.occlusion_rate,
        noise=args.noise,
        camera=args.camera,
        object_split=args.objects,
        object_library=args.library,
        heldout_family=args.heldout_family,
    )
    with open_engine(args.workers, args.ray) as engine:
        manifest = collect(args.out, settings, progress=not args.quiet, engine=engine)
    run = manifest["last_run"]
    rate = run["transitions"] / run["seconds"] if run["seconds"] else 0.0
    startup = f", Ray start-up {engine.startup_seconds:.1f} s" if args.ray else ""
    print(
        f"{args.out}: {manifest['transitions']} transitions in {len(manifest['shards'])} shards; "
        f"this run made {run['transitions']} in {run['seconds']:.1f} s ({rate:.1f}/s, "
        f"{run['engine']}, {run['retries']} retries{startup})"
    )
    return 0


def run_stats(args: argparse.Namespace) -> int:
    from neurosym.dataset_stats import dataset_stats, format_stats

    stats = dataset_stats(args.folder)
    print(json.dumps(stats, indent=2) if args.json else format_stats(stats))
    return 0
