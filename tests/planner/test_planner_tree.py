"""Why, in the tree: rejected proposals in the tree JSON, the summary, HTML and DOT, on
hand-made trees (no successor, no search), and DOT limits that keep a large tree legible."""

from __future__ import annotations

import html
import json
import re
import shutil
import struct
import subprocess

import numpy as np
import pytest
from dotkit import parse_dot

from neurosym.errors import NeurosymError
from neurosym.planner.actions import Action
from neurosym.planner.export import (
    DOT_DEPTH,
    DOT_TOP,
    LEGEND,
    drawn_nodes,
    format_score,
    summary,
    to_dot,
    to_html,
)
from neurosym.planner.tree import Node, Rejection, SearchTree, load_tree, tree_from_json

NAMES = ("red_box", "blue_box", "shelf_top", "table")
PARAMS = {"pick_place": ("x", "y", "z"), "push": ("dx", "dy")}
LITERALS = ("on(red_box, shelf_top)", "on(blue_box, table)")


def node(i, parent, depth, score, action=None, expanded=True, **kw) -> Node:
    literals = np.array([min(1.0, score * 10), score], float)
    h = float(np.minimum(-np.log2(np.clip(literals, 1e-4, 1)), 1.5).sum())
    return Node(i, parent, action, depth, float(depth), score, literals, h, depth + h,
                expanded=expanded, **kw)  # fmt: skip


def small_tree() -> SearchTree:
    """Root, two children; the root's expansion rejected three proposals for two reasons."""
    rejected = {"occupied": 2, "overhang": 1}
    examples = [
        Rejection("pick_place", 0, 2, (0.1, 0.2, 0.9), "occupied"),
        Rejection("push", 1, -1, (0.05, 0.0), "off_support"),
    ]
    tree = SearchTree(NAMES, LITERALS, PARAMS, plan=[0, 1])
    tree.nodes = [
        node(0, None, 0, 2e-5, rejected=rejected, rejected_examples=examples),
        node(1, 0, 1, 0.81, Action("pick_place", 0, 2, (0.1, 0.25, 0.9)), goal=True),
        node(2, 0, 1, 3e-3, Action("push", 1, -1, (0.0, 0.1)), expanded=False),
    ]
    return tree


def big_tree(count: int = 300, branching: int = 12) -> SearchTree:
    """``count`` nodes, ``branching`` children per expanded node, breadth first; the plan
    is the path to the last node, so it reaches the deepest level."""
    tree = SearchTree(NAMES, LITERALS, PARAMS)
    rng = np.random.default_rng(0)
    tree.nodes.append(node(0, None, 0, 1e-4))
    parent = 0
    while len(tree.nodes) < count:
        for _ in range(branching):
            if len(tree.nodes) == count:
                break
            a = Action("pick_place", 0, 2, tuple(float(v) for v in rng.uniform(-1, 1, 3)))
            p = tree.nodes[parent]
            tree.nodes.append(node(len(tree.nodes), parent, p.depth + 1, rng.uniform(0, 1), a))
        parent += 1
    for n in tree.nodes:
        n.expanded = any(m.parent == n.id for m in tree.nodes)
    tree.plan = tree.path(count - 1)
    return tree


# -- JSON ---------------------------------------------------------------------------------


def test_rejections_round_trip_through_the_tree_json(tmp_path):
    tree = small_tree()
    data = json.loads(json.dumps(tree.to_json()))
    root = data["nodes"][0]
    assert root["rejected"] == {
        "counts": {"occupied": 2, "overhang": 1},
        "examples": [
            {"skill": "pick_place", "object": "red_box", "support": "shelf_top",
             "params": {"x": 0.1, "y": 0.2, "z": 0.9}, "reason": "occupied"},
            {"skill": "push", "object": "blue_box", "support": None,
             "params": {"dx": 0.05, "dy": 0.0}, "reason": "off_support"},
        ],
    }  # fmt: skip
    assert "rejected" not in data["nodes"][1]  # only where something was rejected
    loaded = tree_from_json(data)
    assert loaded.nodes[0].rejected == tree.nodes[0].rejected
    assert loaded.nodes[0].rejected_examples == tree.nodes[0].rejected_examples
    assert loaded.nodes[1].rejected == {} and loaded.nodes[1].rejected_examples == []
    path = tmp_path / "tree.json"
    path.write_text(json.dumps(data))
    assert load_tree(str(path)).to_json() == data


