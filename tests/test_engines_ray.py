"""The Ray engine on a real local cluster (2 CPUs, started once for the module).

Collection, task making and evaluation on Ray give what the local processes give
(same seed, same arrays and results), a run interrupted on one engine is finished
by the other, and a worker process that dies is run again by Ray while its shard
is written once.  Skipped where Ray is not installed (``neurosym[cluster]``).
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from contextlib import closing
from pathlib import Path

import numpy as np
import pytest
from datakit import read_shards, task_snapshot

import neurosym.sim.collect as collect_mod
from neurosym.bench.evaluate import EvalConfig, TaskResult, evaluate
from neurosym.bench.tasks import TaskSettings, generate_tasks, load_tasks
from neurosym.cli import main
from neurosym.engines import Engine, Processes, RayCluster
from neurosym.sim.collect import CollectSettings, collect

ray = pytest.importorskip("ray")

TINY = CollectSettings(episodes=4, steps=2, seed=0, points=16, episodes_per_shard=2)
TASKS = TaskSettings(ks=(1,), n=2, envs=("shelf", "table"), split="heldout", seed=0)
ORACLE = EvalConfig(model="oracle", planner="best-first", max_depth=4)


@pytest.fixture(scope="module")
def cluster() -> Iterator[None]:
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


class StopAfter:
    """An engine interrupted (as by Ctrl-C) after it has handed back ``n`` results."""

    def __init__(self, engine: Engine, n: int) -> None:
        self.engine, self.n = engine, n

    def __getattr__(self, name: str):
        return getattr(self.engine, name)

    def map(self, fn, shared, jobs, name=str):
        with closing(self.engine.map(fn, shared, jobs, name)) as results:
            for count, item in enumerate(results, 1):
                yield item
                if count == self.n:
                    raise KeyboardInterrupt


class KillFirstAttempt(StopAfter):
    """Job 0's first attempt ends its worker process on the spot; ``marker`` records it."""

    def __init__(self, engine: Engine, marker: Path) -> None:
        super().__init__(engine, -1)
        self.marker = marker

    def map(self, fn, shared, jobs, name=str):
        marker = self.marker

        def dies_once(shared, job):  # pickled by value: Ray ships it to the worker
            if job == 0 and not marker.exists():
                marker.touch()
                os._exit(1)
            return fn(shared, job)

        return self.engine.map(dies_once, shared, jobs, name)


def assert_same_shards(a: dict, b: dict) -> None:
    assert a.keys() == b.keys() and len(a) == TINY.shards
    for shard in a:
        assert a[shard].keys() == b[shard].keys(), shard
        for key in a[shard]:
            assert a[shard][key].dtype == b[shard][key].dtype, (shard, key)
            np.testing.assert_array_equal(a[shard][key], b[shard][key], err_msg=f"{shard}/{key}")


