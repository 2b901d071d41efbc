"""``neurosym.engines`` without Ray: local processes, and the way ``--ray`` fails without Ray.

The Ray engine itself is tested with a real local cluster in
tests/sim/test_sim_collect_ray.py and tests/bench/test_bench_ray.py.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from neurosym.cli import main
from neurosym.engines import Processes, open_engine
from neurosym.errors import NeurosymError


def _pid_and_square(offset: int, job: int) -> tuple[int, int]:
    if job < 0:
        raise NeurosymError(f"job {job}: negative")
    return os.getpid(), offset + job * job


def test_one_process_runs_the_jobs_here_in_order() -> None:
    with Processes(1) as engine:
        got = list(engine.map(_pid_and_square, 1, [3, 1, 2]))
    assert got == [(0, (os.getpid(), 10)), (1, (os.getpid(), 2)), (2, (os.getpid(), 5))]
    assert (engine.parallel, engine.retries, engine.workers) == (False, 0, 1)


def test_a_pool_runs_every_job_once_elsewhere_and_passes_user_errors_through() -> None:
    engine = Processes(2)
    got = dict(engine.map(_pid_and_square, 0, [1, 2, 3]))
    assert sorted(got) == [0, 1, 2]
    assert {v for _, v in got.values()} == {1, 4, 9}
    assert os.getpid() not in {pid for pid, _ in got.values()} and engine.parallel
    with pytest.raises(NeurosymError, match="job -1: negative"):
        list(engine.map(_pid_and_square, 0, [1, -1]))


def test_bad_engine_requests_are_user_errors() -> None:
    with pytest.raises(NeurosymError, match="workers must be an integer >= 1"):
        Processes(0)
    with pytest.raises(NeurosymError, match="are alternatives"):
        open_engine(2, "local")
    with pytest.raises(NeurosymError, match="needs a cluster address"):
        open_engine(1, " ")


def test_without_ray_the_flag_names_the_extra(tmp_path, monkeypatch, capsys) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray raises ImportError
    with pytest.raises(NeurosymError, match=r"install neurosym\[cluster\]"):
        open_engine(1, "local")
    argv = ["collect", "--episodes", "1", "--out", str(tmp_path / "d"), "--ray", "local"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "pip install 'neurosym[cluster]'" in err and "Traceback" not in err
    assert not (tmp_path / "d").exists()


def test_ray_is_imported_only_for_ray() -> None:
    code = (
        "import sys\n"
        "import neurosym.cli, neurosym.engines, neurosym.bench.evaluate, neurosym.sim.collect\n"
        "neurosym.cli.build_parser()\n"
        "neurosym.engines.open_engine(2, None)\n"
        "assert 'ray' not in sys.modules, 'ray imported'\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr


def _children(pid: int) -> list[int]:
    """Processes whose parent is ``pid``, from /proc."""
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    fields = f.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.append(int(entry))
    return out


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="reads the process table from /proc")
def test_sigterm_stops_a_pool_run_its_workers_and_keeps_what_was_done(tmp_path) -> None:
    out = tmp_path / "tasks"
    cmd = [sys.executable, "-m", "neurosym", "tasks", "--k", "5", "--n", "60", "--env", "table",
           "--seed", "7", "--out", str(out), "--workers", "2"]  # fmt: skip
    run = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not (out.is_dir() and any(out.glob("task_*"))) and time.monotonic() < deadline:
        time.sleep(0.2)
    workers = _children(run.pid)
    assert len(workers) >= 2  # the two workers (and the resource tracker)
    run.send_signal(signal.SIGTERM)
    _, err = run.communicate(timeout=60)
    assert run.returncode == 143
    assert "neurosym tasks: terminated" in err and "Traceback" not in err
    time.sleep(1.0)
    assert not [pid for pid in workers if _alive(pid)]
    done = sorted(out.glob("task_*"))
    assert done and not (out / "tasks.json").exists()  # the finished tasks, no index yet
    assert all((d / "meta.json").is_file() for d in done)
