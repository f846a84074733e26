"""The ``export`` stage: the most refined garment mesh -> garment.glb, garment.obj + .mtl (and garment_obj.zip with
them and their textures), preview.png."""

from __future__ import annotations

import importlib.metadata
from typing import Any

import numpy as np

from pipeline.errors import PipelineError
from pipeline.export.gltf import write_glb
from pipeline.export.material import material_for
from pipeline.export.mesh_source import GarmentMesh, boundary_loops, load_garment
from pipeline.export.obj import write_obj
from pipeline.export.obj_zip import write_obj_zip
from pipeline.export.preview import render_preview, write_png
from pipeline.export.validate import validate_gltf, validator_available
from pipeline.parse.spec import GarmentSpec
from pipeline.stage import StageContext, StageResult

GLB_FILE = "garment.glb"
OBJ_FILE = "garment.obj"
MTL_FILE = "garment.mtl"
PREVIEW_FILE = "preview.png"
TEXTURE_FILE = "garment.png"
"""The base-colour texture beside garment.obj (and inside garment.glb), when the mesh has one."""
NORMAL_FILE = "garment_normal.png"
"""The tangent-space normal map beside garment.obj (and inside garment.glb), when the mesh has one."""
OBJ_ZIP_FILE = "garment_obj.zip"
"""garment.obj + garment.mtl + the textures the MTL names, in one archive (``pipeline.export.obj_zip``)."""


def generator_name() -> str:
    """``asset.generator`` of every GLB we write."""
    try:
        version = importlib.metadata.version("garmentdreamer")
    except importlib.metadata.PackageNotFoundError:
        version = "dev"
    return f"GarmentDreamer {version}"


def openings_extras(mesh: GarmentMesh) -> list[dict[str, Any]]:
    """The labelled openings as JSON for glTF ``extras``: label, centre and perimeter (m), vertex indices."""
    records = []
    for label, loop in mesh.openings.items():
        points = mesh.vertices[loop]
        perimeter = float(np.linalg.norm(points - np.roll(points, -1, axis=0), axis=1).sum())
        records.append({
            "label": label,
            "center": [round(float(c), 6) for c in points.mean(axis=0)],
            "perimeter_m": round(perimeter, 6),
            "vertices": [int(i) for i in loop],
        })
    return records


def run_export(ctx: StageContext) -> StageResult:
    """Write the exports for the garment in ``ctx.workdir`` and report sizes, counts and validator results."""
    spec = GarmentSpec.from_json(ctx.path("spec.json").read_text(encoding="utf-8"))
    mesh = load_garment(ctx.workdir)
    material = material_for(spec)
    ctx.progress(0.05, f"exporting {mesh.source}")

    extras = {
        "openings": openings_extras(mesh),
        "garment": {"category": spec.category, "material": spec.material, "source": mesh.source},
    }
    texture_png = mesh.texture.read_bytes() if mesh.texture is not None else None
    normal_png = mesh.normal_texture.read_bytes() if mesh.normal_texture is not None else None
    glb_bytes = write_glb(
        ctx.path(GLB_FILE), vertices=mesh.vertices, faces=mesh.faces, material=material,
        node_extras=extras, generator=generator_name(), uvs=mesh.uvs, texture_png=texture_png,
        normal_png=normal_png,
    )
    files = [GLB_FILE, OBJ_FILE, MTL_FILE, PREVIEW_FILE]
    if texture_png is not None:
        ctx.path(TEXTURE_FILE).write_bytes(texture_png)
        files.append(TEXTURE_FILE)
    if normal_png is not None:
        ctx.path(NORMAL_FILE).write_bytes(normal_png)
        files.append(NORMAL_FILE)
    obj_bytes, mtl_bytes = write_obj(
        ctx.path(OBJ_FILE), ctx.path(MTL_FILE), mesh.vertices, mesh.faces, material,
        uvs=mesh.uvs, texture_name=TEXTURE_FILE if texture_png is not None else None,
        normal_name=NORMAL_FILE if normal_png is not None else None,
    )
    obj_members = [OBJ_FILE, MTL_FILE] + [name for name in (TEXTURE_FILE, NORMAL_FILE) if name in files]
    obj_zip_bytes = write_obj_zip(ctx.path(OBJ_ZIP_FILE), [ctx.path(name) for name in obj_members])
    files.append(OBJ_ZIP_FILE)
    ctx.progress(0.3, "glb and obj written")

    from pipeline.body import load_body
    from pipeline.template.io import BODY_NAME, read_made_for

    body = load_body(read_made_for(ctx.path(BODY_NAME)))
    preview = render_preview(
        mesh.vertices, mesh.faces, material.base_color_srgb, body.vertices, body.faces,
        size_px=ctx.preset.export.preview_size_px, garment_uvs=mesh.uvs, garment_texture=_texture_pixels(mesh),
        roughness=material.roughness,
    )
    preview_bytes = write_png(ctx.path(PREVIEW_FILE), preview.rgb)
    ctx.preview(PREVIEW_FILE)
    ctx.progress(0.8, "preview rendered")

    metrics: dict[str, Any] = {
        "source": mesh.source,
        "vertices": int(len(mesh.vertices)),
        "faces": int(len(mesh.faces)),
        "openings": len(mesh.openings),
        "opening_labels": sorted(mesh.openings),
        "boundary_loops": len(boundary_loops(mesh.faces)),
        "glb_bytes": glb_bytes,
        "obj_bytes": obj_bytes,
        "mtl_bytes": mtl_bytes,
        "obj_zip_bytes": obj_zip_bytes,
        "preview_bytes": preview_bytes,
        "preview_garment_pixels": int(round(float(preview.garment_coverage.sum()))),
        "base_color_linear": [round(c, 6) for c in material.base_color_linear],
        "roughness": material.roughness,
        "textured": texture_png is not None,
        "normal_mapped": normal_png is not None,
    }
    metrics.update(_validation_metrics(ctx))
    ctx.progress(1.0, "exports validated")
    return StageResult(files=tuple(files), metrics=metrics)


def _texture_pixels(mesh: GarmentMesh) -> np.ndarray | None:
    if mesh.texture is None:
        return None
    from PIL import Image

    with Image.open(mesh.texture) as image:
        return np.asarray(image.convert("RGB"))


def _validation_metrics(ctx: StageContext) -> dict[str, Any]:
    if not validator_available():
        return {"gltf_validator": "not installed", "gltf_errors": None, "gltf_warnings": None}
    report = validate_gltf(ctx.path(GLB_FILE))
    if report.errors:
        raise PipelineError(f"{GLB_FILE} failed glTF validation: {report.errors} errors ({', '.join(report.codes(0))})")
    return {
        "gltf_validator": "khronos",
        "gltf_errors": report.errors,
        "gltf_warnings": report.warnings,
        "gltf_warning_codes": sorted(set(report.codes(1))),
    }
