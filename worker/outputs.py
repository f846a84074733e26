"""A finished job's main outputs: which of its stored artifacts a user wants, and what kind each one is.

Everything a stage stores stays listed under ``/v1/jobs/{id}/artifacts`` (inputs of later stages, previews, metrics);
``outputs`` picks the files a user downloads. A stage that adds a user-facing file adds one line to ``OUTPUT_KINDS``
(the template stage's sewing-pattern files are listed so).
"""

from __future__ import annotations

from collections.abc import Iterable

from worker.db import Artifact

OUTPUT_KINDS: dict[str, str] = {
    "export/garment.glb": "glb",
    "export/garment_obj.zip": "obj_zip",
    "export/garment.obj": "obj",
    "export/garment.mtl": "obj_material",
    "export/garment.png": "obj_texture",
    "export/garment_normal.png": "obj_normal_map",
    "export/preview.png": "preview",
    "splats/gaussians.ply": "gaussians",
    "splats/gaussians.spz": "gaussians_spz",
    "drape/draped.glb": "draped_glb",
    "drape/animation.glb": "animation_glb",
    "template/pattern.json": "pattern_json",
    "template/pattern.svg": "pattern_svg",
    "template/pattern.dxf": "pattern_dxf",
    "template/pattern.pdf": "pattern_pdf",
}
"""``<stage>/<file>`` -> kind, in the order outputs are listed (the GLB first)."""

OUTPUT_STAGE_KINDS: dict[str, str] = {"pattern": "pattern"}
"""Every file of these stages is an output of this kind (a sewing-pattern stage, when one is added)."""


def kind_of(artifact: Artifact) -> str | None:
    """The artifact's output kind, or None when it is not a main output (a stage's input, a preview snapshot)."""
    if artifact.preview:
        return None
    return OUTPUT_KINDS.get(artifact.name) or OUTPUT_STAGE_KINDS.get(artifact.stage)


def main_outputs(artifacts: Iterable[Artifact]) -> list[tuple[str, Artifact]]:
    """(kind, artifact) of each main output, in ``OUTPUT_KINDS`` order, then the stage-wide kinds by name."""
    order = {name: index for index, name in enumerate(OUTPUT_KINDS)}
    found = [(kind, a) for a in artifacts if (kind := kind_of(a)) is not None]
    return sorted(found, key=lambda pair: (order.get(pair[1].name, len(order)), pair[1].name))
