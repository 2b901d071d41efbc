"""The training state that ``neurosym train --resume`` continues from, without pickle.

A run killed in epoch k (a time limit, a pre-empted machine, Ctrl-C) should
go on from the end of epoch k-1 exactly as if it had not stopped: the same
weights, optimiser moments, learning-rate schedule, early-stopping counters,
log and random streams.  ``model.safetensors`` holds the *best* epoch's
weights, which is not where training was, so every epoch also writes
``resume.safetensors`` (atomically, one file): the latest weights, the
optimiser's tensors and the RNG states as tensors, and everything else as
JSON in the file's metadata.  Reading it goes through safetensors, so a run
folder from elsewhere cannot execute code.

A resumed run must be the same training (data, architecture, sizes, epochs,
seed, batch size, learning rate, ...): :func:`check_settings` names every
setting that differs.  Only how it runs (threads, time limit, progress) may
change.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, safe_open, save_file
from torch import nn

from neurosym.atomic import atomic_output
from neurosym.errors import NeurosymError

RESUME_FILE = "resume.safetensors"
FORMAT = "neurosym.train-state/1"


@dataclass
class Progress:
    """Where a run stands after its last completed epoch (the JSON half of the state)."""

    settings: dict
    epochs_done: int = 0
    best: float = math.inf
    best_epoch: int = -1
    waited: int = 0
    history: list[dict] = field(default_factory=list)
    seconds: float = 0.0
    finished: bool = False


@dataclass
class Resumed:
    """A loaded training state: its progress, its tensors and the optimiser's and
    schedule's settings (JSON)."""

    progress: Progress
    tensors: dict[str, torch.Tensor]
    param_groups: list[dict]
    scheduler: dict


def save_state(
    run: str | os.PathLike,
    progress: Progress,
    model: nn.Module,
    optimiser: torch.optim.Optimizer,
    scheduler: torch.optim.lr_scheduler.LRScheduler,
    generators: dict[str, torch.Generator],
) -> None:
    """Write the state after an epoch, replacing the previous one in one atomic step."""
    tensors = {f"model/{k}": v.detach().cpu().contiguous() for k, v in model.state_dict().items()}
    optim = optimiser.state_dict()
    for index, per_param in optim["state"].items():
        for name, value in per_param.items():
            tensors[f"optim/{index}/{name}"] = torch.as_tensor(value).detach().cpu().contiguous()
    tensors["rng/torch"] = torch.get_rng_state()
    if torch.cuda.is_available() and torch.cuda.is_initialized():
        tensors["rng/cuda"] = torch.cuda.get_rng_state()
    for name, generator in generators.items():
        tensors[f"rng/{name}"] = generator.get_state()
    meta = {
        "progress": progress.__dict__,
        "param_groups": optim["param_groups"],
        "scheduler": scheduler.state_dict(),  # a plain function's lambda is saved as None
    }
    with atomic_output(Path(run) / RESUME_FILE, suffix=".safetensors") as tmp:
        save_file(tensors, str(tmp), metadata={"format": FORMAT, "state": json.dumps(meta)})


def _fail(path: Path, message: str) -> NeurosymError:
    return NeurosymError(
        f"{path}: {message} --resume continues a run that 'neurosym train' wrote into this "
        "folder; start it without --resume to train from scratch."
    )


def load_state(run: str | os.PathLike) -> Resumed:
    """The training state that the run in folder ``run`` wrote after its last epoch."""
    path = Path(run) / RESUME_FILE
    if not path.is_file():
        raise _fail(path, "there is no training state here (a run writes it after each epoch).")
    try:
        with safe_open(str(path), framework="pt") as handle:
            metadata = handle.metadata() or {}
        tensors = load_file(str(path))
    except (SafetensorError, OSError, ValueError) as exc:
        raise _fail(path, f"not a readable safetensors file ({exc}).") from None
    if metadata.get("format") != FORMAT:
        raise _fail(path, f"format is {metadata.get('format')!r}, expected {FORMAT!r}.")
    try:
        meta = json.loads(metadata["state"])
        return Resumed(Progress(**meta["progress"]), tensors, meta["param_groups"],
                       meta["scheduler"])
    except (KeyError, TypeError, json.JSONDecodeError) as exc:
        raise _fail(path, f"its state record is damaged ({exc!r}).") from None


def check_settings(run: str | os.PathLike, saved: dict, given: dict) -> None:
    """Refuse to resume a different training, naming each setting that differs."""
    differ = [
        f"{key}: the run has {saved.get(key)!r}, this command {given.get(key)!r}"
        for key in sorted(set(saved) | set(given))
        if saved.get(key) != given.get(key)
    ]
    if differ:
        raise _fail(
            Path(run) / RESUME_FILE,
            "it is another training than this command asks for (" + "; ".join(differ) + ").",
        )


def restore(
    resumed: Resumed,
    model: nn.Module,
    optimiser: torch.optim.Optimizer,
    scheduler: torch.optim.lr_scheduler.LRScheduler,
    generators: dict[str, torch.Generator],
) -> None:
    """Put the saved weights, optimiser, schedule and random streams back in place."""
    tensors = resumed.tensors
    device = next(model.parameters()).device
    weights = {k[len("model/"):]: v for k, v in tensors.items() if k.startswith("model/")}
    model.load_state_dict(weights)
    state: dict[int, dict[str, torch.Tensor]] = {}
    for key, value in tensors.items():
        if key.startswith("optim/"):
            _, index, name = key.split("/", 2)
            moved = value if name == "step" else value.to(device)
            state.setdefault(int(index), {})[name] = moved
    optimiser.load_state_dict({"state": state, "param_groups": resumed.param_groups})
    scheduler.load_state_dict(resumed.scheduler)
    torch.set_rng_state(tensors["rng/torch"])
    if "rng/cuda" in tensors and torch.cuda.is_available():
        torch.cuda.set_rng_state(tensors["rng/cuda"])
    for name, generator in generators.items():
        generator.set_state(tensors[f"rng/{name}"])
