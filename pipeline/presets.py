"""Named quality presets: every number the paper or its reference code fixes lives here.

Each field's comment gives the paper / reference value beside ours (``ref:``), so a reader can see where we
deviate for 2 CPU cores and why. Presets are frozen: they travel in job payloads and must not change under a job.
Variants are made with ``dataclasses.replace``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from pipeline.errors import InvalidInput


@dataclass(frozen=True)
class TemplateConfig:
    """The sewn template (paper §3.1, there a UDF latent-diffusion model; here a sewing pattern sewn on the cloth
    engine, ``pipeline.template.sewn``)."""

    vertex_budget: int = 3000
    """Most vertices the sewn garment may have (about 3k draft, 10k standard, 25k high); the panels are meshed to it."""
    min_angle_deg: float = 20.0
    """Smallest corner angle every template triangle must keep (simulation-ready)."""


@dataclass(frozen=True)
class ExportConfig:
    preview_size_px: int = 512
    """Side of the square preview.png."""


@dataclass(frozen=True)
class SDSConfig:
    """Score distillation for the Gaussians (paper §3.2, reference: GaussianDreamer fork on threestudio)."""

    guidance_scale: float = 100.0
    """Classifier-free guidance scale (ref: 100)."""
    t_range: tuple[float, float] = (0.02, 0.98)
    """Diffusion time range, as fractions of the training timesteps, early in training (ref: 0.02-0.98)."""
    t_range_late: tuple[float, float] = (0.02, 0.55)
    """The narrowed range used after ``narrow_at_fraction`` of the steps (ref: 0.02-0.55)."""
    narrow_at_fraction: float = 500 / 1200
    """When the range narrows (ref: after step 500 of 1200)."""
    prompt_prefix: str = "A DSLR photo of "
    """Prompt wrapper in front of the user's prompt (ref: the same words)."""
    prompt_suffix: str = ", a single garment shown whole, sharp clean outline, plain white background"
    """Suffix asking for a clear garment edge (ref: a suffix with the same aim, other words)."""
    negative_prompt: str = ""
    """Unconditional branch of classifier-free guidance (ref: empty)."""
    model_size_px: int | None = None
    """Side the renders are resized to before the VAE; None = the model's native size (ref: 512 for SD 2.1 base)."""


