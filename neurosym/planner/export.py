"""Search results for people and programs: plan.json, DOT, HTML, a terminal summary and
notes on the view a plan relies on."""

from __future__ import annotations

import html
import json
import textwrap

import numpy as np

from neurosym.lang.goal import Goal
from neurosym.plan import Plan, PlanStep
from neurosym.planner.actions import Action
from neurosym.planner.surfaces import MIN_ELEVATION, edge_on_tops
from neurosym.planner.tree import Node, Rejection, SearchTree
from neurosym.scene import Scene


def goal_text(goal: Goal) -> str:
    """The goal on one line, as plan.json and the terminal show it."""
    parts = [" and ".join(lit.text for lit in d) for d in goal.disjuncts]
    if len(parts) == 1:
        return parts[0]
    return " or ".join(
        f"({p})" if len(d) > 1 else p for p, d in zip(parts, goal.disjuncts, strict=True)
    )


def edge_on_note(scene: Scene, plan: Plan) -> str | None:
    """A note naming the supports ``plan`` rests things on whose top the camera sees edge-on.

    Seen from under :data:`~neurosym.planner.surfaces.MIN_ELEVATION` over its top,
    a desk shows its front edge and little behind it, so where its surface is (a
    cut-out, a missing corner) is a guess: on the held-out desk of
    benchmarks/RESULTS.md, found plans reached the goal less often from such views.
    """
    used = [scene.index(s.support) for s in plan.steps if s.support in scene.names]
    tops = edge_on_tops(scene, used)
    if not tops:
        return None
    seen = ", ".join(f"{scene.names[i]} {np.degrees(e):+.1f} deg" for i, e in tops.items())
    return (
        f"{scene.path or '<scene>'}: note: the plan rests things on tops the camera sees from "
        f"under {np.degrees(MIN_ELEVATION):.0f} deg above them (negative: from below): {seen}. "
        "Behind a front edge seen that low the surface is guessed, not seen; a camera at least "
        "10 deg above a top shows it (docs/real-robot.md)."
    )


def to_plan(tree: SearchTree, plan_nodes: list[Node], found: bool, goal: str, stats: dict) -> Plan:
    """The plan.json of docs/formats.md: steps name segments, each with its predicted literals."""
    steps = []
    for node in plan_nodes:
        a = node.action
        steps.append(
            PlanStep(
                skill=a.skill,
                object=tree.names[a.target],
                params=dict(zip(tree.param_names[a.skill], a.params, strict=True)),
                support=tree.names[a.support] if a.support >= 0 else None,
                predicted=dict(zip(tree.literal_texts, node.literals.tolist(), strict=True)),
            )
        )
    return Plan(goal, found, tuple(steps), stats)


#: What the numbers on a node mean (search.py's priority, scoring.py's score and heuristic),
#: shown with every rendering so that no reader has to look them up.
LEGEND = (
    "f: the search's priority, cost + w * heuristic (w: heuristic_weight, 1 by default); "
    "the open node with the lowest f is expanded next",
    "cost: steps taken so far",
    "heuristic: estimated steps left: -log2 p per literal, each capped "
    "(scoring.LITERAL_COST_CAP), summed over a disjunct (the smallest sum counts); "
    "near 0 when the goal surely holds",
    "score: the best disjunct's product of literal probabilities, 1 when the goal surely "
    "holds (tiny until every literal is likely, so the literals show early progress)",
    "rejected: proposals the geometry turned down at a node's expansion, by reason",
)

#: What ``neurosym solve --dot`` draws unless told otherwise: depth and children per node
#: (measured: a 300-node tree, wide or 8 steps deep, stays under 3000 px a side).
DOT_DEPTH = 3
DOT_TOP = 3
#: Rejected examples listed per node in the terminal summary.
SUMMARY_EXAMPLES = 3


def format_score(p: float) -> str:
    """A probability with its significant digits: 0.000 would hide early progress."""
    if p == 0.0:
        return "0"
    return f"{p:.3f}" if p >= 1e-3 else f"{p:.1e}"


