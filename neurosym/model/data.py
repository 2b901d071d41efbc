"""Transition datasets (docs/ARCHITECTURE.md) as training windows; scenes as model input.

Two choices here shape what the model learns:

* **Object memory in training.**  A segment that is valid but not observed in
  a view gets the points of its last observation, moved by its true centre
  change since then: the same input the planner's object memory builds at
  run time (there with the *predicted* change).  A segment never seen so
  far in the episode is absent from that observation.
* **Windows.**  A sample is an observation t, the next ``horizon`` skills and
  the observations after each, so the trainer can roll the dynamics several
  steps from one encoding.  Windows near an episode's end are shorter and
  padded by repeating the last observation, with ``step_mask`` false.

Every problem with the files is a :class:`~neurosym.errors.NeurosymError`
naming the file and what was expected.
"""

from __future__ import annotations

import json
import os
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import Dataset

from neurosym.errors import NeurosymError
from neurosym.scene import Scene, sample_segments

#: Skills rolled forward from one encoding in training and evaluation (the paper's H).
HORIZON = 3
SHARD_KEYS = (
    "points",
    "observed",
    "valid",
    "movable",
    "relations",
    "centre",
    "skill",
    "target",
    "support",
    "params",
    "env",
    "heldout",
)


@dataclass(frozen=True)
class Manifest:
    """The parts of ``manifest.json`` the model needs; ``raw`` keeps the rest."""

    folder: Path
    relations: tuple[str, ...]
    skills: dict[str, tuple[str, ...]]
    envs: tuple[str, ...]
    segments: int
    points: int
    steps: int
    shards: tuple[str, ...]
    raw: dict


def read_manifest(folder: str | os.PathLike) -> Manifest:
    root = Path(folder)
    path = root / "manifest.json"
    try:
        raw = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise NeurosymError(
            f"{root}: not a transition dataset (no manifest.json); "
            "`neurosym collect` writes one next to the shards."
        ) from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise NeurosymError(f"{path}: cannot read the dataset manifest ({exc}).") from None
    if not isinstance(raw, dict):
        raise NeurosymError(f"{path}: the manifest must be a JSON object.")
    missing = [k for k in ("relations", "skills", "envs", "S", "P", "K") if k not in raw]
    if missing:
        raise NeurosymError(f"{path}: the manifest lacks key(s) {missing}.")
    try:
        skills = {str(k): tuple(str(p) for p in v) for k, v in dict(raw["skills"]).items()}
        shards = raw.get("shards")
        if shards is None:
            shards = sorted(p.name for p in root.glob("shard_*.npz"))
        manifest = Manifest(
            folder=root,
            relations=tuple(str(r) for r in raw["relations"]),
            skills=skills,
            envs=tuple(str(e) for e in raw["envs"]),
            segments=int(raw["S"]),
            points=int(raw["P"]),
            steps=int(raw["K"]),
            shards=tuple(str(s) for s in shards),
            raw=raw,
        )
    except (TypeError, ValueError) as exc:
        raise NeurosymError(f"{path}: malformed manifest ({exc}).") from None
    if not manifest.shards:
        raise NeurosymError(f"{path}: the dataset has no finished shards yet.")
    return manifest


@dataclass
class Episodes:
    """All episodes of a dataset in memory, observations already memory-filled and centred.

    ``local`` (E, K+1, S, P, 3) float16 holds points relative to their
    centroid, ``centroid`` (E, K+1, S, 3) the centroid in the world frame;
    ``present`` marks the segments the encoder sees (observed or remembered).
    """

    local: np.ndarray
    centroid: np.ndarray
    present: np.ndarray
    observed: np.ndarray
    valid: np.ndarray
    movable: np.ndarray
    relations: np.ndarray
    centre: np.ndarray
    skill: np.ndarray
    target: np.ndarray
    support: np.ndarray
    params: np.ndarray
    env: np.ndarray
    heldout: np.ndarray

    def __len__(self) -> int:
        return int(self.valid.shape[0])

    @property
    def steps(self) -> int:
        return int(self.skill.shape[1])


