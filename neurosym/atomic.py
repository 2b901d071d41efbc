"""Output files appear whole or not at all.

A crash, a bad input found half-way or Ctrl-C must never leave a truncated
plan, picture or scene where a user (or their robot) would read it: every
writer goes through a temporary file in the target's folder, renamed into
place only once it is complete.  A place where nothing can be written is the
user's error (:class:`~neurosym.errors.NeurosymError`), not a traceback.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from neurosym.errors import NeurosymError


@contextmanager
def atomic_output(path: str | os.PathLike, suffix: str = "") -> Iterator[Path]:
    """Yield a temporary path to write; it replaces ``path`` when the block succeeds."""
    target = Path(path)
    if target.is_dir():
        raise NeurosymError(f"{target}: is a folder; give the name of a file to write.")
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=suffix)
    except OSError as exc:
        raise _cannot_write(target, exc) from None
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp's 0600 would hide the file from others
        try:
            os.replace(tmp, target)
        except OSError as exc:
            raise _cannot_write(target, exc) from None
    finally:
        Path(tmp).unlink(missing_ok=True)


def _cannot_write(target: Path, exc: OSError) -> NeurosymError:
    """The user's error for a place the file system does not let us write."""
    return NeurosymError(f"{target}: cannot write the file there ({exc.strerror}).")


def _umask() -> int:
    current = os.umask(0)
    os.umask(current)
    return current


def write_text(path: str | os.PathLike, text: str) -> None:
    with atomic_output(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