def _literals(tree: SearchTree, node: Node) -> str:
    return ", ".join(
        f"{t}={p:.2f}" for t, p in zip(tree.literal_texts, node.literals, strict=True)
    )


def _rejected_counts(counts: dict[str, int]) -> str:
    ordered = sorted(counts.items(), key=lambda kv: (-kv[1], kv[0]))
    return ", ".join(f"{reason} {n}" for reason, n in ordered)


def _rejection(tree: SearchTree, r: Rejection) -> str:
    call = Action(r.skill, r.target, r.support, r.params)
    return f"{call.describe(tree.names, tree.param_names[r.skill])}: {r.reason}"


def _label(tree: SearchTree, node: Node, hidden: int = 0) -> str:
    """Short lines (the call, then its parameters): a wide box widens every column of a
    left-to-right drawing."""
    described = tree.describe(node)
    call, _, params = described.partition("; ")
    head = [f"#{node.id} {call}" + (")" if params else "")]
    if params:
        head.append(params.rstrip(")"))
    lines = [
        *head,
        f"score {format_score(node.score)}  f {node.priority:.2f}  "
        f"cost {node.cost:g}  h {node.heuristic:.2f}",
    ]
    if node.rejected:
        text = f"rejected {sum(node.rejected.values())}: {_rejected_counts(node.rejected)}"
        lines.extend(textwrap.wrap(text, 48, subsequent_indent="  "))
    if hidden:
        lines.append(f"+{hidden} more children not drawn")
    return "\\n".join(line.replace("\\", "/").replace('"', "'") for line in lines)


def drawn_nodes(tree: SearchTree, max_depth: int | None = None, top: int | None = None) -> set[int]:
    """The nodes DOT draws: the plan branch, and from the root down to ``max_depth`` the
    ``top`` best-scoring children of every drawn node (None: no limit)."""
    on_plan = set(tree.plan)
    kids: dict[int, list[Node]] = {}
    for n in tree.nodes:
        if n.parent is not None:
            kids.setdefault(n.parent, []).append(n)
    keep = {0} | on_plan if tree.nodes else set()
    queue = [0] if tree.nodes else []
    while queue:
        node = tree.nodes[queue.pop()]
        children = kids.get(node.id, [])
        if max_depth is not None and node.depth >= max_depth:
            children = []
        ranked = sorted(children, key=lambda c: (-c.score, c.priority, c.id))
        chosen = [c.id for c in (ranked if top is None else ranked[:top])]
        chosen += [c.id for c in kids.get(node.id, []) if c.id in on_plan]
        for c in dict.fromkeys(chosen):  # each node is reached once, from its one parent
            keep.add(c)
            queue.append(c)
    return keep


def to_dot(tree: SearchTree, max_depth: int | None = None, top: int | None = None) -> str:
    """Graphviz DOT, left to right; the plan branch bold, goal nodes green, unexpanded dashed.

    ``max_depth`` and ``top`` limit what is drawn (:func:`drawn_nodes`): a search tree
    of a few hundred nodes drawn whole is a strip thousands of pixels long.  A node whose
    children were left out says how many; a legend explains the numbers.
    """
    keep = drawn_nodes(tree, max_depth, top)
    on_plan = set(tree.plan)
    children: dict[int, int] = {}
    for n in tree.nodes:
        if n.parent is not None:
            children[n.parent] = children.get(n.parent, 0) + 1
    lines = [
        "digraph search {",
        "  graph [rankdir=LR, nodesep=0.15, ranksep=0.3];",
        "  node [shape=box, fontname=Helvetica, fontsize=10];",
    ]
    drawn_children: dict[int, int] = {}
    for n in tree.nodes:
        if n.id in keep and n.parent is not None:
            drawn_children[n.parent] = drawn_children.get(n.parent, 0) + 1
    for n in tree.nodes:
        if n.id not in keep:
            continue
        style = ["rounded"]
        if not n.expanded:
            style.append("dashed")
        if n.id in on_plan:
            style.append("bold")
        colour = "darkgreen" if n.goal else ("blue" if n.id in on_plan else "black")
        hidden = children.get(n.id, 0) - drawn_children.get(n.id, 0)
        label = _label(tree, n, hidden)
        lines.append(f'  n{n.id} [label="{label}", style="{",".join(style)}", color={colour}];')
        if n.parent is not None:
            width = 2.5 if n.id in on_plan else 1.0
            lines.append(f"  n{n.parent} -> n{n.id} [penwidth={width}];")
    wrapped = [
        part
        for line in ("bold blue: the plan; green: goal", *LEGEND)
        for part in textwrap.wrap(line, 72, subsequent_indent="  ")
    ]
    legend = "\\l".join(line.replace('"', "'") for line in wrapped)
    lines.append(f'  legend [label="{legend}\\l", shape=note, fontsize=9];')
    lines.append("}")
    return "\n".join(lines) + "\n"


