"""Training: decoder losses on encoded observations and on latents rolled 1..H skills ahead.

The loss of one window (observation t, skills t..t+H-1, observations after
each) has three parts:

* **Decoders on observations.**  Relations and movability as BCE with
  positive weights ``sqrt(negatives / positives)`` from the training set's
  base rates (rare relations such as ``inside`` would otherwise never be
  predicted; the square root keeps probabilities from being inflated far
  beyond calibration, which the planner's soft logic relies on), and box
  centres as MSE in units of ``POSE_UNIT``.
* **Decoders on rolled latents.**  The same losses on ``x̂_{t+k}``, the
  dynamics applied k times to the encoding of observation t, against the
  labels of observation t+k: training on the model's own predictions is what
  keeps errors from compounding over a 3-step plan.
* **Latent consistency.**  MSE between ``x̂_{t+k}`` and the encoding of
  observation t+k, with the target *detached*: gradients of this term move
  the dynamics (and the encoding of t through it), never the target, so the
  encoder cannot make prediction easy by shrinking all latents towards each
  other; the decoder losses keep the latents meaningful.

Multi-GPU: run ``torchrun --nproc_per_node=N -m neurosym.model.train ...``
(see docs/training.md).  With ``WORLD_SIZE`` > 1 the process group is
initialised (NCCL on GPUs, Gloo on CPUs), every rank trains on its
``DistributedSampler`` share of the windows through DistributedDataParallel,
validation sums are all-reduced so every rank takes the same early-stopping
decision, and rank 0 alone writes the run folder.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
import torch.distributed as dist
import torch.nn.functional as F
from torch import nn
from torch.utils.data import DataLoader, DistributedSampler
from tqdm import tqdm

from neurosym.atomic import atomic_output, write_text
from neurosym.errors import NeurosymError
from neurosym.model.base import LatentModel
from neurosym.model.checkpoint import load_model, save_checkpoint
from neurosym.model.config import ModelConfig
from neurosym.model.data import (
    HORIZON,
    Episodes,
    Manifest,
    WindowDataset,
    load_episodes,
    split_episodes,
)
from neurosym.model.evaluate import evaluate_episodes, format_report
from neurosym.model.factory import build_model, parameter_count
from neurosym.model.heads import pair_mask
from neurosym.model.resume import Progress, check_settings, load_state, restore, save_state

#: Pose errors are measured in 5 cm units, so a 5 cm miss weighs like a confident wrong relation.
POSE_UNIT = 0.05
#: Largest positive weight of a rare relation.
MAX_POS_WEIGHT = 30.0
#: Seconds between redraws of curves.png (drawing costs more than a tiny epoch).
CURVE_INTERVAL = 30.0


def masked_mean(values: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    mask = mask.to(values.dtype)
    return (values * mask).sum() / mask.sum().clamp(min=1.0)


class Objective(nn.Module):
    """The training loss of a batch of windows as one ``forward`` (what DDP synchronises)."""

    def __init__(
        self, model: LatentModel, relation_pos_weight: torch.Tensor, movable_pos_weight: float
    ) -> None:
        super().__init__()
        self.model = model
        self.register_buffer("relation_pos_weight", relation_pos_weight.float())
        self.register_buffer("movable_pos_weight", torch.tensor(float(movable_pos_weight)))

    def decoder_terms(
        self,
        latent: torch.Tensor,
        mask: torch.Tensor,
        relations: torch.Tensor,
        movable: torch.Tensor,
        centre: torch.Tensor,
    ) -> dict[str, torch.Tensor]:
        """Losses of (N, S, H) latents against (N, S, S, R), (N, S), (N, S, 3) labels."""
        decoded = self.model.decode(latent, mask)
        rel = F.binary_cross_entropy_with_logits(
            decoded.relations, relations.float(),
            pos_weight=self.relation_pos_weight, reduction="none",
        )
        mov = F.binary_cross_entropy_with_logits(
            decoded.movable, movable.float(), pos_weight=self.movable_pos_weight, reduction="none"
        )
        pose = ((decoded.centre - centre) / POSE_UNIT).pow(2).sum(-1)
        return {
            "relations": masked_mean(rel.mean(-1), pair_mask(mask)),
            "movable": masked_mean(mov, mask),
            "pose": masked_mean(pose, mask),
        }

    def forward(self, batch: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        model = self.model
        present, ids = batch["present"], batch["ids"]
        b, t, s = present.shape
        horizon = t - 1
        z = model.encode(
            batch["local"].flatten(0, 1),
            batch["centroid"].flatten(0, 1),
            present.flatten(0, 1),
            ids.repeat_interleave(t, dim=0),
        ).view(b, t, s, -1)
        movable = batch["movable"]
        observed = self.decoder_terms(
            z.flatten(0, 1),
            present.flatten(0, 1),
            batch["relations"].flatten(0, 1),
            movable.repeat_interleave(t, dim=0),
            batch["centre"].flatten(0, 1),
        )

        x, mask0, steps = z[:, 0], present[:, 0], batch["step_mask"]
        rolled = []
        for k in range(horizon):
            x = model.dynamics_mixed(
                batch["skill"][:, k], x, mask0, batch["target"][:, k], batch["support"][:, k],
                batch["params"][:, k], ids, steps[:, k],
            )
            rolled.append(x)
        rolled_latent = torch.stack(rolled, dim=1)  # (B, H, S, W)
        rolled_mask = mask0[:, None] & steps[:, :, None]
        rollout = self.decoder_terms(
            rolled_latent.flatten(0, 1),
            rolled_mask.flatten(0, 1),
            batch["relations"][:, 1:].flatten(0, 1),
            movable.repeat_interleave(horizon, dim=0),
            batch["centre"][:, 1:].flatten(0, 1),
        )
        consistency = masked_mean(
            (rolled_latent - z[:, 1:].detach()).pow(2).mean(-1), rolled_mask & present[:, 1:]
        )
        parts = {f"obs_{k}": v for k, v in observed.items()}
        parts |= {f"roll_{k}": v for k, v in rollout.items()}
        parts["consistency"] = consistency
        parts["loss"] = sum(parts.values())
        return parts


@dataclass
class Distributed:
    """Where this process sits in a ``torchrun`` job (a single process is rank 0 of 1)."""

    rank: int = 0
    local_rank: int = 0
    world: int = 1
    local_world: int = 1

    @property
    def main(self) -> bool:
        return self.rank == 0


def _init_distributed() -> Distributed:
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world <= 1:
        return Distributed()
    info = Distributed(
        rank=int(os.environ["RANK"]),
        local_rank=int(os.environ.get("LOCAL_RANK", "0")),
        world=world,
        local_world=int(os.environ.get("LOCAL_WORLD_SIZE", str(world))),
    )
    if torch.cuda.is_available():
        torch.cuda.set_device(info.local_rank)
    dist.init_process_group("nccl" if torch.cuda.is_available() else "gloo")
    return info


def positive_weights(episodes: Episodes, indices: np.ndarray) -> tuple[torch.Tensor, float]:
    """sqrt(negatives / positives) per relation and for movability, over the training pairs."""
    present = episodes.present[indices]  # (E, T, S)
    s = present.shape[-1]
    pairs = present[..., :, None] & present[..., None, :] & ~np.eye(s, dtype=bool)
    labels = episodes.relations[indices]
    pos = (labels & pairs[..., None]).sum(axis=(0, 1, 2, 3)).astype(float)
    neg = pairs.sum() - pos
    rel = np.sqrt(neg / np.maximum(pos, 1.0)).clip(max=MAX_POS_WEIGHT)
    mov_pos = float((present & episodes.movable[indices][:, None, :]).sum())
    mov = math.sqrt(max(float(present.sum()) - mov_pos, 0.0) / max(mov_pos, 1.0))
    return torch.tensor(rel, dtype=torch.float32), min(mov, MAX_POS_WEIGHT)


def model_config_for(
    manifest: Manifest,
    episodes: Episodes,
    arch: str,
    overrides: dict | None,
) -> ModelConfig:
    """The dataset's vocabulary plus sizes: bounds from the manifest's ``param_bounds``
    (``{skill: {"low": [...], "high": [...]}}``) where present, else the range of the
    commanded parameters; a skill takes a support where the data ever gives one."""
    bounds = manifest.raw.get("param_bounds") or {}
    low, high, supports = {}, {}, []
    for index, (skill, names) in enumerate(manifest.skills.items()):
        rows = episodes.skill == index
        d = len(names)
        if skill in bounds:
            try:
                low[skill] = tuple(float(v) for v in bounds[skill]["low"])
                high[skill] = tuple(float(v) for v in bounds[skill]["high"])
            except (KeyError, TypeError, ValueError):
                raise NeurosymError(
                    f"{manifest.folder / 'manifest.json'}: param_bounds[{skill!r}] must be "
                    '{"low": [...], "high": [...]} with one number per parameter.'
                ) from None
        elif rows.any():
            values = episodes.params[rows][:, :d]
            lo, hi = values.min(axis=0), values.max(axis=0)
            low[skill] = tuple(float(v) for v in lo)
            high[skill] = tuple(float(v) for v in np.maximum(hi, lo + 1e-3))
        else:
            low[skill], high[skill] = (-1.0,) * d, (1.0,) * d
        if (episodes.support[rows] >= 0).any():
            supports.append(skill)
    settings = {
        "arch": arch,
        "domain": str(manifest.raw.get("domain", "")),
        "relations": manifest.relations,
        "skills": manifest.skills,
        "param_low": low,
        "param_high": high,
        "support_skills": tuple(supports),
        "points_per_segment": manifest.points,
        "max_ids": max(32, manifest.segments),
    }
    settings |= overrides or {}
    return ModelConfig.from_dict(settings)


def _loader(
    dataset: WindowDataset, batch_size: int, shuffle: bool, seed: int, info: Distributed
) -> tuple[DataLoader, DistributedSampler | None]:
    if info.world > 1:
        sampler = DistributedSampler(
            dataset, num_replicas=info.world, rank=info.rank, shuffle=shuffle, seed=seed
        )
        return DataLoader(dataset, batch_size=batch_size, sampler=sampler), sampler
    generator = torch.Generator().manual_seed(seed)
    return DataLoader(dataset, batch_size=batch_size, shuffle=shuffle, generator=generator), None


def _to(batch: dict[str, torch.Tensor], device: torch.device) -> dict[str, torch.Tensor]:
    return {k: v.to(device, non_blocking=True) for k, v in batch.items()}


def _write_log(path: Path, history: list[dict]) -> None:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(history[0]))
    writer.writeheader()
    writer.writerows(history)
    write_text(path, buffer.getvalue())


def _plot_curves(path: Path, history: list[dict]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    epochs = [h["epoch"] for h in history]
    parts = [k[len("val_"):] for k in history[0] if k.startswith("val_") and k != "val_loss"]
    fig, (total, split) = plt.subplots(1, 2, figsize=(11, 4))
    total.plot(epochs, [h["train_loss"] for h in history], label="train")
    total.plot(epochs, [h["val_loss"] for h in history], label="validation")
    total.set(xlabel="epoch", ylabel="loss", title="total loss", yscale="log")
    total.legend()
    for part in parts:
        split.plot(epochs, [max(h[f"val_{part}"], 1e-8) for h in history], label=part)
    split.set(xlabel="epoch", title="validation loss by term", yscale="log")
    split.legend(fontsize=7)
    fig.tight_layout()
    with atomic_output(path, suffix=".png") as tmp:
        fig.savefig(tmp, format="png", dpi=100)
    plt.close(fig)


def _run_epoch(
    objective: nn.Module,
    loader: DataLoader,
    device: torch.device,
    info: Distributed,
    optimiser: torch.optim.Optimizer | None = None,
    scheduler: torch.optim.lr_scheduler.LRScheduler | None = None,
    grad_clip: float = 1.0,
    description: str = "",
    progress: bool = True,
) -> dict[str, float]:
    """Mean of every loss term over the epoch's windows, summed over all ranks."""
    training = optimiser is not None
    objective.train(training)
    sums: dict[str, torch.Tensor] = {}
    count = torch.zeros((), dtype=torch.float64, device=device)
    bar = tqdm(loader, desc=description, leave=False, disable=not (progress and info.main))
    with torch.set_grad_enabled(training):
        for batch in bar:
            batch = _to(batch, device)
            parts = objective(batch)
            if training:
                optimiser.zero_grad(set_to_none=True)
                parts["loss"].backward()
                nn.utils.clip_grad_norm_(objective.parameters(), grad_clip)
                optimiser.step()
                scheduler.step()
            n = batch["ids"].shape[0]
            for key, value in parts.items():
                sums[key] = sums.get(key, 0.0) + value.detach().double() * n
            count += n
            bar.set_postfix(loss=f"{parts['loss'].item():.3f}")
    keys = sorted(sums)
    totals = torch.stack([sums[k] for k in keys] + [count])
    if info.world > 1:
        dist.all_reduce(totals)
    windows = max(float(totals[-1]), 1.0)
    return {k: float(v) / windows for k, v in zip(keys, totals[:-1], strict=True)}


