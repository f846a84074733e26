"""The reference body: ``load_body(shape) -> Body``, built from anny once and then read from the disk cache."""

from __future__ import annotations

import importlib.metadata
import json
from dataclasses import dataclass, field

import numpy as np

from pipeline.body.cache import body_cache_key, cache_dir, save_npz_atomic
from pipeline.body.distance import BodyDistanceQuery, DistanceGrid, build_distance_grid
from pipeline.body.measure import BodyMeasurements, measure_body
from pipeline.body.shape import BodyShape
from pipeline.errors import InvalidInput


@dataclass
class Body:
    """A body in the dressing pose: metres, Y up, feet on y = 0, facing +Z, its left (``_l``) on +X.

    ``landmarks`` holds named points [3]: the joints (neck_base, neck_top, head, shoulder_l/r, elbow_l/r,
    wrist_l/r, hip_l/r, knee_l/r, ankle_l/r, pelvis, spine_*, clavicle_l/r) and the surface-derived chest,
    waist, hips, crotch (midline) and armpit_l/r points.
    """

    vertices: np.ndarray
    """[V, 3] float64."""
    faces: np.ndarray
    """[F, 3] int64, outward winding."""
    landmarks: dict[str, np.ndarray]
    measurements: BodyMeasurements
    shape: BodyShape
    anny_version: str
    cache_key: str
    _query: BodyDistanceQuery | None = field(default=None, init=False, repr=False, compare=False)
    _grid: DistanceGrid | None = field(default=None, init=False, repr=False, compare=False)

    def distance_query(self) -> BodyDistanceQuery:
        """Exact signed-distance queries against this body (built on first use)."""
        if self._query is None:
            self._query = BodyDistanceQuery(self.vertices, self.faces)
        return self._query

    def distance_grid(self) -> DistanceGrid:
        """The body's signed distance on a grid, from the disk cache or computed (a few seconds) and cached."""
        if self._grid is None:
            path = cache_dir() / f"grid-{self.cache_key}.npz"
            if path.is_file():
                data = np.load(path)
                self._grid = DistanceGrid(
                    origin_m=data["origin_m"], spacing_m=float(data["spacing_m"]), values=data["values"]
                )
            else:
                self._grid = build_distance_grid(self.distance_query())
                save_npz_atomic(
                    path,
                    origin_m=self._grid.origin_m,
                    spacing_m=np.float64(self._grid.spacing_m),
                    values=self._grid.values,
                )
        return self._grid


def signed_distance_to_body(body: Body, points: np.ndarray) -> np.ndarray:
    """Exact signed distance [N] (m, positive outside the body) of ``points`` [N, 3]."""
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise InvalidInput(f"points: expected an [N, 3] array, got shape {points.shape}", field="points")
    return body.distance_query().signed_distance(points)


def _anny_version() -> str:
    try:
        return importlib.metadata.version("anny")
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


_MEMORY: dict[str, Body] = {}


def load_body(shape: BodyShape | None = None) -> Body:
    """The body for ``shape`` (default: anny's average adult), from memory, the disk cache, or anny."""
    shape = BodyShape() if shape is None else shape
    if not isinstance(shape, BodyShape):
        raise InvalidInput(f"shape: expected a BodyShape, got {type(shape).__name__}", field="shape")
    version = _anny_version()
    key = body_cache_key(shape.cache_token(), version)
    if key in _MEMORY:
        return _MEMORY[key]
    path = cache_dir() / f"body-{key}.npz"
    body = _read_body(path, shape, version, key) if path.is_file() else None
    if body is None:
        body = _build_body(shape, key)
        _write_body(path, body)
    _MEMORY[key] = body
    return body


def _build_body(shape: BodyShape, key: str) -> Body:
    from pipeline.body.anny_build import build_raw_body

    raw = build_raw_body(shape)
    measurements, landmarks = measure_body(raw.vertices, raw.faces, raw.joints)
    return Body(
        vertices=raw.vertices,
        faces=raw.faces,
        landmarks=landmarks,
        measurements=measurements,
        shape=shape,
        anny_version=raw.anny_version,
        cache_key=key,
    )


def _write_body(path, body: Body) -> None:
    names = sorted(body.landmarks)
    save_npz_atomic(
        path,
        vertices=body.vertices,
        faces=body.faces,
        landmark_names=np.array(names),
        landmark_points=np.stack([body.landmarks[n] for n in names]),
        measurements_json=np.array(json.dumps(body.measurements.to_dict())),
    )


def _read_body(path, shape: BodyShape, version: str, key: str) -> Body | None:
    try:
        data = np.load(path)
        names = [str(n) for n in data["landmark_names"]]
        points = data["landmark_points"]
        return Body(
            vertices=data["vertices"].astype(np.float64),
            faces=data["faces"].astype(np.int64),
            landmarks={n: points[i].astype(np.float64) for i, n in enumerate(names)},
            measurements=BodyMeasurements.from_dict(json.loads(str(data["measurements_json"]))),
            shape=shape,
            anny_version=version,
            cache_key=key,
        )
    except (OSError, KeyError, ValueError):
        return None  # a damaged cache entry is rebuilt, not trusted
