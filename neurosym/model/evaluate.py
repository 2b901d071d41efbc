"""How well a model predicts relations, poses and movability now and after 1..H skills.

The numbers a planner cares about: relation F1 at the observed step, and
after rolling the dynamics 1, 2, 3 steps from the window's first
observation with the recorded actions (errors that compound show up there).
Results are split by environment family and by whether the episode's objects
were held out of training.

Only pairs of distinct segments that exist in the window's first observation
(observed or remembered) count, which is exactly what a planner starting
from that observation could be asked about.  A relation is predicted where
its probability exceeds 0.5.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np
import torch
from torch.utils.data import DataLoader

from neurosym.errors import NeurosymError
from neurosym.model.base import LatentModel
from neurosym.model.data import HORIZON, Episodes, Manifest, WindowDataset, load_episodes
from neurosym.model.heads import Decoded, pair_mask


@dataclass
class _Tally:
    tp: np.ndarray
    fp: np.ndarray
    fn: np.ndarray
    pose_errors: list[np.ndarray] = field(default_factory=list)
    movable_correct: int = 0
    segments: int = 0
    pairs: int = 0


def _ratio(num: float, den: float) -> float | None:
    return float(num / den) if den > 0 else None


class MetricAccumulator:
    """Counts per (group, step); :meth:`result` turns them into precision/recall/F1."""

    def __init__(self, relations: tuple[str, ...]) -> None:
        self.relations = relations
        self.tallies: dict[tuple[str, int], _Tally] = {}

    def add(
        self,
        groups: dict[str, torch.Tensor],
        step: int,
        decoded: Decoded,
        relations: torch.Tensor,
        movable: torch.Tensor,
        centre: torch.Tensor,
        mask: torch.Tensor,
    ) -> None:
        """One batch at one step: labels (B, S, S, R), (B, S), (B, S, 3); ``mask`` (B, S)."""
        predicted = decoded.relations > 0
        labels = relations.bool()
        pairs = pair_mask(mask)
        pose_error = (decoded.centre - centre).norm(dim=-1)
        movable_ok = (decoded.movable > 0) == movable.bool()
        for name, selected in groups.items():
            seg = mask & selected[:, None]
            pm = (pairs & selected[:, None, None])[..., None]
            r = len(self.relations)
            tally = self.tallies.setdefault(
                (name, step), _Tally(np.zeros(r, int), np.zeros(r, int), np.zeros(r, int))
            )
            tally.tp += (predicted & labels & pm).sum(dim=(0, 1, 2)).numpy()
            tally.fp += (predicted & ~labels & pm).sum(dim=(0, 1, 2)).numpy()
            tally.fn += (~predicted & labels & pm).sum(dim=(0, 1, 2)).numpy()
            tally.pose_errors.append(pose_error[seg].numpy())
            tally.movable_correct += int((movable_ok & seg).sum())
            tally.segments += int(seg.sum())
            tally.pairs += int(pm.sum())

    def result(self) -> dict:
        groups: dict[str, dict[str, dict]] = {}
        for (name, step), t in sorted(self.tallies.items()):
            if t.segments == 0:
                continue
            rels = list(enumerate(self.relations))
            precision = {r: _ratio(t.tp[i], t.tp[i] + t.fp[i]) for i, r in rels}
            recall = {r: _ratio(t.tp[i], t.tp[i] + t.fn[i]) for i, r in rels}
            f1 = {r: _ratio(2 * t.tp[i], 2 * t.tp[i] + t.fp[i] + t.fn[i]) for i, r in rels}
            defined = [v for v in f1.values() if v is not None]
            errors = np.concatenate(t.pose_errors)
            groups.setdefault(name, {})[str(step)] = {
                "precision": precision,
                "recall": recall,
                "f1": f1,
                "macro_f1": float(np.mean(defined)) if defined else None,
                "pose_error_mean": float(errors.mean()),
                "pose_error_median": float(np.median(errors)),
                "movable_accuracy": t.movable_correct / t.segments,
                "segments": t.segments,
                "pairs": t.pairs,
                "confusion": {
                    r: {
                        "tp": int(t.tp[i]),
                        "fp": int(t.fp[i]),
                        "fn": int(t.fn[i]),
                        "tn": int(t.pairs - t.tp[i] - t.fp[i] - t.fn[i]),
                    }
                    for i, r in rels
                },
            }
        return {"relations": list(self.relations), "groups": groups}


def _groups(batch: dict[str, torch.Tensor], envs: tuple[str, ...]) -> dict[str, torch.Tensor]:
    env, heldout = batch["env"], batch["heldout"].bool()
    groups = {"all": torch.ones_like(heldout)}
    for i, name in enumerate(envs):
        groups[f"env:{name}"] = env == i
    groups["objects:train"] = ~heldout
    groups["objects:heldout"] = heldout
    return groups


@torch.inference_mode()
def evaluate_episodes(
    model: LatentModel,
    manifest: Manifest,
    episodes: Episodes,
    indices: np.ndarray | list[int] | None = None,
    batch_size: int = 64,
    horizon: int = HORIZON,
    device: str | torch.device = "cpu",
) -> dict:
    """Metrics over every window starting in the chosen episodes (all by default)."""
    model.eval()
    if indices is None:
        indices = np.arange(len(episodes))
    windows = WindowDataset(episodes, indices, horizon, model.config.max_ids, random_ids=False)
    acc = MetricAccumulator(model.config.relations)
    for batch in DataLoader(windows, batch_size=batch_size, shuffle=False):
        batch = {k: v.to(device) for k, v in batch.items()}
        mask = batch["present"][:, 0]
        x = model.encode(batch["local"][:, 0], batch["centroid"][:, 0], mask, batch["ids"])
        groups = {k: v.cpu() for k, v in _groups(batch, manifest.envs).items()}
        for step in range(horizon + 1):
            if step:
                k = step - 1
                active = batch["step_mask"][:, k]
                x = model.dynamics_mixed(
                    batch["skill"][:, k],
                    x,
                    mask,
                    batch["target"][:, k],
                    batch["support"][:, k],
                    batch["params"][:, k],
                    batch["ids"],
                    active,
                )
                mask = mask & active[:, None]
            decoded = model.decode(x, mask)
            acc.add(
                groups,
                step,
                Decoded(*(t.cpu() for t in (decoded.relations, decoded.movable, decoded.centre))),
                batch["relations"][:, step].cpu(),
                batch["movable"].cpu(),
                batch["centre"][:, step].cpu(),
                mask.cpu(),
            )
    return acc.result()


def evaluate(
    model: LatentModel,
    data_dir: str | os.PathLike,
    indices: np.ndarray | list[int] | None = None,
    batch_size: int = 64,
    device: str | torch.device = "cpu",
) -> dict:
    """:func:`evaluate_episodes` on a dataset folder, checking it matches the model's relations."""
    manifest, episodes = load_episodes(data_dir)
    if manifest.relations != model.config.relations:
        raise NeurosymError(
            f"{manifest.folder}: the dataset's relations [{', '.join(manifest.relations)}] "
            f"differ from the model's [{', '.join(model.config.relations)}]."
        )
    return evaluate_episodes(model, manifest, episodes, indices, batch_size, device=device)


