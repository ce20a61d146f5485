r"""Muscle forces on a bone surface: lines of action, point loads and mapped tractions.

**Muscle forces on a bone surface** the user gives (:func:`read_bone_surface`, meshio): the
hip-crossing line of action of every element (:func:`muscle_lines`) pulls the bone at its
attachment point towards its other end. Either

* :func:`point_loads`: the element force at the mesh node nearest the attachment point, or
* :func:`distributed_loads`: each muscle's force spread as a traction over its attachment
  patch (faces within a radius of its attachment points, or faces the user names), the fibre
  direction at each face given by the **polar mapping** of the attachment patch and of the
  muscle's area at the other end (the fan of its elements' other ends) to a unit disc: a face
  at polar coordinates :math:`(\rho, \theta)` of its patch pulls towards the point at the same
  :math:`(\rho, \theta)` of the other area (:class:`PolarPatch`). The tractions
  :math:`t_f = (|F| / |D|)\, Q\, d_f`, with :math:`d_f` the mapped unit directions,
  :math:`D = \sum_f A_f d_f` and :math:`Q` the smallest rotation taking :math:`D` onto the
  muscle's resultant :math:`F`, integrate exactly to :math:`F`; :math:`Q` is the identity
  when the mapped fibres already add up along :math:`F` and its angle is reported.

The writers (FEBio, Abaqus, VTK) are in :mod:`hipocp.export.loads`, which re-exports this
module's API.
"""

from __future__ import annotations

import csv
import warnings
from dataclasses import dataclass
from pathlib import Path

import meshio
import numpy as np
from scipy.spatial import ConvexHull
from scipy.spatial.transform import Rotation

from hipocp.results import Results
from hipocp.trial import StanceLoads

FRAMES = ("pelvis", "femur")
UNITS = {"m": 1.0, "mm": 1e-3}


def check_frame(frame: str, what: str = "export frame") -> None:
    if frame not in FRAMES:
        raise ValueError(f"unknown {what} {frame!r}; expected one of {FRAMES}")


# --------------------------------------------------------------------------- bone surfaces


@dataclass(frozen=True)
class BoneSurface:
    """A triangulated bone surface: points (m, in the bone's frame), faces, the file's unit."""

    source: str
    points_m: np.ndarray
    faces: np.ndarray
    unit: str = "m"

    def __post_init__(self):
        if self.unit not in UNITS:
            raise ValueError(f"unknown length unit {self.unit!r}; expected one of {list(UNITS)}")
        pts, faces = np.asarray(self.points_m, float), np.asarray(self.faces, int)
        if pts.ndim != 2 or pts.shape[1] != 3 or faces.ndim != 2 or faces.shape[1] != 3:
            raise ValueError(f"{self.source}: need (P, 3) points and (F, 3) triangles")
        if faces.size and (faces.min() < 0 or faces.max() >= len(pts)):
            raise ValueError(f"{self.source}: a face refers to a point that does not exist")
        object.__setattr__(self, "points_m", pts)
        object.__setattr__(self, "faces", faces)

    @property
    def scale(self) -> float:
        """Metres per unit of the source file."""
        return UNITS[self.unit]

    @property
    def _corners(self):
        p = self.points_m
        return p[self.faces[:, 0]], p[self.faces[:, 1]], p[self.faces[:, 2]]

    @property
    def areas_m2(self) -> np.ndarray:
        a, b, c = self._corners
        return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)

    @property
    def normals(self) -> np.ndarray:
        a, b, c = self._corners
        n = np.cross(b - a, c - a)
        return n / np.linalg.norm(n, axis=1, keepdims=True)

    @property
    def centroids_m(self) -> np.ndarray:
        a, b, c = self._corners
        return (a + b + c) / 3.0


