"""What the goal and domain parsers share: reading a source file, turning Lark's
exceptions into one-sentence errors, and the closest-name suggestions.

Lark reports a syntax error with terminal names (``RPAR``, ``__ANON_3``); users
need "expected ')' after 'b'".  The expected set comes from Lark's interactive
parser, which replays each terminal through the pending reductions, so it lists
only what really can come next.
"""

from __future__ import annotations

import difflib
import os
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

from lark import Lark, Token
from lark.exceptions import UnexpectedCharacters, UnexpectedInput, UnexpectedToken
from lark.lexer import PatternStr

from neurosym.errors import SourceError, Span
from neurosym.lang.formula import And, Formula, Not, Or, Quantified

#: Largest goal or domain file accepted; real ones are a few kilobytes.
MAX_SOURCE_BYTES = 1_000_000
#: Deepest formula accepted.  Hand-written goals nest a few levels; the cap keeps
#: the recursive passes over a formula far from Python's recursion limit.
MAX_DEPTH = 100

_END = "$END"
_NEWLINE = "_NL"


def read_source(path: str | os.PathLike, error: type[SourceError], what: str) -> str:
    """The text of a goal or domain file, or ``error`` saying why it has none."""
    p = str(path)
    try:
        with open(p, "rb") as fh:
            data = fh.read(MAX_SOURCE_BYTES + 1)
    except OSError as exc:
        raise error(p, "", None, f"cannot read the {what} file ({exc.strerror}).") from None
    if len(data) > MAX_SOURCE_BYTES:
        raise error(p, "", None, f"the {what} file is over the {MAX_SOURCE_BYTES}-byte cap "
                    f"for {what} files.")
    return decode_source(data, p, error, what)


def decode_source(data: bytes, path: str, error: type[SourceError], what: str) -> str:
    """UTF-8 text (a byte-order mark is dropped); anything else is not a source file.

    A control character (NUL, ESC, ...) is refused without echoing its line:
    printed raw it would garble, or drive, the user's terminal.
    """
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise error(path, "", Span(line, 1), f"the {what} file is not UTF-8 text "
                    f"(byte {exc.start} cannot be decoded).") from None
    control = _CONTROL.search(text)
    if control:
        before = text[: control.start()]
        span = Span(before.count("\n") + 1, control.start() - before.rfind("\n"))
        raise error(path, "", span, f"the {what} file holds the control character "
                    f"{control.group()!r}; a {what} file is plain text.")
    return text


_CONTROL = re.compile(r"[\x00-\x08\x0b\x0c\x0e-\x1f\x7f]")


def token_span(token: Token) -> Span:
    """Where a token is; a token that runs over several lines is marked at its start only."""
    end = token.end_column if token.end_line == token.line else None
    return Span(token.line, token.column, end)


def meta_span(meta) -> Span | None:
    """Where a parse-tree node is (Lark's ``meta``), or None for a node without tokens."""
    if getattr(meta, "empty", True):
        return None
    end = meta.end_column if meta.end_line == meta.line else None
    return Span(meta.line, meta.column, end)


def closest(word: str, candidates: Iterable[str]) -> str | None:
    """The candidate a typo most likely meant, if any is close."""
    found = difflib.get_close_matches(word, list(candidates), n=1, cutoff=0.6)
    return found[0] if found else None


def suggestion(word: str, candidates: Iterable[str]) -> str:
    """``" (did you mean 'x'?)"`` or ``""``, to follow the unknown name in a message."""
    best = closest(word, candidates)
    return f" (did you mean '{best}'?)" if best else ""


def word_list(words: Iterable[str], conjunction: str = "or") -> str:
    """``a, b or c``."""
    items = list(words)
    if len(items) <= 1:
        return "".join(items)
    return f"{', '.join(items[:-1])} {conjunction} {items[-1]}"


