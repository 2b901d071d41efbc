"""Compiling goals against a scene and a domain (:mod:`neurosym.lang.goal_compile`):
literals, DNF, quantifier expansion, and every kind of error and diagnostic."""

from __future__ import annotations

import numpy as np
import pytest
from langkit import ENVIRONMENT, MOVABLE, NAMES, index, make_scene

from neurosym.errors import GoalError, SceneError, Span
from neurosym.lang.domain import default_domain, parse_domain
from neurosym.lang.formula import Atom, Const
from neurosym.lang.goal import (
    MAX_DISJUNCTS,
    SceneInfo,
    compile_goal,
    load_goal,
    scene_info,
)

SCENE = make_scene()
DOMAIN = default_domain()


def texts(goal) -> list[list[str]]:
    return [[lit.text for lit in d] for d in goal.disjuncts]


def compile_error(text: str, scene=SCENE, **kw) -> GoalError:
    with pytest.raises(GoalError) as info:
        compile_goal(text, scene, DOMAIN, path="goal.g", **kw)
    return info.value


# -- literals and DNF ----------------------------------------------------------------


def test_design_example_compiles_to_one_conjunction():
    goal = compile_goal("on(red_box, shelf_bottom) and on(blue_box, shelf_bottom)\n"
                        "and not contact(can, red_box)", SCENE, DOMAIN)
    assert texts(goal) == [["on(red_box, shelf_bottom)", "on(blue_box, shelf_bottom)",
                            "not contact(can, red_box)"]]
    first, _, third = goal.literals
    assert (first.predicate, first.args, first.positive) == (
        "on", (index("red_box"), index("shelf_bottom")), True)
    assert (third.predicate, third.args, third.positive) == (
        "contact", (index("can"), index("red_box")), False)
    assert first.span == Span(1, 1, 26)
    assert goal.names == NAMES
    assert goal.diagnostics == ()


def test_or_distributes_into_alternatives():
    goal = compile_goal("(on(can, table) or on(can, shelf_bottom)) and left(can, red_box)",
                        SCENE, DOMAIN)
    assert texts(goal) == [["on(can, table)", "left(can, red_box)"],
                           ["on(can, shelf_bottom)", "left(can, red_box)"]]
    assert [lit.text for lit in goal.literals] == [
        "on(can, table)", "left(can, red_box)", "on(can, shelf_bottom)"]
    assert goal.disjunct_indices == ((0, 1), (2, 1))


def test_negation_moves_inward():
    goal = compile_goal("not (on(can, table) and left(can, red_box))", SCENE, DOMAIN)
    assert texts(goal) == [["not on(can, table)"], ["not left(can, red_box)"]]
    goal = compile_goal("not (on(can, table) or not left(can, red_box))", SCENE, DOMAIN)
    assert texts(goal) == [["not on(can, table)", "left(can, red_box)"]]


def test_alternatives_that_become_equal_are_merged():
    goal = compile_goal("(on(can, table) or (on(can, table) and left(can, red_box)))"
                        " and left(can, red_box)", SCENE, DOMAIN)
    assert texts(goal) == [["on(can, table)", "left(can, red_box)"]]


def test_repeated_literals_and_alternatives_are_merged():
    goal = compile_goal("on(can, table), on(can, table)\n"
                        "(left(can, red_box) or left(can, red_box) or "
                        "(on(can, table) and left(can, red_box)))", SCENE, DOMAIN)
    assert texts(goal) == [["on(can, table)", "left(can, red_box)"]]


def test_unary_movable_and_derived_literals():
    goal = compile_goal("movable(can) and clear(red_box) and not supported(can, table)",
                        SCENE, DOMAIN)
    assert [(lit.predicate, lit.args) for lit in goal.literals] == [
        ("movable", (index("can"),)), ("clear", (index("red_box"),)),
        ("supported", (index("can"), index("table")))]


def test_dsl_and_sexpr_compile_to_equal_goals():
    dsl = compile_goal("on(can, table) and not left(can, red_box)", SCENE, DOMAIN)
    sexpr = compile_goal("(and (on can table)\n  (not (left can red_box)))", SCENE, DOMAIN,
                         path="other.g")
    assert dsl == sexpr
    assert dsl.source != sexpr.source and sexpr.path == "other.g"


# -- quantifiers ---------------------------------------------------------------------


