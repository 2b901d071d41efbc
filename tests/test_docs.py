"""The documentation tells the truth about the repository and the command line.

A user reads README.md and docs/*.md from a clone and nothing else, so every
link and every path they cite must exist in the repository, none may point to
a design file outside it, every ``neurosym ...`` command line they show must
be accepted by the parser (files it names may be placeholders), and the
Python examples of docs/python.md must run.
"""

from __future__ import annotations

import argparse
import glob
import re
import shlex
from pathlib import Path

import pytest

from neurosym.cli import build_parser

ROOT = Path(__file__).resolve().parents[1]
DOCS = sorted([ROOT / "README.md", *(ROOT / "docs").glob("*.md")])
#: Top-level folders of the repository: a backticked path starting with one is a repo path.
REPO_DIRS = ("examples", "docs", "neurosym", "benchmarks", "domains", "grammar", "tests", ".ci")

LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")
CODE_SPAN = re.compile(r"`([^`\n]+)`")
FENCE = re.compile(r"^```[^\n]*\n(.*?)^```", re.S | re.M)
HEADING = re.compile(r"^#{1,6}\s+(.*)$", re.M)


def doc_id(path: Path) -> str:
    return str(path.relative_to(ROOT))


def slug(heading: str) -> str:
    """The anchor a Markdown renderer (GitHub's rule) gives a heading."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def anchors(path: Path) -> set[str]:
    return {slug(h) for h in HEADING.findall(path.read_text(encoding="utf-8"))}


def prose(text: str) -> str:
    """The text outside fenced code blocks (inline code spans are kept)."""
    return FENCE.sub("", text)


@pytest.mark.parametrize("doc", DOCS, ids=doc_id)
def test_links_point_inside_the_repository(doc: Path) -> None:
    missing = []
    for target in LINK.findall(prose(doc.read_text(encoding="utf-8"))):
        if re.match(r"[a-z]+:", target):  # http:, https:, mailto:
            continue
        file_part, _, anchor = target.partition("#")
        path = (doc.parent / file_part).resolve() if file_part else doc
        if not path.exists() or ROOT not in (path, *path.parents):
            missing.append(target)
        elif anchor and path.suffix == ".md" and anchor not in anchors(path):
            missing.append(f"{target} (no such heading)")
    assert not missing, f"{doc_id(doc)} links to what the repository lacks: {missing}"


@pytest.mark.parametrize("doc", DOCS, ids=doc_id)
def test_backticked_repository_paths_exist(doc: Path) -> None:
    missing = []
    for span in CODE_SPAN.findall(doc.read_text(encoding="utf-8")):
        span = span.strip()
        if " " in span or not span.startswith(tuple(f"{d}/" for d in REPO_DIRS)):
            continue
        if "{" in span or re.search(r"/[A-Z_]+(/|$)", span):  # a pattern or a placeholder
            continue
        if not glob.glob(str(ROOT / span.rstrip("/"))):
            missing.append(span)
    assert not missing, f"{doc_id(doc)} cites paths the repository lacks: {missing}"


def test_no_document_cites_a_file_outside_the_repository() -> None:
    sources = [*DOCS, *(ROOT / "neurosym").rglob("*.py"), *(ROOT / "domains").glob("*.pddl")]
    sources += list((ROOT / "grammar").glob("*.lark"))
    outside = re.compile(r"DESIGN\.md|shared folder|/work/shared")
    cited = [doc_id(p) for p in sources if outside.search(p.read_text(encoding="utf-8"))]
    assert not cited, f"these cite a file users never see; cite docs/formats.md: {cited}"


def code_lines(text: str) -> list[str]:
    """Lines of fenced and 4-space indented code blocks, backslash continuations joined."""
    blocks = FENCE.findall(text)
    blocks += [m.group(0) for m in re.finditer(r"(?:^(?: {4}|\t).*\n?)+", prose(text), re.M)]
    lines = []
    for block in blocks:
        joined = re.sub(r"\\\n\s*", " ", block)
        lines += [line.strip() for line in joined.splitlines()]
    return lines


def command_tokens(line: str) -> list[str] | None:
    """The arguments after ``neurosym`` of a shown command line, or None if it is none."""
    line = re.sub(r"^\$\s+", "", line)
    try:
        tokens = shlex.split(line, comments=True)
    except ValueError:
        return None
    if tokens[:1] in (["neurosym"], [".venv/bin/neurosym"]):
        return tokens[1:]
    if "neurosym.model.train" in tokens:  # python -m / torchrun -m: neurosym train's flags
        return ["train", *tokens[tokens.index("neurosym.model.train") + 1 :]]
    return None


def shown_commands() -> list[tuple[str, list[str]]]:
    found = []
    for doc in DOCS:
        for line in code_lines(doc.read_text(encoding="utf-8")):
            tokens = command_tokens(line)
            if tokens is not None:
                found.append((f"{doc_id(doc)}: {line}", tokens))
    return found


COMMANDS = shown_commands()


def test_the_docs_show_commands() -> None:
    assert len(COMMANDS) >= 25  # the README's tour alone shows a dozen


@pytest.mark.parametrize("where,tokens", COMMANDS, ids=[c[0][:80] for c in COMMANDS])
def test_every_shown_command_line_parses(where: str, tokens: list[str]) -> None:
    try:
        build_parser().parse_args(tokens)
    except SystemExit as exc:
        assert exc.code == 0, f"{where}: the command line does not parse"


def subcommand(parser: argparse.ArgumentParser, words: list[str]) -> argparse.ArgumentParser:
    """The sub-parser that ``words`` (``scene from-ply ...``) select, as deep as they go."""
    for word in words:
        subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
        if not subs or word not in subs[0].choices:
            return parser
        parser = subs[0].choices[word]
    return parser


def test_every_inline_command_uses_real_subcommands_and_flags() -> None:
    """`neurosym solve ... --memory mem.npz` in prose: fragments, so only names are checked."""
    root = build_parser()
    commands = {a for a in root._actions if isinstance(a, argparse._SubParsersAction)}
    names = set(next(iter(commands)).choices)
    wrong = []
    for doc in DOCS:
        for span in CODE_SPAN.findall(prose(doc.read_text(encoding="utf-8"))):
            tokens = span.split()
            if tokens[:1] != ["neurosym"] or len(tokens) < 2:
                continue
            if tokens[1] not in names:
                wrong.append(f"{doc_id(doc)}: `{span}` (no command {tokens[1]!r})")
                continue
            parser = subcommand(root, tokens[1:])
            known = set(parser._option_string_actions) | set(root._option_string_actions)
            for flag in (t.split("=")[0] for t in tokens if t.startswith("--")):
                if flag not in known:
                    wrong.append(f"{doc_id(doc)}: `{span}` ({flag} is not a flag of it)")
    assert not wrong, "\n".join(wrong)


def python_examples() -> list[str]:
    return FENCE_PYTHON.findall((ROOT / "docs" / "python.md").read_text(encoding="utf-8"))


FENCE_PYTHON = re.compile(r"^```python\n(.*?)^```", re.S | re.M)


@pytest.mark.parametrize("number", range(len(python_examples())))
def test_python_md_examples_run(number: int, tmp_path: Path, monkeypatch) -> None:
    """Each example as a user runs it from a clone's root (outputs go to a scratch folder)."""
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    monkeypatch.chdir(tmp_path)
    code = python_examples()[number]
    exec(compile(code, f"docs/python.md example {number + 1}", "exec"), {"__name__": "__doc__"})
