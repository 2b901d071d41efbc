"""Regressions of issue 15: each hostile input found there exits 2 with a message naming the
file, leaves its inputs as they were and writes no output."""

from __future__ import annotations

import hashlib
import io
import json
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch
from safetensors.torch import load_file, save_file
from scenekit import tiled

from neurosym.cli import main
from neurosym.plan import Plan, PlanStep, save_plan
from neurosym.scene import (
    PLANNING_POINTS_PER_SEGMENT,
    limit_points,
    load_scene,
    save_scene,
)

ROOT = Path(__file__).resolve().parents[2]
TABLE = ROOT / "examples" / "table"
RGBD = ROOT / "examples" / "rgbd"
MODEL = ROOT / "neurosym" / "models" / "default"
LIE_PLY = (
    "ply\nformat ascii 1.0\nelement vertex 1000000000\nproperty float x\nproperty float y\n"
    "property float z\nend_header\n0 0 0\n"
)


def digest(path: Path) -> str:
    files = sorted(p for p in path.rglob("*") if p.is_file()) if path.is_dir() else [path]
    return hashlib.sha256(b"".join(f.read_bytes() for f in files)).hexdigest()


def refused(capsys, argv: list[str], names: Path | str, *outputs: Path) -> str:
    """Run ``neurosym ARGV``: exit 2, one paragraph naming ``names``, no outputs; the message."""
    assert main([str(a) for a in argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"neurosym {argv[0]}: error: ") and str(names) in err, err
    assert "Traceback" not in err
    assert not [p for p in outputs if p.exists()]
    return err


@pytest.fixture
def table(tmp_path: Path) -> Path:
    scene = tmp_path / "scene.npz"
    shutil.copy(TABLE / "scene.npz", scene)
    return scene


@pytest.fixture
def clouds(tmp_path: Path, table: Path) -> Path:
    folder = tmp_path / "clouds"
    assert main(["scene", "export", str(table), "--ply", str(folder)]) == 0
    return folder


def one_step_plan(path: Path) -> Path:
    step = PlanStep("push", "pink_can", {"dx": 0.05, "dy": 0.0})
    save_plan(Plan("", True, (step,)), path)
    return path


# -- 3: skill parameters the planner or the model does not know ---------------------------

DOMAIN = ROOT / "domains" / "tabletop.pddl"
PUSH = "(:parameters ((dx -0.2 0.2) (dy -0.2 0.2))"
PUSH3 = "(:parameters ((dx -0.2 0.2) (dy -0.2 0.2) (dz -0.1 0.1))"
PLACE = "(:parameters ((x -0.6 0.6) (y 0.2 1.3) (z 0.0 1.5))"


@pytest.mark.parametrize(
    ("old", "new", "model", "says"),
    [
        (PUSH, PUSH3, None, "trained with (dx dy)"),
        (PUSH, "(:parameters ((u -0.2 0.2) (v -0.2 0.2))", None, "trained with (dx dy)"),
        (PLACE, "(:parameters ((x -0.6 0.6) (y 0.2 1.3))", None, "trained with (x y z)"),
        (PUSH, "(:parameters ((dx -0.2 0.2))", "oracle", "missing: dy"),
        (PLACE, "(:parameters ((x -0.6 0.6) (y 0.2 1.3))", "oracle", "missing: z"),
        (PLACE, "(:parameters ()", "oracle", "missing: x, y, z"),
        (PUSH, "(:parameters ((u -0.2 0.2) (v -0.2 0.2))", "oracle", "missing: dx, dy"),
    ],
)  # fmt: skip
def test_3_skill_parameters_are_checked_against_the_planner_and_the_model(
    tmp_path, table, capsys, old, new, model, says
):
    """The planner reads parameters by name, the model was trained with names: both check."""
    text = DOMAIN.read_text()
    old, new = (t.replace("(:parameters", ":parameters") for t in (old, new))
    assert old in text
    domain = tmp_path / "domain.pddl"
    domain.write_text(text.replace(old, new))
    goal = tmp_path / "goal.g"
    goal.write_text("on(pink_can, table)\n")
    plan = tmp_path / "plan.json"
    argv = ["solve", table, goal, "--domain", domain, "--out", plan]
    err = refused(capsys, argv + (["--model", model] if model else []), domain, plan)
    assert says in err


# -- 1, 2: PLY headers and truncation ----------------------------------------------------


def test_1_a_ply_header_lie_is_refused_before_open3d_reads(clouds, tmp_path, capsys, monkeypatch):
    import open3d as o3d

    (clouds / "bin.ply").write_text(LIE_PLY)
    before = digest(clouds)

    def never(*args, **kwargs):
        raise AssertionError("open3d was asked to read a file whose header lies")

    monkeypatch.setattr(o3d.io, "read_point_cloud", never)
    out = tmp_path / "o.npz"
    err = refused(capsys, ["scene", "from-ply", clouds, "--out", out], clouds / "bin.ply", out)
    assert "declares 1000000000 points, over the cap" in err
    assert digest(clouds) == before
    (clouds / "bin.ply").write_text(LIE_PLY.replace("1000000000", "4000000"))  # under the cap
    err = refused(capsys, ["scene", "from-ply", clouds, "--out", out], clouds / "bin.ply", out)
    assert "declares 4000000 vertices (4000000 data lines in all) but the file holds 1" in err


def test_1_declared_points_over_the_cap_are_refused(clouds, tmp_path, capsys):
    text = LIE_PLY.replace("1000000000", "6000000")
    (clouds / "bin.ply").write_text(text + "0 0 0\n" * 10)
    out = tmp_path / "o.npz"
    err = refused(capsys, ["scene", "from-ply", clouds, "--out", out], clouds / "bin.ply", out)
    assert "over the cap" in err


def test_2_a_truncated_ply_is_an_error(clouds, tmp_path, capsys):
    data = (clouds / "bin.ply").read_bytes()
    (clouds / "bin.ply").write_bytes(data[:500])
    out = tmp_path / "o.npz"
    err = refused(capsys, ["scene", "from-ply", clouds, "--out", out], clouds / "bin.ply", out)
    assert "cut off" in err


def test_2_a_truncated_ascii_ply_is_an_error(clouds, tmp_path, capsys):
    import open3d as o3d

    cloud = o3d.io.read_point_cloud(str(clouds / "bin.ply"))
    o3d.io.write_point_cloud(str(clouds / "bin.ply"), cloud, write_ascii=True)
    lines = (clouds / "bin.ply").read_text().splitlines(keepends=True)
    (clouds / "bin.ply").write_text("".join(lines[:-5]))
    out = tmp_path / "o.npz"
    refused(capsys, ["scene", "from-ply", clouds, "--out", out], clouds / "bin.ply", out)


# -- 4: the time limit on large scenes ---------------------------------------------------


def test_4_large_scenes_are_thinned_per_segment_before_encoding():
    scene = load_scene(TABLE / "scene.npz")
    big = tiled(scene, 2_000_000)
    thinned, note = limit_points(big)
    counts = thinned.point_counts
    assert counts.max() <= PLANNING_POINTS_PER_SEGMENT and len(thinned.points) < 150_000
    over = big.point_counts > PLANNING_POINTS_PER_SEGMENT
    assert (counts[over] == PLANNING_POINTS_PER_SEGMENT).all()
    assert (counts[~over] == big.point_counts[~over]).all()  # small segments are kept whole
    assert note is not None and "big.npz" in note and "thinned" in note
    np.testing.assert_allclose(thinned.boxes().lo, big.boxes().lo, atol=0.01)
    np.testing.assert_allclose(thinned.boxes().hi, big.boxes().hi, atol=0.01)
    assert thinned.rgb is not None and len(thinned.rgb) == len(thinned.points)
    again, _ = limit_points(big)
    assert np.array_equal(again.points, thinned.points)  # seeded: the same plan twice
    assert limit_points(scene) == (scene, None)  # a camera-sized scene is untouched


def test_4_help_says_what_the_time_limit_covers(capsys):
    with pytest.raises(SystemExit):
        main(["solve", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "encoding the scene and the search" in text and "startup_seconds" in text


def test_4_the_plan_reports_start_up_apart_and_the_thinning(tmp_path, capsys):
    big = tmp_path / "big.npz"
    save_scene(tiled(load_scene(TABLE / "scene.npz"), 300_000), big)
    out = tmp_path / "plan.json"
    argv = ["solve", big, TABLE / "goal.g", "--model", "oracle", "--out", out, "--time-limit", "5"]
    assert main([str(a) for a in argv]) in (0, 1)
    assert "thinned to" in capsys.readouterr().err
    stats = json.loads(out.read_text())["stats"]
    assert 0 < stats["startup_seconds"] and "seconds" in stats


# -- 5: JSON readers ---------------------------------------------------------------------

JUNK = {
    "random bytes": bytes(np.random.default_rng(0).integers(0, 256, 500, dtype=np.uint8)),
    "deep nesting": b"[" * 100_000 + b"]" * 100_000,
}


@pytest.mark.parametrize("junk", sorted(JUNK))
def test_5_tree_reads_junk_as_an_error(tmp_path, capsys, junk):
    path = tmp_path / "tree.json"
    path.write_bytes(JUNK[junk])
    refused(capsys, ["tree", path], path)


@pytest.mark.parametrize("junk", sorted(JUNK))
def test_5_executed_plans_read_junk_as_an_error(tmp_path, table, capsys, junk):
    path = tmp_path / "plan.json"
    path.write_bytes(JUNK[junk])
    memory, out = tmp_path / "memory.npz", tmp_path / "out.json"
    argv = ["solve", table, TABLE / "goal.g", "--model", "oracle", "--memory", memory]
    refused(capsys, [*argv, "--executed", f"{path}:1", "--out", out], path, memory, out)


@pytest.mark.parametrize("junk", sorted(JUNK))
def test_5_eval_reads_a_junk_task_index_as_an_error(tmp_path, capsys, junk):
    tasks = tmp_path / "tasks"
    tasks.mkdir()
    (tasks / "tasks.json").write_bytes(JUNK[junk])
    refused(capsys, ["eval", tasks, "--model", "oracle", "--quiet"], tasks / "tasks.json")
    assert [p.name for p in tasks.iterdir()] == ["tasks.json"]


@pytest.mark.parametrize("junk", sorted(JUNK))
def test_5_execute_reads_a_junk_plan_as_an_error(tmp_path, table, capsys, junk):
    path = tmp_path / "plan.json"
    path.write_bytes(JUNK[junk])
    refused(capsys, ["execute", table, path], path)


# -- 6, 7: output paths ------------------------------------------------------------------


def test_6_unusable_output_paths_are_refused_before_any_work(tmp_path, table, capsys):
    folder = tmp_path / "folder"
    folder.mkdir()
    goal = TABLE / "goal.g"
    solve = ["solve", table, goal, "--model", "oracle"]
    refused(capsys, [*solve, "--out", folder], folder)
    refused(capsys, [*solve, "--tree", folder], folder)
    refused(capsys, [*solve, "--out", "/proc/plan.json"], "/proc")
    refused(capsys, ["show", table, "--out", folder], folder)
    existing = tmp_path / "file.txt"
    existing.write_text("x")
    refused(capsys, ["scene", "export", table, "--ply", existing], existing)
    assert existing.read_text() == "x"
    rgbd = ["scene", "from-rgbd", "--depth", RGBD / "depth.png", "--mask", RGBD / "mask.png"]
    rgbd += ["--intrinsics", RGBD / "intrinsics.json"]
    refused(capsys, [*rgbd, "--out", folder], folder)
    assert list(folder.iterdir()) == []


def test_7_an_output_never_replaces_an_input_or_another_output(tmp_path, table, capsys):
    before = digest(table)
    goal = TABLE / "goal.g"
    refused(capsys, ["solve", table, goal, "--model", "oracle", "--out", table], table)
    assert digest(table) == before
    same = tmp_path / "same.json"
    refused(capsys, ["solve", table, goal, "--out", same, "--tree", same], same, same)
    refused(capsys, ["solve", table, goal, "--memory", table], table)
    refused(capsys, ["execute", table, one_step_plan(tmp_path / "p.json"), "--out", table], table)
    refused(capsys, ["show", table, "--out", goal], goal)
    assert digest(table) == before


# -- 8: step counts ----------------------------------------------------------------------


@pytest.mark.parametrize("steps", ["5", "99999999999999999999", "1" * 5000])
def test_8_step_counts_past_the_plan_end_are_refused(tmp_path, table, capsys, steps):
    plan = one_step_plan(tmp_path / "plan.json")
    err = refused(capsys, ["execute", table, f"{plan}:{steps}"], plan)
    assert "the plan has 1" in err
    memory = tmp_path / "memory.npz"
    argv = ["solve", table, TABLE / "goal.g", "--model", "oracle", "--memory", memory]
    refused(capsys, [*argv, "--executed", f"{plan}:{steps}"], plan, memory)


# -- 9: model configs and weights --------------------------------------------------------


def copy_model(tmp_path: Path) -> Path:
    model = tmp_path / "model"
    shutil.copytree(MODEL, model)
    return model


def set_model_field(model: Path, **fields) -> None:
    record = json.loads((model / "config.json").read_text())
    record["model"].update(fields)
    (model / "config.json").write_text(json.dumps(record))


@pytest.mark.parametrize(
    ("field", "value", "says"),
    [
        ("max_ids", 1e9, "max_ids is 1000000000.0, expected a whole number"),
        ("width", 1_000_000, "width is 1000000, expected 1 to 512"),
        ("width", "96", "width is '96', expected a whole number"),  # the `strwidth` config
        ("max_ids", 100_000, "max_ids is 100000, expected 2 to 1024"),
    ],
)
def test_9_model_configs_are_bounds_checked(tmp_path, capsys, field, value, says):
    model = copy_model(tmp_path)
    set_model_field(model, **{field: value})
    argv = ["check", TABLE / "scene.npz", TABLE / "expect.g", "--grounding", "model"]
    err = refused(capsys, [*argv, "--model", model], model / "config.json")
    assert says in err


def test_9_a_weights_file_over_the_cap_is_refused_before_reading(tmp_path, capsys, monkeypatch):
    from neurosym.model import checkpoint

    model = copy_model(tmp_path)
    monkeypatch.setattr(checkpoint, "MAX_WEIGHTS_BYTES", 1000)
    argv = ["check", TABLE / "scene.npz", TABLE / "expect.g", "--grounding", "model"]
    err = refused(capsys, [*argv, "--model", model], model / "model.safetensors")
    assert "over the 1000-byte cap" in err


@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_9_nan_or_inf_weights_are_refused_at_load(tmp_path, capsys, bad):
    model = copy_model(tmp_path)
    weights = load_file(str(model / "model.safetensors"))
    decoder = [k for k in weights if "decoder" in k or "head" in k]
    assert decoder
    for key in decoder:
        weights[key] = torch.full_like(weights[key], bad)
    save_file(weights, str(model / "model.safetensors"))
    argv = ["check", TABLE / "scene.npz", TABLE / "expect.g", "--grounding", "model"]
    err = refused(capsys, [*argv, "--model", model], model / "model.safetensors")
    assert "NaN or inf" in err


# -- 10: task ids ------------------------------------------------------------------------


@pytest.mark.parametrize(
    "task_id", ["../../evil", "/tmp/evil", "a/b", "..", "", "task_" + "7" * 300]  # 300: too long
)
def test_10_task_ids_never_leave_their_folder(tmp_path, capsys, task_id):
    tasks = tmp_path / "sets" / "tasks"
    tasks.mkdir(parents=True)
    settings = {"k": [1], "n": 1, "env": ["table"], "objects": "heldout", "seed": 0}
    index = {"format": "neurosym.bench-tasks/1", "settings": settings,
             "tasks": [{"id": task_id, "k": 1, "env": "table"}]}  # fmt: skip
    (tasks / "tasks.json").write_text(json.dumps(index))
    err = refused(capsys, ["eval", tasks, "--model", "oracle", "--quiet"], tasks / "tasks.json")
    assert "task id" in err
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["sets", "tasks", "tasks.json"]


# -- the smaller ones --------------------------------------------------------------------


def test_a_nul_byte_in_a_goal_is_named_not_echoed(tmp_path, table, capsys):
    goal = tmp_path / "goal.g"
    goal.write_bytes(b"on(pink_can, table)\x00\x1b[2J\n")
    err = refused(capsys, ["check", table, goal], f"{goal}:1:20")
    assert "\x00" not in err and "\x1b" not in err and "control character" in err


def test_a_tiny_npz_declaring_a_terabyte_is_called_a_header_lie(tmp_path, capsys):
    header = io.BytesIO()
    shape = (91_625_968_981, 3)  # 1 TiB of float32, in a file of a few hundred bytes
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f4", "fortran_order": False, "shape": shape}
    )
    path = tmp_path / "lie.npz"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("points.npy", header.getvalue() + bytes(48))
    err = refused(capsys, ["check", path, TABLE / "expect.g"], path)
    assert "header declares a float32 array of shape (91625968981, 3)" in err


def test_a_text_file_as_a_scene_is_called_text(tmp_path, capsys):
    path = tmp_path / "scene.npz"
    path.write_text("points,segment\n0,0\n")
    err = refused(capsys, ["check", path, TABLE / "expect.g"], path)
    assert "but a text file" in err and "pickle" not in err


def test_execute_names_the_plan_for_an_environment_segment(tmp_path, table, capsys):
    plan = tmp_path / "plan.json"
    save_plan(Plan("", True, (PlanStep("push", "table", {"dx": 0.05, "dy": 0.0}),)), plan)
    err = refused(capsys, ["execute", table, plan], plan)
    assert "step 1: 'table' is part of the environment" in err


def test_executed_steps_naming_an_unknown_object_name_the_plan(tmp_path, table, capsys):
    plan = tmp_path / "plan.json"
    save_plan(Plan("", True, (PlanStep("push", "ghost", {"dx": 0.05, "dy": 0.0}),)), plan)
    memory = tmp_path / "memory.npz"
    argv = ["solve", table, TABLE / "goal.g", "--model", "oracle", "--memory", memory]
    err = refused(capsys, [*argv, "--executed", f"{plan}:1"], plan, memory)
    assert "unknown object 'ghost'" in err