def test_forall_expands_over_the_type_in_scene_order():
    goal = compile_goal("forall x in movable: on(x, table)", SCENE, DOMAIN)
    assert texts(goal) == [[f"on({n}, table)" for n in MOVABLE]]
    goal = compile_goal("forall s in environment: not contact(can, s)", SCENE, DOMAIN)
    assert texts(goal) == [[f"not contact(can, {n})" for n in ENVIRONMENT]]


def test_exists_expands_to_alternatives():
    goal = compile_goal("exists s in environment: on(can, s)", SCENE, DOMAIN)
    assert texts(goal) == [["on(can, shelf_bottom)"], ["on(can, table)"]]


def test_a_binding_that_relates_a_segment_to_itself_is_skipped():
    goal = compile_goal("forall x in movable: not contact(x, can)", SCENE, DOMAIN)
    assert texts(goal) == [["not contact(red_box, can)", "not contact(blue_box, can)",
                            "not contact(ghost, can)"]]
    goal = compile_goal("forall x in movable: forall y in movable: not contact(x, y)",
                        make_scene(NAMES[:3], ("object",) * 3), DOMAIN)
    assert texts(goal) == [[f"not contact({a}, {b})" for a in NAMES[:3] for b in NAMES[:3]
                            if a != b]]


def test_the_whole_body_of_a_skipped_binding_is_skipped():
    goal = compile_goal("exists x in movable: on(x, red_box) and clear(x)", SCENE, DOMAIN)
    assert texts(goal) == [[f"on({n}, red_box)", f"clear({n})"]
                           for n in ("blue_box", "can", "ghost")]


def test_segment_ranges_over_everything_even_without_kind():
    scene = make_scene(kinds=None)
    goal = compile_goal("forall x in segment: not inside(x, table)", scene, DOMAIN)
    assert len(goal.literals) == len(NAMES) - 1
    assert goal.types is None


def test_predicted_movability_stands_in_for_a_missing_kind():
    scene = make_scene(kinds=None)
    predicted = np.array([0.9, 0.8, 0.7, 0.1, 0.2, 0.6])
    goal = compile_goal("forall x in movable: on(x, table)", scene, DOMAIN, movable=predicted)
    assert texts(goal) == [[f"on({n}, table)" for n in MOVABLE]]
    assert goal == compile_goal("forall x in movable: on(x, table)", SCENE, DOMAIN)


def test_declared_subtypes_come_from_the_scene_types_key():
    types = ("box", "box", "cylinder", "support", "support", "")
    scene = make_scene(types=types)
    goal = compile_goal("forall x in box: exists s in support: on(x, s)", scene, DOMAIN)
    assert texts(goal) == [
        ["on(red_box, shelf_bottom)", "on(blue_box, shelf_bottom)"],
        ["on(red_box, shelf_bottom)", "on(blue_box, table)"],
        ["on(red_box, table)", "on(blue_box, shelf_bottom)"],
        ["on(red_box, table)", "on(blue_box, table)"],
    ]
    info = scene_info(scene, DOMAIN)
    assert info.types[index("can")] == frozenset({"segment", "movable", "cylinder"})
    assert info.types[index("ghost")] == frozenset({"segment", "movable"})


def test_types_key_alone_tells_movability():
    scene = make_scene(kinds=None, types=("box", "box", "chip", "support", "frame", "mesh"))
    goal = compile_goal("forall x in movable: on(x, table)", scene, DOMAIN)
    assert len(goal.literals) == 4


def test_scene_info_can_be_passed_directly():
    info = SceneInfo(("a", "b"), (True, True), (frozenset({"segment", "movable"}),) * 2)
    goal = compile_goal("forall x in movable: left(x, b)", info, DOMAIN)
    assert texts(goal) == [["left(a, b)"]]


def test_compiling_a_formula_object():
    formula = Atom("on", (Const("can"), Const("table")))
    assert texts(compile_goal(formula, SCENE, DOMAIN)) == [["on(can, table)"]]


# -- errors --------------------------------------------------------------------------


def test_unknown_relation_suggests_the_closest():
    err = compile_error("on(can, table)\nabove(can, table) and abve(can, table)")
    assert err.span == Span(2, 23, 27)
    assert err.message == "unknown relation 'abve' (did you mean 'above'?)."
    assert str(err).startswith("goal.g:2:23: unknown relation")


