"""A core install (no pybullet, no open3d) plans, and names the extra a command needs."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SHELF = ROOT / "examples" / "shelf"


def run_without(modules: tuple[str, ...], *argv: str, cwd: Path) -> subprocess.CompletedProcess:
    """``neurosym ARGV`` in a fresh interpreter where ``modules`` are not installed."""
    code = (
        "import sys\n"
        "class NotInstalled:  # finds the blocked modules first and says they are not there\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        f"        if name.split('.')[0] in {modules!r}:\n"
        "            raise ModuleNotFoundError(f'No module named {name!r}', name=name)\n"
        "sys.meta_path.insert(0, NotInstalled())\n"
        "from neurosym.cli import main\n"
        f"sys.exit(main({list(argv)!r}))\n"
    )
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=cwd, timeout=300
    )


def test_core_install_solves_an_example(tmp_path) -> None:
    scene, goal = str(SHELF / "scene.npz"), str(SHELF / "goal.g")
    done = run_without(("pybullet", "open3d"), "solve", scene, goal, "--out", "plan.json",
                       cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "plan found" in done.stdout and (tmp_path / "plan.json").is_file()


def test_a_simulator_command_names_the_sim_extra(tmp_path) -> None:
    done = run_without(("pybullet",), "scene", "new", "--env", "shelf", "--out", "s.npz",
                       cwd=tmp_path)
    assert done.returncode == 2
    assert "pip install 'neurosym[sim]'" in done.stderr
    assert "Traceback" not in done.stderr and not (tmp_path / "s.npz").exists()


def test_a_sensor_command_names_the_sensors_extra(tmp_path) -> None:
    done = run_without(("open3d",), "scene", "export", str(SHELF / "scene.npz"), "--ply", "out",
                       cwd=tmp_path)
    assert done.returncode == 2
    assert "pip install 'neurosym[sensors]'" in done.stderr
    assert "Traceback" not in done.stderr
