"""Planning on task families beyond the standard set, with default flags, on a fresh seed.

Four families (``neurosym tasks``), each made in the simulator and run open loop and
closed loop (with the object memory, as ``neurosym run`` does) with eRDTransformer +
best-first and ``neurosym solve``'s default budget (the depth, nodes and seconds follow
each goal):

- ``one support``: every witness step puts its object on or into one support
  (several objects onto one shelf layer, table or tray), k = 2..4;
- ``not a box``: the procedural furniture that is not a box (L-shaped,
  notched, cut-out and recessed desk tops, stacked and wall-mounted boards,
  turned shelves, cabinets and tables; docs/furniture.md), k = 1..4;
- ``long``: table and drawer worlds with more objects, k = 5, 6, 8 (a shelf's layers hide
  too many of eight objects from the camera for a task to name them all);
- ``unseen``: the furniture family, camera range and objects that the shipped model was
  not trained on (proc_desk, the ``heldout`` camera range, the extended library's
  held-out objects), through the noisy sensor, k = 1..4.

For each it reports both directions of the planner's verdict per k: how often
a plan reported found reaches the goal in physics, and how often, of all
tasks, "no plan" was said while the best partial plan would have reached it
(``neurosym.bench.report.verdict_table``).  Writes the "## Planning on new task
families" section of benchmarks/RESULTS.md.

    .venv/bin/python benchmarks/planning_families.py [--seed 11] [--n 10] [--workers 2]
        [--families one_support,not_a_box,long,unseen]
"""

from __future__ import annotations

import argparse
import datetime
import sys
import time
from pathlib import Path

from planning import machine, replace_section

from neurosym.bench.evaluate import EvalConfig, evaluate
from neurosym.bench.report import detail_table, success_table, summarize, verdict_table
from neurosym.bench.tasks import TaskSettings, generate_tasks
from neurosym.errors import NeurosymError
from neurosym.resources import default_model_dir

HERE = Path(__file__).resolve().parent
SECTION = "## Planning on new task families"
ORIGINAL = ("shelf", "table", "drawer")
NOT_A_BOX = ("proc_desk", "proc_boards", "proc_shelf", "proc_cabinet", "proc_table")
#: The family `make model` holds out of its training data.
HELD_OUT_FAMILY = "proc_desk"


def family_settings(name: str, n: int, seed: int) -> TaskSettings:
    """The task set of one family (see the module docstring)."""
    if name == "one_support":
        return TaskSettings((2, 3, 4), n, ORIGINAL, "heldout", seed, "one_support")
    if name == "not_a_box":
        return TaskSettings((1, 2, 3, 4), n, NOT_A_BOX, "heldout", seed)
    if name == "long":
        return TaskSettings((5, 6, 8), n, ("table", "drawer"), "heldout", seed)
    if name == "unseen":
        return TaskSettings(
            (1, 2, 3, 4), n, (HELD_OUT_FAMILY,), "heldout", seed,
            camera="heldout", library="extended", noise=True,
        )  # fmt: skip
    raise SystemExit(f"unknown family {name!r}; expected one_support, not_a_box, long or unseen")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--families", type=lambda s: s.split(","), default=["one_support", "not_a_box", "long"]
    )
    ap.add_argument("--n", type=int, default=10, help="tasks per plan length")
    ap.add_argument("--seed", type=int, default=11, help="a seed no setting was tuned on")
    ap.add_argument("--model", type=Path, default=default_model_dir())
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--no-closed-loop", dest="closed_loop", action="store_false")
    ap.add_argument("--out", type=Path, default=Path("runs/bench-families"))
    ap.add_argument("--results", type=Path, default=HERE / "RESULTS.md")
    ap.add_argument("--quiet", action="store_true", help="no progress bars")
    args = ap.parse_args()
    from tqdm import tqdm

    start = time.perf_counter()
    command = ".venv/bin/python benchmarks/planning_families.py " + " ".join(sys.argv[1:])
    lines = [
        SECTION,
        "",
        "eRDTransformer + best-first with the default budget (depth, nodes and seconds follow",
        "the goal), plans executed in physics and the goal checked on full geometry.",
        "\"found, reached\": plans reported found that reach the goal; \"false no plan\": of all",
        "tasks, those reported \"no plan\" whose best partial plan reached the goal anyway.",
        "",
        f"- command: `{command.strip()}`",
        f"- machine: {machine()}",
        f"- date: {datetime.date.today().isoformat()}",
        "",
    ]
    configs = [("open loop", EvalConfig(model=str(args.model)))]
    if args.closed_loop:
        closed = EvalConfig(model=str(args.model), closed_loop=True, memory=True)
        configs.append(("closed loop with memory", closed))
    for family in args.families:
        settings = family_settings(family, args.n, args.seed)
        folder = args.out / f"{family}_n{args.n}_s{args.seed}"

        def progress(total: int, initial: int, desc: str = family):
            return tqdm(total=total, initial=initial, desc=desc, disable=args.quiet)

        made = time.perf_counter()
        tasks = generate_tasks(folder, settings, progress=progress)
        made = time.perf_counter() - made
        summaries = []
        for label, config in configs:
            results = evaluate(tasks, config, folder / "results" / label.replace(" ", "_"),
                               args.workers, progress=progress)  # fmt: skip
            summaries.append(summarize(f"{family}, {label}", results))
            print(f"{family}, {label}: {summaries[-1].overall.cell()}", flush=True)
        lines += [
            f"### {family.replace('_', ' ')}",
            "",
            f"k = {', '.join(map(str, settings.ks))}; {settings.n} tasks per k; environments "
            f"{', '.join(settings.envs)}; {settings.split} objects ({settings.library} "
            f"library); {settings.camera} camera range; "
            f"{'noisy' if settings.noise else 'clean'} sensor; seed {settings.seed}; "
            f"task family {settings.family}; tasks made in {made / 60:.1f} min.",
            "",
            success_table(summaries),
            "",
            verdict_table(summaries),
            "",
            detail_table(summaries),
            "",
        ]
    lines.append(f"This invocation: {(time.perf_counter() - start) / 60:.1f} min wall-clock.")
    text = "\n".join(lines) + "\n"
    replace_section(args.results, text, SECTION)
    print(text)


if __name__ == "__main__":
    try:
        main()
    except NeurosymError as exc:  # a family that cannot be made on this seed, say
        print(f"planning_families.py: {exc}", file=sys.stderr)
        sys.exit(2)
