"""The planning-success benchmark: task sets made in the simulator, and their evaluation.

``tasks`` makes k-step tasks (a scene, a goal, a witness plan that achieves
it in physics) as ordinary files any planner can run; ``evaluate`` plans and
executes them with a configuration (successor, planner, open or closed
loop) and records one result file per task; ``report`` turns results into
the success table (Wilson intervals by plan length and environment) and the
bar chart.  docs/benchmark.md describes the whole procedure.
"""

from __future__ import annotations
