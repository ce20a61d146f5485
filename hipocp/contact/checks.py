r"""Checks and measurements of triangulated surfaces (:class:`~hipocp.contact.SurfaceMesh`).

The mesh half of :mod:`hipocp.contact.surfaces`, which re-exports the public names:

* :func:`check_surface` / :func:`validate_surface`: degenerate faces, non-manifold edges
  (shared by more than two faces), inconsistent orientation (two faces traversing their shared
  edge in the same direction) and, for a surface that should be closed, holes (boundary
  loops). Errors name the file, the count and an example index.
* :func:`fit_sphere`: algebraic least-squares sphere refined by geometric least squares.
* :func:`opening_axis` (of a cup) and :func:`radial_hits` (ray-triangle distances from a
  centre, for the layer thicknesses).

Face indices, edges and vertex indices all refer to the mesh passed in; nothing is modified.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from hipocp.contact.foundation import SurfaceMesh

_DEGENERATE_REL_AREA = 1e-10


# --------------------------------------------------------------------------- topology


def _edge_table(faces):
    """Directed edges (3F, 2), their face, undirected edge id and per-edge face count."""
    directed = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    owner = np.tile(np.arange(len(faces)), 3)
    _, edge_id, count = np.unique(
        np.sort(directed, axis=1), axis=0, return_inverse=True, return_counts=True
    )
    return directed, owner, edge_id.ravel(), count


@dataclass(frozen=True)
class SurfaceCheck:
    """Topological and geometric defects of a surface (indices into faces or directed edges).

    ``boundary_loops`` lists, for each connected chain of boundary edges (edges of one face),
    its vertex indices and its length (m).
    """

    n_faces: int
    n_vertices: int
    degenerate_faces: np.ndarray
    non_manifold_edges: np.ndarray
    misoriented_edges: np.ndarray
    boundary_edges: np.ndarray
    boundary_loops: tuple[tuple[np.ndarray, float], ...]

    @property
    def closed(self) -> bool:
        return len(self.boundary_edges) == 0

    @property
    def n_boundary_loops(self) -> int:
        return len(self.boundary_loops)


def check_surface(mesh: SurfaceMesh) -> SurfaceCheck:
    """Find degenerate faces, non-manifold and misoriented edges and boundary loops.

    Edges are returned as ``(vertex a, vertex b, face)`` rows.
    """
    faces, pts = mesh.faces, mesh.points_m
    a, b, c = (pts[faces[:, k]] for k in range(3))
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    scale = float(np.median(area)) if len(area) else 0.0
    repeated = (
        (faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2]) | (faces[:, 2] == faces[:, 0])
    )
    degenerate = np.flatnonzero(repeated | (area <= _DEGENERATE_REL_AREA * max(scale, 1e-300)))
    directed, owner, edge_id, count = _edge_table(faces)
    rows = np.column_stack([directed, owner])
    per_edge = count[edge_id]
    non_manifold = rows[per_edge > 2]
    # two faces sharing an edge must traverse it in opposite directions
    _, dir_id, dir_count = np.unique(directed, axis=0, return_inverse=True, return_counts=True)
    misoriented = rows[(per_edge == 2) & (dir_count[dir_id.ravel()] > 1)]
    boundary = rows[per_edge == 1]
    return SurfaceCheck(
        n_faces=len(faces),
        n_vertices=len(pts),
        degenerate_faces=degenerate,
        non_manifold_edges=non_manifold,
        misoriented_edges=misoriented,
        boundary_edges=boundary,
        boundary_loops=_boundary_loops(boundary[:, :2], pts),
    )


def _boundary_loops(edges, pts):
    """Connected chains of boundary edges: (vertex indices, length), longest first."""
    if len(edges) == 0:
        return ()
    verts, local = np.unique(edges, return_inverse=True)
    local = local.reshape(-1, 2)
    n = len(verts)
    graph = coo_matrix((np.ones(len(local)), (local[:, 0], local[:, 1])), shape=(n, n))
    n_loops, labels = connected_components(graph, directed=False)
    lengths = np.linalg.norm(pts[edges[:, 0]] - pts[edges[:, 1]], axis=1)
    edge_label = labels[local[:, 0]]
    loop_length = np.bincount(edge_label, weights=lengths, minlength=n_loops)
    loops = [(verts[labels == k], float(loop_length[k])) for k in range(n_loops)]
    return tuple(sorted(loops, key=lambda loop: -loop[1]))


def validate_surface(
    mesh: SurfaceMesh, *, closed: bool = False, source: str = "mesh"
) -> SurfaceCheck:
    """Raise ``ValueError`` naming ``source`` for every defect found; return the check.

    Defects: degenerate (zero-area) faces, non-manifold edges (shared by more than two faces),
    inconsistent orientation (neighbouring faces traversing their shared edge in the same
    direction) and, with ``closed=True``, holes (boundary loops). Each is reported with its
    count and an example index.
    """
    if len(mesh.faces) == 0:
        raise ValueError(f"{source}: the mesh has no faces")
    chk = check_surface(mesh)
    problems = []
    if len(chk.degenerate_faces):
        problems.append(
            f"{len(chk.degenerate_faces)} degenerate (zero-area) face(s), first at face "
            f"{chk.degenerate_faces[0]}"
        )
    if len(chk.non_manifold_edges):
        v0, v1, f = chk.non_manifold_edges[0]
        n_edges = len({tuple(sorted(e)) for e in chk.non_manifold_edges[:, :2].tolist()})
        problems.append(
            f"{n_edges} non-manifold edge(s) shared by more than two faces, e.g. edge "
            f"({v0}, {v1}) of face {f}"
        )
    if len(chk.misoriented_edges):
        v0, v1, f = chk.misoriented_edges[0]
        faces = np.unique(chk.misoriented_edges[:, 2])
        problems.append(
            f"inconsistent orientation: {len(chk.misoriented_edges) // 2} edge(s) traversed in "
            f"the same direction by both of their faces ({len(faces)} faces involved), e.g. "
            f"edge ({v0}, {v1}) of face {f}; reverse the vertex order of the flipped faces"
        )
    if closed and not chk.closed:
        v0, v1, f = chk.boundary_edges[0]
        problems.append(
            f"the surface should be closed but has {chk.n_boundary_loops} hole(s) "
            f"({len(chk.boundary_edges)} boundary edges), e.g. edge ({v0}, {v1}) of face {f}"
        )
    if problems:
        raise ValueError(f"{source}: " + "; ".join(problems))
    return chk


def _face_components(faces):
    """Labels of the edge-connected components of a face set."""
    if len(faces) == 0:
        return 0, np.zeros(0, dtype=np.int64)
    _, owner, edge_id, _ = _edge_table(faces)
    incidence = coo_matrix((np.ones(len(owner)), (owner, edge_id)))
    adjacency = (incidence @ incidence.T).tocoo()
    return connected_components(adjacency, directed=False)


def _submesh(mesh: SurfaceMesh, face_index) -> SurfaceMesh:
    faces = mesh.faces[face_index]
    used, inverse = np.unique(faces, return_inverse=True)
    return SurfaceMesh(points_m=mesh.points_m[used], faces=inverse.reshape(-1, 3))


def _reversed(mesh: SurfaceMesh) -> SurfaceMesh:
    return SurfaceMesh(points_m=mesh.points_m, faces=mesh.faces[:, ::-1])


# --------------------------------------------------------------------------- geometry


def fit_sphere(points) -> tuple[np.ndarray, float, float]:
    """Least-squares sphere through ``points`` (N, 3).

    The algebraic fit (linear in centre and :math:`r^2 - |c|^2`) starts a geometric fit
    (:func:`scipy.optimize.least_squares` on the distances :math:`|p - c| - r`).

    Returns
    -------
    centre : numpy.ndarray (3,)
    radius : float
    rms : float
        Root mean square of the geometric residuals (same unit as the points).
    """
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) < 4 or not np.all(np.isfinite(p)):
        raise ValueError(f"a sphere fit needs at least 4 finite 3-D points, got shape {p.shape}")
    shift = p.mean(axis=0)
    scale = float(np.sqrt(((p - shift) ** 2).sum(axis=1).mean()))
    if scale == 0:
        raise ValueError("a sphere fit needs distinct points")
    q = (p - shift) / scale
    a = np.column_stack([2.0 * q, np.ones(len(q))])
    sol, _, rank, _ = np.linalg.lstsq(a, (q**2).sum(axis=1), rcond=None)
    if rank < 4:
        raise ValueError("a sphere fit needs points that are not coplanar")
    c0 = sol[:3]
    r0 = float(np.sqrt(max(sol[3] + c0 @ c0, 1e-12)))

    def residual(x):
        return np.linalg.norm(q - x[:3], axis=1) - x[3]

    def jacobian(x):
        rel = q - x[:3]
        dist = np.linalg.norm(rel, axis=1, keepdims=True)
        return np.column_stack([-rel / dist, -np.ones(len(q))])

    fit = least_squares(residual, np.r_[c0, r0], jac=jacobian, xtol=1e-14, ftol=1e-14, gtol=1e-14)
    centre = fit.x[:3] * scale + shift
    radius = float(abs(fit.x[3]) * scale)
    rms = float(np.sqrt(np.mean(fit.fun**2)) * scale)
    return centre, radius, rms


def opening_axis(mesh: SurfaceMesh, centre) -> np.ndarray:
    """Cup opening axis: minus the area-weighted mean of the unit directions from ``centre`` to
    the face centroids (out of the cup, away from its dome)."""
    rel = mesh.centroids_m - np.asarray(centre, dtype=float)
    rel /= np.linalg.norm(rel, axis=1, keepdims=True)
    v = -(mesh.areas_m2[:, None] * rel).sum(axis=0)
    return v / np.linalg.norm(v)


def _radial_cos(mesh: SurfaceMesh, centre) -> tuple[np.ndarray, np.ndarray]:
    """Cosine between each face normal and the outward radial direction; centroid radii."""
    rel = mesh.centroids_m - np.asarray(centre, dtype=float)
    radius = np.linalg.norm(rel, axis=1)
    return np.einsum("ij,ij->i", mesh.normals, rel) / radius, radius


def _signed_volume(mesh: SurfaceMesh, centre) -> float:
    a, b, c = (mesh.points_m[mesh.faces[:, k]] - centre for k in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def radial_hits(mesh: SurfaceMesh, origin, directions, *, chunk: int = 256) -> np.ndarray:
    """Distance from ``origin`` along each unit direction to the nearest face of ``mesh``
    (``nan`` where the ray misses): Möller-Trumbore ray-triangle intersection, with a
    tolerance of 1e-9 in the barycentric coordinates so that a ray through an edge or vertex
    is not lost between two faces."""
    eps = 1e-9
    o = np.asarray(origin, dtype=float)
    d = np.asarray(directions, dtype=float)
    v0, v1, v2 = (mesh.points_m[mesh.faces[:, k]] for k in range(3))
    e1, e2 = v1 - v0, v2 - v0
    s = o - v0
    out = np.full(len(d), np.nan)
    qvec = np.cross(s, e1)
    t_num = np.einsum("fi,fi->f", e2, qvec)
    for start in range(0, len(d), chunk):
        dk = d[start : start + chunk]
        pvec = np.cross(dk[:, None, :], e2[None, :, :])
        det = np.einsum("rfi,fi->rf", pvec, e1)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / det
            u = np.einsum("rfi,fi->rf", pvec, s) * inv
            v = (dk @ qvec.T) * inv
            t = t_num[None, :] * inv
        ok = (np.abs(det) > 1e-300) & (u >= -eps) & (v >= -eps) & (u + v <= 1 + eps) & (t > 0)
        best = np.where(ok, t, np.inf).min(axis=1)
        out[start : start + chunk] = np.where(np.isfinite(best), best, np.nan)
    return out