def test_unknown_relation_without_a_close_one_lists_them():
    err = compile_error("zzz(can, table)")
    assert err.message.startswith("unknown relation 'zzz'; the domain has left, right,")
    assert "movable, on, supported, clear and empty." in err.message


def test_unknown_object_suggests_the_closest_and_lists_the_scene():
    err = compile_error("on(can, table) and on(red_bx, table)")
    assert err.span == Span(1, 23, 29)
    assert err.message == ("unknown object 'red_bx' (did you mean 'red_box'?); the scene has "
                           "red_box, blue_box, can, shelf_bottom, table, ghost.")


def test_wrong_argument_count():
    err = compile_error("clear(can, table)")
    assert err.span == Span(1, 1, 18)
    assert err.message == "'clear' takes 1 argument, but 2 were given."
    err = compile_error("(on can)")
    assert (err.span, err.message) == (Span(1, 2, 9), "'on' takes 2 arguments, but 1 was given.")


def test_relation_of_an_object_with_itself():
    err = compile_error("on(can, table)\n  left(can, can)")
    assert err.span == Span(2, 3, 17)
    assert err.message == "'left(can, can)' relates can to itself; expected two different objects."
    err = compile_error("forall x in movable: left(x, x)")
    assert "relates the variable x to itself" in err.message


def test_contradiction_in_the_only_alternative_is_an_error():
    err = compile_error("on(can, table)\nleft(red_box, can)\nnot on(can, table)")
    assert err.span == Span(3, 5, 19)
    assert err.message == ("the goal can never hold: it requires both 'on(can, table)' "
                           "(line 1) and 'not on(can, table)'.")


def test_contradiction_in_every_alternative_is_an_error():
    err = compile_error("(on(can, table) or left(can, red_box)) and not on(can, table)"
                        " and not left(can, red_box)")
    assert "the goal can never hold" in err.message


def test_a_contradictory_alternative_among_others_is_dropped_with_a_warning():
    goal = compile_goal("on(can, table) or (left(can, red_box) and not left(can, red_box))",
                        SCENE, DOMAIN, path="goal.g")
    assert texts(goal) == [["on(can, table)"]]
    (warning,) = goal.warnings
    assert warning.span == Span(1, 47, 65)
    assert warning.message == ("an alternative that requires both 'left(can, red_box)' and "
                               "'not left(can, red_box)' can never hold; it was dropped.")
    assert warning.render().startswith("goal.g:1:47: warning: an alternative")


def test_quantifier_over_an_empty_type_is_a_warning():
    goal = compile_goal("on(can, table)\nforall x in container: empty(x)", SCENE, DOMAIN)
    assert texts(goal) == [["on(can, table)"]]
    (warning,) = goal.warnings
    assert warning.span == Span(2, 13, 22)
    assert warning.message == ("'forall x in container' ranges over no segment of this scene "
                               "(the scene has no 'types' key), so it always holds.")


def test_exists_over_an_empty_type_drops_its_alternative():
    scene = make_scene(types=("box",) * 3 + ("support", "frame", "box"))
    goal = compile_goal("on(can, table) or exists d in container: inside(can, d)", scene, DOMAIN)
    assert texts(goal) == [["on(can, table)"]]
    assert goal.warnings[0].message == ("'exists d in container' ranges over no segment of "
                                        "this scene, so it never holds.")


def test_a_goal_that_always_holds_is_an_error():
    err = compile_error("forall x in container: empty(x)")
    assert err.span == Span(1, 13, 22)
    assert err.message == ("the goal always holds in this scene ('forall x in container' ranges "
                           "over no segment); expected something for the planner to achieve.")


def test_a_goal_that_never_holds_for_want_of_segments_is_an_error():
    err = compile_error("exists x in container: inside(can, x)")
    assert err.span == Span(1, 13, 22)
    assert err.message == ("the goal can never hold in this scene ('exists x in container' "
                           "ranges over no segment).")


def test_unknown_type_suggests_the_closest():
    err = compile_error("on(can, table)\nforall x in moveable: on(x, table)")
    assert err.span == Span(2, 13, 21)
    assert err.message == "unknown type 'moveable' (did you mean 'movable'?)."


def test_quantifier_over_movable_needs_a_kind():
    err = compile_error("forall x in movable: on(x, table)", make_scene(kinds=None))
    assert err.span == Span(1, 13, 20)
    assert err.message == ("'forall x in movable' needs to know which segments are movable, "
                           "but the scene has no 'kind' key; pass the predicted movability "
                           "(movable=...).")


