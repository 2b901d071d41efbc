"""Issue 15's hostile inputs, run as a user runs them: exit codes, time, memory, budgets.

Three parts, each against a baseline measured in the same run:

1. every reproduction of the issue, as a fresh ``neurosym`` process: its exit
   status, the first words of its message, and whether its inputs are intact;
2. a PLY header declaring 1e9 (and 1e8) vertices, under ``/usr/bin/time -v``
   (wall seconds and peak memory) next to reading the valid folder;
3. ``neurosym solve --time-limit T`` on the table scene tiled to 2,000,000
   points next to the original scene: process wall time (start to exit)
   against T + 2.5 s, ``stats.seconds`` against 1.1 T, ``stats.startup_seconds``;

plus the goal-parser figures that replaced the wall-clock asserts of
tests/lang/test_goal_parse.py.  Run: ``.venv/bin/python benchmarks/hostile_inputs.py``
(about 2 minutes; ``--quick`` skips T = 5 and the 1e8 case).
"""

from __future__ import annotations

import argparse
import hashlib
import itertools
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
NEUROSYM = [sys.executable, "-m", "neurosym"]
TABLE = ROOT / "examples" / "table"
RGBD = ROOT / "examples" / "rgbd"
MODEL = ROOT / "neurosym" / "models" / "default"
LIE_PLY = (
    "ply\nformat ascii 1.0\nelement vertex {n}\nproperty float x\nproperty float y\n"
    "property float z\nend_header\n0 0 0\n"
)


def digest(paths: list[Path]) -> str:
    h = hashlib.sha256()
    for path in paths:
        files = sorted(p for p in path.rglob("*") if p.is_file()) if path.is_dir() else [path]
        for f in files:
            h.update(f.read_bytes() if f.exists() else b"")
    return h.hexdigest()


def neurosym(*args: object, timeout: float = 300) -> tuple[int, str, float]:
    """Exit status, stderr and wall seconds of one ``neurosym`` process."""
    start = time.perf_counter()
    done = subprocess.run(
        [*NEUROSYM, *map(str, args)], capture_output=True, text=True, timeout=timeout
    )
    return done.returncode, done.stderr, time.perf_counter() - start


def first_words(err: str) -> str:
    text = " ".join(err.split())
    text = re.sub(r"^neurosym [a-z-]+( [a-z-]+)?: error: ", "", text)
    return text[:110] + ("..." if len(text) > 110 else "")


