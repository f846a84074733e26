"""The deformer's configuration (moves into pipeline/presets.py beside the other stage configs)."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class DeformLossWeights:
    """Weights of one deformer stage's losses; a weight of 0 switches that loss off (ablations)."""

    mask: float = 2.0
    normal_consistency: float = 0.1
    laplacian: float = 800.0
    shading: float = 0.0
    normal: float = 0.0
    hole: float = 0.0


@dataclass(frozen=True)
class DeformConfig:
    """Garment deformer (paper §3.3; ref: the paper's code, after neural deferred shading)."""

    render_size_px: int = 96
    """Side of the views the losses are computed at (ref: the 1024² Gaussian renders)."""
    coarse_iterations: int = 160
    """Coarse (mask) steps (ref: 3000, one view each)."""
    coarse_views_per_step: int = 4
    """Views per coarse step (ref: 1); more views per step, far fewer steps."""
    coarse_lr: float = 3e-3
    """Adam on vertex offsets in the unit-ball frame (ref: 1e-3 over 3000 steps)."""
    coarse_weights: DeformLossWeights = field(default_factory=DeformLossWeights)
    """ref: mask 2, normal consistency 0.1, Laplacian 800."""
    remesh_at_fraction: float = 0.5
    """Where in the coarse stage the one isotropic remesh happens (ref: part-way)."""
    remesh_edge_factor: float = 0.5
    """Target edge = mean edge x this (ref: mean / 2)."""
    remesh_regulariser_factor: float = 4.0
    """After the remesh, Laplacian and normal consistency x this (ref: x4)."""
    remesh_lr_factor: float = 0.25
    """After the remesh, vertex learning rate x this (ref: x0.25)."""
    fine_iterations: int = 120
    """Fine steps (ref: 1000 on the 24 views)."""
    fine_views_per_step: int = 4
    fine_lr: float = 1e-3
    """Adam on vertex offsets in the fine stage (ref: 1e-3)."""
    fine_weights: DeformLossWeights = field(
        default_factory=lambda: DeformLossWeights(
            mask=2.0, normal_consistency=0.1, laplacian=40.0, shading=1.0, normal=0.8, hole=2.0
        )
    )
    """ref: hole 2, mask 2, normal consistency 0.1, Laplacian 40, normal 0.8, shading 1."""
    shading_pixel_fraction: float = 0.75
    """Share of pixels the shading loss sees per step (ref: 0.75)."""
    normal_facing_eps: float = -0.1
    """Normal loss counts guidance normals with n·d below this (ref: eps -0.1)."""
    shader_hidden: int = 128
    """Neural shader width (ref: 256)."""
    shader_layers: int = 3
    """Neural shader hidden layers (ref: 3)."""
    shader_octaves: int = 4
    """Positional-encoding octaves of the position (ref: encoding scale 4)."""
    shader_lr: float = 1e-3
    """ref: 1e-3."""
    min_angle_deg: float = 15.0
    """Below this smallest triangle angle the fine mesh is remeshed (openings kept) before it is written."""
