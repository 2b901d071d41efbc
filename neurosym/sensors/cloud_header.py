"""What a PLY or PCD header declares, checked against the file before anything is read.

open3d trusts the header: a 100-byte PLY declaring a billion vertices makes it
allocate for a billion (killed for memory after 80 s), and a cut-off binary
file comes back with garbage points.  :func:`check_cloud_header` reads only
the header, and refuses a count over the cap or one the bytes after the header
cannot hold; the reader then compares open3d's count with the declared one,
so truncation is always an error.
"""

from __future__ import annotations

import re
import struct
from dataclasses import dataclass, field
from pathlib import Path

from neurosym.errors import SensorError

#: Longest header read; real ones are a few hundred bytes.
MAX_HEADER_BYTES = 64 * 1024
PLY_SIZES = {
    "char": 1, "int8": 1, "uchar": 1, "uint8": 1,
    "short": 2, "int16": 2, "ushort": 2, "uint16": 2,
    "int": 4, "int32": 4, "uint": 4, "uint32": 4, "float": 4, "float32": 4,
    "double": 8, "float64": 8,
}  # fmt: skip
PLY_FORMATS = ("ascii", "binary_little_endian", "binary_big_endian")
PCD_DATA = ("ascii", "binary", "binary_compressed")
_COUNT = re.compile(r"[0-9]{1,12}\Z")
#: Longest PLY header line and ASCII word accepted, within RPly's buffers (1024 and 256).
PLY_MAX_LINE = 1000
PLY_MAX_WORD = 250
_LONG_WORD = re.compile(rb"[^ \t\r\n]{%d,}" % (PLY_MAX_WORD + 1))


@dataclass(frozen=True)
class CloudHeader:
    """The number of points a file declares and where its data start."""

    points: int
    header_bytes: int


@dataclass
class _Element:
    """A PLY element as its header declares it; ``row_bytes`` is its smallest binary row."""

    name: str
    count: int
    row_bytes: int = 0
    properties: set[str] = field(default_factory=set)


def _fail(path: Path, message: str) -> SensorError:
    return SensorError(f"{path}: {message}")


def _count(path: Path, text: str, what: str) -> int:
    if not _COUNT.match(text):
        raise _fail(path, f"the header's {what} is {text!r}; expected a whole number.")
    return int(text)


def _header(path: Path, data: bytes, end: re.Pattern[bytes], kind: str) -> tuple[list[str], int]:
    """The header's lines and its length in bytes."""
    found = end.search(data, 0, MAX_HEADER_BYTES)
    if found is None:
        raise _fail(
            path,
            f"no end of a {kind} header in the first {MAX_HEADER_BYTES} bytes; the file is "
            f"not a {kind} point cloud, or it is cut off.",
        )
    try:
        text = data[: found.end()].decode("ascii")
    except UnicodeDecodeError as exc:
        raise _fail(path, f"the {kind} header holds a non-ASCII byte at {exc.start}.") from None
    return text.splitlines(), found.end()


def _data_lines(body: bytes) -> int:
    """Lines after the header (counted, not split: a body may be hundreds of megabytes)."""
    return body.count(b"\n") + (1 if body and not body.endswith(b"\n") else 0)


def _within_cap(path: Path, points: int, cap: int) -> None:
    if points > cap:
        raise _fail(path, f"the header declares {points} points, over the cap of {cap} per scene.")


