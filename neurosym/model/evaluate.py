"""How well a model predicts relations, poses and movability now and after 1..H skills.

The numbers a planner cares about: relation F1 at the observed step, and
after rolling the dynamics 1, 2, 3 steps from the window's first
observation with the recorded actions (errors that compound show up there).
Results are split by environment family, by whether the episode's objects
were held out of training and, where the dataset names one, by whether its
furniture family was; within each group F1 is also reported per pair class
(:data:`PAIR_CLASSES`), because a model that is right about objects and wrong
about the furniture's parts looks fine on a macro average dominated by
object pairs.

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

#: Ordered pairs by the true kinds of their segments; ``object-environment`` takes both orders.
PAIR_CLASSES: tuple[str, ...] = ("object-object", "object-environment", "environment-environment")


def pair_classes(movable: torch.Tensor) -> dict[str, torch.Tensor]:
    """(B, S) true movability -> each pair class's (B, S, S) mask (before the pair mask)."""
    a, b = movable[:, :, None], movable[:, None, :]
    return {
        "object-object": a & b,
        "object-environment": a ^ b,
        "environment-environment": ~a & ~b,
    }


@dataclass
class _Counts:
    """Per-relation true / false positives and false negatives over some ordered pairs."""

    tp: np.ndarray
    fp: np.ndarray
    fn: np.ndarray
    pairs: int = 0

    @classmethod
    def empty(cls, relations: int) -> _Counts:
        return cls(np.zeros(relations, int), np.zeros(relations, int), np.zeros(relations, int))

    def add(self, predicted: torch.Tensor, labels: torch.Tensor, pm: torch.Tensor) -> None:
        self.tp += (predicted & labels & pm).sum(dim=(0, 1, 2)).numpy()
        self.fp += (predicted & ~labels & pm).sum(dim=(0, 1, 2)).numpy()
        self.fn += (~predicted & labels & pm).sum(dim=(0, 1, 2)).numpy()
        self.pairs += int(pm.sum())

    def scores(self, relations: tuple[str, ...]) -> dict:
        rels = list(enumerate(relations))
        t = self
        f1 = {r: _ratio(2 * t.tp[i], 2 * t.tp[i] + t.fp[i] + t.fn[i]) for i, r in rels}
        defined = [v for v in f1.values() if v is not None]
        return {
            "precision": {r: _ratio(t.tp[i], t.tp[i] + t.fp[i]) for i, r in rels},
            "recall": {r: _ratio(t.tp[i], t.tp[i] + t.fn[i]) for i, r in rels},
            "f1": f1,
            "macro_f1": float(np.mean(defined)) if defined else None,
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


@dataclass
class _Tally:
    counts: _Counts
    classes: dict[str, _Counts]
    pose_errors: list[np.ndarray] = field(default_factory=list)
    movable_correct: int = 0
    segments: int = 0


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
        kinds = pair_classes(movable.bool())
        pose_error = (decoded.centre - centre).norm(dim=-1)
        movable_ok = (decoded.movable > 0) == movable.bool()
        r = len(self.relations)
        for name, selected in groups.items():
            seg = mask & selected[:, None]
            pm = pairs & selected[:, None, None]
            tally = self.tallies.setdefault(
                (name, step),
                _Tally(_Counts.empty(r), {c: _Counts.empty(r) for c in PAIR_CLASSES}),
            )
            tally.counts.add(predicted, labels, pm[..., None])
            for c, in_class in kinds.items():
                tally.classes[c].add(predicted, labels, (pm & in_class)[..., None])
            tally.pose_errors.append(pose_error[seg].numpy())
            tally.movable_correct += int((movable_ok & seg).sum())
            tally.segments += int(seg.sum())

    def result(self) -> dict:
        groups: dict[str, dict[str, dict]] = {}
        for (name, step), t in sorted(self.tallies.items()):
            if t.segments == 0:
                continue
            errors = np.concatenate(t.pose_errors)
            scores = t.counts.scores(self.relations)
            groups.setdefault(name, {})[str(step)] = {
                **{k: scores[k] for k in ("precision", "recall", "f1", "macro_f1")},
                "pose_error_mean": float(errors.mean()),
                "pose_error_median": float(np.median(errors)),
                "movable_accuracy": t.movable_correct / t.segments,
                "segments": t.segments,
                "pairs": scores["pairs"],
                "confusion": scores["confusion"],
                "pair_classes": {
                    c: t.classes[c].scores(self.relations) for c in PAIR_CLASSES
                },
            }
        return {"relations": list(self.relations), "groups": groups}


def heldout_family(manifest: Manifest) -> str | None:
    """The furniture family the dataset's collection marked as held out of training, if any."""
    settings = manifest.raw.get("settings")
    name = settings.get("heldout_family") if isinstance(settings, dict) else None
    if name is None:
        return None
    if name not in manifest.envs:
        raise NeurosymError(
            f"{manifest.folder / 'manifest.json'}: settings.heldout_family is {name!r}, "
            f"which is not one of the dataset's environments ({', '.join(manifest.envs)})."
        )
    return str(name)


def _groups(batch: dict[str, torch.Tensor], manifest: Manifest) -> dict[str, torch.Tensor]:
    env, heldout = batch["env"], batch["heldout"].bool()
    groups = {"all": torch.ones_like(heldout)}
    for i, name in enumerate(manifest.envs):
        groups[f"env:{name}"] = env == i
    groups["objects:train"] = ~heldout
    groups["objects:heldout"] = heldout
    family = heldout_family(manifest)
    if family is not None:
        held = env == manifest.envs.index(family)
        groups["family:train"] = ~held
        groups["family:heldout"] = held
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
        groups = {k: v.cpu() for k, v in _groups(batch, manifest).items()}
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
    result = acc.result()
    result["world"] = world_settings(manifest)
    return result


def world_settings(manifest: Manifest) -> dict:
    """What the dataset's worlds were drawn from (camera range, objects, held-out family).

    Datasets collected before these settings existed used the defaults.
    """
    settings = manifest.raw.get("settings")
    settings = settings if isinstance(settings, dict) else {}
    defaults = {"camera": "default", "objects": "mixed", "library": "classic"}
    world = {k: settings.get(k, v) for k, v in defaults.items()}
    world["heldout_family"] = heldout_family(manifest)
    return world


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


def format_pair_classes(metrics: dict, group: str = "all") -> str:
    """F1 per relation for each pair class and step of one group ('-': no positives, no errors)."""
    relations = metrics["relations"]
    heads = ["pair class", "step", "pairs", "macroF1", *[r[:7] for r in relations]]
    rows = []
    for step, m in metrics["groups"].get(group, {}).items():
        for c in PAIR_CLASSES:
            s = m["pair_classes"][c]
            rows.append(
                [c, step, str(s["pairs"]), _cell(s["macro_f1"])]
                + [_cell(s["f1"][r]) for r in relations]
            )
    return f"F1 by pair class ({group})\n" + _table(heads, rows)


def _table(heads: list[str], rows: list[list[str]]) -> str:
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
    return _table(heads, rows)