def read_bone_surface(path, *, unit: str = "mm") -> BoneSurface:
    """A bone surface mesh (any meshio format; triangles, quads split in two), coordinates in
    ``unit`` in the frame of the bone the loads are exported for (femur or pelvis frame of the
    model: origin at the hip joint centre)."""
    if unit not in UNITS:
        raise ValueError(f"unknown length unit {unit!r}; expected one of {list(UNITS)}")
    with warnings.catch_warnings():
        # meshio's STL reader multiplies a uint32 read from an ASCII file: a harmless overflow
        warnings.filterwarnings("ignore", category=RuntimeWarning, module=r"meshio\.")
        mesh = meshio.read(path)
    faces = [c.data for c in mesh.cells if c.type == "triangle"]
    faces += [c.data[:, [0, 1, 2]] for c in mesh.cells if c.type == "quad"]
    faces += [c.data[:, [0, 2, 3]] for c in mesh.cells if c.type == "quad"]
    if not faces:
        raise ValueError(f"{path}: no triangle or quad surface cells")
    return BoneSurface(
        source=str(path),
        points_m=np.asarray(mesh.points[:, :3], float) * UNITS[unit],
        faces=np.vstack(faces),
        unit=unit,
    )


def closest_points(surface: BoneSurface, query) -> tuple[np.ndarray, np.ndarray]:
    """Distance (m) from each query point to the surface and the closest point on it.

    Exact point-triangle distances (projection onto the plane, clamped to the triangle's
    edges and corners), evaluated against every face.
    """
    q = np.atleast_2d(np.asarray(query, float))
    a, b, c = surface._corners
    best_d = np.full(len(q), np.inf)
    best_p = np.zeros_like(q)
    for i, x in enumerate(q):
        p = _closest_on_triangles(x, a, b, c)
        d = np.linalg.norm(p - x, axis=1)
        j = int(np.argmin(d))
        best_d[i], best_p[i] = d[j], p[j]
    return best_d, best_p


def _closest_on_triangles(x, a, b, c):
    """Closest point to ``x`` on each triangle (a, b, c rows): the plane projection if inside,
    else the closest point of the three edges."""
    ab, ac = b - a, c - a
    n = np.cross(ab, ac)
    nn = np.einsum("ij,ij->i", n, n)
    proj = x - (np.einsum("ij,ij->i", x - a, n) / nn)[:, None] * n
    # barycentric test of the projection
    v0, v1, v2 = ab, ac, proj - a
    d00, d01, d11 = (np.einsum("ij,ij->i", u, w) for u, w in ((v0, v0), (v0, v1), (v1, v1)))
    d20, d21 = np.einsum("ij,ij->i", v2, v0), np.einsum("ij,ij->i", v2, v1)
    den = d00 * d11 - d01 * d01
    v = (d11 * d20 - d01 * d21) / den
    w = (d00 * d21 - d01 * d20) / den
    inside = (v >= 0) & (w >= 0) & (v + w <= 1)
    best = proj.copy()
    dist = np.where(inside, np.linalg.norm(proj - x, axis=1), np.inf)
    for p0, p1 in ((a, b), (b, c), (c, a)):
        e = p1 - p0
        s = np.clip(np.einsum("ij,ij->i", x - p0, e) / np.einsum("ij,ij->i", e, e), 0.0, 1.0)
        q = p0 + s[:, None] * e
        dq = np.linalg.norm(q - x, axis=1)
        better = dq < dist
        best[better], dist[better] = q[better], dq[better]
    return best


# --------------------------------------------------------------------------- lines of action


@dataclass(frozen=True)
class MuscleLines:
    """Per instant (rows) and element: the attachment point on the bone, the other end of the
    line of action and the force on the bone, all in the bone's frame (m, N)."""

    bone: str
    time_s: np.ndarray
    names: tuple[str, ...]
    groups: tuple[str, ...]
    points_m: np.ndarray
    other_points_m: np.ndarray
    forces_n: np.ndarray

    def __post_init__(self):
        check_frame(self.bone, "bone")
        n, m = len(self.time_s), len(self.names)
        for key in ("points_m", "other_points_m", "forces_n"):
            value = np.asarray(getattr(self, key), float)
            if value.shape != (n, m, 3):
                raise ValueError(f"muscle lines: {key} has shape {value.shape}, not {(n, m, 3)}")
            object.__setattr__(self, key, value)
        if len(self.groups) != m:
            raise ValueError("muscle lines: one group per element")


