"""Reading and writing STL triangle meshes (binary and ASCII), in numpy arrays."""

from __future__ import annotations

import itertools
import struct

import numpy as np
from numpy.typing import NDArray

from core.errors import MeshUnreadable


class StlError(MeshUnreadable):
    """The bytes are not a readable STL mesh."""


def parse_stl(data: bytes) -> NDArray[np.float64]:
    """Triangles of an STL file as an array of shape (n, 3, 3): triangle, corner, xyz."""
    if len(data) >= 84:
        (count,) = struct.unpack_from("<I", data, 80)
        if count > 0 and len(data) == 84 + 50 * count:
            rows = np.frombuffer(data, dtype=np.uint8, offset=84).reshape(count, 50)
            floats = rows[:, 12:48].copy().view("<f4").reshape(count, 3, 3)
            tris = floats.astype(np.float64)
            if not np.all(np.isfinite(tris)):
                raise StlError("the mesh has non-finite vertices")
            return tris
    try:
        text = data.decode("ascii")
    except UnicodeDecodeError:
        raise StlError("neither a binary STL (size does not match its count) nor ASCII") from None
    vertices = [
        [float(v) for v in line.split()[1:4]]
        for line in text.splitlines()
        if line.strip().startswith("vertex")
    ]
    if not vertices or len(vertices) % 3:
        raise StlError("no triangles found in ASCII STL")
    tris = np.array(vertices, dtype=np.float64).reshape(-1, 3, 3)
    if not np.all(np.isfinite(tris)):
        raise StlError("the mesh has non-finite vertices")
    return tris


def write_stl(triangles: NDArray[np.float64]) -> bytes:
    """Binary STL bytes of triangles shaped (n, 3, 3)."""
    tris = np.asarray(triangles, dtype=np.float64).reshape(-1, 3, 3)
    normals = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    lengths = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.divide(normals, lengths, out=np.zeros_like(normals), where=lengths > 0)
    rows = np.zeros(len(tris), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    rows["n"] = normals
    rows["v"] = tris
    return b"armsynth".ljust(80, b" ") + struct.pack("<I", len(tris)) + rows.tobytes()


def box_triangles(size: tuple[float, float, float]) -> NDArray[np.float64]:
    """The 12 triangles of a box of edge lengths ``size`` (m), centred on the origin."""
    hx, hy, hz = (s / 2 for s in size)
    c = np.array(
        [[sx * hx, sy * hy, sz * hz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
    )
    faces = [
        (0, 1, 3),
        (0, 3, 2),
        (4, 6, 7),
        (4, 7, 5),
        (0, 4, 5),
        (0, 5, 1),
        (2, 3, 7),
        (2, 7, 6),
        (0, 2, 6),
        (0, 6, 4),
        (1, 5, 7),
        (1, 7, 3),
    ]
    return np.array([[c[a], c[b], c[d]] for a, b, d in faces])


def tube_triangles(
    points_m: NDArray[np.float64], radius_m: float, sides: int = 16
) -> NDArray[np.float64]:
    """Triangles of a closed tube of radius ``radius_m`` swept along a polyline (m)."""
    pts = np.asarray(points_m, dtype=np.float64)
    rings = []
    for i in range(len(pts)):
        ahead = pts[min(i + 1, len(pts) - 1)] - pts[max(i - 1, 0)]
        axis = ahead / np.linalg.norm(ahead)
        helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        u = np.cross(axis, helper)
        u /= np.linalg.norm(u)
        v = np.cross(axis, u)
        angles = np.linspace(0.0, 2 * np.pi, sides, endpoint=False)
        rings.append(
            pts[i] + radius_m * (np.cos(angles)[:, None] * u + np.sin(angles)[:, None] * v)
        )
    tris = []
    for a, b in itertools.pairwise(rings):
        for k in range(sides):
            k2 = (k + 1) % sides
            tris.append([a[k], a[k2], b[k2]])
            tris.append([a[k], b[k2], b[k]])
    for ring, centre, flip in ((rings[0], pts[0], True), (rings[-1], pts[-1], False)):
        for k in range(sides):
            k2 = (k + 1) % sides
            tris.append([centre, ring[k2], ring[k]] if flip else [centre, ring[k], ring[k2]])
    return np.array(tris)