def _root_rejected(change):
    def apply(data):
        change(data["nodes"][0]["rejected"])

    return apply


BAD_REJECTED = {
    "not an object": lambda d: d["nodes"][0].update(rejected=[1, 2]),
    "extra key": _root_rejected(lambda r: r.update(more=1)),
    "negative count": _root_rejected(lambda r: r["counts"].update(occupied=-1)),
    "fractional count": _root_rejected(lambda r: r["counts"].update(occupied=1.5)),
    "boolean count": _root_rejected(lambda r: r["counts"].update(occupied=True)),
    "examples not a list": _root_rejected(lambda r: r.update(examples={})),
    "example without reason": _root_rejected(lambda r: r["examples"][0].pop("reason")),
    "reason not a string": _root_rejected(lambda r: r["examples"][0].update(reason=3)),
    "unknown object": _root_rejected(lambda r: r["examples"][0].update(object="duck")),
    "unknown support": _root_rejected(lambda r: r["examples"][0].update(support="sofa")),
    "unknown skill": _root_rejected(lambda r: r["examples"][0].update(skill="fly")),
    "missing param": _root_rejected(lambda r: r["examples"][0]["params"].pop("z")),
    "extra param": _root_rejected(lambda r: r["examples"][1]["params"].update(z=0.0)),
    "param not a number": _root_rejected(lambda r: r["examples"][0]["params"].update(x="a")),
    "param not finite": _root_rejected(lambda r: r["examples"][0]["params"].update(x=1e999)),
}


@pytest.mark.parametrize("name", sorted(BAD_REJECTED))
def test_malformed_rejections_are_refused_with_the_file_named(name):
    data = json.loads(json.dumps(small_tree().to_json()))
    BAD_REJECTED[name](data)
    with pytest.raises(NeurosymError, match=r"^tree\.json: malformed search tree"):
        tree_from_json(data, "tree.json")


# -- summary and HTML ---------------------------------------------------------------------


def test_summary_shows_rejections_tiny_scores_and_the_legend():
    text = summary(small_tree())
    assert "rejected 3: occupied 2, overhang 1" in text
    assert "e.g. pick_place(red_box -> shelf_top; x=+0.100, y=+0.200, z=+0.900): occupied" in text
    assert "e.g. push(blue_box; dx=+0.050, dy=+0.000): off_support" in text
    assert "the geometry rejected 3 proposals: occupied 2, overhang 1" in text
    assert "score 2.0e-05" in text and "score 0.000" not in text
    assert "on(red_box, shelf_top)=0.00, on(blue_box, table)=0.00" in text
    # the open node lists its literals too, so early progress shows
    assert "#2" in text and "on(red_box, shelf_top)=0.03, on(blue_box, table)=0.00" in text
    legend = " ".join(text.split("legend:")[1].split())
    for line in LEGEND:
        assert line in legend
    assert "f: the search's priority, cost + w * heuristic" in text


def test_summary_of_a_tree_without_rejections_says_nothing_of_them():
    tree = small_tree()
    tree.nodes[0].rejected, tree.nodes[0].rejected_examples = {}, []
    text = summary(tree)
    assert "rejected" not in text.split("legend:")[0]


@pytest.mark.parametrize(
    "p, shown", [(0.0, "0"), (1.0, "1.000"), (0.0123, "0.012"), (1.2e-4, "1.2e-04")]
)
def test_scores_keep_their_significant_digits(p, shown):
    assert format_score(p) == shown


