"""``neurosym check`` (unit-test predicates on a scene) and ``neurosym parse``."""

from __future__ import annotations

import argparse
import json
import sys

from neurosym.checking import GROUNDINGS, check_goal, format_table
from neurosym.lang.domain import default_domain, load_domain
from neurosym.lang.goal import SECTIONS, load_goal
from neurosym.scene import load_scene


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "check",
        help="evaluate each literal of a goal file on a scene (exit 1 if any fails)",
        description="Evaluate each literal of EXPECT on SCENE and print a table. Exit status "
        "0 when the expectations hold, 1 when any fails, 2 on bad input.",
    )
    p.add_argument("scene", help="scene .npz file")
    p.add_argument("expect", help="goal-language file of literals expected to hold, or a PDDL "
                   "problem file (its :init facts are the expectations; docs/pddl.md)")
    p.add_argument("--section", choices=SECTIONS, default="init",
                   help="for a PDDL problem file: check its :init facts or its :goal")
    p.add_argument("--domain", help="domain file (default: the shipped tabletop domain)")
    p.add_argument(
        "--grounding",
        choices=GROUNDINGS,
        default="geometric",
        help="geometric: the definitions on the points' boxes; model: the learned classifiers",
    )
    p.add_argument("--model", help="model directory for --grounding model (default: shipped)")
    p.add_argument(
        "--json",
        action="store_true",
        help='print only one JSON object: {"format": "neurosym.check/1", "holds", "score", '
        '"literals": [{"literal", "atom", "value" (the atom\'s), "expected" (false for a '
        'not), "pass"}], "alternatives": [{"literals" (positions in literals), "holds", '
        '"score", "chosen"}]}',
    )
    p.set_defaults(handler=run_check)

    q = sub.add_parser("parse", help="print the ground literals a goal file compiles to")
    q.add_argument("goal", help="goal-language file")
    q.add_argument("--scene", required=True, help="scene .npz file whose segments it names")
    q.add_argument("--domain", help="domain file (default: the shipped tabletop domain)")
    q.add_argument(
        "--json",
        action="store_true",
        help='print only one JSON object: {"format": "neurosym.parse/1", "goal" (the file), '
        '"alternatives": [[{"literal", "predicate", "args" (segment names), "positive"}]], '
        '"notes"}; notes also go to stderr',
    )
    q.set_defaults(handler=run_parse)


def _domain(path: str | None):
    return load_domain(path) if path else default_domain()


def _print_notes(goal) -> None:
    for note in goal.notes:
        print(note.render(), file=sys.stderr)


def run_check(args: argparse.Namespace) -> int:
    scene = load_scene(args.scene)
    domain = _domain(args.domain)
    goal = load_goal(args.expect, scene, domain, section=args.section)
    _print_notes(goal)
    result = check_goal(scene, goal, domain, args.grounding, args.model)
    if args.json:
        print(json.dumps(result.as_json(), indent=2))
    else:
        print(format_table(result, probabilities=args.grounding == "model"))
    return 0 if result.holds else 1


def run_parse(args: argparse.Namespace) -> int:
    scene = load_scene(args.scene)
    domain = _domain(args.domain)
    goal = load_goal(args.goal, scene, domain)
    _print_notes(goal)
    if args.json:
        print(json.dumps(parse_json(goal, scene, args.goal), indent=2))
        return 0
    for k, disjunct in enumerate(goal.disjuncts):
        if len(goal.disjuncts) > 1:
            print(f"disjunct {k + 1}:")
        for lit in disjunct:
            args_text = ", ".join(f"{scene.names[i]}#{i}" for i in lit.args)
            sign = "" if lit.positive else "not "
            print(f"  {sign}{lit.predicate}({args_text})")
    return 0


def parse_json(goal, scene, path: str) -> dict:
    """``neurosym parse --json``'s object: the ground literals of each alternative."""
    return {
        "format": "neurosym.parse/1",
        "goal": path,
        "alternatives": [
            [
                {
                    "literal": lit.text,
                    "predicate": lit.predicate,
                    "args": [scene.names[i] for i in lit.args],
                    "positive": lit.positive,
                }
                for lit in disjunct
            ]
            for disjunct in goal.disjuncts
        ],
        "notes": [note.render() for note in goal.notes],
    }
