"""Multi-process training through torchrun (Gloo on CPU): slow, run with `make test-slow`."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_torchrun_two_processes_train_and_write_one_run(dataset_dir: Path, tmp_path: Path) -> None:
    sizes = {"width": 32, "id_dim": 8, "point_width": 32, "decoder_hidden": 32, "max_ids": 8}
    path = os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    env = dict(os.environ, PYTHONPATH=path)
    command = [
        sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node=2",
        "-m", "neurosym.model.train", "--data", str(dataset_dir), "--out", str(tmp_path / "run"),
        "--epochs", "2", "--batch-size", "4", "--model-json", json.dumps(sizes), "--quiet",
    ]
    done = subprocess.run(command, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert metrics["epochs_run"] == 2
    assert (tmp_path / "run" / "model.safetensors").is_file()
