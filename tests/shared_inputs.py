"""Inputs several test files build alike: a full hemispherical cup, a flat disc of cartilage
under a sphere and a material-only study."""

from __future__ import annotations

import numpy as np
from scipy.spatial import Delaunay

from hipocp.contact.foundation import Cartilage, SurfaceMesh
from hipocp.generic.cartilage import lunate_surface
from hipocp.studies.distributions import ContactDistributions, Fixed

R_HEAD, H = 0.025, 0.004  # head radius and combined cartilage thickness (m)


def hemisphere_mesh(n_faces: int = 2000, *, radius_m: float | None = None):
    """A full hemispherical cup opening straight down (pole = +Y), no fossa, of
    ``radius_m`` (the lunate's own radius when None)."""
    return lunate_surface(
        head_radius_m=R_HEAD,
        thickness_m=H,
        inclination_deg=0.0,
        anteversion_deg=0.0,
        coverage_deg=90.0,
        fossa=False,
        n_faces=n_faces,
        **({} if radius_m is None else {"radius_m": radius_m}),
    )


# the cup's orientation and coverage fixed: only the material is sampled
MATERIAL_ONLY = ContactDistributions(
    head_radius_m=Fixed(R_HEAD),
    inclination_deg=Fixed(45.0),
    anteversion_deg=Fixed(20.0),
    coverage_deg=Fixed(85.0),
)


def disc_mesh(radius_m: float, spacing_m: float) -> SurfaceMesh:
    """A flat disc in z = 0 (normals +z): rings of points about the origin, Delaunay
    triangulated (irregular, many triangles far from equilateral)."""
    pts = [np.zeros((1, 2))]
    for r in np.arange(spacing_m, radius_m + 1e-12, spacing_m):
        n = int(round(2 * np.pi * r / spacing_m))
        t = np.arange(n) * 2 * np.pi / n + 0.37 * r / spacing_m
        pts.append(np.column_stack([r * np.cos(t), r * np.sin(t)]))
    xy = np.vstack(pts)
    tri = Delaunay(xy).simplices
    a, b, c = (xy[tri[:, k]] for k in range(3))
    ccw = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0] > 0
    tri = np.where(ccw[:, None], tri, tri[:, [0, 2, 1]])
    used, faces = np.unique(tri, return_inverse=True)
    pts = np.column_stack([xy[used], np.zeros(len(used))])
    return SurfaceMesh(points_m=pts, faces=faces.reshape(-1, 3))


def disc_cartilage(mesh, *, head_radius_m, thickness_m, poisson, modulus_pa=10e6):
    """The disc under a sphere of radius R touching it at the origin (gap |x - c| - R)."""
    centre = np.array([0.0, 0.0, head_radius_m])
    gap = np.linalg.norm(mesh.centroids_m - centre, axis=1) - head_radius_m
    return Cartilage(
        mesh=mesh,
        head_centre_m=tuple(centre),
        head_radius_m=head_radius_m,
        thickness_m=thickness_m,
        modulus_pa=modulus_pa,
        poisson=poisson,
        gap_m=gap,
        name="disc",
    )


def incongruent(cartilage, *, seed: int):
    """The same surface with random per-face gaps, local thicknesses and normal factors (a
    spherical head still: no contact moment)."""
    from dataclasses import replace

    rng = np.random.default_rng(seed)
    n = cartilage.n_faces
    return replace(
        cartilage,
        gap_m=rng.uniform(-2e-4, 3e-4, n),
        face_thickness_m=cartilage.thickness_m * rng.uniform(0.7, 1.3, n),
        normal_factor=rng.uniform(1.0, 1.2, n),
    )
