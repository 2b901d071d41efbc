"""Search results for people and programs: plan.json, DOT, HTML and a terminal summary."""

from __future__ import annotations

import html
import json

from neurosym.lang.goal import Goal
from neurosym.plan import Plan, PlanStep
from neurosym.planner.tree import Node, SearchTree


def goal_text(goal: Goal) -> str:
    """The goal on one line, as plan.json and the terminal show it."""
    parts = [" and ".join(lit.text for lit in d) for d in goal.disjuncts]
    if len(parts) == 1:
        return parts[0]
    return " or ".join(
        f"({p})" if len(d) > 1 else p for p, d in zip(parts, goal.disjuncts, strict=True)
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


def _label(tree: SearchTree, node: Node) -> str:
    return f"#{node.id} {tree.describe(node)}\\nscore {node.score:.3f}  f {node.priority:.2f}"


def to_dot(tree: SearchTree) -> str:
    """Graphviz DOT; the plan branch is drawn bold, goal nodes green, unexpanded dashed."""
    on_plan = set(tree.plan)
    lines = ["digraph search {", "  node [shape=box, fontname=Helvetica, fontsize=10];"]
    for n in tree.nodes:
        style = ["rounded"]
        if not n.expanded:
            style.append("dashed")
        if n.id in on_plan:
            style.append("bold")
        colour = "darkgreen" if n.goal else ("blue" if n.id in on_plan else "black")
        label = _label(tree, n).replace('"', "'")
        lines.append(f'  n{n.id} [label="{label}", style="{",".join(style)}", color={colour}];')
        if n.parent is not None:
            width = 2.5 if n.id in on_plan else 1.0
            lines.append(f"  n{n.parent} -> n{n.id} [penwidth={width}];")
    lines.append("}")
    return "\n".join(lines) + "\n"


def summary(tree: SearchTree, top: int = 5) -> str:
    """The plan branch with per-literal probabilities, then the best unexpanded nodes."""
    out = ["plan branch:"]
    for i in tree.plan:
        n = tree.nodes[i]
        probs = ", ".join(
            f"{t}={p:.2f}" for t, p in zip(tree.literal_texts, n.literals, strict=True)
        )
        out.append(f"  #{n.id:<5} depth {n.depth}  score {n.score:.3f}  {tree.describe(n)}")
        out.append(f"         {probs}")
    on_plan = set(tree.plan)
    frontier = sorted(
        (n for n in tree.nodes if not n.expanded and n.id not in on_plan),
        key=lambda n: (n.priority, n.id),
    )
    out.append(f"most promising unexpanded nodes ({len(frontier)} in all):")
    for n in frontier[:top]:
        out.append(
            f"  #{n.id:<5} depth {n.depth}  f {n.priority:.2f}  score {n.score:.3f}  "
            f"{tree.describe(n)}"
        )
    expanded = sum(n.expanded for n in tree.nodes)
    out.append(f"{len(tree.nodes)} nodes, {expanded} expanded")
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
</style></head><body>
<h1>Search tree</h1>
<p>Goal: <code>{goal}</code>. {count} nodes; the plan branch is highlighted in blue,
goal nodes in green. Click &#9656; to expand a node's children and a node's text to see
its scores and per-literal probabilities.</p>
<div id="tree"></div>
<script>
const TREE = {data};
const kids = {{}};
TREE.nodes.forEach(n => {{
  if (n.parent !== null) (kids[n.parent] = kids[n.parent] || []).push(n);
}});
const onPlan = new Set(TREE.plan);
function describe(n) {{
  if (!n.action) return "start";
  const a = n.action;
  const p = Object.entries(a.params).map(([k, v]) => k + "=" + v.toFixed(3)).join(", ");
  return a.skill + "(" + a.object + (a.support ? " \\u2192 " + a.support : "") + "; " + p + ")";
}}
function build(n) {{
  const li = document.createElement("li");
  if (onPlan.has(n.id)) li.classList.add("plan");
  if (n.goal) li.classList.add("goal");
  const children = (kids[n.id] || []).slice().sort((a, b) => a.priority - b.priority);
  const t = document.createElement("span");
  t.className = "toggle"; t.textContent = children.length ? "\\u25be" : "\\u00b7";
  const s = document.createElement("span");
  s.textContent = "#" + n.id + "  " + describe(n) + "   score " + n.score.toFixed(3) +
    "   f " + n.priority.toFixed(2) + (n.expanded ? "" : "  (unexpanded)");
  const d = document.createElement("table"); d.className = "detail";
  const rows = [["depth", n.depth], ["cost", n.cost], ["heuristic", n.heuristic.toFixed(3)]]
    .concat(TREE.literals.map((l, i) => [l, n.literals[i].toFixed(3)]));
  rows.forEach(([k, v]) => {{ const r = d.insertRow(); r.insertCell().textContent = k;
    r.insertCell().textContent = v; }});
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
    return _PAGE.format(goal=html.escape(goal), count=len(tree.nodes), data=data)