@pytest.fixture(scope="module")
def local_shards(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """TINY collected by two local processes: the multiprocessing path."""
    folder = tmp_path_factory.mktemp("local")
    collect(folder, TINY, workers=2, progress=False)
    return read_shards(folder)


def test_collection_on_ray_resumes_locally_and_the_other_way_round(
    cluster, local_shards, tmp_path
) -> None:
    with RayCluster("local") as on_ray:
        with pytest.raises(KeyboardInterrupt):
            collect(tmp_path / "a", TINY, progress=False, engine=StopAfter(on_ray, 1))
        assert len(read_shards(tmp_path / "a")) == 1
        collect(tmp_path / "a", TINY, progress=False, engine=Processes(1))
        assert_same_shards(read_shards(tmp_path / "a"), local_shards)

        with pytest.raises(KeyboardInterrupt):
            collect(tmp_path / "b", TINY, progress=False, engine=StopAfter(Processes(1), 1))
        manifest = collect(tmp_path / "b", TINY, progress=False, engine=on_ray)
        assert manifest["last_run"]["transitions"] == 4 and manifest["last_run"]["retries"] == 0
        assert manifest["last_run"]["engine"] == "ray local (2 CPUs)"
        assert_same_shards(read_shards(tmp_path / "b"), local_shards)
    assert ray.is_initialized()  # a session the caller started is left to the caller


# Slow: on Ray 2.61 a retry after a worker's death can abort the driver (pytest with it)
# on Ray's own check "Tried to complete task that was not pending" (task_manager.cc), with
# no report: 1 of 5 default runs in session 27.  `make test-slow` runs it.
@pytest.mark.slow
def test_a_killed_worker_is_run_again_and_its_shard_written_once(
    cluster, local_shards, tmp_path, monkeypatch
) -> None:
    written = []
    real = collect_mod.atomic_savez

    def counting(path, arrays):
        written.append(Path(path).name)
        real(path, arrays)

    monkeypatch.setattr(collect_mod, "atomic_savez", counting)
    marker = tmp_path / "killed"
    with RayCluster("local") as on_ray:
        engine = KillFirstAttempt(on_ray, marker)
        manifest = collect(tmp_path / "data", TINY, progress=False, engine=engine)
    assert marker.exists()  # the first attempt did die
    assert manifest["last_run"]["retries"] == 1 and on_ray.retries == 1
    assert sorted(written) == sorted(local_shards)
    assert_same_shards(read_shards(tmp_path / "data"), local_shards)


def test_collect_command_with_ray_local(cluster, local_shards, tmp_path, capsys) -> None:
    out = tmp_path / "data"
    argv = ["collect", "--episodes", "4", "--steps", "2", "--points", "16"]
    argv += ["--episodes-per-shard", "2", "--no-noise", "--out", str(out), "--ray", "local"]
    assert main([*argv, "--quiet"]) == 0
    assert "/s, ray local (2 CPUs), 0 retries, Ray start-up" in capsys.readouterr().out
    assert_same_shards(read_shards(out), local_shards)
    assert main([*argv, "--workers", "2"]) == 2
    assert "are alternatives" in capsys.readouterr().err


def assert_same_results(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for name in a:
        differ = {k: (a[name].get(k), b[name].get(k)) for k in a[name] | b[name]
                  if a[name].get(k) != b[name].get(k)}
        assert not differ, (name, differ)


def result_contents(folder: Path) -> dict:
    """Every result file, less the wall-clock fields no two runs share."""
    out = {}
    for path in sorted(folder.glob("task_*.json")):
        data = json.loads(path.read_text(encoding="utf-8"))
        TaskResult.from_json(data, str(path))
        out[path.name] = {k: v for k, v in data.items() if k not in ("seconds", "planning_seconds")}
    return out


def test_tasks_and_eval_on_ray_match_local_and_resume_across_engines(
    cluster, tmp_path, capsys
) -> None:
    generate_tasks(tmp_path / "local", TASKS)
    local = task_snapshot(tmp_path / "local")
    evaluate(load_tasks(tmp_path / "local"), ORACLE, tmp_path / "local_results")
    local_results = result_contents(tmp_path / "local_results")
    assert len(local) == 2 and len(local_results) == 2

    with RayCluster("local") as on_ray:
        with pytest.raises(KeyboardInterrupt):
            generate_tasks(tmp_path / "a", TASKS, engine=StopAfter(on_ray, 1))
        assert len(task_snapshot(tmp_path / "a")) == 1
        generate_tasks(tmp_path / "a", TASKS)
        assert task_snapshot(tmp_path / "a") == local

        tasks = load_tasks(tmp_path / "a")
        with pytest.raises(KeyboardInterrupt):
            evaluate(tasks, ORACLE, tmp_path / "a_results", engine=StopAfter(on_ray, 1))
        assert len(result_contents(tmp_path / "a_results")) == 1
        evaluate(tasks, ORACLE, tmp_path / "a_results")
        assert_same_results(result_contents(tmp_path / "a_results"), local_results)

    with pytest.raises(KeyboardInterrupt):
        generate_tasks(tmp_path / "b", TASKS, engine=StopAfter(Processes(1), 1))
    argv = ["tasks", "--k", "1", "--n", "2", "--env", "shelf,table", "--out", str(tmp_path / "b")]
    assert main([*argv, "--ray", "local"]) == 0
    assert "made 1 tasks" in capsys.readouterr().err
    assert task_snapshot(tmp_path / "b") == local
    summary = tmp_path / "b_results.json"
    argv = ["eval", str(tmp_path / "b"), "--model", "oracle", "--max-depth", "4"]
    argv += ["--out", str(summary)]
    assert main([*argv, "--ray", "local"]) == 0
    err = capsys.readouterr().err
    assert "evaluated 2 tasks in" in err and "on ray local (2 CPUs), 0 retries" in err
    assert_same_results(result_contents(tmp_path / "b_results"), local_results)
