"""neurosym: neuro-symbolic task planning for robot manipulation.

A goal written in a small relational language is grounded on a segmented
partial-view point cloud by learned relational classifiers, and a best-first
search over skills in a learned latent dynamics model finds a plan.
"""

from __future__ import annotations

__version__ = "0.1.0"