def tiled(points: int, out: Path) -> Path:
    from neurosym.scene import Scene, load_scene, save_scene

    scene = load_scene(TABLE / "scene.npz")
    reps = -(-points // len(scene.points))
    pts = np.tile(scene.points, (reps, 1))  # copies jittered by 1 mm: the same geometry
    pts += np.random.default_rng(0).normal(0.0, 0.001, pts.shape).astype(np.float32)
    rgb = np.tile(scene.rgb, (reps, 1))[:points] if scene.rgb is not None else None
    big = Scene(pts[:points], np.tile(scene.segment, reps)[:points], scene.names, rgb,
                scene.kind, scene.types, scene.extra)  # fmt: skip
    save_scene(big, out)
    return out


def reproductions(work: Path) -> list[tuple[str, str, list[Path]]]:
    """(label, argument string, inputs) of every reproduction; files are made here."""
    scene = work / "S.npz"
    shutil.copy(TABLE / "scene.npz", scene)
    goal = TABLE / "goal.g"
    export = work / "D"
    subprocess.run([*NEUROSYM, "scene", "export", scene, "--ply", export], check=True,
                   capture_output=True)  # fmt: skip
    lie, cut = work / "lie", work / "cut"
    for folder in (lie, cut):
        shutil.copytree(export, folder)
    (lie / "bin.ply").write_text(LIE_PLY.format(n=1_000_000_000))
    (cut / "bin.ply").write_bytes((export / "bin.ply").read_bytes()[:500])
    rng = np.random.default_rng(0)
    junk = work / "junk.json"
    junk.write_bytes(bytes(rng.integers(0, 256, 500, dtype=np.uint8)))
    deep = work / "deep.json"
    deep.write_bytes(b"[" * 100_000 + b"]" * 100_000)
    plan = work / "plan.json"
    step = {"skill": "push", "object": "pink_can", "params": {"dx": 0.05, "dy": 0.0}}
    plan.write_text(json.dumps({"goal": "", "found": True, "steps": [step]}))
    tasks = {}
    for name, index in (("junk", junk.read_bytes()), ("deep", deep.read_bytes())):
        tasks[name] = work / f"tasks_{name}"
        tasks[name].mkdir()
        (tasks[name] / "tasks.json").write_bytes(index)
    settings = {"k": [1], "n": 1, "env": ["table"], "objects": "heldout", "seed": 0}
    evil = work / "sets" / "tasks_evil"
    evil.mkdir(parents=True)
    entry = {"id": "../../evil", "k": 1, "env": "table"}
    index = {"format": "neurosym.bench-tasks/1", "settings": settings, "tasks": [entry]}
    (evil / "tasks.json").write_text(json.dumps(index))
    folder = work / "folder"
    folder.mkdir()
    existing = work / "existing.txt"
    existing.write_text("keep me\n")
    models = {}
    for label, change in (("max_ids", {"max_ids": 1e9}), ("width", {"width": 1_000_000}),
                          ("strwidth", {"width": "96"})):  # fmt: skip
        models[label] = work / f"model_{label}"
        shutil.copytree(MODEL, models[label])
        record = json.loads((models[label] / "config.json").read_text())
        record["model"].update(change)
        (models[label] / "config.json").write_text(json.dumps(record))
    models["nan"] = work / "model_nan"
    shutil.copytree(MODEL, models["nan"])
    from safetensors.torch import load_file, save_file

    weights = load_file(str(models["nan"] / "model.safetensors"))
    for key in weights:
        if "decoder" in key or "head" in key:
            weights[key] = weights[key] * float("nan")
    save_file(weights, str(models["nan"] / "model.safetensors"))
    domains = {}
    base = (ROOT / "neurosym" / "domains" / "tabletop.pddl").read_text()
    push, place = "((dx -0.2 0.2) (dy -0.2 0.2))", "((x -0.6 0.6) (y 0.2 1.3) (z 0.0 1.5))"
    for label, old, new in (
        ("push 3 params", push, "((dx -0.2 0.2) (dy -0.2 0.2) (dz 0 1))"),
        ("push only dx", push, "((dx -0.2 0.2))"),
        ("pick_place (x y)", place, "((x -0.6 0.6) (y 0.2 1.3))"),
        ("pick_place ()", place, "()"),
        ("push renamed", push, "((ex -0.2 0.2) (ey -0.2 0.2))"),
    ):
        domains[label] = work / f"domain_{len(domains)}.pddl"
        domains[label].write_text(base.replace(old, new))
    from neurosym.scene import Scene, load_scene, save_scene

    s = load_scene(scene)
    many = Scene(s.points, (np.arange(len(s.points)) % 200).astype(np.int32),
                 tuple(f"seg_{i}" for i in range(200)))  # fmt: skip
    save_scene(many, work / "many.npz")
    nul = work / "nul.g"
    nul.write_bytes(b"on(pink_can, table)\x00\x1b[31m\n")
    import io
    import zipfile

    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f4", "fortran_order": False, "shape": (91_625_968_981, 3)}
    )
    with zipfile.ZipFile(work / "tib.npz", "w") as archive:
        archive.writestr("points.npy", header.getvalue() + bytes(48))
    (work / "text.npz").write_text("points,segment\n0,0\n")
    envplan = work / "envplan.json"
    envplan.write_text(plan.read_text().replace("pink_can", "table"))
    ghost = work / "ghost.json"
    ghost.write_text(plan.read_text().replace("pink_can", "ghost"))
    check = f"check {scene} {TABLE / 'expect.g'} --grounding model --model"
    solve = f"solve {scene} {goal}"
    executed = f"{solve} --model oracle --memory {work / 'memory.npz'} --executed"
    out, same, expect = work / "o.npz", work / "same.json", TABLE / "expect.g"
    rgbd = f"scene from-rgbd --depth {RGBD / 'depth.png'} --mask {RGBD / 'mask.png'} "
    rgbd += f"--intrinsics {RGBD / 'intrinsics.json'}"
    cases = [
        ("1 PLY declaring 1e9 vertices", f"scene from-ply {lie} --out {out}", [lie]),
        ("2 PLY cut to 500 bytes", f"scene from-ply {cut} --out {out}", [cut]),
    ]
    for label, domain in domains.items():
        cases.append((f"3 domain: {label}", f"{solve} --domain {domain} --time-limit 2", [domain]))
    for label, bad in (("random bytes", junk), ("deep nesting", deep)):
        cases += [
            (f"5 execute, {label}", f"execute {scene} {bad}", [scene, bad]),
            (f"5 solve --executed, {label}", f"{executed} {bad}:1", [bad]),
            (f"5 tree, {label}", f"tree {bad}", [bad]),
        ]
    for label, folder_ in (("random bytes", tasks["junk"]), ("deep nesting", tasks["deep"])):
        cases.append((f"5 eval tasks.json, {label}", f"eval {folder_} --quiet", [folder_]))
    cases += [
        ("6 solve --out DIR", f"{solve} --out {folder}", [scene]),
        ("6 solve --tree DIR", f"{solve} --tree {folder}", [scene]),
        ("6 show --out DIR", f"show {scene} --out {folder}", [scene]),
        ("6 from-rgbd --out DIR", f"{rgbd} --out {folder}", [scene]),
        ("6 solve --out /proc/plan.json", f"{solve} --out /proc/plan.json", [scene]),
        ("6 export --ply EXISTING_FILE", f"scene export {scene} --ply {existing}", [existing]),
        ("7 solve S G --out S", f"{solve} --out {scene}", [scene]),
        ("7 --out same --tree same", f"{solve} --out {same} --tree {same}", [scene]),
        ("8 execute plan.json:5 (1 step)", f"execute {scene} {plan}:5", [plan]),
        ("8 --executed plan.json:99999999999999999999", f"{executed} {plan}:{'9' * 20}", [plan]),
        ("9 config max_ids 1e9", f"{check} {models['max_ids']}", [models["max_ids"]]),
        ("9 config width 1e6", f"{check} {models['width']}", [models["width"]]),
        ("9 decoder tensors NaN", f"{check} {models['nan']}", [models["nan"]]),
        ("10 task id ../../evil", f"eval {evil} --quiet", [evil.parent]),
        ("200 segments, shipped model", f"solve {work / 'many.npz'} {goal}", [work / "many.npz"]),
        ("execute, environment segment", f"execute {scene} {envplan}", [envplan]),
        ("--executed, unknown object", f"{executed} {ghost}:1", [ghost]),
        ("NUL byte in a goal", f"check {scene} {nul}", [nul]),
        ("strwidth config", f"{check} {models['strwidth']}", [models["strwidth"]]),
        ("npz header claiming 1 TiB", f"check {work / 'tib.npz'} {expect}", [work / "tib.npz"]),
        ("text file as a scene", f"check {work / 'text.npz'} {expect}", [work / "text.npz"]),
    ]
    return cases


