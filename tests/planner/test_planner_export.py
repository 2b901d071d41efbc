"""plan.json, the search tree's JSON / DOT / HTML exports, and their documented schemas."""

from __future__ import annotations

import copy
import json
import re

import pytest
from dotkit import parse_dot
from plankit import (
    IMPOSSIBLE,
    ONE_STEP,
    PLAN_SCHEMA,
    THREE_STEP,
    TREE_SCHEMA,
    flat_scene,
    goal,
    schema_errors,
    solve,
    stacked_scene,
)

from neurosym.errors import NeurosymError
from neurosym.lang.domain import default_domain
from neurosym.plan import load_plan, parse_plan, save_plan
from neurosym.planner.baselines import GreedyCEM, RandomShooting
from neurosym.planner.export import goal_text, summary, to_dot, to_html, to_plan
from neurosym.planner.search import BestFirstSearch
from neurosym.planner.tree import load_tree, tree_from_json

#: DESIGN.md's plan.json example, which the schema must accept as it stands.
DESIGN_EXAMPLE = {
    "goal": "on(red_box, shelf_bottom)",
    "found": True,
    "steps": [
        {
            "skill": "pick_place",
            "object": "red_box",
            "params": {"x": 0.10, "y": 0.55, "z": 0.02},
            "predicted": {"on(red_box, shelf_bottom)": 0.97},
        }
    ],
    "stats": {"expanded": 41, "generated": 1312, "seconds": 0.42},
}


def plan_of(result, scene, text):
    return to_plan(
        result.tree, result.plan, result.found, goal_text(goal(text, scene)), result.stats
    )


@pytest.fixture(scope="module")
def three_step():
    """The 3-step search on the stacked scene: (scene, result)."""
    s = stacked_scene()
    result, _ = solve(s, THREE_STEP)
    assert result.found
    return s, result


# -- the schema check itself ----------------------------------------------------------


def test_schema_accepts_design_example():
    assert schema_errors(DESIGN_EXAMPLE, PLAN_SCHEMA) == []


@pytest.mark.parametrize(
    "break_it, expected",
    [
        (lambda p: p.pop("found"), "missing key 'found'"),
        (lambda p: p.update(extra=1), "unexpected key 'extra'"),
        (lambda p: p.update(found="yes"), "$.found: expected boolean"),
        (lambda p: p["steps"][0].pop("params"), "missing key 'params'"),
        (lambda p: p["steps"][0]["params"].update(x="0.1"), "$.steps[0].params.x"),
        (lambda p: p["steps"][0]["predicted"].update(a=1.5), "maximum"),
        (lambda p: p["stats"].update(expanded=-1), "minimum"),
        (lambda p: p["stats"].update(expanded=True), "expected integer"),
        (lambda p: p.update(steps={}), "$.steps: expected array"),
    ],
)
def test_schema_rejects_broken_plans(break_it, expected):
    plan = copy.deepcopy(DESIGN_EXAMPLE)
    break_it(plan)
    errors = schema_errors(plan, PLAN_SCHEMA)
    assert any(expected in e for e in errors), errors


def test_schemas_agree_with_jsonschema_where_installed(three_step, tmp_path):
    """Cross-check the hand-written validator with the reference implementation."""
    jsonschema = pytest.importorskip("jsonschema")
    s, result = three_step
    save_plan(plan_of(result, s, THREE_STEP), tmp_path / "plan.json")
    jsonschema.validate(json.loads((tmp_path / "plan.json").read_text()), PLAN_SCHEMA)
    jsonschema.validate(json.loads(json.dumps(result.tree.to_json())), TREE_SCHEMA)
    jsonschema.validate(DESIGN_EXAMPLE, PLAN_SCHEMA)


# -- plan.json --------------------------------------------------------------------------


