"""The commands themselves (in this process) against mutated inputs and odd path names.

Exit status 0, 1 or 2 only, never a traceback; on 2 no output file exists
and every input is byte-identical (fuzzkit.run_cli).
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

from fuzzkit import mutants, run_cli
from hypothesis import given
from hypothesis import strategies as st
from seeds import EXAMPLES, cloud_seeds, scene_seeds, tree_seed

#: File names a user might type: spaces, colons, dots, other scripts, too long for the system.
NAMES = st.one_of(
    st.text(st.characters(codec="utf-8", exclude_characters="/\x00"), min_size=1, max_size=300),
    st.integers(250, 300).map(lambda n: "é" * (n // 2)),  # around the 255-byte limit of names
).filter(lambda name: name.strip("."))  # "." and ".." would name the test's folder or above


@given(mutants(cloud_seeds()["ascii.ply"], text=True), NAMES)
def test_scene_from_ply(data: bytes, name: str) -> None:
    with tempfile.TemporaryDirectory() as folder:
        clouds = Path(folder) / "clouds"
        clouds.mkdir()
        (clouds / "table.ply").write_bytes(cloud_seeds()["binary.ply"])
        (clouds / "can.ply").write_bytes(data)
        out = Path(folder) / name
        run_cli(["scene", "from-ply", str(clouds), "--out", str(out)], [clouds], [out])


@given(mutants(tree_seed(), text=True))
def test_tree(data: bytes) -> None:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "tree.json"
        path.write_bytes(data)
        run_cli(["tree", str(path)], [path])


@given(mutants(scene_seeds()["stored"], text=True))
def test_parse_on_a_mutated_scene(data: bytes) -> None:
    with tempfile.TemporaryDirectory() as folder:
        scene = Path(folder) / "scene.npz"
        scene.write_bytes(data)
        goal = Path(folder) / "goal.g"
        shutil.copy(EXAMPLES / "table" / "goal.g", goal)
        run_cli(["parse", str(goal), "--scene", str(scene)], [scene, goal])


@given(NAMES, st.sampled_from(["--out", "--ply"]))
def test_odd_output_names(name: str, option: str) -> None:
    """A name the file system refuses is the user's error; any other name just works."""
    with tempfile.TemporaryDirectory() as folder:
        scene = Path(folder) / "scene.npz"
        shutil.copy(EXAMPLES / "table" / "scene.npz", scene)
        out = Path(folder) / name
        if option == "--out":
            argv = ["scene", "from-ply", str(Path(folder) / "none"), "--out", str(out)]
        else:
            argv = ["scene", "export", str(scene), "--ply", str(out)]
        status = run_cli(argv, [scene], [out])
        assert status == 2 or option == "--ply"


@given(NAMES, st.integers(0, 9))
def test_odd_input_names(name: str, which: int) -> None:
    """A file that does not exist, or whose name the system refuses, is the user's error."""
    with tempfile.TemporaryDirectory() as folder:
        scene, goal = EXAMPLES / "table" / "scene.npz", EXAMPLES / "table" / "expect.g"
        odd = Path(folder) / name
        out = Path(folder) / "out.png"
        argv = [
            ["tree", odd],
            ["check", odd, goal],
            ["check", scene, odd],
            ["check", scene, goal, "--domain", odd],
            ["check", scene, goal, "--grounding", "model", "--model", odd],
            ["scene", "from-ply", odd, "--out", out],
            ["eval", odd, "--quiet"],
            ["execute", scene, odd],
            ["show", odd, "--out", out],
            ["solve", scene, goal, "--model", "oracle", "--memory", out.with_suffix(".npz"),
             "--executed", f"{odd}:1"],
        ][which]  # fmt: skip
        assert run_cli([str(a) for a in argv], [], [out]) == 2