def fill_memory(
    points: np.ndarray, observed: np.ndarray, valid: np.ndarray, centre: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(local float16, centroid float32, present bool) with unobserved segments remembered."""
    steps = observed.shape[1]
    seen_at = np.where(observed, np.arange(steps)[None, :, None], -1)
    last = np.maximum.accumulate(seen_at, axis=1)  # (E, T, S) last observation <= t
    present = valid[:, None, :] & (last >= 0)
    src = np.maximum(last, 0)
    pts = np.take_along_axis(points, src[..., None, None], axis=1).astype(np.float32)
    mean = pts.mean(axis=3)
    local = (pts - mean[..., None, :]).astype(np.float16)
    moved = centre - np.take_along_axis(centre, src[..., None], axis=1)
    centroid = np.where(present[..., None], mean + moved, 0.0).astype(np.float32)
    local[~present] = 0
    return local, centroid, present


def _read_shard(path: Path, manifest: Manifest) -> dict[str, np.ndarray]:
    try:
        with np.load(path, allow_pickle=False) as npz:
            missing = [k for k in SHARD_KEYS if k not in npz.files]
            if missing:
                raise NeurosymError(f"{path}: shard lacks key(s) {missing}.")
            data = {k: npz[k] for k in SHARD_KEYS}
    except (ValueError, OSError, EOFError, zipfile.BadZipFile) as exc:
        raise NeurosymError(
            f"{path}: not a readable .npz shard without pickled objects ({exc})."
        ) from None
    e = data["valid"].shape[0]
    s, p, k, r = manifest.segments, manifest.points, manifest.steps, len(manifest.relations)
    expected = {
        "points": (e, k + 1, s, p, 3),
        "observed": (e, k + 1, s),
        "valid": (e, s),
        "movable": (e, s),
        "relations": (e, k + 1, s, s, r),
        "centre": (e, k + 1, s, 3),
        "skill": (e, k),
        "target": (e, k),
        "support": (e, k),
        "env": (e,),
        "heldout": (e,),
    }
    for key, shape in expected.items():
        if data[key].shape != shape:
            raise NeurosymError(
                f"{path}: key '{key}' has shape {data[key].shape}, expected {shape} "
                f"(manifest: S={s}, P={p}, K={k}, {r} relations)."
            )
    if data["params"].ndim != 3 or data["params"].shape[:2] != (e, k):
        raise NeurosymError(
            f"{path}: key 'params' has shape {data['params'].shape}, expected ({e}, {k}, D)."
        )
    skills = len(manifest.skills)
    if data["skill"].size and (data["skill"].min() < 0 or data["skill"].max() >= skills):
        raise NeurosymError(f"{path}: key 'skill' indexes outside the manifest's {skills} skills.")
    if data["target"].size and (data["target"].min() < 0 or data["target"].max() >= s):
        raise NeurosymError(f"{path}: key 'target' indexes outside the {s} segments.")
    return data


def load_episodes(folder: str | os.PathLike) -> tuple[Manifest, Episodes]:
    """Read every finished shard of a dataset folder into memory."""
    manifest = read_manifest(folder)
    parts: dict[str, list[np.ndarray]] = {}
    for name in manifest.shards:
        path = manifest.folder / name
        if not path.is_file():
            raise NeurosymError(f"{path}: the manifest lists this shard but the file is missing.")
        data = _read_shard(path, manifest)
        valid = data["valid"].astype(bool)
        local, centroid, present = fill_memory(
            data["points"], data["observed"].astype(bool), valid, data["centre"].astype(np.float32)
        )
        shard = {
            "local": local,
            "centroid": centroid,
            "present": present,
            "observed": data["observed"].astype(bool),
            "valid": valid,
            "movable": data["movable"].astype(bool),
            "relations": data["relations"].astype(bool),
            "centre": data["centre"].astype(np.float32),
            "skill": data["skill"].astype(np.int64),
            "target": data["target"].astype(np.int64),
            "support": data["support"].astype(np.int64),
            "params": data["params"].astype(np.float32),
            "env": data["env"].astype(np.int64),
            "heldout": data["heldout"].astype(bool),
        }
        for key, value in shard.items():
            parts.setdefault(key, []).append(value)
    width = max(p.shape[2] for p in parts["params"])
    parts["params"] = [np.pad(p, ((0, 0), (0, 0), (0, width - p.shape[2])))
                       for p in parts["params"]]
    return manifest, Episodes(**{k: np.concatenate(v) for k, v in parts.items()})


def split_episodes(
    episodes: Episodes, val_fraction: float = 0.0, seed: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """(train, validation) episode indices: held-out-object episodes plus a seeded fraction."""
    held = np.flatnonzero(episodes.heldout)
    rest = np.flatnonzero(~episodes.heldout)
    extra = int(round(val_fraction * len(rest)))
    rng = np.random.default_rng(seed)
    chosen = np.sort(rng.permutation(rest)[:extra])
    train = np.setdiff1d(rest, chosen)
    return train, np.sort(np.concatenate([held, chosen]))


class WindowDataset(Dataset):
    """Windows (episode e, start t) of up to ``horizon`` skills, as dicts of tensors.

    With ``random_ids`` every sample draws its segment IDs without replacement
    from ``range(max_ids)`` (the paper's trick for generalising over scene
    sizes), reproducibly from ``(seed, epoch, index)`` whatever the worker.
    """

    def __init__(
        self,
        episodes: Episodes,
        indices: np.ndarray | list[int],
        horizon: int = HORIZON,
        max_ids: int = 32,
        random_ids: bool = True,
        seed: int = 0,
    ) -> None:
        segments = episodes.valid.shape[1]
        if segments > max_ids:
            raise NeurosymError(
                f"The dataset pads scenes to {segments} segments but the model has only "
                f"{max_ids} segment IDs; raise max_ids in the model configuration."
            )
        self.episodes = episodes
        self.horizon = horizon
        self.max_ids = max_ids
        self.random_ids = random_ids
        self.seed = seed
        self.epoch = 0
        self.windows = [(int(e), t) for e in indices for t in range(episodes.steps)]

    def set_epoch(self, epoch: int) -> None:
        self.epoch = epoch

    def __len__(self) -> int:
        return len(self.windows)

    def __getitem__(self, index: int) -> dict[str, torch.Tensor]:
        ep, (e, t) = self.episodes, self.windows[index]
        h = min(self.horizon, ep.steps - t)
        obs = np.minimum(np.arange(t, t + self.horizon + 1), t + h)
        act = np.minimum(np.arange(t, t + self.horizon), t + h - 1)
        obs_mask = np.arange(self.horizon + 1) <= h
        segments = ep.valid.shape[1]
        if self.random_ids:
            rng = np.random.default_rng((self.seed, self.epoch, index))
            ids = rng.choice(self.max_ids, size=segments, replace=False)
        else:
            ids = np.arange(segments)
        item = {
            "local": ep.local[e, obs].astype(np.float32),
            "centroid": ep.centroid[e, obs],
            "present": ep.present[e, obs] & obs_mask[:, None],
            "valid": ep.valid[e],
            "movable": ep.movable[e],
            "relations": ep.relations[e, obs],
            "centre": ep.centre[e, obs],
            "skill": ep.skill[e, act],
            "target": ep.target[e, act],
            "support": ep.support[e, act],
            "params": ep.params[e, act],
            "step_mask": np.arange(self.horizon) < h,
            "ids": ids,
            "env": ep.env[e],
            "heldout": ep.heldout[e],
        }
        return {k: torch.as_tensor(v) for k, v in item.items()}


@dataclass
class ModelInput:
    """One observation as the encoder takes it: (1, S, P, 3), (1, S, 3), (1, S)."""

    local: torch.Tensor
    centroid: torch.Tensor
    mask: torch.Tensor

    @classmethod
    def from_arrays(cls, local: np.ndarray, centroid: np.ndarray, mask: np.ndarray) -> ModelInput:
        return cls(
            torch.as_tensor(np.asarray(local, np.float32))[None],
            torch.as_tensor(np.asarray(centroid, np.float32))[None],
            torch.as_tensor(np.asarray(mask, bool))[None],
        )


def scene_input(scene: Scene, points_per_segment: int, seed: int = 0) -> ModelInput:
    """Sample and centre every segment of a scene the way the training data was made."""
    local, centroid, observed = sample_segments(scene, points_per_segment, seed)
    return ModelInput.from_arrays(local, centroid, observed)
