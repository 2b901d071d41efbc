"""Per-segment point encoder: a two-level PointNet++ set abstraction plus box geometry.

Each segment arrives as ~128 points centred on their centroid (the
encoder input), so the set abstraction sees shape only; where the segment is
comes in separately through the centroid and the extent of its points.  Both
matter to relations: shape says what a segment is (shelf layer, box, can),
position and size say how it relates to the others.

The layers are sized for a 2-core CPU, where this encoder is the main cost of
training: centres are picked by a strided selection (the points come
farthest-point sampled, so every k-th point is already spread over the
segment) and the first layer of each grouped MLP is evaluated per point, not
per grouped point.
"""

from __future__ import annotations

import torch
from torch import nn

#: Local coordinates are scaled to decimetres so a typical object spans about ±1.
LOCAL_SCALE = 10.0


class SetAbstraction(nn.Module):
    """One PointNet++ level: ``centres`` centres, their ``k`` nearest points, shared MLP, max-pool.

    The first MLP layer on ``[p_j - c, f_j]`` equals ``W p_j + V f_j - W c``,
    so it is applied to the P points once and gathered, which is k times
    cheaper than applying it to every (centre, neighbour) pair.  The centre
    term gets its own weights (a Linear on ``[p_j, f_j, c]``, which contains
    the relative form) so that both stay plain layers.
    """

    def __init__(self, centres: int, k: int, in_features: int, widths: tuple[int, ...]) -> None:
        super().__init__()
        self.centres = centres
        self.k = k
        self.point_layer = nn.Linear(3 + in_features, widths[0])
        self.centre_layer = nn.Linear(3, widths[0], bias=False)
        layers: list[nn.Module] = []
        for a, b in zip(widths[:-1], widths[1:], strict=True):
            layers += [nn.ReLU(), nn.Linear(a, b)]
        self.rest = nn.Sequential(*layers)

    def forward(
        self, xyz: torch.Tensor, features: torch.Tensor | None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """(N, P, 3) points and (N, P, C) features -> (N, M, 3) centres and (N, M, C') features."""
        n, p, _ = xyz.shape
        stride = max(1, p // self.centres)
        centres = xyz[:, ::stride][:, : self.centres]
        with torch.no_grad():
            neighbours = torch.cdist(centres, xyz).topk(min(self.k, p), largest=False).indices
        inputs = xyz if features is None else torch.cat([xyz, features], dim=-1)
        per_point = self.point_layer(inputs)  # (N, P, W)
        rows = torch.arange(n, device=xyz.device)[:, None, None]
        grouped = per_point[rows, neighbours] - self.centre_layer(centres)[:, :, None]
        return centres, self.rest(grouped).amax(dim=2)


class PointEncoder(nn.Module):
    """Centred points (N, P, 3) and centroids (N, 3) -> one feature vector per segment (N, F)."""

    def __init__(self, points: int, width: int, out_features: int) -> None:
        super().__init__()
        half = width // 2
        self.level1 = SetAbstraction(min(32, points // 4), 8, 0, (half // 2, half))
        self.level2 = SetAbstraction(8, 8, half, (width, width))
        self.group_all = nn.Sequential(
            nn.Linear(3 + width, width), nn.ReLU(), nn.Linear(width, width)
        )
        self.geometry = nn.Sequential(nn.Linear(6, half), nn.ReLU(), nn.Linear(half, half))
        self.out = nn.Sequential(nn.Linear(width + half, out_features), nn.LayerNorm(out_features))

    def forward(self, local: torch.Tensor, centroid: torch.Tensor) -> torch.Tensor:
        extent = local.amax(dim=1) - local.amin(dim=1)
        xyz = local * LOCAL_SCALE
        xyz1, f1 = self.level1(xyz, None)
        xyz2, f2 = self.level2(xyz1, torch.relu(f1))
        shape = self.group_all(torch.cat([xyz2, torch.relu(f2)], dim=-1)).amax(dim=1)
        where = self.geometry(torch.cat([centroid, extent * LOCAL_SCALE], dim=-1))
        return self.out(torch.cat([torch.relu(shape), where], dim=-1))