@pytest.mark.parametrize("planner", [BestFirstSearch, GreedyCEM, RandomShooting])
def test_saved_plan_validates_and_matches_design(planner, tmp_path):
    s = flat_scene()
    result, _ = solve(s, ONE_STEP, planner=planner, cem_samples=60, shooting_sequences=300)
    assert result.found
    path = tmp_path / "plan.json"
    save_plan(plan_of(result, s, ONE_STEP), path)
    data = json.loads(path.read_text())
    assert schema_errors(data, PLAN_SCHEMA) == []
    assert data["goal"] == "on(red_box, tray)" and data["found"] is True
    parsed = parse_plan(data, str(path), default_domain(), s.names)
    assert [st.object for st in parsed.steps] == ["red_box"]
    step = data["steps"][0]
    assert step["skill"] == "pick_place" and set(step["params"]) == {"x", "y", "z"}
    assert step["predicted"] == {"on(red_box, tray)": 1.0}
    assert step.get("support", "table") in s.names  # optional; a scene name where given


def test_multi_step_plan_round_trips_through_load_plan(three_step, tmp_path):
    s, result = three_step
    plan = plan_of(result, s, THREE_STEP)
    path = tmp_path / "plan.json"
    save_plan(plan, path)
    data = json.loads(path.read_text())
    assert schema_errors(data, PLAN_SCHEMA) == []
    loaded = load_plan(str(path), default_domain(), s.names)
    assert [(st.skill, st.object, st.support) for st in loaded.steps] == [
        (st.skill, st.object, st.support) for st in plan.steps
    ]
    for a, b in zip(loaded.steps, plan.steps, strict=True):
        assert a.params == pytest.approx(b.params, abs=1e-5)
    assert [st.object for st in load_plan(f"{path}:1", default_domain(), s.names).steps] == [
        plan.steps[0].object
    ]
    # Every step names segments of the scene, never internal indices.
    for step in data["steps"]:
        assert step["object"] in s.names and step.get("support", "table") in s.names
    assert set(data["steps"][-1]["predicted"]) == {"on(red_box, tray)", "on(blue_box, red_box)"}
    assert all(p >= 0.5 for p in data["steps"][-1]["predicted"].values())


def test_partial_plan_json_says_not_found(tmp_path):
    s = stacked_scene()
    result, _ = solve(s, IMPOSSIBLE, max_nodes=2)
    path = tmp_path / "plan.json"
    save_plan(plan_of(result, s, IMPOSSIBLE), path)
    data = json.loads(path.read_text())
    assert schema_errors(data, PLAN_SCHEMA) == []
    assert data["found"] is False
    assert data["stats"]["expanded"] == 2
    parse_plan(data, str(path), default_domain(), s.names)


def test_parse_plan_rejects_names_outside_the_scene(three_step):
    s, result = three_step
    data = plan_of(result, s, THREE_STEP).as_json()
    data["steps"][0]["object"] = "purple_box"
    with pytest.raises(NeurosymError, match="purple_box"):
        parse_plan(data, "plan.json", default_domain(), s.names)


def test_or_goal_text_in_the_plan():
    s = stacked_scene()
    text = f"({IMPOSSIBLE}) or on(green_box, tray)"
    assert goal_text(goal(text, s)) == (
        "(on(red_box, blue_box) and on(blue_box, red_box)) or on(green_box, tray)"
    )


# -- tree JSON --------------------------------------------------------------------------


def test_tree_json_matches_its_schema(three_step):
    _, result = three_step
    data = json.loads(json.dumps(result.tree.to_json()))
    assert schema_errors(data, TREE_SCHEMA) == []
    assert len(data["nodes"]) == len(result.tree.nodes)
    assert data["plan"] == result.tree.plan
    assert data["nodes"][0]["action"] is None and data["nodes"][0]["parent"] is None


def test_tree_json_round_trip_is_lossless(three_step, tmp_path):
    _, result = three_step
    original = result.tree.to_json()
    text = json.dumps(original)
    loaded = tree_from_json(json.loads(text))
    assert loaded.to_json() == json.loads(text)
    assert json.dumps(loaded.to_json()) == text
    path = tmp_path / "tree.json"
    path.write_text(text)
    assert load_tree(str(path)).to_json() == original
    assert summary(load_tree(str(path))) == summary(result.tree)


