r"""Contact from both articular surfaces: per-face gap, local thickness and local femoral normal.

:func:`contact_pair` turns an acetabular articular surface and a femoral-head articular surface
(same frame, metres) into a :class:`~hipocp.contact.Cartilage` whose faces carry what the two
surfaces say (see :mod:`hipocp.contact.foundation` for the penetration and the forces):

* the **gap** :math:`g_i` at zero translation, cast from each acetabular face's centroid along
  its normal (towards the head) to the femoral articular surface; negative where the two
  surfaces overlap. A uniform clearance is added only when asked for (``clearance_m``), and
  the summary says so;
* the **femoral normal** :math:`m_i` at the hit point (vertex normals interpolated over the hit
  triangle), which gives the local sphere centre :math:`c_i = y_i - R m_i` and
  :math:`\kappa_i = 1/(-m_i \cdot n_i)`;
* the **local thickness** :math:`h_i`: stated (a number, or one per acetabular face), or measured
  from the layers by :func:`hipocp.contact.surfaces.load_cartilage` (:func:`layer_thickness`).

Acetabular faces whose ray finds no femoral surface within ``max_gap_m``, or finds it tilted
by more than ``acos(min_cos)``, cannot bear on the head: they are left out and counted in the
summary. A pair in which most of the acetabular face has no femoral partner is refused (layers
of different hips, or not registered together), and so is one whose surfaces do not face each
other.

:func:`thicker` scales the layers' thickness as a change of geometry: the subchondral bone of
the femur and the joint space stay, so the femoral articular surface, and with it the
acetabular articular surface, move out by the femoral layer's growth.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.spatial import cKDTree

from hipocp.contact.checks import _submesh, fit_sphere
from hipocp.contact.foundation import Cartilage, SurfaceMesh, validate_against_head


def vertex_normals(mesh: SurfaceMesh) -> np.ndarray:
    """Unit vertex normals (P, 3): area-weighted means of the normals of the faces around."""
    acc = np.zeros_like(mesh.points_m)
    weighted = mesh.normals * mesh.areas_m2[:, None]
    for k in range(3):
        np.add.at(acc, mesh.faces[:, k], weighted)
    norm = np.linalg.norm(acc, axis=1, keepdims=True)
    return acc / np.where(norm > 0, norm, 1.0)


def cast_rays(
    origins, directions, mesh: SurfaceMesh, *, max_distance: float, forward: bool = False
):
    """Intersect lines ``origins + t directions`` with ``mesh`` (Möller-Trumbore).

    Parameters
    ----------
    origins, directions : (N, 3) arrays; directions are unit vectors.
    mesh : the surface to hit.
    max_distance : only hits with ``|t| <= max_distance`` count.
    forward : only ``t > 0`` counts (a ray); otherwise the hit nearest the origin on either
        side (a line).

    Returns
    -------
    t : (N,) distance along the direction (``nan`` where nothing is hit)
    face : (N,) index of the hit face (-1 where nothing is hit)
    bary : (N, 3) barycentric coordinates of the hit point in that face
    """
    o = np.asarray(origins, dtype=float)
    d = np.asarray(directions, dtype=float)
    n = len(o)
    t_out, f_out = np.full(n, np.nan), np.full(n, -1, dtype=np.int64)
    bary = np.zeros((n, 3))
    if n == 0 or len(mesh.faces) == 0:
        return t_out, f_out, bary
    v0, v1, v2 = (mesh.points_m[mesh.faces[:, k]] for k in range(3))
    reach = np.max(np.linalg.norm(np.stack([v0, v1, v2]) - mesh.centroids_m, axis=2))
    tree = cKDTree(mesh.centroids_m)
    # faces whose centroid is near the segment [o - L d, o + L d]: sample it, query balls
    steps = max(int(np.ceil(max_distance / max(reach, 1e-12))), 1)
    samples = np.linspace(0.0 if forward else -1.0, 1.0, 2 * steps + 1) * max_distance
    radius = reach + max_distance / steps
    pairs = set()
    for s in samples:
        for i, found in enumerate(tree.query_ball_point(o + s * d, radius)):
            pairs.update((i, j) for j in found)
    if not pairs:
        return t_out, f_out, bary
    ray, face = np.array(sorted(pairs)).T
    e1, e2 = (v1 - v0)[face], (v2 - v0)[face]
    dk = d[ray]
    pvec = np.cross(dk, e2)
    det = np.einsum("ij,ij->i", pvec, e1)
    ok = np.abs(det) > 1e-300
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s_vec = o[ray] - v0[face]
    bu = np.einsum("ij,ij->i", pvec, s_vec) * inv
    qvec = np.cross(s_vec, e1)
    bv = np.einsum("ij,ij->i", dk, qvec) * inv
    t = np.einsum("ij,ij->i", e2, qvec) * inv
    eps = 1e-9
    ok &= (bu >= -eps) & (bv >= -eps) & (bu + bv <= 1 + eps) & (np.abs(t) <= max_distance)
    if forward:
        ok &= t > 0
    key = np.where(ok, np.abs(t), np.inf)
    order = np.lexsort((key, ray))
    ray, face, t, bu, bv, key = (a[order] for a in (ray, face, t, bu, bv, key))
    first = np.r_[True, ray[1:] != ray[:-1]]
    hit = first & np.isfinite(key)
    r = ray[hit]
    t_out[r], f_out[r] = t[hit], face[hit]
    bary[r] = np.column_stack([1 - bu[hit] - bv[hit], bu[hit], bv[hit]])
    return t_out, f_out, bary


@dataclass(frozen=True)
class ContactPair:
    """A two-surface cartilage and what was measured building it.

    ``faces`` indexes the acetabular faces kept (into the surface passed in); ``summary`` holds
    plain numbers (mm, mm², counts) for reports.
    """

    cartilage: Cartilage
    faces: np.ndarray
    summary: dict


def _area_stats(values, area) -> dict:
    order = np.argsort(values)
    cdf = np.cumsum(area[order]) / area.sum()
    pick = {q: float(values[order][np.searchsorted(cdf, q / 100)]) for q in (5, 50, 95)}
    return {
        "min": float(values.min()),
        "p5": pick[5],
        "median": pick[50],
        "p95": pick[95],
        "max": float(values.max()),
        "mean": float(np.average(values, weights=area)),
    }


def contact_pair(
    acetabular: SurfaceMesh,
    femoral: SurfaceMesh,
    *,
    face_thickness_m,
    head_centre_m=None,
    head_radius_m: float | None = None,
    clearance_m: float = 0.0,
    max_gap_m: float = 3.0e-3,
    min_cos: float = 0.5,
    min_overlap: float = 0.5,
    source: str = "acetabular surface",
    femoral_source: str = "femoral surface",
    name: str | None = None,
    **material,
) -> ContactPair:
    """Contact between an acetabular and a femoral-head articular surface as they are.

    Parameters
    ----------
    acetabular : articular surface of the acetabular layer, normals towards the head (m).
    femoral : articular surface of the femoral-head layer, normals out of the head (m), same
        frame.
    face_thickness_m : combined thickness, a number or one per acetabular face (m).
    head_centre_m, head_radius_m : default: the sphere fitted to the femoral surface.
    clearance_m : uniform clearance added to every measured gap (default 0: the surfaces as
        they are).
    max_gap_m : farthest femoral surface (either side) a face's ray looks for.
    min_cos : faces whose femoral normal is tilted from their own by more than
        ``acos(min_cos)`` are left out.
    min_overlap : least fraction of the acetabular area that must find a femoral partner.
    source, femoral_source, name : named in messages and in the cartilage.
    **material : ``modulus_pa``, ``poisson``, ``law``, ``smoothing_m`` of
        :class:`~hipocp.contact.Cartilage`.

    Raises
    ------
    ValueError
        Surfaces that do not face each other, that do not overlap at zero translation, or that
        overlap by more than the local thickness; a thickness of the wrong shape.
    """
    fit_centre, fit_radius, _ = fit_sphere(femoral.points_m[np.unique(femoral.faces)])
    c0 = np.asarray(fit_centre if head_centre_m is None else head_centre_m, dtype=float)
    c0 = c0.reshape(3)
    radius = float(fit_radius if head_radius_m is None else head_radius_m)
    validate_against_head(acetabular, c0, source=source)
    outward = np.einsum("ij,ij->i", femoral.normals, femoral.centroids_m - fit_centre) > 0
    out_area = femoral.areas_m2[outward].sum() / femoral.areas_m2.sum()
    if out_area < 0.95:
        raise ValueError(
            f"{femoral_source}: {1 - out_area:.0%} of its area has normals pointing into the "
            "femoral head; the femoral articular surface must be oriented out of the head"
        )
    n_ac = len(acetabular.faces)
    h_all = np.broadcast_to(np.asarray(face_thickness_m, dtype=float), (n_ac,)).copy()
    x, n = acetabular.centroids_m, acetabular.normals
    area = acetabular.areas_m2
    t, face, bary = cast_rays(x, n, femoral, max_distance=max_gap_m)
    hit = np.isfinite(t)
    total = area.sum()
    if area[hit].sum() < min_overlap * total:
        raise ValueError(
            f"{source} and {femoral_source}: only {area[hit].sum() / total:.0%} of the "
            f"acetabular articular area ({total * 1e6:.0f} mm²) finds the femoral surface "
            f"within {max_gap_m * 1e3:g} mm along its normal (at least {min_overlap:.0%} "
            "needed): the two surfaces do not overlap at zero translation; are they layers of "
            "the same hip, registered in the same frame and units?"
        )
    vn = vertex_normals(femoral)
    m = np.zeros_like(x)
    m[hit] = np.einsum("ik,ikj->ij", bary[hit], vn[femoral.faces[face[hit]]])
    m[hit] /= np.linalg.norm(m[hit], axis=1, keepdims=True)
    cos = np.where(hit, -np.einsum("ij,ij->i", m, n), np.nan)
    facing = hit & (cos >= min_cos)
    if area[facing].sum() < 0.5 * area[hit].sum():
        raise ValueError(
            f"{source} and {femoral_source}: the surfaces do not face each other: on "
            f"{1 - area[facing].sum() / area[hit].sum():.0%} of the area where they meet, "
            f"the femoral normal is more than {np.degrees(np.arccos(min_cos)):.0f}° from "
            "the opposite of the acetabular normal"
        )
    keep = np.flatnonzero(facing)
    gap = t[keep]
    h = h_all[keep]
    if not np.all(np.isfinite(h) & (h > 0)):
        raise ValueError(f"{source}: the local thickness must be positive and finite")
    y = x[keep] + gap[:, None] * n[keep]
    centres = y - radius * m[keep]
    mesh = _submesh(acetabular, keep)
    a_keep = mesh.areas_m2
    cartilage = Cartilage(
        mesh=mesh,
        head_centre_m=tuple(float(v) for v in c0),
        head_radius_m=radius,
        thickness_m=float(np.average(h, weights=a_keep)),
        clearance_m=clearance_m,
        name=name or source,
        face_points_m=x[keep],
        gap_m=gap,
        face_thickness_m=h,
        curvature_centres_m=centres,
        normal_factor=1.0 / np.minimum(cos[keep], 1.0),
        **material,
    )
    offset = np.linalg.norm(centres - c0, axis=1)
    summary = {
        "n_faces_input": int(n_ac),
        "n_faces": len(keep),
        "n_faces_no_femoral_partner": int((~hit).sum()),
        "n_faces_tilted": int((hit & ~facing).sum()),
        "area_input_mm2": float(total * 1e6),
        "area_mm2": float(a_keep.sum() * 1e6),
        "clearance_added_mm": float(clearance_m * 1e3),
        "gap_mm": {k: 1e3 * v for k, v in _area_stats(gap, a_keep).items()},
        "overlap_area_mm2": float(a_keep[gap < 0].sum() * 1e6),
        "thickness_mm": {k: 1e3 * v for k, v in _area_stats(h, a_keep).items()},
        "tilt_deg_max": float(np.degrees(np.arccos(np.clip(cos[keep].min(), -1, 1)))),
        "centre_offset_mm_max": float(offset.max() * 1e3),
        "centre_offset_mm_mean": float(np.average(offset, weights=a_keep) * 1e3),
        "head_radius_mm": radius * 1e3,
    }
    return ContactPair(cartilage=cartilage, faces=keep, summary=summary)


def thicker(cartilage: Cartilage, factor: float, *, femoral_share: float = 0.5) -> Cartilage:
    """The cartilage with both layers ``factor`` times as thick, as a change of geometry.

    The femoral subchondral bone and the gaps stay where they are: the femoral layer grows
    outwards by ``(factor - 1) h_f`` (``h_f = femoral_share * h_i``), so the femoral articular
    surface, the acetabular articular surface opposite it and the local spheres move out by
    that much (away from each face's local sphere centre, which stays); the local thickness
    becomes ``factor * h_i``. Face areas grow with the radius, and the head radius with the
    femoral layer.

    Parameters
    ----------
    cartilage : Cartilage
    factor : float
        Positive thickness factor.
    femoral_share : float
        Share of the femoral layer in the combined thickness (the generic pair's layers are
        equally thick; pass the measured share for a segmented pair).
    """
    if not (np.isfinite(factor) and factor > 0):
        raise ValueError(f"thickness factor must be positive, got {factor!r}")
    if not 0 <= femoral_share <= 1:
        raise ValueError(f"femoral_share must be in [0, 1], got {femoral_share!r}")
    c0 = np.asarray(cartilage.head_centre_m, dtype=float)
    h = cartilage.face_h_m
    grow = (factor - 1.0) * femoral_share
    shift = grow * h  # outwards, per face
    mesh = cartilage.mesh
    # move the mesh vertices out radially by the mean shift of the faces around each vertex
    acc = np.zeros(len(mesh.points_m))
    cnt = np.zeros(len(mesh.points_m))
    for k in range(3):
        np.add.at(acc, mesh.faces[:, k], shift)
        np.add.at(cnt, mesh.faces[:, k], 1.0)
    rel = mesh.points_m - c0
    dist = np.linalg.norm(rel, axis=1, keepdims=True)
    vshift = np.where(cnt > 0, acc / np.maximum(cnt, 1), 0.0)[:, None]
    moved = SurfaceMesh(points_m=c0 + rel * (1 + vshift / dist), faces=mesh.faces)
    out = cartilage.face_x_m - cartilage.face_centres_m  # away from the local sphere's centre
    x = cartilage.face_x_m + shift[:, None] * out / np.linalg.norm(out, axis=1, keepdims=True)
    centres = None
    if cartilage.curvature_centres_m is not None:
        centres = cartilage.curvature_centres_m  # the local spheres grow about their centres
    scale = factor * np.ones_like(h)
    return replace(
        cartilage,
        mesh=moved,
        face_points_m=x,
        head_radius_m=cartilage.head_radius_m
        + (factor - 1.0) * femoral_share * cartilage.thickness_m,
        thickness_m=cartilage.thickness_m * factor,
        face_thickness_m=None if cartilage.face_thickness_m is None else h * scale,
        curvature_centres_m=centres,
        name=f"{cartilage.name} (thickness x{factor:g})",
    )


def transformed(cartilage: Cartilage, rotation, origin_from, origin_to) -> Cartilage:
    """The cartilage moved rigidly: ``x -> R (x - origin_from) + origin_to`` for every point
    (mesh, contact points, local sphere centres; the head centre goes to ``origin_to``).

    A mirroring ``rotation`` (determinant -1) reverses the faces so that the normals keep
    facing the head.
    """
    rot = np.asarray(rotation, dtype=float)
    a = np.asarray(origin_from, dtype=float)
    b = np.asarray(origin_to, dtype=float)

    def move(p):
        return None if p is None else (np.asarray(p) - a) @ rot.T + b

    faces = cartilage.mesh.faces if np.linalg.det(rot) > 0 else cartilage.mesh.faces[:, ::-1]
    return replace(
        cartilage,
        mesh=SurfaceMesh(points_m=move(cartilage.mesh.points_m), faces=faces),
        head_centre_m=tuple(float(v) for v in move(cartilage.head_centre_m)),
        face_points_m=move(cartilage.face_points_m),
        curvature_centres_m=move(cartilage.curvature_centres_m),
    )


def layer_thickness(
    pair: ContactPair, acetabular_bone: SurfaceMesh, femoral_bone: SurfaceMesh, *, max_m=6e-3
) -> tuple[np.ndarray, dict]:
    """Local layer thicknesses along each kept face's normal (m).

    The acetabular layer from the face's point back (away from the head) to the acetabular
    bone-side sheet; the femoral layer from the femoral hit point on into the head to the
    femoral bone-side sheet. Faces where a ray misses a bone-side sheet take the area-weighted
    median of the others (counted in the returned dict with the coverage).

    Returns
    -------
    combined : (F,) acetabular + femoral thickness per kept face
    info : dict with the area-weighted means (mm) and the coverages
    """
    cart = pair.cartilage
    x, n = cart.face_x_m, cart.mesh.normals
    area = cart.mesh.areas_m2
    y = x + cart.gap_m[:, None] * n
    t_ac, _, _ = cast_rays(x, -n, acetabular_bone, max_distance=max_m, forward=True)
    t_fc, _, _ = cast_rays(y, n, femoral_bone, max_distance=max_m, forward=True)
    info = {}
    layers = []
    for label, t in (("acetabular", t_ac), ("femoral", t_fc)):
        ok = np.isfinite(t)
        coverage = float(area[ok].sum() / area.sum())
        info[f"{label}_coverage"] = coverage
        if coverage < 0.5:
            raise ValueError(
                f"the {label} bone-side sheet is found behind only {coverage:.0%} of the "
                f"contact faces within {max_m * 1e3:g} mm; cannot measure the local thickness "
                "(pass thickness_m)"
            )
        fill = _area_stats(t[ok], area[ok])["median"]
        t = np.where(ok, t, fill)
        info[f"{label}_mm"] = float(np.average(t, weights=area) * 1e3)
        info[f"{label}_filled_faces"] = int((~ok).sum())
        layers.append(t)
    return layers[0] + layers[1], info
