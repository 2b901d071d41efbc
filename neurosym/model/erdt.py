"""eRDTransformer: segment tokens through a transformer, one dynamics transformer per skill.

Read top to bottom: a pre-norm transformer block, the per-skill dynamics
network, then the model, which adds to :class:`~neurosym.model.base.LatentModel`
only how tokens become latents and how latents move under an action.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from neurosym.model.base import LatentModel, attention_keep
from neurosym.model.config import ModelConfig
from neurosym.model.heads import zero_linear


class Block(nn.Module):
    """Pre-norm self-attention + MLP with a key-padding mask (nanoGPT's block, not causal)."""

    def __init__(self, width: int, heads: int, ff_mult: int, dropout: float) -> None:
        super().__init__()
        self.heads = heads
        self.dropout = dropout
        self.ln1 = nn.LayerNorm(width)
        self.qkv = nn.Linear(width, 3 * width)
        self.proj = nn.Linear(width, width)
        self.ln2 = nn.LayerNorm(width)
        self.mlp = nn.Sequential(
            nn.Linear(width, ff_mult * width),
            nn.GELU(),
            nn.Linear(ff_mult * width, width),
            nn.Dropout(dropout),
        )

    def forward(self, x: torch.Tensor, keep: torch.Tensor) -> torch.Tensor:
        b, t, c = x.shape
        q, k, v = self.qkv(self.ln1(x)).view(b, t, 3, self.heads, c // self.heads).unbind(2)
        y = F.scaled_dot_product_attention(
            q.transpose(1, 2),
            k.transpose(1, 2),
            v.transpose(1, 2),
            attn_mask=keep[:, None, None, :],
            dropout_p=self.dropout if self.training else 0.0,
        )
        x = x + self.proj(y.transpose(1, 2).reshape(b, t, c))
        return x + self.mlp(self.ln2(x))


class SkillDynamics(nn.Module):
    """δ_l: the latent tokens plus one action token -> the change of every latent.

    Each token also gets its segment-ID embedding again, so that matching the
    action's target ID to its token does not depend on the encoder having
    kept ID information in the latent.  The output layer starts at zero: an
    untrained dynamics net predicts "nothing moves", a sane prior.
    """

    def __init__(self, config: ModelConfig) -> None:
        super().__init__()
        w = config.width
        self.id_in = nn.Linear(config.id_dim, w, bias=False)
        self.blocks = nn.ModuleList(
            Block(w, config.heads, config.ff_mult, config.dropout)
            for _ in range(config.dynamics_layers)
        )
        self.ln = nn.LayerNorm(w)
        self.delta = zero_linear(w)

    def forward(
        self,
        latent: torch.Tensor,
        mask: torch.Tensor,
        id_vectors: torch.Tensor,
        action: torch.Tensor,
    ) -> torch.Tensor:
        tokens = torch.cat([action[:, None], latent + self.id_in(id_vectors)], dim=1)
        keep = torch.cat([mask.new_ones(mask.shape[0], 1), mask], dim=1)
        for block in self.blocks:
            tokens = block(tokens, keep)
        return self.delta(self.ln(tokens[:, 1:]))


class ERDTransformer(LatentModel):
    """The paper's model: x_i = E(P_i ⊕ Emb(id_i)), x' = x + δ_skill(x, θ')."""

    def __init__(self, config: ModelConfig) -> None:
        super().__init__(config)
        w = config.width
        self.embed = nn.Linear(config.point_width + config.id_dim, w)
        self.encoder = nn.ModuleList(
            Block(w, config.heads, config.ff_mult, config.dropout)
            for _ in range(config.encoder_layers)
        )
        self.ln = nn.LayerNorm(w)
        self.skill_dynamics = nn.ModuleDict({s: SkillDynamics(config) for s in config.skills})

    def _encode(self, tokens: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        x = self.embed(tokens)
        keep = attention_keep(mask)
        for block in self.encoder:
            x = block(x, keep)
        return self.ln(x)

    def _dynamics(
        self,
        skill: str,
        latent: torch.Tensor,
        mask: torch.Tensor,
        id_vectors: torch.Tensor,
        action: torch.Tensor,
    ) -> torch.Tensor:
        return self.skill_dynamics[skill](latent, mask, id_vectors, action)
