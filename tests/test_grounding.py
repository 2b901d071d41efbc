"""Probabilities of goal literals from relation probabilities (:mod:`neurosym.grounding`):
Boolean agreement with the geometric relations, product logic, batches, numpy and torch."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from neurosym.errors import GoalError
from neurosym.grounding import (
    evaluate,
    goal_holds,
    goal_score,
    ground_formula,
    ground_literals,
    literal_probabilities,
)
from neurosym.lang.domain import default_domain, parse_domain
from neurosym.lang.goal import compile_goal
from neurosym.relations import relation_tensor
from neurosym.scene import validate

DOMAIN = default_domain()
R = {name: i for i, name in enumerate(DOMAIN.relations)}

#: name -> (kind, lower corner, upper corner): a box on a table with a cube on it, a can
#: beside it, and a chip lying in a drawer.
BOXES = {
    "table": ("environment", (-0.5, 0.3, 0.0), (0.5, 0.9, 0.7)),
    "red_box": ("object", (0.0, 0.5, 0.7), (0.1, 0.6, 0.8)),
    "cube": ("object", (0.0, 0.5, 0.8), (0.1, 0.6, 0.9)),
    "can": ("object", (0.2, 0.5, 0.7), (0.25, 0.55, 0.9)),
    "drawer": ("environment", (0.6, 0.4, 0.2), (0.9, 0.7, 0.4)),
    "chip": ("object", (0.7, 0.5, 0.2), (0.75, 0.55, 0.25)),
}
NAMES = tuple(BOXES)


def box_scene(boxes=BOXES):
    """Points on a 4x4x4 grid spanning each box, so each segment's box is exactly its box."""
    points, segment = [], []
    for i, (_, lo, hi) in enumerate(boxes.values()):
        axes = [np.linspace(a, b, 4) for a, b in zip(lo, hi, strict=True)]
        grid = np.stack(np.meshgrid(*axes), axis=-1).reshape(-1, 3)
        points.append(grid)
        segment.append(np.full(len(grid), i))
    return validate({
        "points": np.concatenate(points).astype(np.float32),
        "segment": np.concatenate(segment).astype(np.int32),
        "names": np.array(list(boxes), dtype=np.str_),
        "kind": np.array([k for k, _, _ in boxes.values()], dtype=np.str_),
    })


SCENE = box_scene()
REL = relation_tensor(SCENE.boxes(), relations=DOMAIN.relations)
MOV = SCENE.movable()


def probs(text: str, rel=REL, movable=MOV, domain=DOMAIN, scene=SCENE):
    goal = compile_goal(text, scene, domain)
    return goal, literal_probabilities(goal, domain, rel.astype(float), movable.astype(float))


def i(name: str) -> int:
    return NAMES.index(name)


# -- agreement with Boolean logic on the geometric relations --------------------------


def test_geometric_literals_are_what_the_scene_shows():
    goal, p = probs("on(red_box, table) and on(cube, red_box) and not on(cube, table) and "
                    "left(red_box, can) and supported(chip, drawer) and movable(can) and "
                    "not movable(table) and clear(cube) and not clear(red_box) and "
                    "empty(table) and not empty(drawer)")
    assert p.shape == (len(goal.literals),)
    assert p.tolist() == [1.0] * len(goal.literals)


def literal_values(lines: list[str]) -> dict[str, float]:
    goal, p = probs("\n".join(lines))
    return {lit.text: p[k] for k, lit in enumerate(goal.literals)}


def test_derived_predicates_agree_with_boolean_evaluation_everywhere():
    above, contact, inside = (REL[..., R[r]] for r in ("above", "contact", "inside"))
    on = above & contact
    pairs = [(a, b) for a in NAMES for b in NAMES if a != b]
    got = literal_values([f"on({a}, {b})" for a, b in pairs] +
                         [f"supported({a}, {b})" for a, b in pairs] +
                         [f"clear({a})" for a in NAMES] + [f"empty({a})" for a in NAMES])
    assert sum(got.values()) > 0  # the scene does have relations
    for a, b in pairs:
        assert got[f"on({a}, {b})"] == on[i(a), i(b)]
        assert got[f"supported({a}, {b})"] == (contact & (above | inside))[i(a), i(b)]
    for a in NAMES:
        others = [x for x in range(len(NAMES)) if MOV[x] and x != i(a)]
        assert got[f"clear({a})"] == (not any(on[x, i(a)] for x in others))
        assert got[f"empty({a})"] == (not any(inside[x, i(a)] for x in others))


