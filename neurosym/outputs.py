"""Checking a command's output paths before it does any work.

A command that plans for a minute and then finds it cannot write ``--out``
has wasted the minute, and one that writes its plan over the scene it read
has destroyed its input.  :func:`check_outputs` runs first and refuses an
output that is an input, is another output, is a folder (or, for a folder
output, a file), or lies where nothing can be written, so a refused command
leaves every file as it was.
"""

from __future__ import annotations

import os
import stat
import tempfile
from collections.abc import Iterable, Mapping
from pathlib import Path

from neurosym.errors import NeurosymError


class OutputError(NeurosymError):
    """An output path the command cannot or must not write."""


def _same(a: Path, b: Path) -> bool:
    """Whether two paths name one file (hard links and symbolic links included)."""
    try:
        if a.exists() and b.exists():
            return os.path.samefile(a, b)
    except OSError:
        pass
    return os.path.realpath(a) == os.path.realpath(b)


def _stat(path: Path, flag: str) -> os.stat_result | None:
    """What is at ``path`` (None: nothing yet); a name the system refuses is the user's error."""
    try:
        return path.stat()
    except (FileNotFoundError, NotADirectoryError):
        return None
    except OSError as exc:  # a name too long, a loop of links, ...
        raise OutputError(f"{flag} {path}: cannot be used as a path ({exc.strerror}).") from None


def _probe_folder(path: Path, flag: str) -> None:
    """Refuse ``path`` when its folder (or the nearest one that exists) takes no new file."""
    folder = path.parent
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    if not folder.is_dir():
        raise OutputError(f"{flag} {path}: {folder} is a file, so no folder can be made there.")
    try:
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".neurosym-probe-")
    except OSError as exc:
        raise OutputError(
            f"{flag} {path}: cannot write in the folder {folder} ({exc.strerror}); "
            "choose a writable place."
        ) from None
    os.close(fd)
    os.unlink(probe)


def check_outputs(
    inputs: Iterable[str | os.PathLike | None],
    files: Mapping[str, str | os.PathLike | None],
    folders: Mapping[str, str | os.PathLike | None] | None = None,
) -> None:
    """Refuse unusable outputs before any work is done.

    ``inputs`` are the files and folders the command reads (None entries are
    skipped); ``files`` maps each file option (``--out``) to its path and
    ``folders`` each folder option (``scene export --ply``) to its path.
    """
    ins = [Path(p) for p in inputs if p is not None]
    outs: list[tuple[str, Path, bool]] = [
        (flag, Path(p), False) for flag, p in files.items() if p is not None
    ]
    outs += [(flag, Path(p), True) for flag, p in (folders or {}).items() if p is not None]
    for k, (flag, path, is_folder) in enumerate(outs):
        found = _stat(path, flag)
        if is_folder and found is not None and not stat.S_ISDIR(found.st_mode):
            raise OutputError(f"{flag} {path}: is a file; this option names a folder to fill.")
        if not is_folder and found is not None and stat.S_ISDIR(found.st_mode):
            raise OutputError(f"{flag} {path}: is a folder; give the name of a file to write.")
        for given in ins:
            if _same(path, given):
                raise OutputError(
                    f"{flag} {path}: would overwrite the input {given}; write the output "
                    "somewhere else."
                )
        for other_flag, other, _ in outs[:k]:
            if _same(path, other):
                raise OutputError(
                    f"{flag} {path}: is also the path of {other_flag}; give each output its "
                    "own file."
                )
        _probe_folder(path / "_" if is_folder else path, flag)
