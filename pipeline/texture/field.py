"""The neural texture field (NeTF, paper §3.4): surface point -> base colour, a hash grid under a small MLP."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from pipeline.presets import TextureConfig
from pipeline.texture.hashgrid import GridLayout, TcnnHashGrid, grid_layout, hash_encode, init_table


def layout_for(config: TextureConfig) -> GridLayout:
    return grid_layout(config.levels, config.features_per_level, config.log2_table, config.base_res, config.max_res)


class TextureField(torch.nn.Module):
    """Colour in [0, 1] at world points, inside the cube ``[lo, lo + size]`` the field was built for.

    On CPU the encoding is the numba hash grid (``table [L, T, F]`` is a parameter); with ``device="cuda"``
    it is tiny-cuda-nn's grid with the same layout.
    """

    def __init__(self, config: TextureConfig, bounds_lo_m: np.ndarray, bounds_size_m: float, seed: int = 0,
                 device: str = "cpu") -> None:
        super().__init__()
        self.layout = layout_for(config)
        gen = torch.Generator().manual_seed(int(seed))
        self.register_buffer("lo_m", torch.as_tensor(np.asarray(bounds_lo_m, dtype=np.float32)))
        self.register_buffer("size_m", torch.tensor(float(bounds_size_m), dtype=torch.float32))
        self.tcnn = TcnnHashGrid(self.layout).to(device) if device == "cuda" else None
        self.table = None if self.tcnn is not None else torch.nn.Parameter(init_table(self.layout, gen))
        layers: list[torch.nn.Module] = []
        width_in = self.layout.out_dim
        for _ in range(config.mlp_layers):
            layers += [torch.nn.Linear(width_in, config.mlp_hidden), torch.nn.ReLU()]
            width_in = config.mlp_hidden
        layers.append(torch.nn.Linear(width_in, 3))
        self.mlp = torch.nn.Sequential(*layers).to(device)

    @classmethod
    def around(cls, vertices_m: np.ndarray, config: TextureConfig, seed: int = 0, margin: float = 0.02,
               device: str = "cpu") -> "TextureField":
        """A field whose unit cube holds ``vertices_m [V, 3]`` with a relative ``margin`` on every side."""
        lo, hi = vertices_m.min(0), vertices_m.max(0)
        size = float((hi - lo).max()) * (1.0 + 2.0 * margin) + 1e-6
        centre = 0.5 * (lo + hi)
        return cls(config, centre - 0.5 * size, size, seed, device)

    def hash_parameters(self) -> list[torch.nn.Parameter]:
        return list(self.tcnn.parameters()) if self.tcnn is not None else [self.table]

    def unit_points(self, points_m: torch.Tensor) -> torch.Tensor:
        """``[N, 3]`` world points -> the field's unit cube (clamped)."""
        return ((points_m - self.lo_m) / self.size_m).clamp(0.0, 1.0)

    def forward(self, points_m: torch.Tensor) -> torch.Tensor:
        """``[N, 3]`` world points (metres) -> ``[N, 3]`` linear-in-[0, 1] RGB (the renders' colour space)."""
        unit = self.unit_points(points_m.float())
        features = self.tcnn(unit) if self.tcnn is not None else hash_encode(unit, self.table, self.layout)
        return torch.sigmoid(self.mlp(features))

    @torch.no_grad()
    def colours(self, points_m: np.ndarray, chunk: int = 262144) -> np.ndarray:
        """``[N, 3]`` float32 colours at ``points_m [N, 3]``, evaluated in chunks without gradients."""
        out = np.empty((len(points_m), 3), dtype=np.float32)
        for start in range(0, len(points_m), chunk):
            part = torch.from_numpy(np.ascontiguousarray(points_m[start:start + chunk], dtype=np.float32))
            out[start:start + chunk] = self(part.to(self.lo_m.device)).cpu().numpy()
        return out


def save_field(field: TextureField, path: Path) -> None:
    """The NeTF weights (table stored float16: the field is baked already, they are kept for refinement)."""
    state = {k: (v.half() if k == "table" else v) for k, v in field.state_dict().items()}
    torch.save(state, path)


def load_field(path: Path, config: TextureConfig) -> TextureField:
    """A CPU field from ``save_field``'s file (``config`` must give the layout it was saved with)."""
    state = torch.load(path, map_location="cpu", weights_only=True)
    field = TextureField(config, state["lo_m"].numpy(), float(state["size_m"]))
    field.load_state_dict({k: (v.float() if k == "table" else v) for k, v in state.items()})
    return field