def _check_ply(path: Path, data: bytes, cap: int) -> CloudHeader:
    lines, size = _header(path, data, re.compile(rb"^end_header[ \t]*\r?\n", re.M), "PLY")
    body = data[size:]
    # open3d's PLY library (RPly) reads lines and words into fixed buffers and overflows
    # them (the process aborts) on a longer header line or ASCII word.
    for number, line in enumerate(lines, start=1):
        if len(line) > PLY_MAX_LINE:
            raise _fail(path, f"header line {number} is over {PLY_MAX_LINE} characters long.")
    if lines[0].strip() != "ply":
        raise _fail(path, "a PLY file starts with the line 'ply'.")
    fmt = None
    elements: list[_Element] = []
    for number, line in enumerate(lines[1:-1], start=2):
        words = line.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        if words[0] == "format" and len(words) == 3 and words[1] in PLY_FORMATS:
            fmt = words[1]
        elif words[0] == "element" and len(words) == 3:
            elements.append(_Element(words[1], _count(path, words[2], f"{words[1]} count")))
        elif words[0] == "property" and elements and len(words) == 3 and words[1] in PLY_SIZES:
            elements[-1].row_bytes += PLY_SIZES[words[1]]
            elements[-1].properties.add(words[2])
        elif (
            words[0] == "property" and elements and len(words) == 5 and words[1] == "list"
            and words[2] in PLY_SIZES and words[3] in PLY_SIZES
        ):
            elements[-1].row_bytes += PLY_SIZES[words[2]]  # a list holds at least its length
            elements[-1].properties.add(words[4])
        else:
            where = f"header line {number} ({line.strip()!r})"
            raise _fail(path, f"{where} is not a PLY format, element or property line.")
    if fmt is None:
        raise _fail(path, f"the PLY header has no 'format' line (one of {', '.join(PLY_FORMATS)}).")
    vertex = next((e for e in elements if e.name == "vertex"), None)
    if vertex is None or not {"x", "y", "z"} <= vertex.properties:
        raise _fail(path, "the PLY header declares no 'vertex' element with x, y and z.")
    _within_cap(path, vertex.count, cap)
    if fmt == "ascii":
        long_word = _LONG_WORD.search(body)
        if long_word:
            raise _fail(
                path,
                f"the ASCII data hold a word of over {PLY_MAX_WORD} characters at byte "
                f"{size + long_word.start()}; PLY numbers are short.",
            )
        # Every row is a line with one number per property; a lie shows as too few lines.
        rows, lines_held = sum(e.count for e in elements), _data_lines(body)
        if lines_held < rows:
            raise _fail(
                path,
                f"the header declares {vertex.count} vertices ({rows} data lines in all) but the "
                f"file holds {lines_held}; it is cut off, or the header is wrong.",
            )
    else:
        needed = sum(e.count * e.row_bytes for e in elements)  # the smallest body allowed
        if len(body) < needed:
            raise _fail(
                path,
                f"the header declares {vertex.count} vertices ({needed} bytes of data at least) "
                f"but {len(body)} bytes follow it; the file is cut off, or the header is wrong.",
            )
    return CloudHeader(vertex.count, size)


def _check_pcd(path: Path, data: bytes, cap: int) -> CloudHeader:
    lines, size = _header(path, data, re.compile(rb"^DATA[^\n]*\n", re.M), "PCD")
    body = data[size:]
    fields: dict[str, list[str]] = {}
    for line in lines:
        words = line.split()
        if words and not words[0].startswith("#"):
            fields[words[0].upper()] = words[1:]
    names = fields.get("FIELDS", [])
    if not {"x", "y", "z"} <= set(names):
        raise _fail(path, f"the PCD header's FIELDS are {names}; x, y and z are needed.")
    sizes = [_count(path, s, "SIZE") for s in fields.get("SIZE", [])]
    counts = [_count(path, c, "COUNT") for c in fields.get("COUNT", ["1"] * len(names))]
    if len(sizes) != len(names) or len(counts) != len(names):
        raise _fail(path, "the PCD header's SIZE and COUNT need one entry per FIELDS entry.")
    points = _count(path, (fields.get("POINTS") or ["?"])[0], "POINTS")
    _within_cap(path, points, cap)
    width = _count(path, (fields.get("WIDTH") or [str(points)])[0], "WIDTH")
    height = _count(path, (fields.get("HEIGHT") or ["1"])[0], "HEIGHT")
    if width * height != points:
        raise _fail(path, f"the PCD header's WIDTH {width} x HEIGHT {height} != POINTS {points}.")
    mode = (fields.get("DATA") or [""])[0]
    if mode not in PCD_DATA:
        raise _fail(path, f"the PCD header's DATA is {mode!r}; expected one of {PCD_DATA}.")
    row = sum(s * c for s, c in zip(sizes, counts, strict=True))
    if mode == "ascii":
        held = _data_lines(body)
        if held < points:
            raise _fail(path, f"the header declares {points} points but {held} lines follow it.")
        return CloudHeader(points, size)
    expected = points * row
    if mode == "binary" and len(body) < expected:
        raise _fail(
            path,
            f"the header declares {points} points ({expected} bytes of data) but {len(body)} "
            "bytes follow it; the file is cut off, or the header is wrong.",
        )
    if mode == "binary_compressed":
        if len(body) < 8:
            raise _fail(path, "the compressed PCD data has no size record; the file is cut off.")
        compressed, unpacked = struct.unpack("<II", body[:8])
        if unpacked != expected:
            raise _fail(
                path,
                f"the header declares {points} points ({expected} bytes of data) but the "
                f"compressed data say they unpack to {unpacked} bytes.",
            )
        if compressed > len(body) - 8:
            raise _fail(
                path,
                f"the compressed data declare {compressed} bytes but {len(body) - 8} follow; "
                "the file is cut off.",
            )
    return CloudHeader(points, size)


def check_cloud_header(path: Path, cap: int) -> CloudHeader:
    """The points ``path`` declares, refused over ``cap`` or beyond what its bytes hold."""
    try:
        data = path.read_bytes()  # the caller caps the file size
    except OSError as exc:
        raise _fail(path, f"cannot read the file ({exc.strerror}).") from None
    check = _check_ply if path.suffix.lower() == ".ply" else _check_pcd
    return check(path, data, cap)
