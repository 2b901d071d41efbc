"""What the fuzz tests share: mutations of valid files, and the checks a refusal must pass.

Every mutation starts from a valid file (so the mutant gets past the first
checks and reaches the deep ones): truncation, bit flips, random bytes,
spliced bytes, numbers in the text replaced by lies (huge, negative, NaN),
deep nesting.  :func:`refused_cleanly` runs a reader or a command on the
mutant and checks the project's rule: it either works or raises
:class:`NeurosymError`, no output appears on failure and the inputs are
byte-identical afterwards.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import os
import re
from collections.abc import Callable, Iterable
from pathlib import Path

from hypothesis import strategies as st

from neurosym.cli import main
from neurosym.errors import NeurosymError

#: Number lies: sizes past every cap, negative counts, non-numbers, an integer JSON cannot hold.
LIES = (
    b"0", b"-1", b"1000000000", b"99999999999999999999", b"1e9", b"1e309", b"-0", b"NaN",
    b"Infinity", b"-Infinity", b"2147483648", b"4294967296", b"3.5", b"7" * 5000,
)  # fmt: skip
_NUMBER = re.compile(rb"-?[0-9]+(?:\.[0-9]+)?(?:[eE][-+]?[0-9]+)?")


def _flip(data: bytes, flips: list[tuple[int, int]]) -> bytes:
    out = bytearray(data)
    for position, bit in flips:
        out[position % len(out)] ^= 1 << bit
    return bytes(out)


def _lie(data: bytes, which: int, lie: bytes) -> bytes:
    numbers = list(_NUMBER.finditer(data))
    if not numbers:
        return data
    m = numbers[which % len(numbers)]
    return data[: m.start()] + lie + data[m.end() :]


def _splice(data: bytes, position: int, chunk: bytes) -> bytes:
    at = position % (len(data) + 1)
    return data[:at] + chunk + data[at:]


def mutants(seed: bytes, text: bool = False) -> st.SearchStrategy[bytes]:
    """Mutations of ``seed``; ``text`` adds number lies and deep nesting (JSON, PLY headers)."""
    index = st.integers(0, 2**31)
    options = [
        st.integers(0, max(len(seed) - 1, 0)).map(lambda n: seed[:n]),
        st.lists(st.tuples(index, st.integers(0, 7)), min_size=1, max_size=8).map(
            lambda flips: _flip(seed, flips)
        ),
        st.binary(max_size=600),
        st.tuples(index, st.binary(min_size=1, max_size=32)).map(lambda a: _splice(seed, *a)),
    ]
    if text:
        options += [
            st.lists(st.tuples(index, st.sampled_from(LIES)), min_size=1, max_size=3).map(
                lambda lies: _apply_lies(seed, lies)
            ),
            st.tuples(index, st.integers(60, 100_000)).map(
                lambda a: _splice(seed, a[0], b"[" * a[1] + b"]" * a[1])
            ),
        ]
    return st.one_of(options)


def _apply_lies(seed: bytes, lies: list[tuple[int, bytes]]) -> bytes:
    for which, lie in lies:
        seed = _lie(seed, which, lie)
    return seed


def digest(paths: Iterable[Path]) -> dict[Path, str]:
    """Contents of files (and of the files in folders), to compare before and after."""
    out = {}
    for path in paths:
        files = sorted(p for p in path.rglob("*") if p.is_file()) if path.is_dir() else [path]
        for f in files:
            out[f] = hashlib.sha256(f.read_bytes()).hexdigest()
    return out


def refused_cleanly(
    run: Callable[[], object], inputs: Iterable[Path], outputs: Iterable[Path] = ()
) -> object | None:
    """``run()``'s result, or None when it raised NeurosymError; other errors propagate.

    Either way the inputs must be unchanged, and on a refusal no output may exist.
    """
    inputs, outputs = list(inputs), list(outputs)
    before = digest(inputs)
    try:
        result = run()
    except NeurosymError as exc:
        assert str(exc).strip(), "an error needs a message"
        result = None
    assert digest(inputs) == before, "an input changed"
    if result is None:
        assert not [p for p in outputs if os.path.lexists(p)], "a refused run left an output"
    return result


def run_cli(argv: list[str], inputs: Iterable[Path], outputs: Iterable[Path] = ()) -> int:
    """``neurosym ARGV`` in this process: exit 0, 1 or 2, never a traceback.

    On exit 2 the error is one paragraph naming the command, no output exists,
    and the inputs are unchanged.
    """
    inputs, outputs = list(inputs), list(outputs)
    before = digest(inputs)
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        status = main(argv)
    assert status in (0, 1, 2), status
    assert digest(inputs) == before, "an input changed"
    if status == 2:
        message = err.getvalue()
        assert f"neurosym {argv[0]}: error: " in message, message
        assert "Traceback" not in message
        assert not [p for p in outputs if os.path.lexists(p)], "a refused command left an output"
    return status