@dataclass(frozen=True)
class StanceGeometry:
    """What the muscle exports need of a stance: per instant (rows) the hip-crossing segment
    of every element, pelvis-side and leg-side points in the pelvis frame (m), and the femur's
    orientation (femur to pelvis); ``leg_segments`` names the body each leg point is fixed in
    (``"femur"``, ``"tibia"``, ...; ``"none"`` for an element that does not cross the hip, ``""``
    when unknown) and ``groups`` the muscle each element belongs to."""

    time_s: np.ndarray
    names: tuple[str, ...]
    pelvis_points_m: np.ndarray
    leg_points_m: np.ndarray
    femur_rotation: np.ndarray
    leg_segments: tuple[str, ...]
    groups: tuple[str, ...] = ()

    def __post_init__(self):
        if not self.groups:
            object.__setattr__(self, "groups", tuple(self.names))

    def on(self, segment: str) -> list[str]:
        """Elements whose leg point is fixed in ``segment``."""
        return [n for n, s in zip(self.names, self.leg_segments, strict=True) if s == segment]


def stance_geometry(stance: StanceLoads, names, leg_segments=None, groups=None):
    """The geometry of a prepared stance (``leg_segments`` default: unknown, ``""``;
    ``groups`` default: the element names)."""
    return StanceGeometry(
        time_s=np.asarray(stance.time_s, float),
        names=tuple(names),
        pelvis_points_m=np.array([ld.pelvis_points_m.T for ld in stance.loads]),
        leg_points_m=np.array([ld.leg_points_m.T for ld in stance.loads]),
        femur_rotation=np.array([ld.femur_rotation for ld in stance.loads]),
        leg_segments=tuple(leg_segments or [""] * len(names)),
        groups=tuple(groups or names),
    )


def write_stance_geometry(geometry: StanceGeometry, out_dir, *, prefix: str = "") -> list[Path]:
    """``geometry_points.csv`` (one row per instant and element) and ``femur_rotation.csv``
    (the nine entries of R, row by row, per instant)."""
    from hipocp.io import write_table

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    header = ["instant", "time_s", "element", "group", "leg_segment"]
    header += [f"pelvis_point_{a}_m" for a in "xyz"] + [f"leg_point_{a}_m" for a in "xyz"]
    labels = list(zip(geometry.names, geometry.groups, geometry.leg_segments, strict=True))
    rows = [
        [k, t, *label, *geometry.pelvis_points_m[k, j], *geometry.leg_points_m[k, j]]
        for k, t in enumerate(geometry.time_s)
        for j, label in enumerate(labels)
    ]
    fmt = "{:.17g}"
    points = write_table(out / f"{prefix}geometry_points.csv", header, rows, fmt=fmt)
    rot_header = ["time_s"] + [f"r{i}{j}" for i in range(3) for j in range(3)]
    rot_rows = [
        [t, *r.ravel()] for t, r in zip(geometry.time_s, geometry.femur_rotation, strict=True)
    ]
    rot = write_table(out / f"{prefix}femur_rotation.csv", rot_header, rot_rows, fmt=fmt)
    return [points, rot]


def read_stance_geometry(folder, *, prefix: str = "") -> StanceGeometry:
    """Read what :func:`write_stance_geometry` wrote."""

    folder = Path(folder)
    with (folder / f"{prefix}geometry_points.csv").open() as fh:
        rows = list(csv.reader(fh))[1:]
    n_t = max(int(r[0]) for r in rows) + 1
    names = list(dict.fromkeys(r[2] for r in rows))
    groups = {r[2]: r[3] for r in rows}
    segs = {r[2]: r[4] for r in rows}
    m = len(names)
    values = np.array([[float(x) for x in r[5:11]] for r in rows]).reshape(n_t, m, 6)
    from hipocp.io import read_table

    _, rot = read_table(folder / f"{prefix}femur_rotation.csv")
    return StanceGeometry(
        time_s=rot[:, 0],
        names=tuple(names),
        pelvis_points_m=values[:, :, :3],
        leg_points_m=values[:, :, 3:],
        femur_rotation=rot[:, 1:].reshape(-1, 3, 3),
        leg_segments=tuple(segs[n] for n in names),
        groups=tuple(groups[n] for n in names),
    )