@dataclass(frozen=True)
class Grammar:
    """A Lark parser plus the plain words for its regex terminals and comments."""

    lark: Lark
    words: Mapping[str, str]  # terminal name -> "a relation name"
    comment: str  # the characters that start a comment

    def describe(self, terminal: str) -> str:
        if terminal in self.words:
            return self.words[terminal]
        if terminal == _END:
            return "the end of the file"
        if terminal == _NEWLINE:
            return "the end of the line"
        pattern = self.lark.get_terminal(terminal).pattern
        if isinstance(pattern, PatternStr):
            return f"'{pattern.value}'"
        return terminal.lower()

    def expected(self, terminals: Iterable[str]) -> str:
        """The terminals in plain words: named things first, then keywords, then ends."""
        order = list(self.words)

        def key(name: str) -> tuple[int, int, str]:
            if name in self.words:
                return (0, order.index(name), "")
            text = self.describe(name)
            rank = 3 if name in (_NEWLINE, _END) else 1 if text[1:2].isalpha() else 2
            return (rank, 0, text)

        words = [self.describe(t) for t in sorted(set(terminals), key=key)]
        return word_list(dict.fromkeys(words))  # two terminals may read the same


_TOKEN = re.compile(r'"(?:[^"\\\n]|\\.)*"?|[?:]?[A-Za-z0-9_.+-]+|\S')


def _previous_token(text: str, offset: int, comment: str) -> tuple[str, int] | None:
    """The last token ending at or before ``offset``: its text and end offset."""
    last = None
    pos = 0
    while pos < offset:
        if text[pos] in comment:
            nl = text.find("\n", pos)
            pos = len(text) if nl < 0 else nl
            continue
        if text[pos].isspace():
            pos += 1
            continue
        m = _TOKEN.match(text, pos)
        if m is None or m.end() > offset:
            break
        last = (m.group(), m.end())
        pos = m.end()
    return last


def _position(text: str, offset: int) -> tuple[int, int]:
    """1-based line and column of a character offset."""
    line = text.count("\n", 0, offset) + 1
    return line, offset - (text.rfind("\n", 0, offset) + 1) + 1


def syntax_error(
    exc: UnexpectedInput, grammar: Grammar, text: str, path: str | None,
    error: type[SourceError],
) -> SourceError:
    """A Lark parse failure as ``expected X after 'P', but found 'F'``."""
    if isinstance(exc, UnexpectedToken):
        token = exc.token
        found_end = token.type in (_END, _NEWLINE)
        offset = len(text) if token.type == _END else token.start_pos
        found = grammar.describe(token.type) if found_end else f"'{_shorten(token.value)}'"
        span = None if found_end else token_span(token)
    elif isinstance(exc, UnexpectedCharacters):
        offset = exc.pos_in_stream
        run = re.match(r"\S+", text[offset:])
        found = f"'{_shorten(run.group() if run else text[offset])}'"
        span = Span(exc.line, exc.column, exc.column + (len(run.group()) if run else 1))
    else:  # pragma: no cover - the LALR frontend raises only the two kinds above
        raise exc
    parser = getattr(exc, "interactive_parser", None)
    accepts = parser.accepts() if parser is not None else set(exc.expected or ())
    prev = _previous_token(text, offset, grammar.comment)
    where = f"after '{_shorten(prev[0])}'" if prev else "at the start of the file"
    if span is None:  # point just past the last token, where something is missing
        line, column = _position(text, prev[1]) if prev else (1, 1)
        span = Span(line, column, column + 1)
    message = f"expected {grammar.expected(accepts)} {where}, but found {found}."
    if not accepts:
        message = f"unexpected {found} {where}."
    return error(path, text, span, message)


def _shorten(text: str, limit: int = 24) -> str:
    return text if len(text) <= limit else text[: limit - 3] + "..."


def check_depth(
    formula: Formula, text: str, path: str | None, error: type[SourceError]
) -> None:
    """Refuse formulas nested deeper than :data:`MAX_DEPTH` (checked without recursion)."""
    stack: list[tuple[Formula, int]] = [(formula, 1)]
    while stack:
        node, depth = stack.pop()
        if depth > MAX_DEPTH:
            raise error(path, text, node.span,
                        f"the formula nests more than {MAX_DEPTH} levels deep here; "
                        f"split it into simpler parts.")
        if isinstance(node, (And, Or)):
            stack.extend((part, depth + 1) for part in node.parts)
        elif isinstance(node, (Not, Quantified)):
            stack.append((node.body, depth + 1))