def _cell(value: float | None, scale: float = 1.0, digits: int = 2) -> str:
    return "-" if value is None else f"{value * scale:.{digits}f}"


def format_confusion(metrics: dict, group: str = "all") -> str:
    """Per relation and step: true/false positives and negatives over ordered pairs."""
    lines = [f"confusion ({group}): tp / fp / fn / tn over ordered pairs of segments"]
    lines.append(f"{'relation':<9} {'step':>4}  {'tp':>8} {'fp':>8} {'fn':>8} {'tn':>9}")
    steps = metrics["groups"].get(group, {})
    for r in metrics["relations"]:
        for step, m in sorted(steps.items(), key=lambda kv: int(kv[0])):
            c = m["confusion"][r]
            lines.append(f"{r:<9} {step:>4}  {c['tp']:>8} {c['fp']:>8} {c['fn']:>8} {c['tn']:>9}")
    return "\n".join(lines)


def format_report(metrics: dict) -> str:
    """A fixed-width table: one row per group and step, F1 per relation, pose error in cm."""
    relations = metrics["relations"]
    heads = ["group", "step", "macroF1", *[r[:7] for r in relations]]
    heads += ["pose cm", "med cm", "movable"]
    rows = []
    for group, steps in metrics["groups"].items():
        for step, m in steps.items():
            rows.append(
                [group, step, _cell(m["macro_f1"])]
                + [_cell(m["f1"][r]) for r in relations]
                + [
                    _cell(m["pose_error_mean"], 100.0, 1),
                    _cell(m["pose_error_median"], 100.0, 1),
                    _cell(m["movable_accuracy"]),
                ]
            )
    widths = [max(len(str(r[i])) for r in [heads, *rows]) for i in range(len(heads))]
    lines = [
        "  ".join(
            str(c).rjust(w) if i else str(c).ljust(w)
            for i, (c, w) in enumerate(zip(row, widths, strict=True))
        )
        for row in [heads, *rows]
    ]
    lines.insert(1, "-" * len(lines[0]))
    return "\n".join(lines)
