"""Valid files of every kind neurosym reads, made once: the seeds the fuzz tests mutate."""

from __future__ import annotations

import io
import json
import tempfile
from functools import cache
from pathlib import Path

import numpy as np

from neurosym.bench.tasks import TASKS_FORMAT
from neurosym.memory import ObjectMemory
from neurosym.memory.files import memory_arrays
from neurosym.plan import Plan, PlanStep
from neurosym.scene import Scene, load_scene, scene_arrays

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
RGBD = EXAMPLES / "rgbd"
#: The rgbd example's files, as load_frame takes them.
RGBD_FILES = {
    "depth": "depth.png",
    "mask": "mask.png",
    "intrinsics": "intrinsics.json",
    "extrinsics": "extrinsics.json",
    "rgb": "rgb.png",
}
_TMP = tempfile.TemporaryDirectory(prefix="neurosym-seeds-")


def table_scene() -> Scene:
    return load_scene(EXAMPLES / "table" / "scene.npz")


def npz_bytes(arrays: dict[str, np.ndarray], compressed: bool = False) -> bytes:
    buf = io.BytesIO()
    (np.savez_compressed if compressed else np.savez)(buf, **arrays)
    return buf.getvalue()


@cache
def scene_seeds() -> dict[str, bytes]:
    """The table scene stored (its .npy headers readable, for header lies) and compressed."""
    arrays = scene_arrays(table_scene())
    return {"stored": npz_bytes(arrays), "compressed": npz_bytes(arrays, True)}


@cache
def memory_seed() -> bytes:
    memory = ObjectMemory()
    memory.update((), {}, table_scene())
    return npz_bytes(memory_arrays(memory))


@cache
def plan_seed() -> bytes:
    steps = (
        PlanStep("pick_place", "pink_can", {"x": 0.1, "y": 0.6, "z": 0.4}, "table", {"a": 0.9}),
        PlanStep("push", "white_can", {"dx": 0.05, "dy": -0.05}, None, {"a": 0.95}),
    )
    plan = Plan("on(pink_can, table)", True, steps, {"expanded": 3, "seconds": 0.5})
    return (json.dumps(plan.as_json(), indent=2) + "\n").encode()


@cache
def tree_seed() -> bytes:
    """A two-node search tree in the format `neurosym solve --tree` writes."""
    names = list(table_scene().names)
    node = {"depth": 0, "cost": 0.0, "score": 0.2, "heuristic": 1.0, "priority": 1.0}
    root = {"id": 0, "parent": None, "action": None, **node, "goal": False, "expanded": True,
            "literals": [0.2]}  # fmt: skip
    call = {"skill": "pick_place", "object": "pink_can", "support": "table",
            "params": {"x": 0.1, "y": 0.6, "z": 0.4}}  # fmt: skip
    rejected = {"counts": {"occupied": 2}, "examples": [{**call, "reason": "occupied"}]}
    child = {**root, "id": 1, "parent": 0, "action": call, "depth": 1, "goal": True,
             "expanded": False, "literals": [0.9], "rejected": rejected}  # fmt: skip
    tree = {
        "format": "neurosym-search-tree/1",
        "names": names,
        "literals": ["on(pink_can, table)"],
        "param_names": {"pick_place": ["x", "y", "z"], "push": ["dx", "dy"]},
        "plan": [0, 1],
        "nodes": [root, child],
    }
    return (json.dumps(tree) + "\n").encode()


@cache
def task_set_seed() -> dict[str, bytes]:
    """tasks.json and one task's meta.json of a one-task set (as `neurosym tasks` writes)."""
    settings = {"k": [1], "n": 1, "env": ["table"], "objects": "heldout", "seed": 0}
    meta = {"id": "task_0001", "k": 1, "env": "table", "seed": 3, "split": "heldout",
            "literals": ["on(pink_can, table)"], "settings": settings}  # fmt: skip
    index = {"format": TASKS_FORMAT, "settings": settings,
             "tasks": [{"id": "task_0001", "k": 1, "env": "table"}]}  # fmt: skip
    return {"tasks.json": json.dumps(index).encode(), "meta.json": json.dumps(meta).encode()}


@cache
def model_seed() -> Path:
    """A small eRDTransformer checkpoint (random weights: only the files' form matters here)."""
    import torch

    from neurosym.model.checkpoint import save_checkpoint
    from neurosym.model.config import ModelConfig
    from neurosym.model.factory import build_model

    torch.manual_seed(0)
    sizes = {"width": 16, "id_dim": 8, "point_width": 16, "heads": 2, "encoder_layers": 1,
             "dynamics_layers": 1, "decoder_hidden": 16, "points_per_segment": 16, "max_ids": 8}
    config = ModelConfig(**sizes)
    return save_checkpoint(build_model(config), Path(_TMP.name) / "model")


@cache
def cloud_seeds() -> dict[str, bytes]:
    """One segment's cloud as binary and ASCII PLY and as the three kinds of PCD."""
    import open3d as o3d

    scene = table_scene()
    own = scene.segment == scene.index("pink_can")
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(scene.points[own].astype(float)))
    cloud.colors = o3d.utility.Vector3dVector(scene.rgb[own] / 255.0)
    out = {}
    folder = Path(_TMP.name)
    for name, suffix, kwargs in (
        ("binary.ply", ".ply", {"write_ascii": False}),
        ("ascii.ply", ".ply", {"write_ascii": True}),
        ("binary.pcd", ".pcd", {"write_ascii": False, "compressed": False}),
        ("ascii.pcd", ".pcd", {"write_ascii": True}),
        ("compressed.pcd", ".pcd", {"write_ascii": False, "compressed": True}),
    ):
        path = folder / f"seed_{name}"
        assert o3d.io.write_point_cloud(str(path), cloud, **kwargs)
        assert path.suffix == suffix
        out[name] = path.read_bytes()
    return out
