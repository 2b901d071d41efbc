"""The parts both architectures share: decoders, the action encoder, the pairwise MLP.

Sharing them is what makes eRDTransformer and eRD-GNN a fair comparison: the
two differ only in how latents are computed and rolled forward.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

#: Logit given to pairs that cannot hold a relation (padding, a segment with itself).
MASKED_LOGIT = -30.0


def mlp(sizes: tuple[int, ...]) -> nn.Sequential:
    """Linear layers with ReLU between them (none after the last); ReLUs work in place
    (safe after a Linear, whose backward needs only its input) to save memory traffic."""
    layers: list[nn.Module] = []
    for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:], strict=True)):
        layers.append(nn.Linear(a, b))
        if i < len(sizes) - 2:
            layers.append(nn.ReLU(inplace=True))
    return nn.Sequential(*layers)


def zero_linear(width: int) -> nn.Linear:
    """A square layer that starts at zero: a residual dynamics step begins as "no change"."""
    layer = nn.Linear(width, width)
    nn.init.zeros_(layer.weight)
    nn.init.zeros_(layer.bias)
    return layer


class PairMLP(nn.Module):
    """An MLP on ``[x_a, x_b, x_a - x_b]`` for every ordered pair (a, b): (B, S, C) -> (B, S, S, O).

    The first layer is linear, and ``[x_a, x_b, x_a - x_b]`` spans the same
    space as ``[x_a, x_b]``, so it splits into a term per segment for a and
    one for b that are broadcast-added: S projections instead of S² keeps the
    relation decoder cheap enough to score thousands of successors a second.
    """

    def __init__(self, in_features: int, hidden: int, out_features: int) -> None:
        super().__init__()
        self.first_a = nn.Linear(in_features, hidden)
        self.first_b = nn.Linear(in_features, hidden, bias=False)
        self.rest = nn.Sequential(
            nn.ReLU(inplace=True),
            nn.Linear(hidden, hidden),
            nn.ReLU(inplace=True),
            nn.Linear(hidden, out_features),
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.rest(self.first_a(x)[:, :, None] + self.first_b(x)[:, None, :])


def pair_mask(mask: torch.Tensor) -> torch.Tensor:
    """(B, S) segment mask -> (B, S, S): both segments exist and they differ."""
    eye = torch.eye(mask.shape[1], dtype=torch.bool, device=mask.device)
    return mask[:, :, None] & mask[:, None, :] & ~eye


@dataclass
class Decoded:
    """Decoder outputs for a batch of latent states.

    ``relations[b, i, j, r]`` is the logit of ``r(i, j)`` in the config's
    relation order; pairs with padding or with itself are ``MASKED_LOGIT``.
    ``centre`` is the predicted box centre in metres, world frame.
    """

    relations: torch.Tensor  # (B, S, S, R)
    movable: torch.Tensor  # (B, S)
    centre: torch.Tensor  # (B, S, 3)


class Decoder(nn.Module):
    """D_r, D_p and D_e of the paper: relations, box centre and movability from latents."""

    def __init__(self, width: int, hidden: int, num_relations: int) -> None:
        super().__init__()
        self.relations = PairMLP(width, hidden, num_relations)
        self.movable = mlp((width, hidden, 1))
        self.centre = mlp((width, hidden, 3))

    def relation_logits(self, latent: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """Only the relation head: what search needs for every candidate."""
        return self.relations(latent).masked_fill(~pair_mask(mask)[..., None], MASKED_LOGIT)

    def forward(self, latent: torch.Tensor, mask: torch.Tensor) -> Decoded:
        return Decoded(
            self.relation_logits(latent, mask),
            self.movable(latent).squeeze(-1),
            self.centre(latent),
        )


class ActionEncoder(nn.Module):
    """E_a: ``Emb(target id) ⊕ MLP(scaled params) [⊕ Emb(support id)]`` -> one (B, W) action vector.

    Parameters are scaled from the skill's bounds to [-1, 1] so one network
    handles metres of placement and centimetres of push alike.  A support of
    -1 ("none") gets a learned vector instead of an ID embedding.
    """

    def __init__(
        self,
        low: tuple[float, ...],
        high: tuple[float, ...],
        has_support: bool,
        id_dim: int,
        width: int,
    ) -> None:
        super().__init__()
        self.register_buffer("low", torch.tensor(low, dtype=torch.float32), persistent=False)
        self.register_buffer("high", torch.tensor(high, dtype=torch.float32), persistent=False)
        self.num_params = len(low)
        self.params = mlp((self.num_params, width // 2, width // 2))
        self.no_support = nn.Parameter(torch.zeros(id_dim)) if has_support else None
        parts = id_dim * (2 if has_support else 1) + width // 2
        self.out = mlp((parts, width, width))

    def forward(
        self,
        target: torch.Tensor,
        support: torch.Tensor,
        support_given: torch.Tensor,
        params: torch.Tensor,
    ) -> torch.Tensor:
        """``target``, ``support`` (B, I): the segments' ID embeddings; params (B, >=D)."""
        scaled = 2.0 * (params[:, : self.num_params] - self.low) / (self.high - self.low) - 1.0
        parts = [target, self.params(scaled)]
        if self.no_support is not None:
            parts.append(torch.where(support_given[:, None], support, self.no_support))
        return self.out(torch.cat(parts, dim=-1))
