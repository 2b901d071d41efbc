"""Every reader against mutated files: it reads them or raises NeurosymError, nothing else.

Inputs must be byte-identical afterwards (a reader never writes) and the
message must name the file.  Example budgets come from the hypothesis
profile (tests/conftest.py); ``make fuzz`` runs fifty times as many.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

from fuzzkit import mutants, refused_cleanly
from hypothesis import given
from hypothesis import strategies as st
from seeds import (
    RGBD,
    RGBD_FILES,
    cloud_seeds,
    memory_seed,
    model_seed,
    plan_seed,
    scene_seeds,
    table_scene,
    task_set_seed,
    tree_seed,
)

from neurosym.bench.tasks import load_tasks
from neurosym.errors import NeurosymError
from neurosym.jsonfile import read_json
from neurosym.lang.domain import default_domain
from neurosym.memory import load_memory
from neurosym.model.checkpoint import CONFIG_FILE, WEIGHTS_FILE, load_model
from neurosym.plan import load_plan
from neurosym.planner.tree import tree_from_json
from neurosym.scene import load_scene
from neurosym.sensors.ply import scene_from_ply
from neurosym.sensors.rgbd import load_frame

DOMAIN = default_domain()
NAMES = table_scene().names


def _message_names(path: Path, run) -> object:
    """``run()``'s result; a refusal's message must name ``path``."""
    try:
        return run()
    except NeurosymError as exc:
        assert str(path) in str(exc), str(exc)
        raise


def _one_file(name: str, data: bytes, read) -> object:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / name
        path.write_bytes(data)
        return refused_cleanly(lambda: _message_names(path, lambda: read(path)), [path])


@given(st.sampled_from(sorted(scene_seeds())).flatmap(lambda k: mutants(scene_seeds()[k], True)))
def test_scene_npz(data: bytes) -> None:
    _one_file("scene.npz", data, load_scene)


@given(mutants(memory_seed(), text=True))
def test_memory_npz(data: bytes) -> None:
    _one_file("memory.npz", data, load_memory)


@given(mutants(plan_seed(), text=True))
def test_plan_json(data: bytes) -> None:
    _one_file("plan.json", data, lambda p: load_plan(str(p), DOMAIN, NAMES))


@given(
    st.one_of(
        st.integers(0, 10**30).map(str),
        st.text(st.characters(codec="utf-8", exclude_characters="\x00"), max_size=12),
    )
)
def test_plan_step_counts(steps: str) -> None:
    """``PLAN:N``: N within the plan's two steps reads, anything else is refused."""
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "plan.json"
        path.write_bytes(plan_seed())
        plan = refused_cleanly(lambda: load_plan(f"{path}:{steps}", DOMAIN, NAMES), [path])
        if steps.isascii() and steps.isdigit() and int(steps) <= 2:
            assert plan is not None and len(plan.steps) == int(steps)
        else:
            assert plan is None


@given(mutants(tree_seed(), text=True))
def test_tree_json(data: bytes) -> None:
    _one_file("tree.json", data, lambda p: tree_from_json(read_json(p, "search tree"), str(p)))


@given(st.sampled_from(sorted(task_set_seed())).flatmap(
    lambda k: st.tuples(st.just(k), mutants(task_set_seed()[k], text=True))
))  # fmt: skip
def test_task_sets(case: tuple[str, bytes]) -> None:
    which, data = case
    with tempfile.TemporaryDirectory() as folder:
        root = Path(folder) / "tasks"
        task = root / "task_0001"
        task.mkdir(parents=True)
        for name in ("scene.npz", "goal.g", "witness.json"):
            (task / name).write_bytes(b"")
        files = {**task_set_seed(), which: data}
        (root / "tasks.json").write_bytes(files["tasks.json"])
        (task / "meta.json").write_bytes(files["meta.json"])
        refused_cleanly(lambda: load_tasks(root), [root])
        assert sorted(p.name for p in Path(folder).iterdir()) == ["tasks"]  # nothing outside


@given(st.sampled_from([CONFIG_FILE, WEIGHTS_FILE]).flatmap(
    lambda name: st.tuples(st.just(name), mutants((model_seed() / name).read_bytes(), True))
))  # fmt: skip
def test_model_directory(case: tuple[str, bytes]) -> None:
    name, data = case
    with tempfile.TemporaryDirectory() as folder:
        model = Path(folder) / "model"
        shutil.copytree(model_seed(), model)
        (model / name).write_bytes(data)
        refused_cleanly(lambda: _message_names(model, lambda: load_model(model)), [model])


@given(st.sampled_from(sorted(cloud_seeds())).flatmap(
    lambda k: st.tuples(st.just(k), mutants(cloud_seeds()[k], text=True))
))  # fmt: skip
def test_ply_and_pcd(case: tuple[str, bytes]) -> None:
    kind, data = case
    with tempfile.TemporaryDirectory() as folder:
        clouds = Path(folder) / "clouds"
        clouds.mkdir()
        (clouds / f"table{Path(kind).suffix}").write_bytes(cloud_seeds()["binary.ply"])
        (clouds / f"can{Path(kind).suffix}").write_bytes(data)
        scene = refused_cleanly(lambda: scene_from_ply(clouds), [clouds])
        if scene is not None:  # what was read is what the header declared, all finite
            assert scene.names == ("can", "table") and len(scene.points) > 0


@given(st.sampled_from(sorted(RGBD_FILES)).flatmap(
    lambda k: st.tuples(st.just(k), mutants((RGBD / RGBD_FILES[k]).read_bytes(), True))
))  # fmt: skip
def test_rgbd_frames(case: tuple[str, bytes]) -> None:
    which, data = case
    with tempfile.TemporaryDirectory() as folder:
        paths = {k: Path(folder) / name for k, name in RGBD_FILES.items()}
        for k, path in paths.items():
            path.write_bytes(data if k == which else (RGBD / RGBD_FILES[k]).read_bytes())
        refused_cleanly(
            lambda: load_frame(
                paths["depth"], paths["mask"], paths["intrinsics"], paths["extrinsics"],
                paths["rgb"], 1000.0,
            ),
            list(paths.values()),
        )
