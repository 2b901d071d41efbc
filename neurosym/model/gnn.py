"""eRD-GNN: the baseline of the paper, a relational-dynamics graph network over segments.

The point encoder, segment IDs, decoders and action encoders are those of
:class:`~neurosym.model.base.LatentModel`, exactly as in eRDTransformer;
only the encoder and the per-skill dynamics are message passing over the
fully connected graph of existing segments instead of attention.
"""

from __future__ import annotations

import torch
from torch import nn

from neurosym.model.base import LatentModel
from neurosym.model.config import ModelConfig
from neurosym.model.heads import PairMLP, mlp, pair_mask, zero_linear


class MessagePassing(nn.Module):
    """Rounds of edge MLP, mean over incoming edges, residual node update: (B, S, H) -> (B, S, H).

    The message to a from b is ``PairMLP(h)[a, b]``; padding and self-loops
    send nothing, and a node without neighbours receives zeros.
    """

    def __init__(self, width: int, hidden: int, rounds: int) -> None:
        super().__init__()
        self.norms = nn.ModuleList(nn.LayerNorm(width) for _ in range(rounds))
        self.edges = nn.ModuleList(PairMLP(width, hidden, width) for _ in range(rounds))
        self.nodes = nn.ModuleList(mlp((2 * width, hidden, width)) for _ in range(rounds))

    def forward(self, h: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        edges = pair_mask(mask)[..., None].to(h.dtype)
        count = edges.sum(dim=2).clamp(min=1.0)
        for norm, edge, node in zip(self.norms, self.edges, self.nodes, strict=True):
            x = norm(h)
            messages = (edge(x) * edges).sum(dim=2) / count
            h = h + node(torch.cat([x, messages], dim=-1))
        return h


class GraphDynamics(nn.Module):
    """δ_l as a graph net: the action vector is broadcast to every node with its ID embedding.

    As in :class:`~neurosym.model.erdt.SkillDynamics`, the output starts at
    zero so an untrained net predicts that nothing moves.
    """

    def __init__(self, config: ModelConfig) -> None:
        super().__init__()
        w = config.width
        self.inputs = nn.Linear(w + config.id_dim + w, w)
        self.graph = MessagePassing(w, config.decoder_hidden, config.gnn_rounds)
        self.ln = nn.LayerNorm(w)
        self.delta = zero_linear(w)

    def forward(
        self,
        latent: torch.Tensor,
        mask: torch.Tensor,
        id_vectors: torch.Tensor,
        action: torch.Tensor,
    ) -> torch.Tensor:
        broadcast = action[:, None].expand(-1, latent.shape[1], -1)
        h = self.inputs(torch.cat([latent, id_vectors, broadcast], dim=-1))
        return self.delta(self.ln(self.graph(h, mask)))


class ERDGNN(LatentModel):
    """Same interface as :class:`~neurosym.model.erdt.ERDTransformer`, graph nets inside."""

    def __init__(self, config: ModelConfig) -> None:
        super().__init__(config)
        w = config.width
        self.embed = nn.Linear(config.point_width + config.id_dim, w)
        self.encoder = MessagePassing(w, config.decoder_hidden, config.gnn_rounds)
        self.ln = nn.LayerNorm(w)
        self.skill_dynamics = nn.ModuleDict({s: GraphDynamics(config) for s in config.skills})

    def _encode(self, tokens: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        return self.ln(self.encoder(self.embed(tokens), mask))

    def _dynamics(
        self,
        skill: str,
        latent: torch.Tensor,
        mask: torch.Tensor,
        id_vectors: torch.Tensor,
        action: torch.Tensor,
    ) -> torch.Tensor:
        return self.skill_dynamics[skill](latent, mask, id_vectors, action)
