"""``neurosym export pddl``: a scene, its domain and a goal as PDDL files (docs/pddl.md)."""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from neurosym.atomic import write_text
from neurosym.checking import GROUNDINGS, geometric_probabilities
from neurosym.grounding import BELIEF
from neurosym.lang.domain import default_domain, load_domain
from neurosym.lang.goal import load_goal, scene_info
from neurosym.lang.pddl_export import domain_text, holding_facts, problem_text
from neurosym.outputs import check_outputs
from neurosym.scene import load_scene


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("export", help="write a scene and a goal in another format (pddl)")
    formats = p.add_subparsers(dest="format", metavar="FORMAT", required=True)
    q = formats.add_parser(
        "pddl",
        help="write DIR/domain.pddl and DIR/problem.pddl",
        description="Write the domain (types, relations, derived predicates, skills as "
        "actions without symbolic effects) to DIR/domain.pddl and the scene (its segments, "
        "the relations that hold, the goal) to DIR/problem.pddl. docs/pddl.md says what is "
        "exported and what is not.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    q.add_argument("scene", help="scene .npz file")
    q.add_argument("goal", nargs="?", help="goal file (.g or a PDDL problem); without it the "
                   "problem's goal is (and)")
    q.add_argument("--out", required=True, help="folder to write domain.pddl and problem.pddl in")
    q.add_argument("--domain", help="domain file (default: the shipped tabletop domain)")
    q.add_argument("--grounding", choices=GROUNDINGS, default="geometric",
                   help="how the :init relations are decided: the scene's geometry or the "
                   f"learned model, at p >= {BELIEF}")
    q.add_argument("--model", help="model directory for --grounding model (default: shipped)")
    q.add_argument("--inline-derived", action="store_true",
                   help="expand derived predicates where they are used instead of writing "
                   ":derived axioms (for readers without axioms, e.g. unified-planning)")
    q.add_argument("--name", help="problem name (default: the scene file's name)")
    q.set_defaults(handler=run_pddl)


def run_pddl(args: argparse.Namespace) -> int:
    out = Path(args.out)
    domain_file, problem_file = out / "domain.pddl", out / "problem.pddl"
    check_outputs([args.scene, args.goal, args.domain],
                  {"--out (domain.pddl)": domain_file, "--out (problem.pddl)": problem_file})
    scene = load_scene(args.scene)
    domain = load_domain(args.domain) if args.domain else default_domain()
    if args.grounding == "geometric":
        rel, movable = geometric_probabilities(scene, domain)
    else:
        from neurosym.planner.latent import model_probabilities

        rel, movable = model_probabilities(scene, domain, args.model)
    goal = load_goal(args.goal, scene, domain, movable=movable) if args.goal else None
    for note in goal.notes if goal else ():
        print(note.render(), file=sys.stderr)
    info = scene_info(scene, domain, movable)
    facts = holding_facts(domain, scene.names, rel, movable, BELIEF)
    name = args.name or _problem_name(Path(args.scene))
    comment = (f"Scene {args.scene}: its segments, the relations that hold at p >= "
               f"{BELIEF} ({args.grounding} grounding),\nand "
               + (f"the goal {args.goal} as neurosym compiled it (ground literals, "
                  "alternatives joined by or)." if args.goal else "no goal."))
    domain_pddl = domain_text(domain, inline_derived=args.inline_derived)
    problem_pddl = problem_text(name, domain, info, facts, goal,
                                inline_derived=args.inline_derived, comment=comment)
    write_text(domain_file, domain_pddl)
    write_text(problem_file, problem_pddl)
    print(f"wrote {domain_file} and {problem_file}")
    return 0


def _problem_name(scene: Path) -> str:
    """The scene file's name as a PDDL name: ``examples/shelf/scene.npz`` is ``shelf-scene``."""
    parts = [p for p in (scene.parent.name, scene.stem) if p]
    name = re.sub(r"[^A-Za-z0-9_-]+", "-", "-".join(parts)).strip("-_")
    return name if name[:1].isalpha() else f"scene-{name}".rstrip("-")