def run_reproductions(work: Path) -> None:
    print("## 1. Reproductions (a fresh process each)\n")
    print("| defect | exit | inputs intact | message |\n| --- | --- | --- | --- |")
    for label, argv, inputs in reproductions(work):
        before = digest(inputs)
        status, err, _ = neurosym(*argv.split())
        intact = "yes" if digest(inputs) == before else "NO"
        print(f"| {label} | {status} | {intact} | {first_words(err).replace('|', '/')} |")
    print()


def timed(args: list[object]) -> tuple[int, float, float]:
    """Exit status, wall seconds and peak resident MB under /usr/bin/time -v."""
    done = subprocess.run(["/usr/bin/time", "-v", *NEUROSYM, *map(str, args)],
                          capture_output=True, text=True)  # fmt: skip
    elapsed = r"Elapsed \(wall clock\) time.*: (?:(\d+):)?(\d+(?:\.\d+)?)$"
    wall = re.search(elapsed, done.stderr, re.M)
    rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", done.stderr)
    seconds = float(wall.group(2)) + 60 * float(wall.group(1) or 0)
    return done.returncode, seconds, int(rss.group(1)) / 1024


def run_header_lies(work: Path, quick: bool) -> None:
    print("## 2. PLY header lies (/usr/bin/time -v, median of 3 processes)\n")
    print("| folder | exit | wall s | peak MB |\n| --- | --- | --- | --- |")
    status, wall, peak = timed(["scene", "from-ply", work / "none", "--out", work / "x.npz"])
    label = "a folder that does not exist (process start-up)"
    print(f"| {label} | {status} | {wall:.2f} | {peak:.0f} |")
    cases = (("valid export (baseline)", None), ("1e9 declared", 10**9), ("1e8 declared", 10**8))
    for label, n in cases:
        if quick and n == 10**8:
            continue
        folder = work / f"ply_{n}"
        shutil.copytree(work / "D", folder)
        if n is not None:
            (folder / "bin.ply").write_text(LIE_PLY.format(n=n))
        runs = [timed(["scene", "from-ply", folder, "--out", work / f"ply_{n}.npz"])
                for _ in range(3)]  # fmt: skip
        status, wall, peak = sorted(runs, key=lambda r: r[1])[1]  # the median run
        print(f"| {label} | {status} | {wall:.2f} | {peak:.0f} |")
    print()


