"""neurosym.testing: the pytest-facing assertions on the shipped examples."""

from __future__ import annotations

from pathlib import Path

import pytest

from neurosym.errors import GoalError
from neurosym.testing import assert_fails, assert_holds, evaluate

SHELF = Path(__file__).resolve().parents[1] / "examples" / "shelf" / "scene.npz"


def test_assert_holds_passes_and_returns_rows():
    result = assert_holds(SHELF, "on(cyan_chips, shelf_top)")
    assert [r.literal for r in result.rows] == ["on(cyan_chips, shelf_top)"]
    assert result.rows[0].passed


def test_assert_holds_failure_names_the_literal_and_value():
    with pytest.raises(AssertionError) as info:
        assert_holds(SHELF, "on(cyan_chips, shelf_top) and on(cyan_chips, shelf_bottom)")
    message = str(info.value)
    assert "on(cyan_chips, shelf_bottom)" in message
    assert "FAIL" in message and "1 passed, 1 failed" in message


def test_assert_fails():
    assert_fails(SHELF, "on(cyan_chips, shelf_bottom)")
    with pytest.raises(AssertionError, match="not to hold"):
        assert_fails(SHELF, "on(cyan_chips, shelf_top)")


def test_bad_goal_text_is_a_goal_error():
    with pytest.raises(GoalError, match="cyan_chip"):
        evaluate(SHELF, "on(cyan_chip, shelf_top)")