@dataclass(frozen=True)
class SplatsConfig:
    """3D Gaussian generation around the template (paper §3.2; ref: a GaussianDreamer fork, 3DGS schedule)."""

    iterations: int = 160
    """Optimisation steps (ref: 1200 at batch 4 on a GPU)."""
    init_points: int = 36000
    """Gaussians sampled on the template at the start (ref: 50,000 plus points within 0.01 of the surface). The
    guide's colours make these a good start, so the budget goes in here rather than into densification: polka
    dots 24.9 dB at 12,000 (grown to 20,000), 28.6 dB at 36,000 (grown to 42,000)."""
    init_jitter_m: float = 0.0005
    """Standard deviation of the offset along the normal at initialisation (ref: within 0.01 of a unit-size scene;
    ours was 0.002: on a flat-coloured surface the depth scatter only adds speckle)."""
    init_colour_footprint: float = 0.25
    """Surface footprint of each Gaussian's initial colour, in sample spacings (ours was 1: averaging over the whole
    footprint blurs print edges before the Gaussian's own width blurs them again; ref: random colours)."""
    init_edge_aspect: float = 2.5
    """Largest across/along aspect of the initial discs on a colour edge (1: round discs; ref: round). Narrow across
    an edge, a disc shifts that edge less with the view (``pipeline.splats.init_shape``)."""
    views_per_step: int = 1
    """Views rendered per step (ref: batch 4)."""
    train_view_pool: int = 48
    """Distinct training cameras drawn at the start (the embedded guide renders each target once). Ours was 24: at
    one view per step each camera was seen ~7 times and the Gaussians fitted those views better than new ones (the
    striped tee's textured mesh, scored on Gaussian renders between the training views, 25.41 -> 25.76 dB at 48)."""
    train_elevation_deg: tuple[float, float] = (-40.0, 60.0)
    """Training elevation range (ref: -22 to 70; ours reaches the -36 deg row of the 24 output views)."""
    train_distance_scale: tuple[float, float] = (0.85, 1.25)
    """Camera distance range as multiples of the framing distance (ref: 1.5-4.0 in scene units)."""
    fov_deg: float = 40.0
    """Vertical field of view of training and output views (ref: 40-70 training, 70 test)."""
    resolution_schedule_px: tuple[int, ...] = (128, 256)
    """Coarse-to-fine render sizes (ref: 1024 fixed; DreamGaussian 128 -> 256 -> 512). Ours ends at the output size:
    ending at 192 px left stripe edges soft and white prints part-transparent (mask IoU 0.95 instead of 0.98)."""
    resolution_steps_at: tuple[float, ...] = (0.0, 0.2)
    """Fractions of training at which each size starts (ref: DreamGaussian 30% / 60%; ours reaches the output
    size sooner: 64/128/256 px from 0/30/60% gave dots 27.5 dB, 128/256 px from 0/20% 28.6 dB)."""
    output_size_px: int = 256
    """Side of the 24 output views (ref: 1024)."""
    lr_position: tuple[float, float] = (2e-4, 2e-5)
    """Position learning rate, start -> end, exponential (ref: 5e-5 -> 2.5e-5 in a unit scene; ours in metres)."""
    lr_color: float = 0.025
    """Colour learning rate (ref: 0.0125; ours twice that for a schedule of a few hundred steps: +0.3 dB)."""
    lr_opacity: float = 0.1
    """Opacity (logit) learning rate (ref: 0.01; 3DGS 0.05; ours recovers from the reset in fewer steps)."""
    lr_scale: float = 0.005
    """Log-scale learning rate (ref: 0.005)."""
    lr_rotation: float = 0.001
    """Quaternion learning rate (ref: 0.001)."""
    densify_from_to: tuple[float, float] = (0.25, 0.75)
    """Densify between these fractions of training (ref: steps 300-900 of 1200)."""
    densify_every_fraction: float = 1 / 12
    """Densify interval as a fraction of training (ref: every 100 of 1200 steps)."""
    densify_grad_threshold: float = 2e-4
    """Mean screen-space position gradient (NDC units) above which a Gaussian is cloned or split (ref: 2e-4)."""
    min_opacity: float = 0.05
    """Gaussians fainter than this are pruned (ref: 0.05)."""
    opacity_reset_at: tuple[float, ...] = (0.5,)
    """Fractions of training at which opacities are clamped down (ref: 3DGS resets every 3000 of 30000 steps)."""
    opacity_reset_value: float = 0.3
    """Opacity ceiling of a reset (ref: 3DGS 0.01; ours higher, so few steps recover)."""
    max_gaussians: int = 42000
    """Densification stops growing past this count (memory and time on 2 cores)."""
    mask_threshold: float = 0.8
    """Alpha at or above which a pixel is in the garment mask (ref: alpha >= 0.8)."""
    # Colours are SH degree 0 (ref: 0): plain RGB per Gaussian, written as f_dc in gaussians.ply.
    score_every_nth_view: int = 3
    """Held-out PSNR / IoU are measured on every n-th of the 24 views (the guide renders each reference view)."""

    def __post_init__(self) -> None:
        # zip() in the schedule would silently drop the sizes that have no start fraction.
        if len(self.resolution_schedule_px) != len(self.resolution_steps_at):
            raise ValueError(f"splats.resolution_steps_at: expected one start fraction per size in "
                             f"resolution_schedule_px {self.resolution_schedule_px}, got {self.resolution_steps_at}")


@dataclass(frozen=True)
class VSDConfig:
    """Variational score distillation with a LoRA UNet, for the texture stage (paper §3.4, ref: ProlificDreamer)."""

    guidance_scale: float = 7.5
    """CFG scale of the frozen model (ref: 7.5)."""
    t_range: tuple[float, float] = (0.02, 0.5)
    """Diffusion time range as fractions (ref: 0.02-0.5)."""
    lora_rank: int = 4
    """Rank of the LoRA adapter on the UNet's attention projections (ref: LoRA, rank not stated; 4 is ours)."""
    lora_lr: float = 1e-4
    """Adam learning rate of the LoRA weights (ref: 1e-4)."""
    prompt_prefix: str = "A DSLR photo of "
    prompt_suffix: str = ", a single garment shown whole, plain white background"


