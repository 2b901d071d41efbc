"""``neurosym train`` and ``neurosym evaluate-model``: the learned half of the planner."""

from __future__ import annotations

import argparse
import json

from neurosym.atomic import write_text
from neurosym.errors import NeurosymError


def register(sub: argparse._SubParsersAction) -> None:
    t = sub.add_parser(
        "train",
        help="train an eRDTransformer or eRD-GNN on a collected dataset",
        description="Train on DATA (from 'neurosym collect'); RUN receives the best checkpoint "
        "(config.json + model.safetensors), log.csv, curves.png and metrics.json. Validation "
        "uses the held-out-object episodes.",
    )
    t.add_argument("--data", required=True, help="dataset folder")
    t.add_argument("--arch", choices=("erdt", "gnn"), default="erdt")
    t.add_argument("--out", required=True, help="run folder to write")
    t.add_argument("--epochs", type=int, default=30)
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--batch-size", type=int, default=32)
    t.add_argument("--lr", type=float, default=1e-3)
    t.add_argument("--patience", type=int, default=5, help="epochs without improvement")
    t.add_argument("--threads", type=int, default=None, help="torch threads (default: cores)")
    t.add_argument(
        "--time-limit",
        type=float,
        default=None,
        help="stop before an epoch that would end after this many seconds",
    )
    t.add_argument("--model-json", default="{}", help="sizes, e.g. '{\"width\": 64}'")
    t.add_argument(
        "--val-fraction",
        type=float,
        default=0.0,
        help="share of the training-object episodes also held back for validation",
    )
    t.add_argument(
        "--resume",
        action="store_true",
        help="continue the run in --out from its last completed epoch (the same data and "
        "settings; --threads and --time-limit may change)",
    )
    t.add_argument("--quiet", action="store_true", help="no progress bar")
    t.set_defaults(handler=run_train)

    e = sub.add_parser(
        "evaluate-model",
        help="relation F1 now and after 1-3 predicted steps, pose error, movable accuracy",
        description="Relation F1 at the observed step and after 1-3 predicted steps, per "
        "environment family, object split and (where the dataset marks one) held-out "
        "furniture family, and per pair class (object-object, object-environment, "
        "environment-environment); pose error and movable accuracy.",
    )
    e.add_argument("run", help="model directory (a training run or the shipped model)")
    e.add_argument("--data", required=True, help="dataset folder")
    e.add_argument(
        "--split",
        choices=("heldout", "train", "all"),
        default="heldout",
        help="which episodes to evaluate (default: held-out objects)",
    )
    e.add_argument("--out", help="also write the metrics as JSON here")
    e.add_argument(
        "--json",
        action="store_true",
        help='print only one JSON object: {"format": "neurosym.model-metrics/1"} and the '
        "metrics --out writes, instead of the tables",
    )
    e.set_defaults(handler=run_evaluate)


def run_train(args: argparse.Namespace) -> int:
    from neurosym.model.train import train
    from neurosym.outputs import check_outputs

    check_outputs([args.data], {}, folders={"--out": args.out})
    try:
        overrides = json.loads(args.model_json)
    except json.JSONDecodeError as exc:
        raise NeurosymError(f"--model-json is not valid JSON ({exc.msg}).") from None
    if not isinstance(overrides, dict):
        raise NeurosymError("--model-json must be a JSON object of model sizes.")
    metrics = train(
        args.data,
        args.arch,
        args.out,
        args.epochs,
        args.seed,
        batch_size=args.batch_size,
        lr=args.lr,
        patience=args.patience,
        model_overrides=overrides,
        threads=args.threads,
        progress=not args.quiet,
        time_limit=args.time_limit,
        val_fraction=args.val_fraction,
        resume=args.resume,
    )
    if not metrics:  # a rank other than 0 under torchrun: rank 0 reports
        return 0
    print(
        f"{args.out}: best epoch {metrics['best_epoch']} of {metrics['epochs_run']}, "
        f"{metrics['seconds']:.0f} s; metrics in {args.out}/metrics.json"
    )
    return 0


def run_evaluate(args: argparse.Namespace) -> int:
    import numpy as np

    from neurosym.model.checkpoint import load_model
    from neurosym.model.data import load_episodes
    from neurosym.model.evaluate import (
        evaluate_episodes,
        format_confusion,
        format_pair_classes,
        format_report,
    )
    from neurosym.outputs import check_outputs

    check_outputs([args.run, args.data], {"--out": args.out})
    model = load_model(args.run)
    manifest, episodes = load_episodes(args.data)
    if manifest.relations != model.config.relations:
        raise NeurosymError(
            f"{args.data}: the dataset's relations {list(manifest.relations)} differ from the "
            f"model's {list(model.config.relations)}."
        )
    held = np.asarray(episodes.heldout, bool)
    chosen = {
        "heldout": np.flatnonzero(held),
        "train": np.flatnonzero(~held),
        "all": np.arange(len(held)),
    }[args.split]
    if not len(chosen):
        raise NeurosymError(f"{args.data}: no {args.split} episodes to evaluate.")
    metrics = evaluate_episodes(model, manifest, episodes, chosen)
    if args.out:
        write_text(args.out, json.dumps(metrics, indent=2) + "\n")
    if args.json:
        print(json.dumps({"format": "neurosym.model-metrics/1", **metrics}, indent=2))
        return 0
    print(format_report(metrics))
    print()
    print(format_pair_classes(metrics))
    print()
    print(format_confusion(metrics))
    return 0
