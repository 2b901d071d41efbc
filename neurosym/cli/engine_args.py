"""``--ray ADDRESS|local`` for the commands that map work over an engine, and their summary.

``neurosym collect``, ``neurosym tasks`` and ``neurosym eval`` run on local processes
(``--workers N``) or on a Ray cluster (``--ray``, docs/cluster.md); Ray is imported
only when ``--ray`` is given.  The summary goes to standard error, beside the
progress bar, so that standard output stays the command's own.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable

from neurosym.engines import Engine, ProgressBar, RayCluster, open_engine

__all__ = ["RunSummary", "add_ray_argument", "open_engine"]


def add_ray_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--ray",
        metavar="ADDRESS|local",
        help="run one job per shard or task on a Ray cluster: 'local' starts one on this "
        "machine's cores, HOST:PORT (or auto) joins a running one (needs neurosym[cluster]; "
        "docs/cluster.md)",
    )


class _Counted:
    """A progress bar that also counts what this run finished."""

    def __init__(self, bar: ProgressBar, summary: RunSummary) -> None:
        self.bar, self.summary = bar, summary

    def update(self, n: int = 1) -> object:
        self.summary.made += n
        return self.bar.update(n)

    def close(self) -> object:
        return self.bar.close()


class RunSummary:
    """Times one run and prints ``VERB N <unit> in S s (R/s) on ENGINE, K retries`` at its end."""

    def __init__(
        self, engine: Engine, unit: str, quiet: bool = False, verb: str = "made"
    ) -> None:
        self.engine, self.unit, self.quiet, self.verb = engine, unit, quiet, verb
        self.made = 0
        self.start = time.perf_counter()

    def counting(
        self, make_bar: Callable[[int, int], ProgressBar]
    ) -> Callable[[int, int], ProgressBar]:
        def make(total: int, initial: int = 0) -> ProgressBar:
            return _Counted(make_bar(total, initial), self)

        return make

    def line(self) -> str:
        seconds = time.perf_counter() - self.start
        rate = self.made / seconds if seconds > 0 else 0.0
        text = (
            f"{self.verb} {self.made} {self.unit} in {seconds:.1f} s ({rate:.2f}/s) on "
            f"{self.engine.label}, {self.engine.retries} retries"
        )
        if isinstance(self.engine, RayCluster):
            text += f"; Ray start-up {self.engine.startup_seconds:.1f} s"
        return text

    def __enter__(self) -> RunSummary:
        return self

    def __exit__(self, exc_type: object, *exc: object) -> None:
        if exc_type is None and not self.quiet:
            print(self.line(), file=sys.stderr)
