"""A tiny task set shared by the benchmark tests: made once per session, in the simulator."""

from __future__ import annotations

from pathlib import Path

import pytest
from benchkit import TINY

from neurosym.bench.tasks import TaskSet, generate_tasks


@pytest.fixture(scope="session")
def tiny_tasks(tmp_path_factory: pytest.TempPathFactory) -> TaskSet:
    return generate_tasks(Path(tmp_path_factory.mktemp("tasks")), TINY)
