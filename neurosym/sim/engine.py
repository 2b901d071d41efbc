"""pybullet, imported once without the banner its C module prints on stderr.

``import pybullet`` writes "pybullet build time: ..." straight to file
descriptor 2, so every simulator command's error message would start with a
line of engine chatter.  The package imports this module before anything
else; whatever else the import prints on stderr is passed through.
"""

from __future__ import annotations

import os
import sys
import tempfile

from neurosym.extras import require

BANNER = "pybullet build time"


def _import_quietly() -> None:
    if "pybullet" in sys.modules:
        return
    sys.stderr.flush()
    with tempfile.TemporaryFile() as captured:
        saved = os.dup(2)
        os.dup2(captured.fileno(), 2)
        try:
            require("pybullet")  # a missing simulator is named, with its install line
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            captured.seek(0)
            text = captured.read().decode("utf-8", errors="replace")
            rest = "".join(
                line for line in text.splitlines(keepends=True) if not line.startswith(BANNER)
            )
            if rest:
                sys.stderr.write(rest)
                sys.stderr.flush()


_import_quietly()