@dataclass(frozen=True)
class DeformLossWeights:
    """Weights of one deformer stage's losses; a weight of 0 switches that loss off (ablations)."""

    mask: float = 2.0
    normal_consistency: float = 0.1
    normal_consistency_from_start: bool = True
    """Normal consistency measures each face pair's bend from its bend on the stage's starting mesh (the
    template, or the remeshed or coarse mesh), not from flat as in the paper (pipeline.deform.regularizers): a sewn
    template's pleats, hems and collar folds are the garment's. Draft, seed 0, against the teacher: the pleated
    skirt's coarse mesh 2.16 -> 1.90 mm and handed on (the flat form's was refused), trousers 1.13 -> 1.07 mm, the
    shirt's fine mesh 1.68 -> 1.74 mm (BENCHMARKS.md, Deformer)."""
    laplacian: float = 800.0
    shading: float = 0.0
    normal: float = 0.0
    hole: float = 0.0


@dataclass(frozen=True)
class DeformConfig:
    """Garment deformer (paper §3.3; ref: the paper's code, after neural deferred shading)."""

    render_size_px: int = 128
    """Side of the views the losses are computed at (ref: the 1024² Gaussian renders). Ours was 96: a pixel there
    is 2.7 of the 256 px views, and the outlines and occlusion edges it leaves cost the texture most of its error
    (BENCHMARKS.md, Texture)."""
    coarse_iterations: int = 160
    """Coarse (mask) steps (ref: 3000, one view each)."""
    coarse_views_per_step: int = 4
    """Views per coarse step (ref: 1); more views per step, far fewer steps."""
    coarse_lr: float = 3e-3
    """Adam on vertex offsets in the unit-ball frame (ref: 1e-3 over 3000 steps)."""
    coarse_weights: DeformLossWeights = field(default_factory=lambda: DeformLossWeights(mask=0.5))
    """ref: mask 2, normal consistency 0.1, Laplacian 800. Ours: mask 0.5. A silhouette shows the envelope of the
    relief (fold and pleat crests), so at mask 2 the coarse mesh followed it outwards, 3.2 mm on average on the
    pleated skirt, and ended farther from the embedded teacher than the template (Chamfer 2.89 -> 3.46 mm); at 0.5
    it takes the hem and waistband thickness and stays on the folds' mean, 2.89 -> 2.71 mm, held-out error
    12.76 -> 11.37 (BENCHMARKS.md, Deformer against the teacher)."""
    coarse_tangle_laplacian_factor: float = 4.0
    """A coarse mesh that crosses itself where the template did not is fitted again with the Laplacian weight x this
    (0: never; pipeline.deform.coarse.run_coarse_untangled). Only the tangled pay for it: one more coarse stage."""
    remesh_at_fraction: float = 0.5
    """Where in the coarse stage the one isotropic remesh happens (ref: part-way)."""
    remesh_edge_factor: float = 0.5
    """Target edge = mean edge x this (ref: mean / 2)."""
    remesh_max_vertices: int = 12000
    """The remesh never makes more vertices than about this (ref: no cap; ours keeps 2 cores within budget)."""
    remesh_regulariser_factor: float = 4.0
    """After the remesh, Laplacian and normal consistency x this (ref: x4)."""
    remesh_lr_factor: float = 0.25
    """After the remesh, vertex learning rate x this (ref: x0.25)."""
    fine_iterations: int = 200
    """Fine steps (ref: 1000 on the 24 views). Ours was 120; at 128 px 200 steps gave the striped tee's texture
    +0.45 dB and 300 steps +0.1 more (BENCHMARKS.md, Texture)."""
    fine_views_per_step: int = 4
    fine_check_every: int = 25
    """Every this many fine steps the mesh is judged on the held-out views (pipeline.deform.early_stop; ~0.1 s a
    check at 128 px); 0 judges only the start and the end. The stage hands on the best state judged."""
    fine_patience: int = 2
    """The fine stage stops after this many checks in a row that did not improve on the best one (ref: no early
    stop, 1000 steps). At 2 x 25 steps: the real chain's skirt and trousers, whose held-out error rose from the
    first check on, stop after 50 of 200 steps; the shirt, best after 25, after 75."""
    fine_lr: float = 1e-3
    """Adam on vertex offsets in the fine stage (ref: 1e-3)."""
    fine_step_smoothing: float = 0.0
    """lambda of the fine stage's smoothed parametrisation ``u = (I + lambda L) offsets`` (Nicolet et al. 2021);
    0 optimises the offsets directly (ref: directly). Standard sets 10: directly, its 160 steps crumpled the
    t-shirt (782 self-intersections); the draft's do not (0 on bench.deform's four cases at 200 steps, 128 px), and
    lambda 10 there cost a third of the Chamfer gain (measured at 120 steps, 96 px; BENCHMARKS.md)."""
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
    antialias_renders: bool = False
    """Antialias the shaded RGB and normal renders too, not only the mask (ref: neural deferred shading does; off
    here: on the tube benchmark it left the fine mesh further from the known garment than the coarse one)."""
    shader_hidden: int = 128
    """Neural shader width (ref: 256)."""
    shader_layers: int = 3
    """Neural shader hidden layers (ref: 3)."""
    shader_octaves: int = 4
    """Positional-encoding octaves of the position (ref: encoding scale 4)."""
    shader_lr: float = 1e-3
    """ref: 1e-3."""
    self_check_views: str = "guide"
    """What the self-check judges the held-out cameras against: ``guide``, the guidance's own renders of them where
    it can make them (the embedded teacher's, as the splats stage's self-check scores), else the Gaussians' views;
    ``gaussians``, always the Gaussians' views (what the stage did before session 12: their depth is 3-5 mm off the
    teacher, median, and leans to the template they started on, so it refused every real-chain gain)."""
    min_angle_deg: float = 15.0
    """Below this smallest triangle angle the fine mesh is remeshed (openings kept) before it is written."""
    hole_edge_gradients: bool = True
    """Antialias the hole mask, so the hole loss also moves the openings' rims (silhouette gradients), not only
    the normals of mismatched pixels through the straight-through estimate (ref: straight-through only)."""
    output_taubin_iterations: int = 10
    """Taubin passes over the fine mesh before it is written, openings kept (ref: Taubin smoothing after a
    quadric decimation to 40k faces, pass count not given; no decimation here, our meshes are under 40k faces)."""
    taubin_lambda: float = 0.5
    """Taubin's smoothing factor (ref: not given; Taubin 1995's usual pair 0.5 / -0.53)."""
    taubin_mu: float = -0.53
    """Taubin's inflating factor, |mu| > lambda."""


