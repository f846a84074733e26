"""Fine stage (paper §3.3.2): shading, normal and hole losses add the guidance's detail, openings held open."""

from __future__ import annotations

from collections.abc import Callable

import torch

from pipeline.deform.coarse import regulariser_loss
from pipeline.presets import DeformConfig
from pipeline.deform.early_stop import HeldOutCheckpoints
from pipeline.deform.frame import UnitFrame
from pipeline.deform.guidance import Guidance
from pipeline.deform.hole import facing_away_score, hole_loss, hole_mask
from pipeline.deform.losses import mask_loss, normal_loss, rgb_l1_loss, sample_pixels
from pipeline.deform.mesh_state import DeformMesh
from pipeline.deform.optimise import SmoothedOffsets, VertexOffsets, visible_vertices
from pipeline.deform.render_ops import GeometryRender, pixel_rays, render_geometry
from pipeline.deform.shader import NeuralShader

ProgressFn = Callable[[float], None]


def facing_away_masks(mesh: DeformMesh, frame: UnitFrame, guidance: Guidance, chunk: int = 8) -> torch.Tensor:
    """``[B, H, W]`` binary facing-away (hole) masks of ``mesh`` in every guidance view, no gradients."""
    verts_world = frame.to_world_torch(torch.tensor(mesh.verts, dtype=torch.float32))
    masks = []
    with torch.no_grad():
        for start in range(0, len(guidance), chunk):
            cams = guidance.cameras[list(range(start, min(start + chunk, len(guidance))))]
            render = render_geometry(verts_world, mesh.faces_torch, cams, True, mesh.edges)
            score = facing_away_score(render.normals, render.positions, render.cam_centers)
            masks.append(render.to_image((score > 0).float()))
    return torch.cat(masks)


def _shading_term(
    render: GeometryRender, batch: Guidance, shader: NeuralShader, frame: UnitFrame, config: DeformConfig,
    generator: torch.Generator,
) -> torch.Tensor:
    """L1 between the shaded mesh and the guidance RGB on a random share of the guidance's garment pixels."""
    if not config.antialias_renders:
        on_garment = batch.mask.reshape(-1)[render.fg_index] > 0.5
        pixels = sample_pixels(on_garment, config.shading_pixel_fraction, generator)
        rgb = shader(frame.to_unit_torch(render.positions[pixels]), render.normals[pixels], render.view_dirs[pixels])
        return rgb_l1_loss(rgb, batch.rgb.reshape(-1, 3)[render.fg_index[pixels]])
    rgb = shader(frame.to_unit_torch(render.positions), render.normals, render.view_dirs)
    on_white = render.to_image(rgb - 1.0) + 1.0  # the guidance's white background behind the mesh
    image = render.antialiased(on_white)
    pixels = sample_pixels(batch.mask > 0.5, config.shading_pixel_fraction, generator)
    return rgb_l1_loss(image[pixels], batch.rgb[pixels])


def _normal_term(render: GeometryRender, batch: Guidance, config: DeformConfig) -> torch.Tensor:
    """Weighted ``1 - cos`` against the guidance normals on the guidance's garment pixels."""
    if not config.antialias_renders:
        on_garment = batch.mask.reshape(-1)[render.fg_index] > 0.5
        target = batch.normals.reshape(-1, 3)[render.fg_index]
        return normal_loss(render.normals, target, render.view_dirs, on_garment, config.normal_facing_eps)
    image = render.antialiased(render.to_image(render.normals))
    rays = pixel_rays(batch.cameras)
    return normal_loss(image, batch.normals, rays, batch.mask > 0.5, config.normal_facing_eps)


def hole_image(render: GeometryRender, config: DeformConfig) -> torch.Tensor:
    """``[B, H, W]`` facing-away mask of the current mesh, straight-through at covered pixels (paper Eq. 7).

    With ``hole_edge_gradients`` the mask is also antialiased (the raster's silhouette pairs are found once per
    step, shared with the coverage mask). The straight-through gradient alone only turns the normals of pixels
    that are wrong; an opening that has shrunk is wrong along its rim, and only the rim edge's screen position
    decides those pixels, so without the silhouette gradient the rim itself is never pushed back out.
    """
    score = facing_away_score(render.normals, render.positions, render.cam_centers)
    image = render.to_image(hole_mask(score, torch.ones_like(score)))
    if not config.hole_edge_gradients:
        return image
    return render.antialiased(image[..., None])[..., 0]


