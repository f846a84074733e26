"""glTF 2.0 output of a drape: the garment at rest on the body, and body + garment through the motion.

Motion is stored as morph targets, one per frame after the first, played by a weights animation (frame k has
weight 1 on target k): the one glTF animation path that carries free-form cloth and works in every viewer.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pygltflib as gl

from pipeline.geometry.normals import vertex_normals


@dataclass(frozen=True)
class MeshPart:
    """One node's mesh: ``frames_m`` [F, V, 3] (F = 1 for a still), ``faces`` [T, 3], linear RGBA colour."""

    name: str
    frames_m: np.ndarray
    faces: np.ndarray
    rgba: tuple[float, float, float, float]
    double_sided: bool = False


class _GlbWriter:
    """Accumulates binary views and accessors into one buffer."""

    def __init__(self) -> None:
        self.doc = gl.GLTF2(asset=gl.Asset(version="2.0", generator="GarmentDreamer drape"))
        self.doc.scenes = [gl.Scene(nodes=[])]
        self.doc.scene = 0
        self.blob = bytearray()

    def _view(self, data: bytes, target: int | None) -> int:
        while len(self.blob) % 4:
            self.blob.append(0)
        self.doc.bufferViews.append(gl.BufferView(buffer=0, byteOffset=len(self.blob), byteLength=len(data), target=target))
        self.blob.extend(data)
        return len(self.doc.bufferViews) - 1

    def accessor(self, array: np.ndarray, kind: str, target: int | None, with_bounds: bool = True) -> int:
        if array.dtype.kind == "f":
            array = np.ascontiguousarray(array, dtype=np.float32)
            component = gl.FLOAT
        else:
            array = np.ascontiguousarray(array, dtype=np.uint32)
            component = gl.UNSIGNED_INT
        count = array.shape[0] if kind != "SCALAR" else array.size
        view = self._view(array.tobytes(), target)
        flat = array.reshape(count, -1)
        bounds = {}
        if with_bounds:
            bounds = {"min": flat.min(0).tolist(), "max": flat.max(0).tolist()}
        self.doc.accessors.append(gl.Accessor(bufferView=view, componentType=component, count=count, type=kind, **bounds))
        return len(self.doc.accessors) - 1

    def add_part(self, part: MeshPart) -> int:
        """Add a mesh node; returns the node index. Frames after the first become morph targets."""
        base = part.frames_m[0]
        position = self.accessor(base, "VEC3", gl.ARRAY_BUFFER)
        normal = self.accessor(vertex_normals(base, part.faces), "VEC3", gl.ARRAY_BUFFER)
        indices = self.accessor(np.asarray(part.faces).ravel(), "SCALAR", gl.ELEMENT_ARRAY_BUFFER, with_bounds=False)
        targets = [{"POSITION": self.accessor(frame - base, "VEC3", gl.ARRAY_BUFFER)} for frame in part.frames_m[1:]]
        self.doc.materials.append(
            gl.Material(
                name=part.name,
                pbrMetallicRoughness=gl.PbrMetallicRoughness(baseColorFactor=list(part.rgba), metallicFactor=0.0, roughnessFactor=0.9),
                doubleSided=part.double_sided,
            )
        )
        primitive = gl.Primitive(
            attributes=gl.Attributes(POSITION=position, NORMAL=normal),
            indices=indices,
            material=len(self.doc.materials) - 1,
            targets=targets or None,
        )
        mesh = gl.Mesh(name=part.name, primitives=[primitive])
        if targets:
            mesh.weights = [0.0] * len(targets)
        self.doc.meshes.append(mesh)
        self.doc.nodes.append(gl.Node(name=part.name, mesh=len(self.doc.meshes) - 1))
        node = len(self.doc.nodes) - 1
        self.doc.scenes[0].nodes.append(node)
        return node

    def add_frame_animation(self, nodes: list[int], times_s: np.ndarray) -> None:
        """One animation: at frame k, every node's target k - 1 has weight 1 (frame 0 is the base shape)."""
        n_targets = len(times_s) - 1
        weights = np.zeros((len(times_s), n_targets), dtype=np.float32)
        weights[np.arange(1, len(times_s)), np.arange(n_targets)] = 1.0
        time_acc = self.accessor(np.asarray(times_s, dtype=np.float32), "SCALAR", None)
        weight_acc = self.accessor(weights.ravel(), "SCALAR", None, with_bounds=False)
        samplers = [gl.AnimationSampler(input=time_acc, output=weight_acc, interpolation="LINEAR")]
        channels = [gl.AnimationChannel(sampler=0, target=gl.AnimationChannelTarget(node=n, path="weights")) for n in nodes]
        self.doc.animations.append(gl.Animation(name="drape", samplers=samplers, channels=channels))

    def save(self, path: Path) -> None:
        self.doc.buffers = [gl.Buffer(byteLength=len(self.blob))]
        self.doc.set_binary_blob(bytes(self.blob))
        self.doc.save_binary(str(path))


def write_still(path: Path, parts: list[MeshPart]) -> None:
    """A GLB with one node per part, each at its first frame (e.g. draped.glb: garment + body)."""
    writer = _GlbWriter()
    for part in parts:
        writer.add_part(MeshPart(part.name, part.frames_m[:1], part.faces, part.rgba, part.double_sided))
    writer.save(path)


def write_animation(path: Path, parts: list[MeshPart], times_s: np.ndarray) -> None:
    """A GLB whose parts play their frames at ``times_s`` [F] (e.g. animation.glb: body and garment moving)."""
    writer = _GlbWriter()
    nodes = [writer.add_part(part) for part in parts]
    if len(times_s) > 1:
        writer.add_frame_animation(nodes, times_s)
    writer.save(path)
