"""User-facing errors.

Every failure a user can cause (a bad file, a bad argument) is raised as a
:class:`NeurosymError` whose message is one readable paragraph; the CLI prints
it and exits with status 2.  Anything else escaping is a bug in neurosym, and
only then does a traceback make sense.
"""

from __future__ import annotations

from dataclasses import dataclass


class NeurosymError(Exception):
    """An error caused by the user's input, with a one-paragraph message."""


@dataclass(frozen=True)
class Span:
    """A place in a source file: 1-based line and column, end column exclusive."""

    line: int
    column: int
    end_column: int | None = None


def caret_block(source: str, span: Span) -> str:
    """The source line of ``span`` with a caret (or a run of them) under it."""
    lines = source.splitlines()
    if not 1 <= span.line <= len(lines):
        return ""
    text = lines[span.line - 1].expandtabs(1)
    width = 1
    if span.end_column is not None and span.end_column > span.column:
        width = span.end_column - span.column
    return f"    {text}\n    {' ' * (span.column - 1)}{'^' * width}"


class SourceError(NeurosymError):
    """An error at a place in a text file (goal or domain)."""

    def __init__(
        self, path: str | None, source: str, span: Span | None, message: str
    ) -> None:
        self.path = path or "<string>"
        self.source = source
        self.span = span
        self.message = message
        super().__init__(self.render())

    def __reduce__(self) -> tuple:
        """Rebuilt from its parts: an error raised in a worker process reaches the parent."""
        return type(self), (self.path, self.source, self.span, self.message)

    def render(self) -> str:
        if self.span is None:
            return f"{self.path}: {self.message}"
        where = f"{self.path}:{self.span.line}:{self.span.column}"
        block = caret_block(self.source, self.span)
        return f"{where}: {self.message}" + (f"\n{block}" if block else "")


class GoalError(SourceError):
    """A goal file that does not parse or does not fit the scene and domain."""


class DomainError(SourceError):
    """A domain file that does not parse or is inconsistent."""


class SceneError(NeurosymError):
    """A scene file that cannot be read or breaks the scene format (docs/formats.md)."""


class SensorError(NeurosymError):
    """A camera image, calibration file, names file or point cloud that cannot make a scene."""


@dataclass(frozen=True)
class Diagnostic:
    """A warning or note about a source file that does not stop compilation."""

    path: str
    span: Span | None
    message: str
    source: str = ""
    severity: str = "warning"  # "warning": probably a mistake; "note": worth knowing

    def render(self) -> str:
        if self.span is None:
            return f"{self.path}: {self.severity}: {self.message}"
        block = caret_block(self.source, self.span)
        where = f"{self.path}:{self.span.line}:{self.span.column}"
        head = f"{where}: {self.severity}: {self.message}"
        return head + (f"\n{block}" if block else "")
