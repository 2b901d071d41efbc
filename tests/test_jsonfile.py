"""The safe JSON reader: sizes, encodings and depths are checked before decoding."""

from __future__ import annotations

import re

import pytest

from neurosym.errors import NeurosymError
from neurosym.jsonfile import MAX_JSON_DEPTH, nesting_depth, read_json


def test_brackets_inside_strings_do_not_count_as_nesting():
    assert nesting_depth(b'{"a": [1, {"b": "[[[[{{{{"}], "c": "\\\\\\"[["}') == 3
    assert nesting_depth(b"") == 0 and nesting_depth(b"12") == 0


def test_the_depth_cap_admits_its_own_depth(tmp_path):
    ok, deep = tmp_path / "ok.json", tmp_path / "deep.json"
    ok.write_text("[" * MAX_JSON_DEPTH + "]" * MAX_JSON_DEPTH)
    deep.write_text("[" * (MAX_JSON_DEPTH + 1) + "]" * (MAX_JSON_DEPTH + 1))
    assert read_json(ok, "plan") is not None
    with pytest.raises(NeurosymError, match=f"{MAX_JSON_DEPTH + 1} levels deep"):
        read_json(deep, "plan")


@pytest.mark.parametrize(
    ("data", "says"),
    [
        (b"\xff\xfe{}", "not UTF-8 JSON text (byte 0"),
        (b'{"a": 1,}', "not valid JSON (line 1, column 9"),
        (b'{"a": NaN}', "holds NaN, which JSON does not have"),
        (b'{"a": -Infinity}', "holds -Infinity"),
        (b'{"a": 1e999}', "beyond a double's range"),
        (b"7" * 5000, "holds a value JSON cannot decode"),
    ],
)
def test_what_is_not_json_is_named(tmp_path, data, says):
    path = tmp_path / "x.json"
    path.write_bytes(data)
    with pytest.raises(NeurosymError, match=re.escape(says)) as info:
        read_json(path, "plan")
    assert str(info.value).startswith(f"{path}: the plan ")


def test_size_cap_and_unreadable_files(tmp_path):
    path = tmp_path / "x.json"
    path.write_text("[1, 2, 3]")
    with pytest.raises(NeurosymError, match="over the 4-byte cap"):
        read_json(path, "plan", cap=4)
    with pytest.raises(NeurosymError, match="cannot read the plan"):
        read_json(tmp_path, "plan")
    assert read_json(path, "plan") == [1, 2, 3]