@dataclass(frozen=True)
class TextureConfig:
    """Neural texture field and UV bake (paper §3.4; ref: the paper's code, an instant-ngp hash grid + MLP)."""

    levels: int = 16
    """Hash-grid levels (ref: 16)."""
    features_per_level: int = 2
    """Features per level (ref: 2)."""
    log2_table: int = 16
    """log2 of entries per level (ref: 19; 2^16 draft keeps the dense Adam step cheap on 2 cores)."""
    base_res: int = 16
    """Coarsest grid cells per side of the garment's bounding cube (ref: 16)."""
    max_res: int = 1024
    """Finest grid cells per side (ref: 1024)."""
    mlp_hidden: int = 32
    """MLP width (ref: 32)."""
    mlp_layers: int = 2
    """MLP hidden layers (ref: 2)."""
    iterations: int = 300
    """Reconstruction steps (ref: 600, whole images per step; ours a pixel batch per step; past the held-out peak
    the field fits the Gaussian renders' per-view noise: session 1's draft 200 -> 22.3 dB, 600 -> 21.3 dB). Draft
    was 200 at 8,192 pixels: 300 at 16,384 lifts the striped tee 26.34 -> 26.63 dB (seeds 1 / 2: 25.12 -> 25.71 /
    25.11 -> 25.69) for 5 s more (BENCHMARKS.md, Texture)."""
    pixels_per_step: int = 16384
    """Garment pixels drawn from all training views per step (ref: whole 1024² renders)."""
    lr_hash: float = 1e-2
    """Adam learning rate of the hash table (ref: 1e-2)."""
    lr_mlp: float = 1e-3
    """Adam learning rate of the MLP (ref: 1e-3)."""
    train_views: int = 40
    """Views the field is fitted to: views.npz's, plus extra renders of gaussians.ply up to this (ref: 40)."""
    held_out_views: int = 4
    """Gaussian renders between the training azimuths, used only to score the textured mesh (PSNR)."""
    texture_size_px: int = 512
    """Side of the baked base-colour texture (ref: 1024; ours 512 draft, 1024 standard, 2048 high)."""
    gutter_px: int = 16
    """Texels around each chart filled by dilation so bilinear and mip lookups see no background (ref: 16)."""
    vsd_iterations: int = 200
    """VSD refinement steps with the diffusion guidance (ref: 200 at 512²); none with the embedded guide."""
    vsd_render_px: int = 64
    """Side of the renders VSD scores (ref: 512)."""
    turntable_frames: int = 24
    """Frames of the turntable preview (animated WebP)."""
    turntable_size_px: int = 256
    normal_map: bool = True
    """Bake a tangent-space normal map from views.npz's normals into the same UVs (texture_normal.png)."""
    view_weight_power: float = 8.0
    """Each training pixel is drawn in proportion to ``(cos / best cos) ** view_weight_power``: its view's angle to
    the mesh normal against the most head-on view of the same face (``pipeline.texture.fit``). The views show a
    surface a few millimetres off the mesh (relief, the Gaussians' own depth), and a pixel lands on the mesh that
    far times tan(angle) from where it belongs, so oblique views smear a print. 0: every pixel alike. On the draft
    striped tee's texture against the teacher's albedo: 0 -> 21.5 dB, 2 -> 23.2, 4 -> 23.7, 8 -> 24.2 (BENCHMARKS.md,
    Texture)."""
    delight: str = "views"
    """Divide the views' lighting out of the texture (``pipeline.texture.lighting``): ``views`` fits the shading
    at the views' own normals (relief finer than the mesh included, as texture_normal.png carries it), ``mesh`` at
    the mesh's, ``off`` bakes the lit colours as they are (radiance, what the stage did before)."""


