"""Pressure fields on the articular face of a finite-element result (:mod:`hipocp.contact.fe`).

The articular face of the 10-node tetrahedra is a set of 6-node triangles (corners, then the
midside nodes of edges 1-2, 2-3, 3-1, as CalculiX numbers them). A nodal field on it is
interpolated linearly over the four sub-triangles of each face (:func:`split_quadratic`,
:func:`surface_integrals`). The pressure is the layer's normal stress at the nodes
(:func:`normal_stress`); in a nearly incompressible layer the midside nodes' values oscillate
on the element scale (:func:`midside_excess` measures it), so the reported field takes the
corners and is linear between them (:func:`corner_interpolated`; docs/fe_reference.md).
"""

from __future__ import annotations

import numpy as np


def split_quadratic(faces6: np.ndarray) -> np.ndarray:
    """The four linear sub-triangles of each 6-node triangle (corners, then the midside nodes
    of edges 1-2, 2-3, 3-1, as CalculiX numbers them)."""
    c0, c1, c2, m01, m12, m20 = faces6.T
    return np.concatenate(
        [
            np.column_stack([c0, m01, m20]),
            np.column_stack([m01, c1, m12]),
            np.column_stack([m20, m12, c2]),
            np.column_stack([m01, m12, m20]),
        ]
    )


#: Midside node of each edge of a 6-node triangle and the edge's two corners.
_EDGES6 = ((3, 0, 1), (4, 1, 2), (5, 2, 0))


def corner_interpolated(faces6: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Nodal values ``p`` with each midside node of the 6-node triangles ``faces6`` replaced
    by the mean of its edge's two corners: the field linear over each face between its
    corners, on the same nodes."""
    q = np.array(p, dtype=float, copy=True)
    for m, a, b in _EDGES6:
        q[faces6[:, m]] = 0.5 * (p[faces6[:, a]] + p[faces6[:, b]])
    return q


def midside_excess(faces6: np.ndarray, p: np.ndarray, *, above: float = 0.5) -> float:
    """Median over the edges whose corners' mean exceeds ``above`` times the peak of
    ``p[midside] / mean(p[corners])``: about 1 for a field smooth on the element scale
    (a parabola over a 3 mm edge of a 20 mm patch: below 1.006), above it where the
    midside nodes oscillate. NaN when no edge is that loaded."""
    peak = float(np.max(p)) if len(p) else 0.0
    ratios = []
    for m, a, b in _EDGES6:
        mean = 0.5 * (p[faces6[:, a]] + p[faces6[:, b]])
        sel = mean > above * peak
        ratios.append(p[faces6[sel, m]] / mean[sel])
    r = np.concatenate(ratios)
    return float(np.median(r)) if r.size and peak > 0 else float("nan")


def surface_integrals(
    points: np.ndarray, faces: np.ndarray, p: np.ndarray, *, loaded: np.ndarray | None = None
) -> dict:
    """Contact metrics of nodal pressures ``p`` (>= 0) on triangles ``faces``.

    Load (the scalar integral), resultant (the integral of ``p`` times the unit normal of the
    triangles as oriented) and centre of pressure integrate the linear interpolant of ``p``;
    the contact area is
    the tributary area (a third of each adjacent triangle) of the nodes with ``p > 0`` (and
    ``loaded``, when given), which
    puts the contact edge halfway between a loaded and an unloaded node; mean pressure is the
    load over that area and peak pressure the largest nodal value.
    """
    x = points[faces]
    a = 0.5 * np.linalg.norm(np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0]), axis=1)
    v = p[faces]
    load = float((a * v.mean(axis=1)).sum())
    # integral of a linear field times x over a triangle: A/12 (sum v + v_i) x_i
    moment = ((a / 12.0)[:, None, None] * (v.sum(axis=1)[:, None] + v)[:, :, None] * x).sum(
        axis=(0, 1)
    )
    tributary = np.bincount(faces.ravel(), weights=np.repeat(a / 3.0, 3), minlength=len(p))
    area = float(tributary[(p > 0) if loaded is None else (loaded & (p > 0))].sum())
    # resultant of the pressure along the faces' normals (their orientation's sign)
    normal = np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
    resultant = ((a * v.mean(axis=1))[:, None] * normal).sum(axis=0)
    return {
        "area": area,
        "load": load,
        "resultant": resultant,
        "mean": load / area if area > 0 else 0.0,
        "centre": moment / load if load > 0 else np.full(3, np.nan),
        "peak": float(p[np.unique(faces)].max()) if len(faces) else 0.0,
    }


def normal_stress(points, faces, node_ids, stress: dict) -> np.ndarray:
    """Compressive normal stress ``-n . sigma . n`` (Pa) at the vertices of the triangulated
    articular face (``points``, ``faces``; ``node_ids`` their CalculiX node numbers), from
    the nodal stresses of an ``.frd`` ``STRESS`` block (MPa; xx, yy, zz, xy, yz, zx), ``n``
    the area-weighted vertex normal. Zero where the block has no value."""
    x = points[faces]
    area_vec = np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0])
    n = np.zeros_like(points)
    for k in range(3):
        np.add.at(n, faces[:, k], area_vec)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
    sig = np.zeros((len(points), 3, 3))
    for i, node in enumerate(node_ids):
        v = stress.get(int(node))
        if v is not None:
            xx, yy, zz, xy, yz, zx = v[:6]
            sig[i] = [[xx, xy, zx], [xy, yy, yz], [zx, yz, zz]]
    return -np.einsum("ni,nij,nj->n", n, sig, n) * 1e6
