"""Output paths are checked before a command works: never over an input or another output."""

from __future__ import annotations

import os

import pytest

from neurosym.outputs import OutputError, check_outputs


def test_an_output_that_is_an_input_under_another_name_is_refused(tmp_path):
    scene = tmp_path / "scene.npz"
    scene.write_bytes(b"x")
    (tmp_path / "link.npz").symlink_to(scene)
    os.link(scene, tmp_path / "hard.npz")
    for other in ("link.npz", "hard.npz", "./scene.npz"):
        with pytest.raises(OutputError, match="would overwrite the input"):
            check_outputs([scene], {"--out": tmp_path / other})
    assert scene.read_bytes() == b"x"


def test_two_outputs_on_one_path_are_refused(tmp_path):
    with pytest.raises(OutputError, match="--tree .* is also the path of --out"):
        check_outputs([], {"--out": tmp_path / "a.json", "--tree": tmp_path / "a.json"})


def test_folders_and_files_in_each_others_place(tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(OutputError, match="is a folder"):
        check_outputs([], {"--out": tmp_path})
    with pytest.raises(OutputError, match="is a file"):
        check_outputs([], {}, folders={"--ply": tmp_path / "file"})
    with pytest.raises(OutputError, match="no folder can be made there"):
        check_outputs([], {"--out": tmp_path / "file" / "plan.json"})


def test_new_folders_are_fine_and_nothing_is_left_behind(tmp_path):
    check_outputs([], {"--out": tmp_path / "new" / "deeper" / "plan.json"})
    check_outputs([], {}, folders={"--log": tmp_path / "episode"})
    assert list(tmp_path.iterdir()) == []  # the write probe cleans up


def test_an_unwritable_place_is_refused(tmp_path):
    with pytest.raises(OutputError, match="cannot write in the folder /proc"):
        check_outputs([], {"--out": "/proc/plan.json"})