def train(
    data_dir: str | os.PathLike,
    arch: str = "erdt",
    out_dir: str | os.PathLike = "runs/erdt",
    epochs: int = 30,
    seed: int = 0,
    *,
    batch_size: int = 32,
    lr: float = 1e-3,
    weight_decay: float = 1e-4,
    patience: int = 5,
    val_fraction: float = 0.0,
    grad_clip: float = 1.0,
    horizon: int = HORIZON,
    model_overrides: dict | None = None,
    device: str | None = None,
    threads: int | None = None,
    progress: bool = True,
    time_limit: float | None = None,
    resume: bool = False,
) -> dict:
    """Train a model on a transition dataset; write ``out_dir`` and return its metrics.

    ``out_dir`` receives the best checkpoint (``model.safetensors`` +
    ``config.json``), ``log.csv`` (one row per epoch), ``curves.png`` and
    ``metrics.json`` (the returned dict: best epoch, losses, evaluation on
    the validation episodes).  Validation is every held-out-object episode
    plus ``val_fraction`` of the others; with neither, 10 % of the episodes
    are held back, since early stopping needs something to stop on.

    ``threads`` defaults to every core (shared among the ranks on one
    machine); on a machine busy with other work, fewer threads are much
    faster, since PyTorch's CPU threads spin while they wait for each other.
    ``time_limit`` (seconds) ends training before an epoch that would run
    past it, so a training budget holds like every other budget.
    ``resume`` continues the run in ``out_dir`` from the end of its last
    completed epoch (``resume.safetensors``, :mod:`neurosym.model.resume`),
    exactly as if it had not stopped; the settings must be the run's.
    Ranks other than 0 return an empty dict.
    """
    if epochs < 1:
        raise NeurosymError(f"epochs is {epochs}; training needs at least one epoch.")
    info = _init_distributed()
    torch.set_num_threads(threads or max(1, (os.cpu_count() or 1) // info.local_world))
    torch.manual_seed(seed)
    run = Path(out_dir)
    settings = {
        "data": str(Path(data_dir).resolve()), "arch": arch, "epochs": epochs, "seed": seed,
        "batch_size": batch_size, "lr": lr, "weight_decay": weight_decay, "patience": patience,
        "val_fraction": val_fraction, "grad_clip": grad_clip, "horizon": horizon,
        "model_overrides": model_overrides or {}, "world_size": info.world,
    }
    resumed = load_state(run) if resume else None
    if resumed is not None:
        check_settings(run, resumed.progress.settings, settings)
        if resumed.progress.finished:
            raise NeurosymError(
                f"{run}: this run already finished ({resumed.progress.epochs_done} epochs, best "
                f"epoch {resumed.progress.best_epoch}); there is nothing to resume."
            )
    if device is None:
        device = f"cuda:{info.local_rank}" if torch.cuda.is_available() else "cpu"
    dev = torch.device(device)

    manifest, episodes = load_episodes(data_dir)
    train_idx, val_idx = split_episodes(episodes, val_fraction, seed)
    if len(val_idx) == 0:
        train_idx, val_idx = split_episodes(episodes, 0.1, seed)
    if len(train_idx) == 0 or len(val_idx) == 0:
        raise NeurosymError(
            f"{manifest.folder}: {len(episodes)} episode(s) cannot be split into training and "
            "validation episodes; collect more episodes."
        )
    config = model_config_for(manifest, episodes, arch, model_overrides)
    model = build_model(config).to(dev)
    rel_weight, mov_weight = positive_weights(episodes, train_idx)
    objective = Objective(model, rel_weight, mov_weight).to(dev)
    wrapped: nn.Module = objective
    if info.world > 1:
        ids = [info.local_rank] if dev.type == "cuda" else None
        # Batches without some skill leave that skill's network unused.
        wrapped = nn.parallel.DistributedDataParallel(
            objective, device_ids=ids, find_unused_parameters=True
        )

    train_set = WindowDataset(episodes, train_idx, horizon, config.max_ids, True, seed)
    val_set = WindowDataset(episodes, val_idx, horizon, config.max_ids, False, seed)
    train_loader, train_sampler = _loader(train_set, batch_size, True, seed, info)
    val_loader, _ = _loader(val_set, batch_size, False, seed, info)

    optimiser = torch.optim.AdamW(model.parameters(), lr=lr, weight_decay=weight_decay)
    total_steps = max(1, epochs * len(train_loader))
    warmup = min(100, total_steps // 10 + 1)

    def schedule(step: int) -> float:
        if step < warmup:
            return (step + 1) / warmup
        done = min(1.0, (step - warmup) / max(1, total_steps - warmup))
        return 0.05 + 0.95 * 0.5 * (1.0 + math.cos(math.pi * done))

    scheduler = torch.optim.lr_scheduler.LambdaLR(optimiser, schedule)
    # What made the data, not where it lay: a shipped config names no folder of the
    # machine that trained it, and the same collection settings collect the same bytes.
    training_record = {
        "data": Path(data_dir).resolve().name,
        "collection": manifest.raw.get("settings"),
        "episodes_train": len(train_idx),
        "episodes_val": len(val_idx),
        "windows_train": len(train_set),
        "seed": seed,
        "horizon": horizon,
        "relation_pos_weight": [round(float(w), 4) for w in rel_weight],
    }

    generators = {"train_loader": train_loader.generator, "val_loader": val_loader.generator}
    generators = {k: g for k, g in generators.items() if g is not None}
    progress_state = Progress(settings)
    if resumed is not None:
        restore(resumed, model, optimiser, scheduler, generators)
        progress_state = resumed.progress
    history = progress_state.history
    best, best_epoch, waited = progress_state.best, progress_state.best_epoch, progress_state.waited
    stopped_early = False
    start, last_plot = time.perf_counter(), -math.inf
    for epoch in range(progress_state.epochs_done, epochs):
        done_here = epoch - progress_state.epochs_done
        if time_limit is not None and done_here:
            per_epoch = (time.perf_counter() - start) / done_here
            if time.perf_counter() - start + per_epoch > time_limit:
                stopped_early = True  # the next epoch would overrun the wall-clock budget
                break
        train_set.set_epoch(epoch)
        if train_sampler is not None:
            train_sampler.set_epoch(epoch)
        tic = time.perf_counter()
        train_parts = _run_epoch(
            wrapped, train_loader, dev, info, optimiser, scheduler, grad_clip,
            f"epoch {epoch + 1}/{epochs}", progress,
        )
        val_parts = _run_epoch(objective, val_loader, dev, info, progress=False)
        if not math.isfinite(train_parts["loss"] + val_parts["loss"]):
            raise NeurosymError(
                f"Training diverged in epoch {epoch + 1} (train loss {train_parts['loss']}, "
                f"validation loss {val_parts['loss']}); lower the learning rate (lr={lr})."
            )
        row = {"epoch": epoch + 1, "lr": optimiser.param_groups[0]["lr"],
               "seconds": round(time.perf_counter() - tic, 2)}
        row |= {f"train_{k}": v for k, v in train_parts.items()}
        row |= {f"val_{k}": v for k, v in val_parts.items()}
        history.append(row)
        improved = val_parts["loss"] < best
        if improved:
            best, best_epoch, waited = val_parts["loss"], epoch + 1, 0
        else:
            waited += 1
        if info.main:
            if improved:
                save_checkpoint(model, run, training_record | {"best_epoch": best_epoch,
                                                               "best_val_loss": best})
            _write_log(run / "log.csv", history)
            if time.perf_counter() - last_plot >= CURVE_INTERVAL:
                _plot_curves(run / "curves.png", history)
                last_plot = time.perf_counter()
            if progress:
                tqdm.write(f"epoch {epoch + 1}: train {train_parts['loss']:.4f}  "
                           f"val {val_parts['loss']:.4f}" + ("  *" if improved else ""))
        finished = waited >= patience or epoch + 1 == epochs
        if info.main:
            save_state(
                run,
                Progress(settings, epoch + 1, best, best_epoch, waited, history,
                         progress_state.seconds + time.perf_counter() - start, finished),
                model, optimiser, scheduler, generators,
            )
        if waited >= patience:
            stopped_early = True
            break

    metrics: dict = {}
    if info.main:
        _plot_curves(run / "curves.png", history)
        best_model = load_model(run, device=dev)
        evaluation = evaluate_episodes(best_model, manifest, episodes, val_idx, device=dev)
        metrics = {
            "arch": arch,
            "parameters": parameter_count(model),
            "best_epoch": best_epoch,
            "best_val_loss": best,
            "epochs_run": len(history),
            "stopped_early": stopped_early,
            "seconds": round(progress_state.seconds + time.perf_counter() - start, 1),
            "final": history[-1],
            "evaluation": evaluation,
        }
        write_text(run / "metrics.json", json.dumps(metrics, indent=2) + "\n")
        if progress:
            tqdm.write(format_report(evaluation))
    if info.world > 1:
        dist.barrier()
        dist.destroy_process_group()
    return metrics


def main(argv: list[str] | None = None) -> None:
    """``python -m neurosym.model.train ...``, the entry point ``torchrun`` needs.

    It takes exactly ``neurosym train``'s flags, so the documented command and
    the multi-process one cannot drift apart.
    """
    from neurosym.cli import main as cli_main

    raise SystemExit(cli_main(["train", *(sys.argv[1:] if argv is None else argv)]))


if __name__ == "__main__":
    main()
