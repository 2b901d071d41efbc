"""What a collection or a task set wrote, as plain values, for comparing runs (``datakit``).

Arrays and texts, not file bytes: a zip archive stamps its members with the time of
writing, so the same data written twice differs in bytes only there.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from neurosym.scene import load_scene, scene_arrays


def read_shards(folder: Path) -> dict[str, dict[str, np.ndarray]]:
    """Every shard listed in a dataset's manifest, as plain arrays."""
    manifest = json.loads((folder / "manifest.json").read_text(encoding="utf-8"))
    out = {}
    for name in manifest["shards"]:
        with np.load(folder / name, allow_pickle=False) as z:
            out[name] = {k: z[k] for k in z.files}
    return out


def task_snapshot(folder: Path) -> dict:
    """Every task of a set: its scene's arrays and its goal, witness and meta texts."""
    out = {}
    for task in sorted(p for p in folder.iterdir() if p.name.startswith("task_")):
        arrays = scene_arrays(load_scene(task / "scene.npz"))
        out[task.name] = (
            {k: np.asarray(v).tolist() for k, v in arrays.items()},
            *((task / f).read_text() for f in ("goal.g", "witness.json", "meta.json")),
        )
    return out
