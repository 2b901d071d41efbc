"""What every latent model has: point encoder, segment IDs, decoders, action encoders.

A subclass supplies only the two learned maps that distinguish the
architectures, ``_encode`` (segment tokens -> latents) and ``_dynamics``
(latents and an action -> latent change); the method signatures the trainer,
evaluator and planner use are defined once, here.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import torch
from torch import nn

from neurosym.model.config import ModelConfig
from neurosym.model.heads import ActionEncoder, Decoded, Decoder
from neurosym.model.pointnet import PointEncoder


def default_ids(batch: int, segments: int, device: torch.device) -> torch.Tensor:
    """Inference IDs 0..S-1: training draws them at random so any fixed choice works."""
    return torch.arange(segments, device=device).expand(batch, segments)


def attention_keep(mask: torch.Tensor) -> torch.Tensor:
    """Key mask for attention that never leaves a query with nothing to attend to.

    A sample with no valid segment at all (a fully padded observation) would
    otherwise give NaN; its outputs are masked away anyway.
    """
    return mask | ~mask.any(dim=1, keepdim=True)


class LatentModel(nn.Module, ABC):
    """Encoder, decoders and per-skill dynamics over one latent token per segment.

    Shapes: B samples, S segments (padded), P points per segment, H = width.
    ``mask`` (B, S) marks the segments that exist; ``ids`` (B, S) are their
    segment IDs in ``range(max_ids)`` (default 0..S-1); ``target`` and
    ``support`` are segment *indices* (support -1 = none) mapped to IDs here.
    """

    def __init__(self, config: ModelConfig) -> None:
        super().__init__()
        self.config = config
        self.point_encoder = PointEncoder(
            config.points_per_segment, config.point_width, config.point_width
        )
        self.segment_ids = nn.Embedding(config.max_ids, config.id_dim)
        self.decoder = Decoder(config.width, config.decoder_hidden, len(config.relations))
        self.actions = nn.ModuleDict(
            {
                skill: ActionEncoder(
                    config.param_low[skill],
                    config.param_high[skill],
                    skill in config.support_skills,
                    config.id_dim,
                    config.width,
                )
                for skill in config.skills
            }
        )

    @abstractmethod
    def _encode(self, tokens: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """(B, S, F + I) segment tokens -> (B, S, H) latents."""

    @abstractmethod
    def _dynamics(
        self,
        skill: str,
        latent: torch.Tensor,
        mask: torch.Tensor,
        id_vectors: torch.Tensor,
        action: torch.Tensor,
    ) -> torch.Tensor:
        """The change of every latent (B, S, H) under the encoded action (B, H)."""

    def point_features(
        self, points: torch.Tensor, centroid: torch.Tensor, mask: torch.Tensor
    ) -> torch.Tensor:
        """(B, S, P, 3) centred points, (B, S, 3) centroids -> (B, S, F) features P_i.

        Only existing segments go through the point encoder: datasets pad to the
        largest scene, and padding would otherwise cost as much as real segments.
        """
        b, s = mask.shape
        out = points.new_zeros(b, s, self.config.point_width)
        return out.index_put((mask,), self.point_encoder(points[mask], centroid[mask]))

    def encode_features(
        self, features: torch.Tensor, mask: torch.Tensor, ids: torch.Tensor | None = None
    ) -> torch.Tensor:
        """Point features P_i -> latents x_i (B, S, H), zero at padding."""
        if ids is None:
            ids = default_ids(*mask.shape, mask.device)
        tokens = torch.cat([features, self.segment_ids(ids)], dim=-1)
        return self._encode(tokens, mask) * mask[..., None]

    def encode(
        self,
        points: torch.Tensor,
        centroid: torch.Tensor,
        mask: torch.Tensor,
        ids: torch.Tensor | None = None,
    ) -> torch.Tensor:
        return self.encode_features(self.point_features(points, centroid, mask), mask, ids)

    def decode(self, latent: torch.Tensor, mask: torch.Tensor) -> Decoded:
        return self.decoder(latent, mask)

    def dynamics(
        self,
        skill: str,
        latent: torch.Tensor,
        mask: torch.Tensor,
        target: torch.Tensor,
        support: torch.Tensor,
        params: torch.Tensor,
        ids: torch.Tensor | None = None,
    ) -> torch.Tensor:
        """Next latents ``x + f_skill(x, a)`` for one skill; params (B, >=D) in world units."""
        if skill not in self.actions:
            known = ", ".join(self.actions)
            raise ValueError(f"unknown skill {skill!r}; this model has dynamics for {known}")
        b, s = mask.shape
        if ids is None:
            ids = default_ids(b, s, mask.device)
        id_vectors = self.segment_ids(ids)
        rows = torch.arange(b, device=mask.device)
        action = self.actions[skill](
            id_vectors[rows, target],
            id_vectors[rows, support.clamp(min=0)],
            support >= 0,
            params,
        )
        delta = self._dynamics(skill, latent, mask, id_vectors, action)
        return latent + delta * mask[..., None]

    def dynamics_mixed(
        self,
        skill: torch.Tensor,
        latent: torch.Tensor,
        mask: torch.Tensor,
        target: torch.Tensor,
        support: torch.Tensor,
        params: torch.Tensor,
        ids: torch.Tensor | None = None,
        active: torch.Tensor | None = None,
    ) -> torch.Tensor:
        """One step where sample b applies skill ``config.skills[skill[b]]``; inactive ones stay.

        Recorded episodes mix skills within a batch; each skill's network runs
        once on its own rows.
        """
        if ids is None:
            ids = default_ids(*mask.shape, mask.device)
        out = latent
        for index, name in enumerate(self.config.skills):
            chosen = skill == index
            if active is not None:
                chosen &= active
            rows = torch.nonzero(chosen).squeeze(1)
            if rows.numel():
                moved = self.dynamics(
                    name, latent[rows], mask[rows], target[rows], support[rows], params[rows],
                    ids[rows],
                )
                out = out.index_copy(0, rows, moved)
        return out