@dataclass(frozen=True)
class DiffusionBudget:
    """How much the diffusion guidance runs (SDS for the Gaussians, paper §3.2; VSD for the texture, §3.4) in one
    preset on one kind of worker. It replaces the matching fields of ``splats``, ``sds`` and ``texture`` when a job's
    guidance is ``diffusion`` (``Preset.for_diffusion``); the embedded guide keeps its own, much cheaper schedule."""

    sds_iterations: int
    """SDS steps of the Gaussians (ref: 1200)."""
    sds_views_per_step: int
    """Views rendered and scored per SDS step (ref: a batch of 4)."""
    sds_render_px: int
    """Side the Gaussians are rendered at for SDS (ref: 512-1024, GaussianDreamer's 512 / 1024)."""
    sds_model_size_px: int | None
    """Side the renders are resized to before the VAE; None = the model's own (512 for SD 1.5 / 2.1 base, 768 for
    SD 2.1). Below it the UNet sees a smaller latent grid: cheaper, and further from what the model was trained on."""
    vsd_iterations: int
    """VSD refinement steps of the texture (ref: 200)."""
    vsd_render_px: int
    """Side of the textured-mesh renders VSD scores (ref: 512); resized to the model's size before the VAE."""


PAPER_DIFFUSION_BUDGET = DiffusionBudget(sds_iterations=1200, sds_views_per_step=4, sds_render_px=512,
                                         sds_model_size_px=None, vsd_iterations=200, vsd_render_px=512)
"""The paper's budget (GaussianDreamer's SDS schedule, ProlificDreamer-style VSD at 512 px): a GPU worker's."""


@dataclass(frozen=True)
class Preset:
    name: str
    template: TemplateConfig = field(default_factory=TemplateConfig)
    export: ExportConfig = field(default_factory=ExportConfig)
    sds: SDSConfig = field(default_factory=SDSConfig)
    splats: SplatsConfig = field(default_factory=SplatsConfig)
    vsd: VSDConfig = field(default_factory=VSDConfig)
    deform: DeformConfig = field(default_factory=DeformConfig)
    texture: TextureConfig = field(default_factory=TextureConfig)
    drape_by_default: bool = False
    """Whether jobs of this preset drape the garment and play the walk unless their options say ``drape: false``
    (draft leaves it out: ~35 s more on a 3k-vertex garment; standard and high include it)."""
    diffusion_gpu: DiffusionBudget = PAPER_DIFFUSION_BUDGET
    """The diffusion path's budget on a CUDA worker: the paper's."""
    diffusion_cpu: DiffusionBudget = DiffusionBudget(sds_iterations=40, sds_views_per_step=1, sds_render_px=256,
                                                     sds_model_size_px=256, vsd_iterations=10, vsd_render_px=256)
    """The diffusion path's budget without CUDA: a documented reduction (README, "Diffusion budgets"). Sized by
    ``bench.diffusion_budget`` with an SD-1.5-sized model on 2 cores: an SDS step costs 35 CPU s at 256 px and 145 at
    512, a VSD step 63 / 248, so the paper's 1200 x 4 steps at 512 px would take about 96 h there; draft's 40 + 10
    steps at 256 px take about 12 + 5 min. The model at 256 px (a quarter of its training size) and 40 steps is a
    smoke run of the path: expect a garment that follows the prompt far less than under the GPU budget."""

    def diffusion_budget(self, device: str) -> DiffusionBudget:
        """The budget for a diffusion model on ``device`` ("cuda..." or "cpu")."""
        return self.diffusion_gpu if str(device).startswith("cuda") else self.diffusion_cpu

    def for_diffusion(self, device: str) -> Preset:
        """This preset with the diffusion budget for ``device`` in place of the embedded guide's schedule."""
        budget = self.diffusion_budget(device)
        return dataclasses.replace(
            self,
            splats=dataclasses.replace(self.splats, iterations=budget.sds_iterations,
                                       views_per_step=budget.sds_views_per_step,
                                       resolution_schedule_px=(budget.sds_render_px,), resolution_steps_at=(0.0,)),
            sds=dataclasses.replace(self.sds, model_size_px=budget.sds_model_size_px),
            texture=dataclasses.replace(self.texture, vsd_iterations=budget.vsd_iterations,
                                        vsd_render_px=budget.vsd_render_px),
        )