def test_goal_holds_and_score_on_a_boolean_state():
    goal, p = probs("on(can, red_box) or on(cube, red_box) and clear(cube)")
    assert goal_holds(goal, p) == np.True_
    assert goal_score(goal, p) == 1.0
    goal, p = probs("on(can, red_box) or on(cube, table)")
    assert goal_holds(goal, p) == np.False_
    assert goal_score(goal, p) == 0.0


def test_relation_order_follows_the_domain():
    reordered = parse_domain(
        "(define (domain r) (:relations inside contact above)"
        "(:derived (on ?a ?b) (and (above ?a ?b) (contact ?a ?b))))")
    rel = relation_tensor(SCENE.boxes(), relations=reordered.relations)
    text = "on(red_box, table) and not on(cube, table) and inside(chip, drawer)"
    _, p_reordered = probs(text, rel=rel, domain=reordered)
    _, p_default = probs(text)
    assert p_reordered.tolist() == p_default.tolist() == [1.0, 1.0, 1.0]


# -- product logic -------------------------------------------------------------------

ABC = {"a": ("object", (0, 0, 0), (1, 1, 1)), "b": ("object", (2, 0, 0), (3, 1, 1)),
       "c": ("environment", (4, 0, 0), (5, 1, 1))}
ABC_SCENE = box_scene(ABC)


def soft_state(seed: int = 0, batch: tuple[int, ...] = ()):
    rng = np.random.default_rng(seed)
    return rng.random((*batch, 3, 3, len(DOMAIN.relations))), rng.random((*batch, 3))


def test_product_logic_values():
    rel, mov = soft_state()
    goal = compile_goal("on(a, c) and clear(c) and clear(a) and not supported(a, c) "
                        "and movable(b)", ABC_SCENE, DOMAIN)
    p = literal_probabilities(goal, DOMAIN, rel, mov)

    def on(x, y):
        return rel[x, y, R["above"]] * rel[x, y, R["contact"]]

    a, b, c = 0, 1, 2
    supported = rel[a, c, R["contact"]] * (
        1 - (1 - rel[a, c, R["above"]]) * (1 - rel[a, c, R["inside"]]))
    expected = [on(a, c), (1 - on(a, c)) * (1 - on(b, c)), 1 - on(b, a), 1 - supported, mov[b]]
    np.testing.assert_allclose(p, expected, rtol=1e-12)


def test_goal_score_is_the_best_alternative_and_holds_thresholds_each_literal():
    goal = compile_goal("left(a, b) and right(a, b) or left(b, a)", ABC_SCENE, DOMAIN)
    assert [lit.text for lit in goal.literals] == ["left(a, b)", "right(a, b)", "left(b, a)"]
    p = np.array([[0.9, 0.8, 0.5], [0.9, 0.4, 0.7], [0.6, 0.6, 0.1]])
    np.testing.assert_allclose(goal_score(goal, p), [0.72, 0.7, 0.36])
    assert goal_holds(goal, p).tolist() == [True, True, True]
    assert goal_holds(goal, p, threshold=0.65).tolist() == [True, True, False]
    # A literal holds at p >= threshold, as the planners' goal test and check say it.
    assert goal_holds(goal, np.array([0.9, 0.5, 0.5])) == np.True_
    assert goal_holds(goal, np.array([0.9, 0.49, 0.49])) == np.False_


