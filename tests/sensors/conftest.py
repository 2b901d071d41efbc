"""Fixtures for the sensor tests (builders live in ``sensorkit``)."""

from __future__ import annotations

from pathlib import Path

import pytest
from sensorkit import NAMES, synthetic_frame

from neurosym.sensors.rgbd import save_frame


@pytest.fixture
def frame_files(tmp_path: Path) -> dict[str, Path]:
    return save_frame(tmp_path / "frame", synthetic_frame(), NAMES)