def muscle_lines(results: Results, geometry, *, bone: str = "femur", elements=None):
    """The lines of action of the solved stance on the femur or the pelvis.

    ``geometry``: a :class:`StanceGeometry` or the problem's :class:`StanceLoads`.
    ``elements``: element or muscle names to keep (default: all; for the femur pass only
    those whose hip-crossing segment ends on the femur, e.g. ``geometry.on("femur")``). The
    femur frame has its origin at the hip joint centre and turns with the femur; the head
    translation of a coupled solve moves the femur with its frame. Forces below zero (within
    the solver's tolerance of the zero bound) are taken as zero.
    """
    check_frame(bone, "bone")
    if isinstance(geometry, StanceLoads):
        geometry = stance_geometry(geometry, results.muscle_names)
    if len(geometry.time_s) != results.n_instants or not np.allclose(
        geometry.time_s, results.time_s
    ):
        raise ValueError("the stance's instants differ from the results' instants")
    if tuple(geometry.names) != tuple(results.muscle_names):
        raise ValueError("the stance geometry's elements differ from the results' muscles")
    names = list(results.muscle_names)
    keep = list(range(len(names)))
    if elements is not None:
        wanted = set(elements)
        keep = [j for j in keep if names[j] in wanted or results.muscle_groups[j] in wanted]
        unknown = wanted - {names[j] for j in keep} - {results.muscle_groups[j] for j in keep}
        if unknown:
            raise ValueError(f"no muscle or element called {sorted(unknown)} in the results")
    span = np.linalg.norm(geometry.pelvis_points_m - geometry.leg_points_m, axis=2).min(axis=0)
    flat = [names[j] for j in keep if not span[j] > 0]
    if flat:
        raise ValueError(
            f"elements {flat} have no hip-crossing segment (muscles below the hip, e.g. of a "
            "whole-leg equilibrium): leave them out with elements=..."
        )
    pts, other, force = [], [], []
    for k in range(results.n_instants):
        u = results.translation_m[k]
        p, s = geometry.pelvis_points_m[k, keep], geometry.leg_points_m[k, keep]
        e = p - (s + u)
        e /= np.linalg.norm(e, axis=1, keepdims=True)
        f = np.maximum(results.forces_n[k, keep], 0.0)[:, None] * e  # -1e-7 N is a zero
        if bone == "femur":
            r = geometry.femur_rotation[k]
            pts.append(s @ r), other.append((p - u) @ r), force.append(f @ r)
        else:
            pts.append(p), other.append(s + u), force.append(-f)
    return MuscleLines(
        bone=bone,
        time_s=results.time_s,
        names=tuple(names[j] for j in keep),
        groups=tuple(results.muscle_groups[j] for j in keep),
        points_m=np.array(pts),
        other_points_m=np.array(other),
        forces_n=np.array(force),
    )


def leg_segments(model) -> list[str]:
    """The segment each element of a :class:`hipocp.model.Model` reaches the leg on (``"none"``
    for the knee and ankle muscles of a whole leg, which do not cross the hip)."""
    return [
        m.path[m.crossing_index].segment if m.crosses_hip else "none" for m in model.all_muscles
    ]


def _check_on_surface(lines: MuscleLines, surface: BoneSurface, tolerance_m: float):
    """Mean attachment point of every element, checked to lie within the tolerance of the
    surface at every instant (the distance at the mean plus the largest excursion from it
    bounds the others; they are computed exactly only where that bound exceeds it)."""
    mean = lines.points_m.mean(axis=0)
    dist, _ = closest_points(surface, mean)
    spread = np.linalg.norm(lines.points_m - mean, axis=2).max(axis=0)
    for j in np.flatnonzero(dist + spread > tolerance_m):
        dist[j] = max(dist[j], closest_points(surface, lines.points_m[:, j])[0].max())
    far = np.flatnonzero(dist > tolerance_m)
    if far.size:
        j = int(far[np.argmax(dist[far])])
        raise ValueError(
            f"{surface.source}: the attachment point of {lines.names[j]!r} lies "
            f"{dist[j] * 1e3:.3g} mm from the bone surface, beyond the tolerance of "
            f"{tolerance_m * 1e3:.3g} mm ({far.size} elements in all: is the mesh in the "
            f"{lines.bone} frame and in the unit given?)"
        )
    return mean