def _image_terms(
    render: GeometryRender,
    batch: Guidance,
    reference_holes: torch.Tensor | None,
    shader: NeuralShader,
    frame: UnitFrame,
    config: DeformConfig,
    generator: torch.Generator,
) -> dict[str, torch.Tensor]:
    """The fine stage's image losses on one batch of views (zero-weight terms skipped).

    With ``antialias_renders`` (as the reference renders), shaded colours and normals are antialiased like the mask,
    so silhouette edges, the openings' rims among them, also move to fit colours and normals.
    """
    weights = config.fine_weights
    terms: dict[str, torch.Tensor] = {}
    if weights.hole and reference_holes is not None:
        terms["hole"] = weights.hole * hole_loss(hole_image(render, config), reference_holes)
    if weights.mask:
        terms["mask"] = weights.mask * mask_loss(render.mask, batch.mask)
    if weights.shading:
        terms["shading"] = weights.shading * _shading_term(render, batch, shader, frame, config, generator)
    if weights.normal:
        terms["normal"] = weights.normal * _normal_term(render, batch, config)
    return terms


def run_fine(
    coarse: DeformMesh,
    frame: UnitFrame,
    guidance: Guidance,
    config: DeformConfig,
    generator: torch.Generator,
    progress: ProgressFn = lambda _: None,
    reference_holes: torch.Tensor | None = None,
    checkpoints: HeldOutCheckpoints | None = None,
) -> tuple[DeformMesh, list[dict[str, float]]]:
    """Jointly fit vertex offsets and a neural shader; only vertices visible in a step's views move.

    With ``fine_step_smoothing`` the offsets are stepped in the smoothed parametrisation (``SmoothedOffsets``):
    the normal loss constrains only a pixel's average normal, so with triangles near or under a pixel plain Adam
    random-walks the rest into a crumpled, self-intersecting surface.

    The hole reference ``[B, H, W]`` defaults to the coarse mesh's facing-away masks in every guidance view, frozen
    at the start. With ``checkpoints`` the mesh is judged on held-out views every ``fine_check_every``
    steps and at the end; the stage stops once it has not improved for ``checkpoints.patience`` checks and returns
    the best state judged: ``coarse`` itself when none beat the checkpoints' reference (pipeline.deform.early_stop).
    Returns the fine mesh (same connectivity as ``coarse``) and a per-step loss log.
    """
    if reference_holes is None and config.fine_weights.hole:
        reference_holes = facing_away_masks(coarse, frame, guidance)
    params = (SmoothedOffsets(coarse, config.fine_lr, config.fine_step_smoothing) if config.fine_step_smoothing
              else VertexOffsets(coarse, config.fine_lr))
    shader = NeuralShader(config.shader_hidden, config.shader_layers, config.shader_octaves)
    shader_opt = torch.optim.Adam(shader.parameters(), lr=config.shader_lr)
    history: list[dict[str, float]] = []
    for step in range(config.fine_iterations):
        views = torch.randperm(len(guidance), generator=generator)[: config.fine_views_per_step]
        batch = guidance.select(views)
        displacement = params.displacement()
        verts_world = frame.to_world_torch(params.base + displacement)
        holes = reference_holes[views] if reference_holes is not None else None
        render = render_geometry(verts_world, coarse.faces_torch, batch.cameras, True, coarse.edges)
        terms = _image_terms(render, batch, holes, shader, frame, config, generator)
        terms.update(regulariser_loss(params, coarse, config.fine_weights, displacement))
        sum(terms.values()).backward()
        params.step(visible_vertices(render.raster.face_id, coarse.faces_torch, len(coarse.verts)))
        shader_opt.step()
        shader_opt.zero_grad(set_to_none=True)
        history.append({name: float(value.detach()) for name, value in terms.items()})
        progress((step + 1) / config.fine_iterations)
        if _checkpoint_due(checkpoints, step + 1, config) and checkpoints.observe(step + 1, params.current_verts()):
            break
    if checkpoints is None:
        return coarse.with_verts(params.current_verts()), history
    if not checkpoints.log or checkpoints.log[-1]["step"] != len(history):
        checkpoints.observe(len(history), params.current_verts())
    if checkpoints.best_step == 0:
        return coarse, history
    return coarse.with_verts(checkpoints.best_verts_unit), history


def _checkpoint_due(checkpoints: HeldOutCheckpoints | None, steps_done: int, config: DeformConfig) -> bool:
    return checkpoints is not None and config.fine_check_every > 0 and steps_done % config.fine_check_every == 0
