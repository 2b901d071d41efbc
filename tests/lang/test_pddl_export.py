"""The PDDL export (:mod:`neurosym.lang.pddl_export`) read back by two PDDL libraries,
the ``pddl`` package and unified-planning, and by neurosym itself, and evaluated by
unified-planning's simulator against neurosym's own grounding."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from langkit import make_scene

from neurosym.checking import check_goal, geometric_probabilities
from neurosym.grounding import BELIEF, literal_probabilities
from neurosym.lang.domain import default_domain, parse_domain
from neurosym.lang.goal import compile_goal, load_goal, scene_info
from neurosym.lang.pddl_export import (
    ExportError,
    domain_text,
    holding_facts,
    problem_text,
)
from neurosym.scene import load_scene

pddl_parser = pytest.importorskip("pddl.parser.domain")
pddl_problem_parser = pytest.importorskip("pddl.parser.problem")
up_io = pytest.importorskip("unified_planning.io")
up_environment = pytest.importorskip("unified_planning.environment")
up_simulator = pytest.importorskip("unified_planning.engines.sequential_simulator")
up_plans = pytest.importorskip("unified_planning.plans")

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
FAMILIES = ("shelf", "table", "drawer")
DOMAIN = default_domain()


def export(family: str, goal_file: str | None, inline: bool = False):
    scene = load_scene(EXAMPLES / family / "scene.npz")
    rel, movable = geometric_probabilities(scene, DOMAIN)
    goal = load_goal(EXAMPLES / family / goal_file, scene, DOMAIN) if goal_file else None
    facts = holding_facts(DOMAIN, scene.names, rel, movable, BELIEF)
    info = scene_info(scene, DOMAIN)
    problem = problem_text(family, DOMAIN, info, facts, goal, inline_derived=inline)
    return scene, goal, facts, domain_text(DOMAIN, inline_derived=inline), problem


def read_up(domain: str, problem: str):
    """unified-planning's reader.  Its default refuses a type and a predicate of one name
    (PDDL keeps them apart); neurosym has both a type and a head called movable."""
    env = up_environment.get_environment()  # UP's grounder uses the global one anyway
    before = env.error_used_name
    env.error_used_name = False
    try:
        with pytest.warns(UserWarning, match="Name movable already defined"):
            return up_io.PDDLReader(environment=env).parse_problem_string(domain, problem)
    finally:
        env.error_used_name = before


@pytest.mark.parametrize("inline", [False, True])
@pytest.mark.parametrize("family", FAMILIES)
@pytest.mark.parametrize("goal_file", ["goal.g", "expect.g", "problem.pddl", None])
def test_the_pddl_package_reads_the_export(family, goal_file, inline):
    scene, goal, facts, domain_pddl, problem_pddl = export(family, goal_file, inline)
    domain = pddl_parser.DomainParser()(domain_pddl)
    assert domain.name == "tabletop"
    assert {a.name for a in domain.actions} == {"pick_place", "push"}
    assert {p.predicate.name for p in domain.derived_predicates} == (
        set() if inline else {"on", "supported", "clear", "empty"})
    problem = pddl_problem_parser.ProblemParser()(problem_pddl)
    assert sorted(o.name for o in problem.objects) == sorted(scene.names)
    assert len(problem.init) == len(facts) > 0
    types = {o.name: set(o.type_tags) for o in problem.objects}
    assert types == {n: {t} for n, t in zip(scene.names, scene.types, strict=True)}


@pytest.mark.parametrize("family", FAMILIES)
@pytest.mark.parametrize("goal_file", ["goal.g", "expect.g"])
def test_unified_planning_reads_the_inlined_export_and_agrees_on_the_goal(family, goal_file):
    """UP's simulator decides the goal on :init as neurosym's check does on the scene."""
    scene, goal, facts, domain_pddl, problem_pddl = export(family, goal_file, inline=True)
    problem = read_up(domain_pddl, problem_pddl)
    assert sorted(o.name for o in problem.all_objects) == sorted(scene.names)
    sim = up_simulator.UPSequentialSimulator(problem)
    state = sim.get_initial_state()
    holds = check_goal(scene, goal, DOMAIN).holds
    assert sim.is_goal(state) == holds
    assert holds == (goal_file == "expect.g")  # a goal still to reach; expectations that hold


@pytest.mark.parametrize("family", FAMILIES)
def test_unified_planning_applies_actions_where_neurosym_says_clear(family):
    """The (= ...) guards make PDDL skip the self-binding that neurosym skips."""
    scene, _, _, domain_pddl, problem_pddl = export(family, None, inline=True)
    problem = read_up(domain_pddl, problem_pddl)
    sim = up_simulator.UPSequentialSimulator(problem)
    state = sim.get_initial_state()
    push = problem.action("push")
    rel, movable = geometric_probabilities(scene, DOMAIN)
    verdicts = []
    for i, name in enumerate(scene.names):
        if scene.kind[i] != "object":
            continue
        clear = compile_goal(f"clear({name})", scene, DOMAIN)
        p = literal_probabilities(clear, DOMAIN, rel, movable)[0]
        verdicts.append(bool(p >= BELIEF))
        step = up_plans.ActionInstance(push, (problem.object(name),))
        assert sim.is_applicable(state, step) == verdicts[-1], name
    assert verdicts  # each example has movable objects to push


def test_a_disjunctive_goal_is_exported_as_its_alternatives():
    scene = make_scene(unobserved=())
    goal = compile_goal("on(can, table) or (on(red_box, table), not left(can, red_box))",
                        scene, DOMAIN)
    info = scene_info(scene, DOMAIN)
    text = problem_text("p", DOMAIN, info, [], goal)
    assert ("(:goal (or (and (on can table)) (and (on red_box table) (not (left can red_box))))))"
            in text)
    problem = read_up(domain_text(DOMAIN, inline_derived=True),
                      problem_text("p", DOMAIN, info, [], goal, inline_derived=True))
    assert "or" in str(problem.goals[0])


@pytest.mark.parametrize("family", FAMILIES)
def test_neurosym_reads_its_own_export_back(family):
    scene, goal, facts, _, problem_pddl = export(family, "goal.g")
    assert compile_goal(problem_pddl, scene, DOMAIN) == goal
    init = compile_goal(problem_pddl, scene, DOMAIN, section="init")
    assert len(init.literals) == len(facts)
    assert check_goal(scene, init, DOMAIN).holds


def test_derived_bodies_get_guards_and_inlining_renames_captured_variables():
    domain = parse_domain("""(define (domain d)
      (:relations above contact)
      (:derived (on ?a ?b) (and (above ?a ?b) (contact ?a ?b)))
      (:derived (covered ?a) (exists (?x - movable) (on ?x ?a)))
      (:skill lift :object (?x - movable) :parameters ((z 0 1))
        :precondition (forall (?y - movable) (not (covered ?y))) :doc "lift x"))""")
    axioms = domain_text(domain)
    assert "(:derived (covered ?a - segment)\n    (exists (?x - movable) " \
           "(and (not (= ?x ?a)) (on ?x ?a))))" in axioms
    inlined = domain_text(domain, inline_derived=True)
    assert (":precondition (forall (?y - movable) (not (exists (?x - movable) "
            "(and (not (= ?x ?y)) (and (above ?x ?y) (contact ?x ?y))))))") in inlined
    pddl_parser.DomainParser()(axioms)
    pddl_parser.DomainParser()(inlined)


def test_names_pddl_cannot_hold_are_refused():
    scene = make_scene(names=("_red", "table"), kinds=("object", "environment"), unobserved=())
    with pytest.raises(ExportError, match="segment name '_red' is not a PDDL name"):
        problem_text("p", DOMAIN, scene_info(scene, DOMAIN), [], None)
    scene = make_scene(names=("Box", "box"), kinds=("object", "environment"), unobserved=())
    with pytest.raises(ExportError, match="'Box' and 'box' differ only in case"):
        problem_text("p", DOMAIN, scene_info(scene, DOMAIN), [], None)


def test_holding_facts_follow_the_threshold_and_skip_self_pairs():
    names = ("a", "b")
    rel = np.zeros((2, 2, len(DOMAIN.relations)))
    rel[0, 1, DOMAIN.relation_index("left")] = 0.5
    rel[1, 0, DOMAIN.relation_index("right")] = 0.49
    rel[0, 0, DOMAIN.relation_index("contact")] = 1.0
    facts = holding_facts(DOMAIN, names, rel, np.array([0.9, 0.1]), 0.5)
    assert [(f.predicate, f.args) for f in facts] == [("movable", ("a",)), ("left", ("a", "b"))]
