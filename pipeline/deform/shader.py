"""Neural shader ``S(x, n, d) -> RGB`` (paper Eq. 3, after Worchel et al. 2022).

The fine stage renders the mesh with this shader and compares against the guidance RGB. Because the shader sees the
normal and the view direction, shading that the guidance shows (folds darkening, highlights) can only be matched by
moving the geometry, which is what makes RGB carry geometric detail.
"""

from __future__ import annotations

import math

import torch
from torch import nn


class PositionalEncoding(nn.Module):
    """Sinusoids of ``x`` at ``octaves`` doubling frequencies: ``[..., 3] -> [..., 3 + 6 * octaves]``."""

    def __init__(self, octaves: int) -> None:
        super().__init__()
        if octaves < 0:
            raise ValueError(f"octaves: expected >= 0, got {octaves}")
        self.register_buffer("freqs", math.pi * 2.0 ** torch.arange(octaves, dtype=torch.float32), persistent=False)

    @property
    def out_dim(self) -> int:
        return 3 + 6 * int(self.freqs.numel())

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        angles = (x[..., None, :] * self.freqs[:, None]).flatten(-2)
        return torch.cat([x, torch.sin(angles), torch.cos(angles)], dim=-1)


class NeuralShader(nn.Module):
    """MLP over (encoded position, normal, view direction) with a sigmoid RGB output.

    Args:
        hidden: width of each hidden layer (reference 256).
        layers: number of hidden ReLU layers (reference 3).
        octaves: positional-encoding octaves of the position (reference encoding scale 4).
    """

    def __init__(self, hidden: int = 256, layers: int = 3, octaves: int = 4) -> None:
        super().__init__()
        self.encoding = PositionalEncoding(octaves)
        dims = [self.encoding.out_dim + 6] + [hidden] * layers
        blocks: list[nn.Module] = []
        for d_in, d_out in zip(dims[:-1], dims[1:]):
            blocks += [nn.Linear(d_in, d_out), nn.ReLU(inplace=True)]
        blocks.append(nn.Linear(dims[-1], 3))
        self.mlp = nn.Sequential(*blocks)

    def forward(self, positions: torch.Tensor, normals: torch.Tensor, view_dirs: torch.Tensor) -> torch.Tensor:
        """RGB ``[N, 3]`` in (0, 1) for ``positions``, unit ``normals`` and unit ``view_dirs``, each ``[N, 3]``.

        Positions are expected in the deformer's normalised frame (garment within the unit ball).
        """
        features = torch.cat([self.encoding(positions), normals, view_dirs], dim=-1)
        return torch.sigmoid(self.mlp(features))