PRESETS: dict[str, Preset] = {
    "draft": Preset(name="draft", template=TemplateConfig(vertex_budget=3000), export=ExportConfig(512)),
    "standard": Preset(
        name="standard", template=TemplateConfig(vertex_budget=10000), export=ExportConfig(768),
        # Kept at 112 px / 160 fine steps and 32 cameras below (draft went to 128 / 200 / 48): 160 px / 240 steps /
        # 64 cameras lifted the striped tee 27.79 -> 28.43 dB but took the denim skirt 37.85 -> 36.48 (each change
        # alone: ~36.5) and doubled the run, 123 -> 228 s (BENCHMARKS.md, Texture).
        deform=DeformConfig(render_size_px=112, coarse_iterations=200, fine_iterations=160, shader_hidden=256,
                            remesh_max_vertices=20000, fine_step_smoothing=10.0),
        # 300 steps, not the reference 600: held-out PSNR of the striped t-shirt peaks there (24.8 dB; 600: 24.6)
        # and the fit is half the stage's time (BENCHMARKS.md, Texture).
        texture=TextureConfig(log2_table=18, iterations=300, pixels_per_step=16384, texture_size_px=1024),
        # Training reaches the 512 px output size (it ended at 320 px: stripes 29.7 dB; now 32.4, dots 31.1).
        splats=SplatsConfig(iterations=300, init_points=60000, max_gaussians=70000, train_view_pool=32,
                            resolution_schedule_px=(128, 256, 512), resolution_steps_at=(0.0, 0.2, 0.5),
                            output_size_px=512),
        drape_by_default=True,
        diffusion_gpu=dataclasses.replace(PAPER_DIFFUSION_BUDGET, sds_render_px=768),
        diffusion_cpu=DiffusionBudget(sds_iterations=100, sds_views_per_step=1, sds_render_px=256,
                                      sds_model_size_px=256, vsd_iterations=20, vsd_render_px=256),
    ),
    "high": Preset(
        name="high", template=TemplateConfig(vertex_budget=25000), export=ExportConfig(1024),
        deform=DeformConfig(render_size_px=192, coarse_iterations=800, fine_iterations=600, shader_hidden=256,
                            remesh_max_vertices=50000, fine_step_smoothing=10.0),
        texture=TextureConfig(log2_table=19, iterations=600, pixels_per_step=65536, texture_size_px=2048),
        splats=SplatsConfig(iterations=800, init_points=80000, max_gaussians=100000, train_view_pool=48,
                            views_per_step=2, resolution_schedule_px=(128, 256, 512, 768),
                            resolution_steps_at=(0.0, 0.2, 0.4, 0.6), output_size_px=768),
        drape_by_default=True,
        diffusion_gpu=dataclasses.replace(PAPER_DIFFUSION_BUDGET, sds_render_px=1024),
        # 512 px on the CPU would cost 4x a step (bench.diffusion_budget): more steps at 256 instead.
        diffusion_cpu=DiffusionBudget(sds_iterations=200, sds_views_per_step=1, sds_render_px=256,
                                      sds_model_size_px=256, vsd_iterations=40, vsd_render_px=256),
    ),
}

DEFAULT_PRESET = "draft"


def get_preset(name: str) -> Preset:
    """The preset called ``name``; an unknown name is refused with the list of known ones."""
    try:
        return PRESETS[name]
    except KeyError:
        known = ", ".join(PRESETS)
        raise InvalidInput(f"preset: unknown preset {name!r}; expected one of {known}", field="preset") from None