def run_time_limit(work: Path, quick: bool) -> None:
    print("## 3. --time-limit on a 2,000,000-point scene (shipped model)\n")
    big = tiled(2_000_000, work / "big.npz")
    print("| scene | T | exit | wall s | T + 2.5 | stats.seconds | 1.1 T | startup_seconds | "
          "wall - startup |")  # fmt: skip
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    hard = work / "stack.g"  # no plan within any of these budgets: the time limit binds
    hard.write_text("on(pink_can, yellow_can)\non(yellow_can, white_can)\n")
    runs = [(TABLE / "goal.g", "goal.g"), (hard, "stacking goal")]
    scenes = (("table (baseline)", TABLE / "scene.npz"), ("table x 2M points", big))
    for limit, (goal, goal_label), (label, scene) in itertools.product(
        (1.0,) if quick else (1.0, 5.0), runs, scenes
    ):
        out = work / "plan.json"
        out.unlink(missing_ok=True)
        status, err, wall = neurosym("solve", scene, goal, "--time-limit", limit,
                                     "--max-nodes", 10**6, "--out", out)  # fmt: skip
        label = f"{label}, {goal_label}"
        stats = json.loads(out.read_text())["stats"] if out.exists() else {}
        seconds, startup = stats.get("seconds", float("nan")), stats.get("startup_seconds")
        rest = wall - startup if startup is not None else float("nan")
        print(f"| {label} | {limit:g} | {status} | {wall:.2f} | {limit + 2.5:g} | "
              f"{seconds:.2f} | {1.1 * limit:.2f} | {startup} | {rest:.2f} |")  # fmt: skip
    print()


def run_parser_figures() -> None:
    from neurosym.lang.goal_parser import parse_goal

    print("## 4. Goal parser (the figures that replaced tests/lang/test_goal_parse.py's asserts)\n")
    cases = {
        "on(a, b) + 200,000 blank lines + or": "on(a, b)" + "\n  " * 200_000 + "\n  or on(c, b)",
        "the same with 20,000 (baseline)": "on(a, b)" + "\n  " * 20_000 + "\n  or on(c, b)",
        "chain of 20,000 'and'": " and ".join(f"on(a{i}, b)" for i in range(20_000)),
        "chain of 2,000 'and' (baseline)": " and ".join(f"on(a{i}, b)" for i in range(2_000)),
    }
    print("| goal text | parse s |\n| --- | --- |")
    for label, text in cases.items():
        start = time.perf_counter()
        parse_goal(text)
        print(f"| {label} | {time.perf_counter() - start:.3f} |")
    print()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="T = 1 only, no 1e8 case")
    args = parser.parse_args()
    load = os.getloadavg()[0]
    print(f"machine: {os.cpu_count()} CPU cores ({platform.machine()}), Python "
          f"{platform.python_version()}, load average {load:.1f} at the start\n")  # fmt: skip
    with tempfile.TemporaryDirectory(prefix="neurosym-hostile-") as folder:
        work = Path(folder)
        run_reproductions(work)
        run_header_lies(work, args.quick)
        run_time_limit(work, args.quick)
    run_parser_figures()


if __name__ == "__main__":
    main()
