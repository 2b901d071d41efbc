"""The package's layering, as docs/ARCHITECTURE.md's module table draws it, holds in the code.

The table is the single source: this test parses it (the rules are in the
paragraph above it) and walks every module's imports with ``ast``, those
inside functions included, so a lazy import cannot slip past.  A module the
table does not cover fails with the row to add; a row that names no module
fails as stale.
"""

from __future__ import annotations

import ast
import importlib.util
import re
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "neurosym"
DOC = ROOT / "docs" / "ARCHITECTURE.md"
PYPROJECT = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
TABLE_HEAD = "| module | job | may import |"


@dataclass(frozen=True)
class Row:
    modules: tuple[str, ...]  # full dotted names the row covers (a package covers its modules)
    neurosym: frozenset[str]  # allowed neurosym modules or packages, full dotted names
    third_party: frozenset[str]  # allowed top-level third-party import names
    everything: bool


def module_names() -> dict[str, Path]:
    """Every module of the package by dotted name (a package by its ``__init__``)."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(ROOT).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


MODULES = module_names()


def _is_package(name: str) -> bool:
    return (ROOT / Path(*name.split(".")) / "__init__.py").is_file()


def _exists(name: str) -> bool:
    return name in MODULES


def _strip_remarks(cell: str) -> str:
    return re.sub(r"\([^()]*\)", "", cell)


def _full(name: str) -> str:
    name = name.strip().strip("`").strip()
    return name if name == "neurosym" or name.startswith("neurosym.") else f"neurosym.{name}"


def parse_table(text: str) -> tuple[list[Row], frozenset[str]]:
    """The rows of the module table and the foundation modules, from the doc's text."""
    lines = text.splitlines()
    foundation_lines = [ln for ln in lines if ln.startswith("Foundation:")]
    assert len(foundation_lines) == 1, f"{DOC}: expected one line starting 'Foundation:'"
    foundation = frozenset(
        _full(n) for n in re.findall(r"`([^`]+)`", foundation_lines[0].split(":", 1)[1])
    )
    start = lines.index(TABLE_HEAD)  # ValueError names the missing header
    rows = []
    for line in lines[start + 2 :]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        assert len(cells) == 3, f"{DOC}: table row needs 3 cells: {line!r}"
        names = [n.strip() for n in _strip_remarks(cells[0]).split(" / ")]
        first = _full(names[0])
        parent = first.rsplit(".", 1)[0]
        covered = [first] + [f"{parent}.{n.strip('`')}" for n in names[1:]]
        allowed = [e.strip().strip("`") for e in _strip_remarks(cells[2]).split(",")]
        allowed = [e for e in allowed if e and e not in ("–", "-")]
        everything = allowed == ["everything"]
        ours, theirs = set(), set()
        for entry in [] if everything else allowed:
            if _exists(_full(entry)):
                ours.add(_full(entry))
            else:
                theirs.add(entry)
        rows.append(Row(tuple(covered), frozenset(ours), frozenset(theirs), everything))
    return rows, foundation


ROWS, FOUNDATION = parse_table(DOC.read_text(encoding="utf-8"))


def row_of(module: str) -> Row | None:
    """The most specific row covering ``module``: its own, else its nearest package's.

    The top-level package's row covers only ``neurosym/__init__.py``, not every module.
    """
    best, depth = None, -1
    for row in ROWS:
        for name in row.modules:
            own = module == name
            inside = name != "neurosym" and _is_package(name) and module.startswith(name + ".")
            if (own or inside) and name.count(".") > depth:
                best, depth = row, name.count(".")
    return best


def imports_of(module: str, path: Path) -> set[str]:
    """Every module ``module`` imports, anywhere in its file, by full dotted name.

    ``from neurosym.x import y`` counts ``neurosym.x.y`` where ``y`` is a module,
    else ``neurosym.x``; relative imports are resolved against the module's package.
    """
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                origin = ".".join(base + ([node.module] if node.module else []))
            else:
                origin = node.module
            if origin == "__future__":
                continue
            subs = [f"{origin}.{a.name}" for a in node.names]
            found = [s for s in subs if s in MODULES]
            out.update(found)
            if len(found) < len(subs):
                out.add(origin)
    return out


def _allowed(module: str, target: str, row: Row) -> bool:
    if row.everything or target == module:
        return True
    package = module if _is_package(module) else module.rsplit(".", 1)[0]
    if package != "neurosym" and (target == package or target.startswith(package + ".")):
        return True  # a module of its own package
    return any(target == a or target.startswith(a + ".") for a in row.neurosym | FOUNDATION)