# --------------------------------------------------------------------------- nodal loads


@dataclass(frozen=True)
class NodalLoads:
    """Forces (N) at mesh nodes over stance: ``forces_n`` (N instants, K nodes, 3), with the
    0-based ``nodes`` and the muscles loading each node (``labels``); optional face
    tractions (N, F, 3) in N/m² for the VTK output."""

    surface: BoneSurface
    time_s: np.ndarray
    nodes: np.ndarray
    forces_n: np.ndarray
    labels: tuple[str, ...]
    tractions_pa: np.ndarray | None = None
    patch_id: np.ndarray | None = None


def point_loads(lines: MuscleLines, surface: BoneSurface, *, tolerance_m: float = 5e-3):
    """Each element's force at the mesh node nearest its (mean) attachment point."""
    mean = _check_on_surface(lines, surface, tolerance_m)
    nearest = np.array([int(np.argmin(np.linalg.norm(surface.points_m - x, axis=1))) for x in mean])
    nodes = np.unique(nearest)
    forces = np.zeros((len(lines.time_s), len(nodes), 3))
    labels = []
    for i, node in enumerate(nodes):
        here = np.flatnonzero(nearest == node)
        forces[:, i] = lines.forces_n[:, here].sum(axis=1)
        labels.append(" ".join(dict.fromkeys(lines.groups[j] for j in here)))
    return NodalLoads(surface, lines.time_s, nodes, forces, tuple(labels))


# --------------------------------------------------------------------------- polar mapping


@dataclass(frozen=True)
class PolarPatch:
    r"""An area mapped to the unit disc by polar coordinates about its centre.

    In the plane through ``centre`` spanned by ``u`` and ``v`` (normal ``normal``), a point at
    distance :math:`r` and angle :math:`\theta` from the centre has :math:`\rho = r /
    R(\theta)`, with :math:`R(\theta)` the distance to the boundary along that ray
    (``boundary``: 2-D segments in (u, v) coordinates). A patch without area (fewer than three
    non-collinear points) is its centre: :math:`R = 0`.
    """

    centre: np.ndarray
    normal: np.ndarray
    u: np.ndarray
    v: np.ndarray
    boundary: np.ndarray

    def radius(self, theta) -> np.ndarray:
        """:math:`R(\\theta)`: the farthest crossing of the boundary by the ray at theta."""
        theta = np.atleast_1d(np.asarray(theta, float))
        if len(self.boundary) == 0:
            return np.zeros_like(theta)
        d = np.column_stack([np.cos(theta), np.sin(theta)])
        a, b = self.boundary[:, 0], self.boundary[:, 1]
        e = b - a
        den = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (a[None, :, 0] * e[None, :, 1] - a[None, :, 1] * e[None, :, 0]) / den
            s = (a[None, :, 0] * d[:, None, 1] - a[None, :, 1] * d[:, None, 0]) / den
        hit = (np.abs(den) > 1e-300) & (s >= -1e-12) & (s <= 1 + 1e-12) & (t > 0)
        r = np.where(hit, t, -np.inf).max(axis=1)
        if np.any(~np.isfinite(r)):
            raise ValueError("a ray from the patch centre misses its boundary")
        return r

    def polar(self, x) -> tuple[np.ndarray, np.ndarray]:
        """:math:`(\\rho, \\theta)` of points (projected onto the patch plane)."""
        rel = np.atleast_2d(np.asarray(x, float)) - self.centre
        pu, pv = rel @ self.u, rel @ self.v
        theta = np.arctan2(pv, pu)
        big_r = self.radius(theta)
        return np.hypot(pu, pv) / big_r, theta

    def point(self, rho, theta) -> np.ndarray:
        """The point of the patch plane at :math:`(\\rho, \\theta)`."""
        rho, theta = np.asarray(rho, float), np.asarray(theta, float)
        r = rho * self.radius(theta)
        return (
            self.centre
            + (r * np.cos(theta))[:, None] * self.u
            + (r * np.sin(theta))[:, None] * self.v
        )


