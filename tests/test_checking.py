"""``neurosym check``'s engine and table: alternatives of an ``or`` and ``not`` rows."""

from __future__ import annotations

from pathlib import Path

from neurosym.checking import format_table
from neurosym.testing import evaluate

TABLE = Path(__file__).resolve().parents[1] / "examples" / "table" / "scene.npz"


def test_the_holding_alternative_is_chosen_and_the_other_is_not_a_failure() -> None:
    result = evaluate(TABLE, "on(pink_can, bin) or on(yellow_can, table)")
    assert result.holds and result.chosen == 1
    assert [a.holds for a in result.alternatives] == [False, True]
    text = format_table(result, probabilities=False)
    assert "FAIL" not in text and "unmet (not needed)" in text
    assert text.splitlines()[-1] == "goal holds (alternative 2)"


def test_without_a_holding_alternative_the_closest_is_marked() -> None:
    result = evaluate(TABLE, "on(pink_can, bin) or on(yellow_can, table) and on(pink_can, bin)")
    assert not result.holds and result.chosen == 1  # 1 of 2 passes beats 0 of 1
    text = format_table(result, probabilities=False)
    assert "alternative 2 of 2: 1 of 2 pass  <- closest" in text
    assert text.count("FAIL") == 2


def test_a_not_row_shows_the_atom_then_the_literal() -> None:
    result = evaluate(TABLE, "not on(pink_can, bin)")
    row = result.rows[0]
    assert (row.atom, row.value) == ("on(pink_can, bin)", 0.0)
    assert (row.expected, row.passed) == (False, True)
    line = format_table(result, probabilities=False).splitlines()[1]
    assert line.split() == ["not", "on(pink_can,", "bin)", "false", "→", "not:", "true", "pass"]
    assert result.as_json()["literals"][0]["atom"] == "on(pink_can, bin)"