def _rejected_lines(tree: SearchTree, n: Node, indent: str) -> list[str]:
    if not n.rejected:
        return []
    out = [f"{indent}rejected {sum(n.rejected.values())}: {_rejected_counts(n.rejected)}"]
    for r in n.rejected_examples[:SUMMARY_EXAMPLES]:
        out.append(f"{indent}  e.g. {_rejection(tree, r)}")
    return out


def summary(tree: SearchTree, top: int = 5) -> str:
    """The plan branch with per-literal probabilities and what the geometry rejected at each
    step, then the best unexpanded nodes, then a legend of the numbers."""
    out = ["plan branch:"]
    for i in tree.plan:
        n = tree.nodes[i]
        out.append(
            f"  #{n.id:<5} depth {n.depth}  score {format_score(n.score)}  f {n.priority:.2f}  "
            f"{tree.describe(n)}"
        )
        out.append(f"         {_literals(tree, n)}")
        out.extend(_rejected_lines(tree, n, "         "))
    on_plan = set(tree.plan)
    frontier = sorted(
        (n for n in tree.nodes if not n.expanded and n.id not in on_plan),
        key=lambda n: (n.priority, n.id),
    )
    out.append(f"most promising unexpanded nodes ({len(frontier)} in all):")
    for n in frontier[:top]:
        out.append(
            f"  #{n.id:<5} depth {n.depth}  f {n.priority:.2f}  score {format_score(n.score)}  "
            f"{tree.describe(n)}"
        )
        out.append(f"         {_literals(tree, n)}")
    expanded = sum(n.expanded for n in tree.nodes)
    out.append(f"{len(tree.nodes)} nodes, {expanded} expanded")
    totals: dict[str, int] = {}
    for n in tree.nodes:
        for reason, count in n.rejected.items():
            totals[reason] = totals.get(reason, 0) + count
    if totals:
        out.append(
            f"the geometry rejected {sum(totals.values())} proposals: {_rejected_counts(totals)}"
        )
    out.append("legend:")
    for line in LEGEND:
        out.extend(textwrap.wrap(line, 88, initial_indent="  ", subsequent_indent="    "))
    return "\n".join(out)


_PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>neurosym search tree</title>
<style>
body {{ font: 14px/1.4 system-ui, sans-serif; margin: 1.5em; }}
ul {{ list-style: none; padding-left: 1.2em; border-left: 1px dotted #bbb; }}
li > span {{ cursor: pointer; padding: 1px 4px; border-radius: 3px; }}
li.plan > span {{ background: #dbe9ff; font-weight: bold; }}
li.goal > span {{ background: #d4f5d4; }}
li.collapsed > ul {{ display: none; }}
.toggle {{ display: inline-block; width: 1em; color: #666; }}
table {{ border-collapse: collapse; margin: 4px 0 6px 1.2em; font-size: 12px; }}
td {{ padding: 0 8px; border-bottom: 1px solid #eee; }}
.detail {{ display: none; }} li.open > .detail {{ display: block; }}
.rejected {{ color: #a33; }}
#legend {{ font-size: 12px; color: #444; }}
</style></head><body>
<h1>Search tree</h1>
<p>Goal: <code>{goal}</code>. {count} nodes; the plan branch is highlighted in blue,
goal nodes in green. Click &#9656; to expand a node's children and a node's text to see
its scores, per-literal probabilities and the proposals the geometry rejected there.</p>
<ul id="legend">{legend}</ul>
<div id="tree"></div>
<script>
const TREE = {data};
const kids = {{}};
TREE.nodes.forEach(n => {{
  if (n.parent !== null) (kids[n.parent] = kids[n.parent] || []).push(n);
}});
const onPlan = new Set(TREE.plan);
function call(a) {{
  const p = Object.entries(a.params).map(([k, v]) => k + "=" + v.toFixed(3)).join(", ");
  return a.skill + "(" + a.object + (a.support ? " \\u2192 " + a.support : "") + "; " + p + ")";
}}
function describe(n) {{ return n.action ? call(n.action) : "start"; }}
function score(p) {{ return p === 0 ? "0" : p >= 1e-3 ? p.toFixed(3) : p.toExponential(1); }}
function rejectedCounts(r) {{
  return Object.entries(r.counts).sort((a, b) => b[1] - a[1] || (a[0] < b[0] ? -1 : 1))
    .map(([k, v]) => k + " " + v).join(", ");
}}
function build(n) {{
  const li = document.createElement("li");
  if (onPlan.has(n.id)) li.classList.add("plan");
  if (n.goal) li.classList.add("goal");
  const children = (kids[n.id] || []).slice().sort((a, b) => a.priority - b.priority);
  const t = document.createElement("span");
  t.className = "toggle"; t.textContent = children.length ? "\\u25be" : "\\u00b7";
  const s = document.createElement("span");
  const nRejected = n.rejected ? Object.values(n.rejected.counts).reduce((a, b) => a + b, 0) : 0;
  s.textContent = "#" + n.id + "  " + describe(n) + "   score " + score(n.score) +
    "   f " + n.priority.toFixed(2) + (n.expanded ? "" : "  (unexpanded)") +
    (nRejected ? "   rejected " + nRejected : "");
  const d = document.createElement("table"); d.className = "detail";
  const rows = [["depth", n.depth], ["cost", n.cost], ["heuristic", n.heuristic.toFixed(3)],
    ["f", n.priority.toFixed(3)], ["score", score(n.score)]]
    .concat(TREE.literals.map((l, i) => [l, n.literals[i].toFixed(3)]));
  if (n.rejected) {{
    rows.push(["rejected", rejectedCounts(n.rejected)]);
    n.rejected.examples.forEach(e => rows.push(["  " + e.reason, call(e)]));
  }}
  rows.forEach(([k, v]) => {{ const r = d.insertRow(); r.insertCell().textContent = k;
    r.insertCell().textContent = v; if (k === "rejected" || k.startsWith("  "))
    r.className = "rejected"; }});
  li.append(t, s, d);
  s.onclick = () => li.classList.toggle("open");
  if (children.length) {{
    const ul = document.createElement("ul");
    children.forEach(c => ul.appendChild(build(c)));
    li.appendChild(ul);
    if (!onPlan.has(n.id)) li.classList.add("collapsed");
    t.onclick = () => {{ li.classList.toggle("collapsed");
      t.textContent = li.classList.contains("collapsed") ? "\\u25b8" : "\\u25be"; }};
    if (!onPlan.has(n.id)) t.textContent = "\\u25b8";
  }}
  return li;
}}
const root = document.createElement("ul");
root.appendChild(build(TREE.nodes[0]));
document.getElementById("tree").appendChild(root);
</script></body></html>
"""


def to_html(tree: SearchTree, goal: str) -> str:
    """One self-contained page (no network): a collapsible tree, the plan highlighted."""
    data = json.dumps(tree.to_json()).replace("</", "<\\/")
    legend = "".join(f"<li>{html.escape(line)}</li>" for line in LEGEND)
    return _PAGE.format(goal=html.escape(goal), count=len(tree.nodes), data=data, legend=legend)
