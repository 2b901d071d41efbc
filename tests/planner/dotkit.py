"""A strict reader for the DOT subset ``neurosym.planner.export.to_dot`` writes."""

from __future__ import annotations

import re

_ID = r"n(\d+)"
_ATTRS = r"\[((?:\s*\w+=(?:\"[^\"]*\"|[\w.]+)\s*,?)*)\]"
NODE_LINE = re.compile(rf"^\s*{_ID}\s*{_ATTRS};$")
EDGE_LINE = re.compile(rf"^\s*{_ID}\s*->\s*{_ID}\s*{_ATTRS};$")
LEGEND_LINE = re.compile(rf"^\s*legend\s*{_ATTRS};$")
DEFAULT_LINE = re.compile(rf"^\s*(node|edge|graph)\s*{_ATTRS};$")


def _attrs(text: str) -> dict[str, str]:
    return {k: v.strip('"') for k, v in re.findall(r"(\w+)=(\"[^\"]*\"|[\w.]+)", text)}


def parse_dot(text: str) -> tuple[str, dict[int, dict[str, str]], list[tuple[int, int]], str]:
    """Graph name, nodes with attributes, edges, and the legend's label.

    Raises AssertionError on anything else (a malformed line, a node declared
    twice, no legend or two), so a broken export fails the test.
    """
    lines = text.rstrip("\n").split("\n")
    head = re.match(r"^digraph\s+(\w+)\s*\{$", lines[0])
    assert head, lines[0]
    assert lines[-1] == "}"
    nodes: dict[int, dict[str, str]] = {}
    edges: list[tuple[int, int]] = []
    legends = []
    for line in lines[1:-1]:
        if m := NODE_LINE.match(line):
            assert int(m.group(1)) not in nodes, f"node declared twice: {line}"
            nodes[int(m.group(1))] = _attrs(m.group(2))
        elif m := EDGE_LINE.match(line):
            edges.append((int(m.group(1)), int(m.group(2))))
        elif m := LEGEND_LINE.match(line):
            legends.append(_attrs(m.group(1))["label"])
        else:
            assert DEFAULT_LINE.match(line), f"not a DOT statement: {line!r}"
    assert len(legends) == 1, f"expected one legend, found {len(legends)}"
    return head.group(1), nodes, edges, legends[0]
