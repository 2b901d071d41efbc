"""The planner's view of a model: encode a scene once, then score many successors per call.

Search expands a node into K candidate actions; all of them go through the
skill's dynamics and the relation decoder as one batch under
``torch.inference_mode``, with no Python loop over candidates.  The point
encoder, by far the most expensive part, runs once per observation: its
per-segment features are kept on the state (the object memory re-encodes
only what it moved).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from neurosym.errors import NeurosymError
from neurosym.model.base import LatentModel
from neurosym.model.data import ModelInput, scene_input
from neurosym.scene import Scene

Indices = torch.Tensor | np.ndarray | list[int]


@dataclass
class LatentState:
    """One encoded observation and the batched successor/decoder calls on it.

    ``latent`` (S, H) is the root latent state, ``features`` (S, F) the cached
    point features, ``mask`` (S,) the segments that exist.  Methods take
    batches of latents (B, S, H) descending from this state, so that the
    mask (and the scene size) is shared by all of them.
    """

    model: LatentModel
    latent: torch.Tensor
    features: torch.Tensor
    mask: torch.Tensor
    names: tuple[str, ...] = ()

    @property
    def root(self) -> torch.Tensor:
        """The state as a batch of one, (1, S, H)."""
        return self.latent[None]

    def _mask(self, batch: int) -> torch.Tensor:
        return self.mask.expand(batch, -1)

    def _long(self, values: Indices, batch: int, name: str) -> torch.Tensor:
        out = torch.as_tensor(values, dtype=torch.long, device=self.latent.device).reshape(-1)
        if out.shape[0] != batch:
            raise ValueError(f"{name} has {out.shape[0]} entries for a batch of {batch} latents")
        return out

    @torch.inference_mode()
    def successors(
        self,
        skill: str,
        latents: torch.Tensor,
        targets: Indices,
        supports: Indices,
        params: torch.Tensor | np.ndarray,
    ) -> torch.Tensor:
        """Latents after ``skill`` with per-row target/support indices and params (B, D)."""
        b = latents.shape[0]
        params = torch.as_tensor(params, dtype=torch.float32, device=self.latent.device)
        return self.model.dynamics(
            skill,
            latents,
            self._mask(b),
            self._long(targets, b, "targets"),
            self._long(supports, b, "supports"),
            params.reshape(b, -1),
        )

    @torch.inference_mode()
    def relation_probs(self, latents: torch.Tensor) -> torch.Tensor:
        """(B, S, S, R) probabilities ``[b, i, j, r] = P(r(i, j))``, ~0 for padding and i = j."""
        return torch.sigmoid(self.model.decoder.relation_logits(latents, self._mask(len(latents))))

    @torch.inference_mode()
    def movable_probs(self, latents: torch.Tensor) -> torch.Tensor:
        """(B, S) probability that each segment is a movable object."""
        return torch.sigmoid(self.model.decoder.movable(latents).squeeze(-1))

    @torch.inference_mode()
    def centres(self, latents: torch.Tensor) -> torch.Tensor:
        """(B, S, 3) predicted box centres (metres, world frame)."""
        return self.model.decoder.centre(latents)

    @torch.inference_mode()
    def pose_change(self, latents: torch.Tensor) -> torch.Tensor:
        """(B, S, 3) predicted centre change from this state: what the object memory applies."""
        return self.centres(latents) - self.centres(self.root)


@torch.inference_mode()
def encode_input(model: LatentModel, data: ModelInput, names: tuple[str, ...] = ()) -> LatentState:
    """Encode one observation given as arrays (e.g. assembled by the object memory)."""
    segments = data.mask.shape[1]
    if segments > model.config.max_ids:
        raise NeurosymError(
            f"The scene has {segments} segments but the model knows only "
            f"{model.config.max_ids} segment IDs (max_ids in its config.json)."
        )
    model.eval()
    device = next(model.parameters()).device
    local, centroid, mask = (t.to(device) for t in (data.local, data.centroid, data.mask))
    features = model.point_features(local, centroid, mask)
    latent = model.encode_features(features, mask)
    return LatentState(model, latent[0], features[0], mask[0], names)


def encode_scene(model: LatentModel, scene: Scene, seed: int = 0) -> LatentState:
    """Sample, centre and encode every segment of a scene (segments without points are absent)."""
    if scene.num_segments > model.config.max_ids:
        raise NeurosymError(
            f"{scene.path or 'the scene'}: has {scene.num_segments} segments but the model "
            f"knows only {model.config.max_ids} segment IDs (max_ids in its config.json); "
            "merge or drop segments, or train a model with a larger max_ids."
        )
    data = scene_input(scene, model.config.points_per_segment, seed)
    return encode_input(model, data, scene.names)
