"""The ``neurosym`` command as a user runs it: a subprocess, exit codes, files, messages.

Exit status contract (``neurosym.cli``): 0 success, 1 "ran fine but the answer is no"
(an expectation or goal that fails), 2 bad input with one readable paragraph on
stderr and no traceback (a traceback only with ``--debug``).  Everything is written
under ``tmp_path``; the shipped examples are only read.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from neurosym.plan import Plan, PlanStep, save_plan
from neurosym.scene import Scene, load_scene, save_scene

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
FAMILIES = ("shelf", "table", "drawer")
TABLE = EXAMPLES / "table" / "scene.npz"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def neurosym(*args: object, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONWARNINGS": "ignore"}
    return subprocess.run(
        [sys.executable, "-m", "neurosym", *map(str, args)],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
    )


def assert_user_error(proc: subprocess.CompletedProcess, command: str, *fragments: str) -> None:
    """Exit 2, one paragraph on stderr naming the problem, no traceback."""
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    assert "Traceback" not in proc.stderr, proc.stderr
    text = proc.stderr.strip()
    assert text.startswith(f"neurosym {command}: error: "), text
    assert "\n\n" not in text, text
    for fragment in fragments:
        assert fragment in text, (fragment, text)


def write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


# --- scenes and pictures --------------------------------------------------------------


@pytest.mark.parametrize("family", FAMILIES)
def test_scene_new_writes_a_scene_that_show_draws(family: str, tmp_path: Path) -> None:
    made = neurosym("scene", "new", "--env", family, "--seed", 3, "--out", "s.npz", cwd=tmp_path)
    assert made.returncode == 0, made.stderr
    assert made.stdout.startswith(f"wrote s.npz: {family}, ")
    assert made.stderr == ""  # not even the engine's build-time banner
    scene = load_scene(tmp_path / "s.npz")
    assert "sim" in scene.extra and scene.kind is not None and len(scene.points) > 100
    assert all(name in made.stdout for name in scene.names)
    shown = neurosym("show", "s.npz", "--out", "s.png", cwd=tmp_path)
    assert shown.returncode == 0, shown.stderr
    png = (tmp_path / "s.png").read_bytes()
    assert png.startswith(PNG_MAGIC) and len(png) > 10_000
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.npz", "s.png"]


def test_scene_new_is_deterministic_and_rejects_an_unknown_family(tmp_path: Path) -> None:
    for out in ("a.npz", "b.npz"):
        made = neurosym("scene", "new", "--env", "table", "--seed", 5, "--out", out, cwd=tmp_path)
        assert made.returncode == 0, made.stderr
    a, b = np.load(tmp_path / "a.npz"), np.load(tmp_path / "b.npz")
    assert sorted(a.files) == sorted(b.files)
    for key in a.files:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    bad = neurosym("scene", "new", "--env", "kitchen", "--out", "c.npz", cwd=tmp_path)
    assert bad.returncode == 2 and "invalid choice: 'kitchen'" in bad.stderr
    assert not (tmp_path / "c.npz").exists()


# --- check and parse ------------------------------------------------------------------


@pytest.mark.parametrize("family", FAMILIES)
def test_check_passes_on_the_shipped_examples(family: str, tmp_path: Path) -> None:
    folder = EXAMPLES / family
    table = neurosym("check", folder / "scene.npz", folder / "expect.g", cwd=tmp_path)
    assert table.returncode == 0, table.stdout + table.stderr
    assert "0 failed: goal holds" in table.stdout
    as_json = neurosym("check", folder / "scene.npz", folder / "expect.g", "--json", cwd=tmp_path)
    assert as_json.returncode == 0, as_json.stderr
    record = json.loads(as_json.stdout)
    assert record["format"] == "neurosym.check/1" and record["holds"] is True
    assert [a["chosen"] for a in record["alternatives"]] == [True]
    rows = record["literals"]
    assert rows
    for row in rows:
        assert set(row) == {"literal", "atom", "value", "expected", "pass"}
        assert row["pass"] is True and row["value"] in (0.0, 1.0)
        assert row["value"] == (1.0 if row["expected"] else 0.0)
    lines = [ln for ln in folder.joinpath("expect.g").read_text().splitlines() if ln.strip()]
    literals = [ln.strip() for ln in lines if not ln.startswith("#")]
    assert [r["literal"] for r in rows] == literals


def test_check_exits_1_when_an_expectation_fails(tmp_path: Path) -> None:
    expect = write(tmp_path / "e.g", "on(yellow_can, table)\nnot on(pink_can, table)\n")
    table = neurosym("check", TABLE, expect, cwd=tmp_path)
    assert table.returncode == 1, table.stdout + table.stderr
    assert "1 passed, 1 failed: goal does not hold" in table.stdout
    failing = [ln for ln in table.stdout.splitlines() if ln.endswith("FAIL")]
    assert len(failing) == 1 and failing[0].startswith("not on(pink_can, table)")
    rows = json.loads(neurosym("check", TABLE, expect, "--json", cwd=tmp_path).stdout)["literals"]
    assert [r["pass"] for r in rows] == [True, False]
    assert rows[1] == {
        "literal": "not on(pink_can, table)",
        "atom": "on(pink_can, table)",
        "value": 1.0,
        "expected": False,
        "pass": False,
    }


def test_parse_prints_the_ground_literals(tmp_path: Path) -> None:
    goal = write(tmp_path / "g.g", "on(pink_can, bin) and not contact(yellow_can, white_can)\n")
    out = neurosym("parse", goal, "--scene", TABLE, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert out.stdout.splitlines() == [
        "  on(pink_can#3, bin#1)",
        "  not contact(yellow_can#4, white_can#5)",
    ]
    alternatives = write(tmp_path / "o.g", "on(pink_can, bin) or on(pink_can, low_table)\n")
    out = neurosym("parse", alternatives, "--scene", TABLE, cwd=tmp_path)
    assert out.stdout.splitlines() == [
        "disjunct 1:",
        "  on(pink_can#3, bin#1)",
        "disjunct 2:",
        "  on(pink_can#3, low_table#2)",
    ]
    typo = write(tmp_path / "t.g", "on(pink_can, bin)\non(pnk_can, table)\n")
    assert_user_error(
        neurosym("parse", typo, "--scene", TABLE, cwd=tmp_path),
        "parse",
        "t.g:2:",
        "pnk_can",
        "pink_can",
    )


# --- execute --------------------------------------------------------------------------


@pytest.fixture(scope="module")
def witness(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """plan.json putting pink_can on a free spot of low_table, found with the engine."""
    from neurosym.sim.placement import free_spot
    from neurosym.sim.scenes import world_from_scene

    with world_from_scene(load_scene(TABLE)) as world:
        spot = free_spot(world, "pink_can", np.random.default_rng(0), on="low_table")
    assert spot is not None
    folder = tmp_path_factory.mktemp("plans")
    step = PlanStep("pick_place", "pink_can", dict(zip("xyz", spot.xyz, strict=True)), "low_table")
    save_plan(Plan("on(pink_can, low_table)", True, (step,)), folder / "plan.json")
    return folder / "plan.json"


def test_execute_exits_0_when_the_goal_holds(witness: Path, tmp_path: Path) -> None:
    goal = write(tmp_path / "g.g", "on(pink_can, low_table)\n")
    out = neurosym("execute", TABLE, witness, "--goal", goal, "--out", "after.npz", cwd=tmp_path)
    assert out.returncode == 0, out.stdout + out.stderr
    assert out.stderr == ""
    lines = out.stdout.splitlines()
    assert lines[0].startswith("step 1: pick_place(pink_can) ok (tracking error ")
    assert "above(pink_can, low_table)" in out.stdout
    assert "  holds  on(pink_can, low_table)" in lines
    assert lines[-1] == "goal achieved in simulation"
    after = load_scene(tmp_path / "after.npz")
    assert after.names == load_scene(TABLE).names and "sim" in after.extra
    # the scene written after the plan is itself a simulator scene the next step can use
    again = neurosym("execute", "after.npz", f"{witness}:0", "--goal", goal, cwd=tmp_path)
    assert again.returncode == 0, again.stdout + again.stderr


def test_execute_exits_1_when_the_goal_does_not_hold(witness: Path, tmp_path: Path) -> None:
    goal = write(tmp_path / "g.g", "on(pink_can, table)\n")
    out = neurosym("execute", TABLE, witness, "--goal", goal, cwd=tmp_path)
    assert out.returncode == 1, out.stdout + out.stderr
    assert "  FAILS  on(pink_can, table)" in out.stdout.splitlines()
    assert out.stdout.splitlines()[-1] == "goal NOT achieved in simulation"
    # with no plan steps (PLAN:0) the goal holds if it held already
    held = neurosym("execute", TABLE, f"{witness}:0", "--goal", goal, cwd=tmp_path)
    assert held.returncode == 0 and "relations now true: none" in held.stdout


def test_execute_without_a_goal_reports_whether_every_step_completed(tmp_path: Path) -> None:
    plans = {"up": (0.6, 1.3, 1.5), "fine": (-0.6, 0.2, 0.0)}
    codes = {}
    for name, xyz in plans.items():
        step = PlanStep("pick_place", "pink_can", dict(zip("xyz", xyz, strict=True)))
        save_plan(Plan("", True, (step, step)), tmp_path / f"{name}.json")
        codes[name] = neurosym("execute", TABLE, f"{name}.json", cwd=tmp_path)
    assert codes["up"].returncode == 1, codes["up"].stdout + codes["up"].stderr
    assert "step 1: pick_place(pink_can) FAILED: pink_can fell" in codes["up"].stdout
    assert "stopped after step 1; 1 step(s) not run" in codes["up"].stdout
    assert codes["fine"].returncode == 0, codes["fine"].stdout + codes["fine"].stderr


def _bare_scene(path: Path) -> Path:
    scene = load_scene(TABLE)
    save_scene(Scene(scene.points, scene.segment, scene.names, scene.rgb, scene.kind), path)
    return path


@pytest.mark.parametrize(
    "case, fragments",
    [
        ("unknown object", ("plan.json: step 1: unknown object 'pnk_can'", "pink_can")),
        ("environment object", ("step 1: 'table' is part of the environment",)),
        ("no sim key", ("bare.npz has no 'sim' key",)),
        ("malformed json", ("plan.json: the plan is not valid JSON (line 1",)),
        ("out of bounds", ("plan.json: step 1: parameter x=3.0 is outside the domain's bounds",)),
        ("bad step count", ("expected PLAN.json or PLAN.json:STEPS with a number",)),
    ],
)
def test_execute_exits_2_on_bad_input(case: str, fragments: tuple, tmp_path: Path) -> None:
    scene, plan = TABLE, "plan.json"
    step = {"skill": "pick_place", "object": "pink_can", "params": {"x": 0.0, "y": 0.6, "z": 0.4}}
    data: object = {"goal": "", "found": True, "steps": [step]}
    if case == "unknown object":
        step["object"] = "pnk_can"
    elif case == "environment object":
        step.update(skill="push", object="table", params={"dx": 0.05, "dy": 0.0})
    elif case == "no sim key":
        scene = _bare_scene(tmp_path / "bare.npz")
    elif case == "out of bounds":
        step["params"]["x"] = 3.0
    elif case == "bad step count":
        plan = "plan.json:two"
    text = "{'steps': []" if case == "malformed json" else json.dumps(data)
    write(tmp_path / "plan.json", text)
    before = sorted(p.name for p in tmp_path.iterdir())
    out = neurosym("execute", scene, plan, "--out", "after.npz", cwd=tmp_path)
    assert_user_error(out, "execute", *fragments)
    assert len(out.stderr.strip().splitlines()) == 1, out.stderr
    assert out.stdout == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # no --out, no temp file


# --- data, training, evaluation -------------------------------------------------------

COLLECT = (
    "collect",
    "--episodes",
    3,
    "--steps",
    2,
    "--episodes-per-shard",
    2,
    "--points",
    16,
    "--heldout-fraction",
    0.5,
    "--quiet",
    "--out",
    "data",
)


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("collected")
    made = neurosym(*COLLECT, cwd=root)
    assert made.returncode == 0, made.stderr
    assert made.stdout.startswith("data: 6 transitions in 2 shards; this run made 6 in ")
    assert made.stderr == ""
    return root / "data"


def test_collect_resumes_and_refuses_other_settings(dataset: Path) -> None:
    cwd = dataset.parent
    again = neurosym(*COLLECT, cwd=cwd)
    assert again.returncode == 0, again.stderr
    assert "data: 6 transitions in 2 shards; this run made 0 in" in again.stdout
    other = neurosym(*COLLECT, "--seed", 1, cwd=cwd)
    assert_user_error(other, "collect", "other settings", "--out")
    for flag in ("--episodes", "--steps", "--workers", "--points", "--episodes-per-shard"):
        args = [a for a in COLLECT]
        if flag in args:
            args[args.index(flag) + 1] = 0
        else:
            args += [flag, 0]
        assert_user_error(neurosym(*args, cwd=cwd), "collect", f"{flag} must be at least 1")
    bad_env = neurosym(*COLLECT, "--env", "shelf,kitchen", cwd=cwd)
    assert bad_env.returncode == 2 and "expected a comma-separated list" in bad_env.stderr
    assert sorted(p.name for p in dataset.iterdir()) == [
        "manifest.json",
        "shard_00000.npz",
        "shard_00001.npz",
    ]


def test_dataset_stats_text_and_json(dataset: Path) -> None:
    text = neurosym("dataset", "stats", dataset, cwd=dataset.parent)
    assert text.returncode == 0, text.stderr
    assert text.stdout.startswith("episodes 3 (")
    assert "transitions 6" in text.stdout and "relation base rates" in text.stdout
    raw = neurosym("dataset", "stats", dataset, "--json", cwd=dataset.parent)
    stats = json.loads(raw.stdout)
    assert stats["episodes"] == 3 and stats["transitions"] == 6
    assert sum(v["steps"] for v in stats["per_skill"].values()) == 6
    # The manifest names every family the environment index may take; three were drawn.
    drawn = {e: v["episodes"] for e, v in stats["per_env"].items() if v["episodes"]}
    assert drawn == dict.fromkeys(FAMILIES, 1)


@pytest.mark.slow  # 8 s on a quiet 2-core machine, over 20 s on a busy one
def test_train_one_epoch_then_evaluate(dataset: Path, tmp_path: Path) -> None:
    trained = neurosym(
        "train",
        "--data",
        dataset,
        "--out",
        "run",
        "--epochs",
        1,
        "--threads",
        1,
        "--batch-size",
        4,
        "--quiet",
        cwd=tmp_path,
    )
    assert trained.returncode == 0, trained.stdout + trained.stderr
    assert "run: best epoch 1 of 1" in trained.stdout
    run = tmp_path / "run"
    for name in ("config.json", "model.safetensors", "metrics.json"):
        assert (run / name).is_file() and (run / name).stat().st_size > 0, name
    metrics = json.loads((run / "metrics.json").read_text())
    assert metrics["epochs_run"] == 1 and metrics["best_epoch"] == 1
    evaluated = neurosym(
        "evaluate-model",
        "run",
        "--data",
        dataset,
        "--split",
        "all",
        "--out",
        "m.json",
        cwd=tmp_path,
    )
    assert evaluated.returncode == 0, evaluated.stderr
    header = evaluated.stdout.splitlines()[0].split()
    assert header[:3] == ["group", "step", "macroF1"] and "contact" in header
    assert any(ln.startswith("all ") for ln in evaluated.stdout.splitlines())
    assert isinstance(json.loads((tmp_path / "m.json").read_text()), dict)
    missing = neurosym("evaluate-model", "run", "--data", "nowhere", cwd=tmp_path)
    assert_user_error(missing, "evaluate-model", "nowhere")


def in_process(argv: list[object], cwd: Path, monkeypatch, capsys) -> subprocess.CompletedProcess:
    """``neurosym.cli.main`` (what the subprocess runs) in this process: for commands that
    would spend most of a subprocess importing torch."""
    from neurosym.cli import main

    monkeypatch.chdir(cwd)
    status = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return subprocess.CompletedProcess(argv, status, out, err)


def test_train_rejects_bad_model_sizes_before_training(
    dataset: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture
) -> None:
    for sizes, message in (("{w", "is not valid JSON"), ("[1]", "must be a JSON object")):
        argv = ["train", "--data", dataset, "--out", "r", "--model-json", sizes]
        assert_user_error(in_process(argv, tmp_path, monkeypatch, capsys), "train", message)
    assert not list(tmp_path.iterdir())


# --- missing inputs and --debug -------------------------------------------------------

MISSING = [
    ("show", ["show", "gone.npz", "--out", "x.png"], "gone.npz"),
    ("check", ["check", "gone.npz", "{expect}"], "gone.npz"),
    ("check", ["check", "{scene}", "gone.g"], "gone.g"),
    ("check", ["check", "{scene}", "{expect}", "--domain", "gone.pddl"], "gone.pddl"),
    ("check", ["check", "{scene}", "{expect}", "--grounding", "model", "--model", "gone"], "gone"),
    ("parse", ["parse", "gone.g", "--scene", "{scene}"], "gone.g"),
    ("parse", ["parse", "{expect}", "--scene", "gone.npz"], "gone.npz"),
    ("execute", ["execute", "gone.npz", "{plan}"], "gone.npz"),
    ("execute", ["execute", "{scene}", "gone.json"], "gone.json"),
    ("execute", ["execute", "{scene}", "{plan}", "--goal", "gone.g"], "gone.g"),
    ("execute", ["execute", "{scene}", "{plan}", "--domain", "gone.pddl"], "gone.pddl"),
    ("dataset", ["dataset", "stats", "gone"], "gone"),
    ("train", ["train", "--data", "gone", "--out", "run", "--epochs", "1"], "gone"),
    ("evaluate-model", ["evaluate-model", "gone", "--data", "gone_data"], "gone"),
    ("tree", ["tree", "gone.json"], "gone.json"),
]


@pytest.mark.parametrize("command, argv, name", MISSING, ids=[" ".join(m[1]) for m in MISSING])
def test_a_missing_input_file_exits_2_naming_it(
    command: str,
    argv: list[str],
    name: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture,
) -> None:
    """In-process, to keep the matrix fast."""
    plan = write(tmp_path / "plan.json", '{"steps": []}')
    fill = {"scene": str(TABLE), "expect": str(EXAMPLES / "table" / "expect.g"), "plan": plan}
    out = in_process([a.format(**fill) for a in argv], tmp_path, monkeypatch, capsys)
    assert_user_error(out, command, name)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.json"]  # nothing written


def test_a_missing_input_file_in_a_real_process(tmp_path: Path) -> None:
    out = neurosym("execute", "gone.npz", "plan.json", "--out", "after.npz", cwd=tmp_path)
    assert_user_error(out, "execute", "gone.npz: cannot read the scene file")
    assert out.stdout == "" and not list(tmp_path.iterdir())


def test_debug_shows_the_traceback(tmp_path: Path) -> None:
    plain = neurosym("check", "gone.npz", "gone.g", cwd=tmp_path)
    assert_user_error(plain, "check", "gone.npz")
    debug = neurosym("--debug", "check", "gone.npz", "gone.g", cwd=tmp_path)
    assert debug.returncode not in (0, 2)
    assert "Traceback (most recent call last)" in debug.stderr
    assert "SceneError" in debug.stderr and "gone.npz" in debug.stderr


def test_a_reader_that_stops_early_is_not_a_traceback(tmp_path: Path) -> None:
    """``neurosym check ... --json | head -1``: the closed pipe ends the command quietly."""
    expect = EXAMPLES / "table" / "expect.g"
    cmd = [sys.executable, "-m", "neurosym", "check", str(TABLE), str(expect), "--json"]
    proc = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()  # before the command (still importing) prints anything
    err = proc.stderr.read().decode()
    proc.wait(timeout=60)
    assert "Traceback" not in err and "BrokenPipeError" not in err, err
    assert proc.returncode == 141
