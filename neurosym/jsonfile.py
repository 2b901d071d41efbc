"""Reading untrusted JSON files: plans, search trees, task sets, episode logs, model configs.

``json.load`` on a file from outside fails in ways that are not the user's
kind of error: random bytes raise ``UnicodeDecodeError``, 100,000 nested
brackets raise ``RecursionError`` from the decoder, a huge file is read whole,
``NaN`` and ``Infinity`` (a Python extension, not JSON) reach ``int()`` as floats.
:func:`read_json` checks the size, the encoding and the nesting depth *before*
decoding, so every problem is a :class:`~neurosym.errors.NeurosymError` naming
the file and the place.
"""

from __future__ import annotations

import json
import math
import os
import re

import numpy as np

from neurosym.errors import NeurosymError

#: Largest JSON file read (bytes); search trees of large budgets reach tens of megabytes.
MAX_JSON_BYTES = 256 * 1024 * 1024
#: Deepest nesting of arrays and objects accepted; neurosym's own files nest a few levels
#: (a search tree is a flat list of nodes), and Python's decoder recurses once per level.
MAX_JSON_DEPTH = 64

#: A JSON string literal (escapes included), removed before counting brackets.
_STRING = re.compile(rb'"(?:[^"\\]|\\.)*"', re.DOTALL)


def nesting_depth(data: bytes) -> int:
    """The deepest nesting of ``[`` / ``{`` in JSON text, brackets inside strings ignored."""
    code = np.frombuffer(_STRING.sub(b'""', data), np.uint8)
    step = np.isin(code, np.frombuffer(b"[{", np.uint8)).astype(np.int64)
    step -= np.isin(code, np.frombuffer(b"]}", np.uint8))
    return int(np.cumsum(step).max(initial=0))


class _NotJson(ValueError):
    """A value Python's decoder accepts but JSON (RFC 8259) does not."""


def _no_constant(name: str) -> object:
    raise _NotJson(name)


def _finite_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise _NotJson(f"the number {text[:40]} (beyond a double's range)")
    return value


def parse_json(
    data: bytes,
    path: str,
    subject: str,
    error: type[NeurosymError] = NeurosymError,
    max_depth: int = MAX_JSON_DEPTH,
) -> object:
    """Decode JSON bytes; messages read ``{path}: {subject} is ...`` (subject "the plan")."""
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise error(
            f"{path}: {subject} is not UTF-8 JSON text (byte {exc.start} cannot be decoded)."
        ) from None
    depth = nesting_depth(data)
    if depth > max_depth:
        raise error(
            f"{path}: {subject} nests arrays and objects {depth} levels deep; at most "
            f"{max_depth} are accepted."
        )
    try:
        return json.loads(text, parse_constant=_no_constant, parse_float=_finite_float)
    except _NotJson as exc:
        raise error(f"{path}: {subject} holds {exc}, which JSON does not have.") from None
    except json.JSONDecodeError as exc:
        raise error(
            f"{path}: {subject} is not valid JSON (line {exc.lineno}, column {exc.colno}: "
            f"{exc.msg})."
        ) from None
    except ValueError as exc:  # e.g. an integer literal longer than Python converts
        raise error(f"{path}: {subject} holds a value JSON cannot decode ({exc}).") from None


def read_json(
    path: str | os.PathLike,
    what: str,
    error: type[NeurosymError] = NeurosymError,
    cap: int = MAX_JSON_BYTES,
) -> object:
    """The decoded JSON of the file at ``path``: size-capped, UTF-8, depth-checked.

    ``what`` names the file's role in messages ("plan", "search tree").
    """
    p = os.fspath(path)
    try:
        with open(p, "rb") as fh:
            data = fh.read(cap + 1)
    except OSError as exc:
        raise error(f"{p}: cannot read the {what} ({exc.strerror}).") from None
    if len(data) > cap:
        raise error(f"{p}: the {what} is over the {cap}-byte cap for JSON files.")
    return parse_json(data, p, f"the {what}", error)