def violations(module: str, path: Path) -> list[str]:
    row = row_of(module)
    if row is None:
        return [
            f"{module} ({path.relative_to(ROOT)}) has no row in {DOC.relative_to(ROOT)}'s module "
            "table: add a row `| `" + module + "` | what it does | what it may import |` (or "
            "extend the row of the package it belongs to) so the layering stays drawn."
        ]
    out = []
    third_party_seen = set()
    for target in sorted(imports_of(module, path)):
        top = target.split(".")[0]
        if top != "neurosym":
            if top in third_party_seen:
                continue  # one message per library, not one per submodule
            third_party_seen.add(top)
        if top == "neurosym":
            if not _allowed(module, target, row):
                out.append(
                    f"{module} imports {target}, which its row ({', '.join(row.modules)}) does "
                    "not allow"
                )
        elif top not in sys.stdlib_module_names and not row.everything:
            if top not in row.third_party:
                out.append(
                    f"{module} imports the third-party {top}, which its row "
                    f"({', '.join(row.modules)}) does not allow"
                )
    return out


@pytest.mark.parametrize("module", sorted(MODULES))
def test_module_imports_follow_the_table(module: str) -> None:
    problems = violations(module, MODULES[module])
    assert not problems, (
        "; ".join(problems) + f". Fix the import, or, if the layering itself changed, the row "
        f"in {DOC.relative_to(ROOT)}."
    )


def test_every_row_names_existing_modules_and_installed_libraries() -> None:
    """A stale row (a module renamed away, a misspelt library) would allow nothing real."""
    for row in ROWS:
        for name in row.modules:
            assert _exists(name), f"{DOC.name}: the row for {name} names no module"
        for name in row.third_party:
            declared = re.search(rf'"{re.escape(name)}\b', PYPROJECT)  # an optional extra's
            assert importlib.util.find_spec(name) is not None or declared, (
                f"{DOC.name}: the row for {', '.join(row.modules)} allows {name!r}, which is "
                "neither a neurosym module nor an installed or declared library"
            )
    for name in FOUNDATION:
        assert _exists(name), f"{DOC.name}: the foundation names {name}, which is no module"


def test_foundation_modules_import_only_the_foundation() -> None:
    for name in FOUNDATION:
        for target in imports_of(name, MODULES[name]):
            if target.startswith("neurosym"):
                assert target in FOUNDATION, f"foundation module {name} imports {target}"


def test_only_the_simulator_imports_pybullet_and_it_imports_no_upper_layer() -> None:
    """The two rules the README states, checked on their own for a plainer message."""
    upper = ("neurosym.planner", "neurosym.memory", "neurosym.closed_loop", "neurosym.bench")
    for module, path in MODULES.items():
        found = imports_of(module, path)
        in_sim = module == "neurosym.sim" or module.startswith("neurosym.sim.")
        pybullet = sorted(t for t in found if t.split(".")[0].startswith("pybullet"))
        assert in_sim or not pybullet, f"{module} imports {pybullet}; only neurosym.sim may"
        if in_sim:
            bad = sorted(t for t in found if t.startswith(upper))
            assert not bad, f"the simulator module {module} imports {bad}"


def test_the_checker_sees_lazy_relative_and_from_imports(tmp_path: Path) -> None:
    """The walker itself: an import inside a function, a relative one, ``from pkg import mod``."""
    source = tmp_path / "mod.py"
    source.write_text(
        "from neurosym import scene\n"
        "def f():\n    import pybullet\n    from . import search\n    from ..lang import goal\n",
        encoding="utf-8",
    )
    # Read as if it were neurosym/planner/mod.py.
    found = imports_of("neurosym.planner.mod", source)
    assert {"neurosym.scene", "pybullet", "neurosym.planner.search", "neurosym.lang.goal"} <= found
    row = row_of("neurosym.planner.mod")
    assert row is not None and "neurosym.planner" in row.modules
    problems = " ".join(violations("neurosym.planner.mod", source))
    assert "the third-party pybullet" in problems and "neurosym.search" not in problems
    assert "neurosym.lang.goal" not in problems and "neurosym.scene" not in problems
    assert row_of("neurosym.unknown_module") is None
    assert violations("neurosym.unknown_module", PACKAGE / "unknown_module.py")[0].startswith(
        "neurosym.unknown_module (neurosym/unknown_module.py) has no row"
    )