def test_derived_predicate_that_quantifies_needs_a_kind():
    err = compile_error("on(can, table) and clear(can)", make_scene(kinds=None))
    assert err.span == Span(1, 20, 30)
    assert err.message.startswith("'clear' ranges over movable segments, but the scene has no "
                                  "'kind' key")


def test_unobserved_object_is_a_note():
    goal = compile_goal("on(ghost, table) and not left(ghost, can)", SCENE, DOMAIN, path="g.g")
    assert texts(goal) == [["on(ghost, table)", "not left(ghost, can)"]]
    (note,) = goal.notes
    assert goal.warnings == ()
    assert note.span == Span(1, 4, 9)
    assert note.message == ("'ghost' is in the scene but not observed in this view; the goal "
                            "uses what is remembered of it.")
    assert note.render().startswith("g.g:1:4: note: 'ghost'")


def test_unbound_variable_in_an_sexpr_goal():
    err = compile_error("(on ?x table)")
    assert err.span == Span(1, 5, 7)
    assert "variable ?x is not bound here" in err.message


def test_too_many_alternatives_is_an_error():
    names = tuple(f"o{i}" for i in range(14)) + ("t1", "t2")
    scene = make_scene(names, ("object",) * 14 + ("environment",) * 2, unobserved=())
    err = compile_error("forall x in movable: on(x, t1) or on(x, t2)", scene)
    assert f"more than {MAX_DISJUNCTS} alternatives" in err.message


def test_typed_derived_parameters_are_checked():
    domain = parse_domain("(define (domain d) (:relations above contact)\n"
                          "(:derived (rests ?a - movable ?b - support) (contact ?a ?b))"
                          "(:types support - environment box - movable))")
    scene = make_scene(types=("box",) * 3 + ("support", "support", "box"))
    assert len(compile_goal("rests(can, table)", scene, domain).literals) == 1
    with pytest.raises(GoalError) as info:
        compile_goal("rests(table, can)", scene, domain)
    assert info.value.message == "'rests' expects a movable as argument 1, but table is support."
    # Without a types key only the root types can be checked.
    assert len(compile_goal("rests(can, shelf_bottom)", SCENE, domain).literals) == 1


def test_scene_types_must_be_known_to_the_domain():
    with pytest.raises(SceneError, match=r"segment 'can' has type 'cylindr', which domain "
                       r"'tabletop' does not declare \(did you mean 'cylinder'\?\)"):
        compile_goal("on(can, table)", make_scene(types=("box", "box", "cylindr", "", "", "")),
                     DOMAIN)


def test_scene_types_must_agree_with_kind():
    with pytest.raises(SceneError, match="segment 'table' has kind 'environment' but type "
                       "'box', a movable type"):
        compile_goal("on(can, table)", make_scene(types=("", "", "", "", "box", "")), DOMAIN)


# -- files ---------------------------------------------------------------------------


def test_load_goal_reads_a_file(tmp_path):
    path = tmp_path / "goal.g"
    path.write_text("# put the can away\non(can, shelf_bottom)\n")
    goal = load_goal(path, SCENE, DOMAIN)
    assert texts(goal) == [["on(can, shelf_bottom)"]]
    assert goal.path == str(path)


def test_load_goal_errors_name_the_file(tmp_path):
    path = tmp_path / "bad.g"
    path.write_text("on(can, shelf_bottom) and\n  on(can, tabel)\n")
    with pytest.raises(GoalError) as info:
        load_goal(path, SCENE, DOMAIN)
    assert str(info.value).startswith(
        f"{path}:2:11: unknown object 'tabel' (did you mean 'table'?)")


def test_load_goal_of_a_missing_or_binary_file(tmp_path):
    with pytest.raises(GoalError, match="cannot read the goal file"):
        load_goal(tmp_path / "nope.g", SCENE, DOMAIN)
    path = tmp_path / "binary.g"
    path.write_bytes(b"on(can, table)\n\xff\xfe")
    with pytest.raises(GoalError) as info:
        load_goal(path, SCENE, DOMAIN)
    assert info.value.message == "the goal file is not UTF-8 text (byte 15 cannot be decoded)."
    assert info.value.span == Span(2, 1)