def _plane_basis(normal, forward, reference):
    n = normal if normal @ forward >= 0 else -normal
    u = reference - (reference @ n) * n
    u /= np.linalg.norm(u)
    return n, u, np.cross(n, u)


def _reference(*normals) -> np.ndarray:
    """The frame axis farthest from being normal to any of the planes (the angle origin of
    both patches of a muscle): the axis with the largest smallest in-plane projection."""
    n = np.array(normals)
    score = (1.0 - (n @ np.eye(3)) ** 2).min(axis=0)
    return np.eye(3)[int(np.argmax(score))]


def patch_from_faces(surface: BoneSurface, faces, forward, reference) -> PolarPatch:
    """The polar patch of a set of faces: area-weighted centre and normal; boundary edges
    (those of one face of the set) projected on the plane."""
    faces = np.asarray(faces, int)
    area = surface.areas_m2[faces]
    centre = (area[:, None] * surface.centroids_m[faces]).sum(axis=0) / area.sum()
    normal = (area[:, None] * surface.normals[faces]).sum(axis=0)
    n, u, v = _plane_basis(normal / np.linalg.norm(normal), forward, reference)
    tri = surface.faces[faces]
    edges = np.sort(np.vstack([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    uniq, count = np.unique(edges, axis=0, return_counts=True)
    rim = uniq[count == 1]
    ends = surface.points_m[rim] - centre  # (S, 2, 3)
    return PolarPatch(centre, n, u, v, np.stack([ends @ u, ends @ v], axis=-1))


def patch_from_points(points, forward, reference) -> PolarPatch:
    """The polar patch of a point cloud: best-fit plane, convex hull as the boundary, hull
    area centroid as the centre; fewer than three non-collinear points give a point."""
    pts = np.atleast_2d(np.asarray(points, float))
    mean = pts.mean(axis=0)
    _, sv, vt = np.linalg.svd(pts - mean)
    if len(pts) < 3 or sv[1] < 1e-9 * max(sv[0], 1e-300):
        n, u, v = _plane_basis(forward, forward, reference)
        return PolarPatch(mean, n, u, v, np.zeros((0, 2, 2)))
    n, u, v = _plane_basis(vt[2], forward, reference)
    xy = np.column_stack([(pts - mean) @ u, (pts - mean) @ v])
    ring = xy[ConvexHull(xy).vertices]
    nxt = np.roll(ring, -1, axis=0)
    cross = ring[:, 0] * nxt[:, 1] - nxt[:, 0] * ring[:, 1]
    c2 = ((ring + nxt) * cross[:, None]).sum(axis=0) / (3.0 * cross.sum())
    centre = mean + c2[0] * u + c2[1] * v
    return PolarPatch(centre, n, u, v, np.stack([ring - c2, nxt - c2], axis=1))


def _align(a, b) -> np.ndarray:
    """The smallest rotation matrix taking unit vector ``a`` onto unit vector ``b``."""
    axis = np.cross(a, b)
    s, c = np.linalg.norm(axis), float(np.clip(a @ b, -1.0, 1.0))
    if s < 1e-15:
        if c > 0:
            return np.eye(3)
        perp = np.cross(a, _reference(a))
        return Rotation.from_rotvec(np.pi * perp / np.linalg.norm(perp)).as_matrix()
    return Rotation.from_rotvec(axis / s * np.arctan2(s, c)).as_matrix()


@dataclass(frozen=True)
class PatchTractions:
    """One muscle's tractions: its patch (face indices), per instant the traction of every
    patch face (N/m²), the mapped unit directions and the angle (rad) of the alignment
    rotation :math:`Q`."""

    group: str
    faces: np.ndarray
    tractions_pa: np.ndarray
    directions: np.ndarray
    alignment_rad: np.ndarray


def mapped_directions(patch: PolarPatch, other: PolarPatch, x) -> np.ndarray:
    """Unit fibre directions at points ``x`` of ``patch``: towards the point of ``other`` at the
    same polar coordinates."""
    rho, theta = patch.polar(x)
    d = other.point(rho, theta) - np.atleast_2d(x)
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def patch_tractions(surface, faces, other_points, forces, group="") -> PatchTractions:
    """Tractions of one muscle over its patch ``faces`` at every instant, from its elements'
    other ends ``other_points`` (N, M, 3) and forces on the bone ``forces`` (N, M, 3)."""
    faces = np.asarray(faces, int)
    area, x = surface.areas_m2[faces], surface.centroids_m[faces]
    n_t = len(other_points)
    tractions = np.zeros((n_t, len(faces), 3))
    directions = np.zeros_like(tractions)
    angle = np.zeros(n_t)
    centre = area @ x / area.sum()
    forward0 = other_points.mean(axis=(0, 1)) - centre
    forward0 /= np.linalg.norm(forward0)
    normal = area @ surface.normals[faces]
    reference = _reference(forward0, normal / np.linalg.norm(normal))
    patch = patch_from_faces(surface, faces, forward0, reference)
    for k in range(n_t):
        other = patch_from_points(other_points[k], forward0, reference)
        d = mapped_directions(patch, other, x)
        total = forces[k].sum(axis=0)
        big_d = area @ d
        directions[k] = d
        if np.linalg.norm(total) == 0:
            continue
        q = _align(big_d / np.linalg.norm(big_d), total / np.linalg.norm(total))
        angle[k] = np.linalg.norm(Rotation.from_matrix(q).as_rotvec())
        tractions[k] = np.linalg.norm(total) / np.linalg.norm(big_d) * d @ q.T
    return PatchTractions(group, faces, tractions, directions, angle)


def distributed_loads(
    lines: MuscleLines,
    surface: BoneSurface,
    *,
    patch_radius_m: float = 0.01,
    tolerance_m: float = 5e-3,
    patches: dict | None = None,
) -> tuple[NodalLoads, list[PatchTractions]]:
    """Each muscle's force as a traction over its attachment patch (module docstring).

    The patch of a muscle is ``patches[muscle]`` (face indices) where given, otherwise the
    faces whose centroid lies within ``patch_radius_m`` of one of its elements' attachment
    points. Nodal forces: each face's :math:`t_f A_f` split equally over its three corners.
    """
    mean = _check_on_surface(lines, surface, tolerance_m)
    patches = patches or {}
    unknown = sorted(set(patches) - set(lines.groups))
    if unknown:
        raise ValueError(f"patches given for {unknown}, which are not among the muscles")
    centroids, n_t = surface.centroids_m, len(lines.time_s)
    face_t = np.zeros((n_t, len(surface.faces), 3))
    patch_id = np.full(len(surface.faces), -1)
    out = []
    for g, group in enumerate(dict.fromkeys(lines.groups)):
        idx = [j for j, name in enumerate(lines.groups) if name == group]
        if group in patches:
            faces = np.asarray(patches[group], int)
        else:
            dist = np.linalg.norm(centroids[:, None, :] - mean[None, idx, :], axis=2).min(axis=1)
            faces = np.flatnonzero(dist <= patch_radius_m)
        if faces.size == 0:
            raise ValueError(
                f"{surface.source}: no face within {patch_radius_m * 1e3:g} mm of the "
                f"attachment of {group!r}; increase patch_radius_m"
            )
        pt = patch_tractions(
            surface,
            faces,
            lines.other_points_m[:, idx],
            lines.forces_n[:, idx],
            group,
        )
        out.append(pt)
        face_t[:, faces] += pt.tractions_pa
        patch_id[faces] = g
    face_f = face_t * surface.areas_m2[None, :, None]
    nodal = np.zeros((n_t, len(surface.points_m), 3))
    for corner in range(3):
        np.add.at(nodal, (slice(None), surface.faces[:, corner]), face_f / 3.0)
    loaded = np.flatnonzero(np.abs(nodal).max(axis=(0, 2)) > 0)
    labels = []
    for node in loaded:
        groups = {
            out[i].group for i, pt in enumerate(out) if np.any(surface.faces[pt.faces] == node)
        }
        labels.append(" ".join(sorted(groups)))
    loads = NodalLoads(
        surface, lines.time_s, loaded, nodal[:, loaded], tuple(labels), face_t, patch_id
    )
    return loads, out
