"""Settings shared by the benchmark tests (the fixtures are in conftest.py)."""

from __future__ import annotations

from neurosym.bench.tasks import TaskSettings

#: Plan lengths 1 and 2, one task per environment each: the first tasks of seed 0.
TINY = TaskSettings(ks=(1, 2), n=3, envs=("shelf", "table", "drawer"), split="heldout", seed=0)
#: One task drawn from another camera range and object library, seen through the noisy sensor.
UNSEEN = TaskSettings(
    ks=(1,),
    n=1,
    envs=("table",),
    split="heldout",
    seed=3,
    camera="heldout",
    library="extended",
    noise=True,
)
