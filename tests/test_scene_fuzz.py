"""Fuzzing ``load_scene``: whatever the bytes, the only failure is a SceneError."""

from __future__ import annotations

import io
import tempfile
import zipfile
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from neurosym.errors import SceneError
from neurosym.scene import Scene, load_scene


def _valid_npz(compressed: bool) -> bytes:
    rng = np.random.default_rng(0)
    data = {
        "points": rng.uniform(-1, 1, size=(24, 3)).astype(np.float32),
        "segment": (np.arange(24) % 3).astype(np.int32),
        "names": np.array(["shelf", "red_box", "can"]),
        "rgb": rng.integers(0, 256, size=(24, 3), dtype=np.uint8),
        "kind": np.array(["environment", "object", "object"]),
        "sim": np.array('{"seed": 1}'),
    }
    buf = io.BytesIO()
    (np.savez_compressed if compressed else np.savez)(buf, **data)
    return buf.getvalue()


SEEDS = {"compressed": _valid_npz(True), "stored": _valid_npz(False)}
_DIR = tempfile.TemporaryDirectory(prefix="neurosym-fuzz-")
FUZZ = settings(
    max_examples=max(100, settings().max_examples),  # `make fuzz` raises it (tests/conftest.py)
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


def load_bytes(raw: bytes) -> Scene | None:
    """Load ``raw`` as a scene file; None where it is refused with a SceneError."""
    path = Path(_DIR.name) / "fuzz.npz"
    path.write_bytes(raw)
    try:
        scene = load_scene(path)
    except SceneError as exc:
        assert str(exc).startswith(f"{path}: ")
        return None
    assert isinstance(scene, Scene)
    return scene


def test_seeds_are_valid_scenes():
    for raw in SEEDS.values():
        scene = load_bytes(raw)
        assert scene is not None and scene.names == ("shelf", "red_box", "can")


@FUZZ
@given(
    st.one_of(
        st.binary(max_size=512),
        st.binary(max_size=512).map(lambda b: b"PK\x03\x04" + b),
        st.binary(max_size=512).map(lambda b: b"PK\x05\x06" + b),
        st.binary(max_size=512).map(lambda b: b"\x93NUMPY\x01\x00" + b),
        st.binary(max_size=512).map(lambda b: b"\x80\x04" + b),
    )
)
def test_random_bytes(raw):
    load_bytes(raw)


@st.composite
def mutated(draw) -> bytes:
    raw = bytearray(SEEDS[draw(st.sampled_from(sorted(SEEDS)))])
    for _ in range(draw(st.integers(1, 6))):
        op = draw(st.sampled_from(["flip", "set", "truncate", "insert", "delete"]))
        at = draw(st.integers(0, max(len(raw) - 1, 0)))
        if op == "flip" and raw:
            raw[at] ^= 1 << draw(st.integers(0, 7))
        elif op == "set" and raw:
            raw[at] = draw(st.sampled_from([0x00, 0xFF, 0x7F, 0x80, 0x20, 0x28, 0x29]))
        elif op == "truncate":
            del raw[at:]
        elif op == "insert":
            raw[at:at] = draw(st.binary(min_size=1, max_size=16))
        elif op == "delete":
            del raw[at : at + draw(st.integers(1, 16))]
    return bytes(raw)


@FUZZ
@given(mutated())
def test_mutated_valid_files(raw):
    load_bytes(raw)


def _members() -> dict[str, bytes]:
    with zipfile.ZipFile(io.BytesIO(SEEDS["stored"])) as zf:
        return {name: zf.read(name) for name in zf.namelist()}


MEMBERS = _members()


@st.composite
def header_mutated(draw) -> bytes:
    """Archives (with correct CRCs) in which one .npy header is edited: shapes, dtypes, ..."""
    members = dict(MEMBERS)
    name = draw(st.sampled_from(sorted(members)))
    raw = bytearray(members[name])
    at = raw.index(b"{")
    end = raw.index(b"\n", at)  # the header dict, then space padding up to the newline
    header = bytes(raw[at:end]).rstrip()
    edits = [
        (b"'<f4'", b"'<f8'"),
        (b"'<f4'", b"'|O'"),
        (b"'<i4'", b"'<U999999999'"),
        (b"'<U7'", b"'<U0'"),
        (b"'|u1'", b"'<c16'"),
        (b"(24, 3)", b"(24000000000000, 3)"),
        (b"(24, 3)", b"(2400000000, 3)"),
        (b"(24, 3)", b"(-1, 3)"),
        (b"(24, 3)", b"(3, 24)"),
        (b"(24,)", b"(99999999999999999999,)"),
        (b"(3,)", b"()"),
        (b"False", b"True"),
        (b"'descr'", b"'desc'"),
        (b"}", b""),
    ]
    old, new = draw(st.sampled_from(edits))
    replacement = draw(st.one_of(
        st.just(header.replace(old, new)),
        st.binary(max_size=40).map(lambda junk: b"{" + junk + b"}"),
    ))
    raw[at:end] = replacement[: end - at].ljust(end - at, b" ")  # same header length
    members[name] = bytes(raw)
    method = draw(st.sampled_from([zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED]))
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=method) as zf:
        for member, data in members.items():
            zf.writestr(member, data)
    return buf.getvalue()


@FUZZ
@given(header_mutated())
def test_mutated_array_headers(raw):
    load_bytes(raw)