def test_html_page_carries_rejections_and_the_legend():
    tree = small_tree()
    page = to_html(tree, "on(red_box, shelf_top)")
    m = re.search(r"const TREE = (.*?);\nconst kids", page, re.S)
    assert m
    data = json.loads(m.group(1).replace("<\\/", "</"))
    assert data["nodes"][0]["rejected"]["counts"] == {"occupied": 2, "overhang": 1}
    assert '<ul id="legend">' in page
    for line in LEGEND:
        assert f"<li>{html.escape(line)}</li>" in page
    assert "n.rejected.examples.forEach" in page and "toExponential" in page


# -- DOT ----------------------------------------------------------------------------------


def test_dot_draws_everything_by_default_with_rejections_and_a_legend():
    tree = small_tree()
    _, nodes, edges, legend = parse_dot(to_dot(tree))
    assert sorted(nodes) == [0, 1, 2] and sorted(edges) == [(0, 1), (0, 2)]
    assert "rejected 3: occupied 2, overhang 1" in nodes[0]["label"]
    assert "score 2.0e-05" in nodes[0]["label"]
    assert "cost + w * heuristic" in legend
    assert max(len(line) for line in legend.split("\\l")) <= 72  # wrapped, not one wide box


def test_dot_limits_keep_the_plan_branch_and_the_best_children():
    tree = big_tree()
    assert max(n.depth for n in tree.nodes) >= 3 and len(tree.plan) >= 4
    _, nodes, edges, _ = parse_dot(to_dot(tree, max_depth=2, top=2))
    drawn = set(nodes)
    assert set(tree.plan) <= drawn
    assert drawn == drawn_nodes(tree, 2, 2)
    # every drawn node's parent is drawn, and the edges are exactly those
    assert sorted(edges) == sorted((tree.nodes[i].parent, i) for i in drawn if i != 0)
    # at most the root, 2 + 4 best children, and the plan branch
    assert len(drawn) <= 1 + 2 + 4 + len(tree.plan)
    kids = [n for n in tree.nodes if n.parent == 0]
    best = sorted(kids, key=lambda n: -n.score)[:2]
    assert {n.id for n in best} <= drawn
    hidden = len(kids) - len([n for n in kids if n.id in drawn])
    assert f"+{hidden} more children not drawn" in nodes[0]["label"]
    only_plan = drawn_nodes(tree, top=0)
    assert only_plan == set(tree.plan)


def _png_size(data: bytes) -> tuple[int, int]:
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", data[16:24])


@pytest.mark.skipif(shutil.which("dot") is None, reason="the Graphviz dot binary is not installed")
@pytest.mark.parametrize("branching", [2, 12, 40])  # deep (a plan of 8 steps) to wide
def test_a_300_node_tree_renders_under_4000_px_with_the_cli_limits(branching):
    tree = big_tree(300, branching)
    assert len(tree.nodes) == 300
    text = to_dot(tree, max_depth=DOT_DEPTH, top=DOT_TOP)
    png = subprocess.run(["dot", "-Tpng"], input=text.encode(), capture_output=True, check=True)
    width, height = _png_size(png.stdout)
    assert width < 4000 and height < 4000, (width, height)


def test_a_number_too_large_for_a_float_is_a_malformed_tree():
    data = {
        "format": "neurosym-search-tree/1", "names": ["a"], "literals": ["x"],
        "param_names": {}, "plan": [0],
        "nodes": [{"id": 0, "parent": None, "action": None, "depth": 0, "cost": 10**400,
                   "score": 0.1, "literals": [0.1], "heuristic": 0, "priority": 0,
                   "goal": False, "expanded": False}],
    }  # fmt: skip
    with pytest.raises(NeurosymError, match="malformed search tree.*OverflowError"):
        tree_from_json(data)
