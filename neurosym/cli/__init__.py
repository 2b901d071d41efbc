"""The ``neurosym`` command.

Each sub-command lives in its own module exposing ``register(subparsers)``;
this module only builds the parser and turns user errors into exit status 2
with one readable paragraph (a traceback only with ``--debug``).
"""

from __future__ import annotations

import argparse
import copy
import os
import signal
import sys
import threading
import time
from collections.abc import Sequence

from neurosym import __version__
from neurosym.errors import NeurosymError

#: Modules under neurosym.cli that contribute sub-commands, in help order.
COMMAND_MODULES = (
    "check",
    "export",
    "show",
    "solve",
    "scene_cmds",
    "simulate",
    "episode",
    "data",
    "learn",
    "bench",
)


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """``--help`` shows each option's default, unless it has none or its help already says it.

    ``None`` and ``False`` (an unset path, a switch that is off) are not shown:
    "(default: None)" tells a reader nothing.  Tuples print as a comma list, the
    way such options are typed.
    """

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if (
            not action.option_strings
            or default is None
            or default is False
            or default is argparse.SUPPRESS
            or "default" in text
        ):
            return text
        shown = ",".join(map(str, default)) if isinstance(default, tuple) else str(default)
        return f"{text} (default: {shown.replace('%', '%%')})".lstrip()

    def _format_action(self, action: argparse.Action) -> str:
        # argparse prints no help line for an option without help; give it one for its default.
        if not action.help and self._get_help_string(action):
            action = copy.copy(action)
            action.help = self._get_help_string(action)
        return super()._format_action(action)


class Parser(argparse.ArgumentParser):
    """Every neurosym parser and sub-parser shows its defaults (:class:`HelpFormatter`)."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="neurosym",
        description="Neuro-symbolic task planning from segmented point clouds.",
    )
    parser.add_argument("--version", action="version", version=f"neurosym {__version__}")
    parser.add_argument(
        "--debug", action="store_true", help="show a traceback for errors in input files"
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    import importlib

    for name in COMMAND_MODULES:
        importlib.import_module(f"neurosym.cli.{name}").register(sub)
    return parser


class Terminated(BaseException):
    """SIGTERM, raised where the command is, so that it stops as Ctrl-C stops it: its
    workers stopped, what it finished kept, nothing half-written."""


def _terminate(signum: int, frame: object) -> None:
    raise Terminated


def main(argv: Sequence[str] | None = None) -> int:
    started = time.monotonic()  # before the sub-commands' imports: they are start-up too
    parser = build_parser()
    args = parser.parse_args(argv)
    args.started = started
    in_main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _terminate) if in_main_thread else None
    try:
        status = int(args.handler(args))
        sys.stdout.flush()  # a closed pipe (`| head`) shows here, not at interpreter exit
        return status
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141  # 128 + SIGPIPE, as a shell reports a reader that stopped early
    except NeurosymError as exc:
        if args.debug:
            raise
        print(f"neurosym {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"neurosym {args.command}: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        print(f"neurosym {args.command}: terminated", file=sys.stderr)
        return 143  # 128 + SIGTERM
    finally:
        if in_main_thread:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
