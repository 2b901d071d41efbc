"""Hypothesis profiles for the fuzz tests (tests/fuzz, tests/test_scene_fuzz.py, tests/lang).

``default`` keeps ``make test`` fast while still running several hundred generated
inputs across the fuzz tests; ``make fuzz`` (``HYPOTHESIS_PROFILE=fuzz``) runs the
same tests with fifty times the examples.
"""

from __future__ import annotations

import os

from hypothesis import HealthCheck, settings

_COMMON = {
    "deadline": None,  # a loaded CI machine must not turn a slow example into a failure
    "suppress_health_check": [HealthCheck.too_slow, HealthCheck.data_too_large],
    "derandomize": False,
}
settings.register_profile("default", max_examples=30, **_COMMON)
settings.register_profile("fuzz", max_examples=1500, **_COMMON)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))