def test_constant_literals_get_the_batch_shape():
    alone = {"a": ABC["a"], "c": ABC["c"]}
    goal = compile_goal("clear(a) and on(a, c)", box_scene(alone), DOMAIN)
    rel = np.full((4, 2, 2, len(DOMAIN.relations)), 0.5)
    p = literal_probabilities(goal, DOMAIN, rel, np.full((4, 2), 0.5))
    assert p.shape == (4, 2)
    np.testing.assert_allclose(p[:, 0], 1.0)  # no other movable segment can lie on a
    np.testing.assert_allclose(p[:, 1], 0.25)


def test_leading_batch_dimensions():
    rel, mov = soft_state(1, batch=(2, 5))
    goal = compile_goal("on(a, c) or clear(b)\nnot left(a, b)", ABC_SCENE, DOMAIN)
    p = literal_probabilities(goal, DOMAIN, rel, mov)
    assert p.shape == (2, 5, len(goal.literals))
    for j in range(2):
        for k in range(5):
            np.testing.assert_allclose(p[j, k], literal_probabilities(goal, DOMAIN, rel[j, k],
                                                                      mov[j, k]))
    assert goal_score(goal, p).shape == (2, 5)
    assert goal_holds(goal, p).shape == (2, 5)


def test_torch_matches_numpy_and_passes_gradients():
    rel, mov = soft_state(2, batch=(3,))
    goal = compile_goal("on(a, c) and clear(c) or supported(b, c)", ABC_SCENE, DOMAIN)
    expected = literal_probabilities(goal, DOMAIN, rel, mov)
    rel_t = torch.tensor(rel, requires_grad=True)
    p = literal_probabilities(goal, DOMAIN, rel_t, torch.tensor(mov))
    assert isinstance(p, torch.Tensor) and p.shape == (3, len(goal.literals))
    np.testing.assert_allclose(p.detach().numpy(), expected, rtol=1e-12)
    score = goal_score(goal, p)
    np.testing.assert_allclose(score.detach().numpy(), goal_score(goal, expected), rtol=1e-12)
    assert goal_holds(goal, p).dtype == torch.bool
    score.sum().backward()
    grad = rel_t.grad.numpy()
    assert np.all(grad[:, 1, 2, R["contact"]] > 0)  # supported(b, c) needs contact(b, c)
    assert np.all(grad[:, :, :, R["left"]] == 0)  # no literal uses left


def test_a_skill_precondition_grounds_for_chosen_arguments():
    rel, mov = soft_state(3)
    goal = compile_goal("clear(a) and clear(b)", ABC_SCENE, DOMAIN)
    clear = literal_probabilities(goal, DOMAIN, rel, mov)
    pick = DOMAIN.skill("pick_place")
    for k, name in enumerate("ab"):
        expr = ground_formula(pick.precondition, {pick.object.var: "abc".index(name)}, goal, DOMAIN)
        assert evaluate(expr, rel, mov) == pytest.approx(clear[k])


# -- plumbing ------------------------------------------------------------------------


def test_grounding_is_cached_per_goal_and_domain():
    goal = compile_goal("clear(c)", ABC_SCENE, DOMAIN)
    assert ground_literals(goal, DOMAIN) is ground_literals(goal, DOMAIN)
    other = parse_domain("(define (domain o) (:relations above contact)"
                         "(:derived (clear ?a) (not (exists (?x) (above ?x ?a)))))")
    assert ground_literals(goal, other) != ground_literals(goal, DOMAIN)


def test_shapes_must_fit_the_goal_and_domain():
    goal = compile_goal("on(a, c)", ABC_SCENE, DOMAIN)
    rel, mov = soft_state()
    with pytest.raises(ValueError, match=r"expected rel \(\.\.\., 3, 3, 8\)"):
        literal_probabilities(goal, DOMAIN, rel[..., :4], mov)
    with pytest.raises(ValueError, match="different batch shapes"):
        literal_probabilities(goal, DOMAIN, rel[None], mov)


def test_a_domain_without_the_goals_predicate_is_refused():
    goal = compile_goal("on(a, c)", ABC_SCENE, DOMAIN)
    bare = parse_domain("(define (domain b) (:relations left right front behind above "
                        "below contact inside))")
    with pytest.raises(GoalError, match="uses 'on', which domain 'b' does not define"):
        literal_probabilities(goal, bare, *soft_state())
