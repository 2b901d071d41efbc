"""How many CPU threads torch uses while planning, set by whoever runs the planner.

A search's batches are a few hundred states, and torch's CPU threads
spin-wait for each other: with a second job on a 2-core machine, 2 threads
measured 10x slower than 1 (benchmarks/RESULTS.md).  The thread count is
process-wide state, so the command line and the Python API set it once, and no
constructor does it behind their back.
"""

from __future__ import annotations

#: Torch threads while planning (see the module docstring).
PLANNING_THREADS = 1


def use_planning_threads(threads: int = PLANNING_THREADS) -> None:
    """Set torch's intra-op thread count for planning (imports torch only here)."""
    import torch

    torch.set_num_threads(threads)
