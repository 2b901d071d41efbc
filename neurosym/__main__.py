"""``python -m neurosym`` runs the command line."""

from __future__ import annotations

import sys

from neurosym.cli import main

sys.exit(main())