def test_baseline_trees_round_trip():
    s = flat_scene()
    for planner in (GreedyCEM, RandomShooting):
        result, _ = solve(s, ONE_STEP, planner=planner, cem_samples=60, shooting_sequences=300)
        data = json.loads(json.dumps(result.tree.to_json()))
        assert schema_errors(data, TREE_SCHEMA) == []
        assert tree_from_json(data).to_json() == data


def _tree_json(three_step) -> dict:
    return json.loads(json.dumps(three_step[1].tree.to_json()))


def _set(path, value):
    def change(d):
        target = d
        for key in path[:-1]:
            target = target[key]
        target[path[-1]] = value

    return change


GARBAGE = {
    "empty object": lambda d: d.clear(),
    "wrong format": _set(["format"], "neurosym-search-tree/0"),
    "nodes missing": lambda d: d.pop("nodes"),
    "names not a list": _set(["names"], 5),
    "ids out of order": _set(["nodes", 1, "id"], 7),
    "unknown object": _set(["nodes", 1, "action", "object"], "purple_box"),
    "unknown skill": _set(["nodes", 1, "action", "skill"], "fly"),
    "missing param": lambda d: d["nodes"][1]["action"]["params"].popitem(),
    "parent out of range": _set(["nodes", 1, "parent"], 10**6),
    "parent not earlier": _set(["nodes", 1, "parent"], 1),
    "parent a string": _set(["nodes", 1, "parent"], "0"),
    "plan id out of range": _set(["plan"], [0, 10**6]),
    "plan a string": _set(["plan"], "0 1"),
    "too few literals": _set(["nodes", 0, "literals"], [0.5]),
    "literals not numbers": _set(["nodes", 0, "literals"], ["a", "b"]),
    "score not a number": _set(["nodes", 0, "score"], "high"),
}


@pytest.mark.parametrize("name", sorted(GARBAGE))
def test_tree_from_json_rejects_garbage(three_step, name):
    data = _tree_json(three_step)
    GARBAGE[name](data)
    with pytest.raises(NeurosymError, match="tree"):
        tree_from_json(data, "tree.json")


@pytest.mark.parametrize(
    "content", ["", "not json", "[1, 2]", '"tree"', "{", json.dumps({"format": 3})]
)
def test_load_tree_rejects_garbage_files(tmp_path, content):
    path = tmp_path / "tree.json"
    path.write_text(content)
    with pytest.raises(NeurosymError, match=re.escape(str(path))):
        load_tree(str(path))


def test_load_tree_missing_file(tmp_path):
    with pytest.raises(NeurosymError, match="cannot read"):
        load_tree(str(tmp_path / "nothing.json"))


# -- DOT ----------------------------------------------------------------------------------

def test_dot_is_a_digraph_with_one_line_per_node(three_step):
    _, result = three_step
    tree = result.tree
    _, nodes, edges, _ = parse_dot(to_dot(tree))
    assert sorted(nodes) == [n.id for n in tree.nodes]
    assert sorted(edges) == sorted((n.parent, n.id) for n in tree.nodes[1:])
    for i in tree.plan:
        assert "bold" in nodes[i]["style"]
        assert nodes[i]["label"].startswith(f"#{i} ")
    assert nodes[tree.plan[-1]]["color"] == "darkgreen"


# -- HTML ---------------------------------------------------------------------------------


def embedded_tree(page: str) -> dict:
    m = re.search(r"const TREE = (.*?);\nconst kids", page, re.S)
    assert m, "the page does not embed the tree"
    return json.loads(m.group(1).replace("<\\/", "</"))


def test_html_is_self_contained_and_holds_the_plan(three_step):
    _, result = three_step
    page = to_html(result.tree, THREE_STEP)
    assert page.startswith("<!DOCTYPE html>") and page.rstrip().endswith("</html>")
    lowered = page.lower()
    assert "http://" not in lowered and "https://" not in lowered
    assert "<link" not in lowered and " src=" not in lowered and "@import" not in lowered
    data = embedded_tree(page)
    assert data == json.loads(json.dumps(result.tree.to_json()))
    assert data["plan"] == result.tree.plan
    text = json.dumps(data["plan"])
    assert text in page
    assert lowered.count("</script>") == 1
    assert "on(red_box, tray) and on(blue_box, red_box)" in page
