"""Long runs of random skills: nothing raises, nothing hangs, every skill stays in budget."""

from __future__ import annotations

import numpy as np
import pytest

from neurosym.sim.labels import compute_labels
from neurosym.sim.proposals import execute_step, occluding_place, occluding_push, random_skill
from neurosym.sim.scenes import generate_world, observe, scene_from_world
from neurosym.sim.skills import SKILL_TIME_LIMIT


@pytest.mark.slow
@pytest.mark.parametrize("family", ["shelf", "table", "drawer"])
def test_many_random_and_occluding_skills(family: str) -> None:
    rng = np.random.default_rng(99)
    for episode in range(10):
        with generate_world(family, 1000 + episode, split="all") as world:
            for step in range(8):
                propose = (random_skill, occluding_push, occluding_place)[step % 3]
                proposal = propose(world, rng)
                if proposal is None:
                    continue
                result = execute_step(world, proposal)
                assert result.seconds < SKILL_TIME_LIMIT + 0.5
                if result.ok:
                    assert np.all(np.isfinite(result.achieved))
                scene, labels = observe(world)
                assert scene.names == labels.names
        assert world.closed


@pytest.mark.slow
@pytest.mark.parametrize("family", ["shelf", "table", "drawer"])
def test_determinism_over_many_seeds(family: str) -> None:
    for seed in range(20):
        with generate_world(family, seed) as a, generate_world(family, seed) as b:
            sa, sb = scene_from_world(a), scene_from_world(b)
            assert sa.points.tobytes() == sb.points.tobytes()
            assert str(sa.extra["sim"]) == str(sb.extra["sim"])
            np.testing.assert_array_equal(compute_labels(a).relations, compute_labels(b).relations)
