"""Tiny task sets shared by the benchmark tests: made once per session, in the simulator."""

from __future__ import annotations

from pathlib import Path

import pytest
from benchkit import TINY, UNSEEN

from neurosym.bench.tasks import TaskSet, generate_tasks


@pytest.fixture(scope="session")
def tiny_tasks(tmp_path_factory: pytest.TempPathFactory) -> TaskSet:
    return generate_tasks(Path(tmp_path_factory.mktemp("tasks")), TINY)


@pytest.fixture(scope="session")
def unseen_tasks(tmp_path_factory: pytest.TempPathFactory) -> TaskSet:
    """UNSEEN's one task: held-out camera, extended library, noisy sensor."""
    return generate_tasks(Path(tmp_path_factory.mktemp("unseen")), UNSEEN)
