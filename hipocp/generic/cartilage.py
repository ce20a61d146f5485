r"""A generic acetabular lunate (horseshoe) cartilage surface for the elastic-foundation model.

Geometry, in the pelvis frame (X anterior, Y superior, Z lateral for the right hip; origin at the
hip joint centre, which is the femoral head centre):

* the femoral head is the sphere of radius :math:`r` about the origin, and the acetabular
  articular surface, on which the springs sit and the pressure is evaluated, is the concentric
  sphere of radius :math:`r + g`, with :math:`g` the radial clearance (default 0: congruent);
  the combined cartilage thickness :math:`h` is a stated number (the subchondral bones are at
  :math:`r - h_f` and :math:`r + g + h_a`);
* the acetabular opening axis (out of the cup) for the radiographic inclination :math:`i` and
  anteversion :math:`a` of Murray (1993) is :math:`n = (\sin a, -\cos a \cos i, \cos a \sin i)`;
  the cup apex (pole) is :math:`-n`;
* polar angle :math:`\theta` is measured from the pole, and the rim is at
  :math:`\theta = \theta_c` (``coverage_deg``; 90° is a hemisphere);
* azimuth :math:`\varphi` is measured about the axis, :math:`\varphi = 0` toward the inferior
  direction :math:`-Y` projected perpendicular to the axis (toward the acetabular notch);
* the fossa (non-articular) is the spherical cap of angular radius ``fossa_radius_deg`` whose centre
  lies at :math:`\theta = ` ``fossa_offset_deg`` on the meridian :math:`\varphi = 0`;
* the notch is the band :math:`|\varphi| <` ``notch_half_width_deg`` from the fossa centre
  (:math:`\theta \ge` ``fossa_offset_deg``) out to the rim.

What is left is the lunate surface. The default angles give an articular area of about
2600 mm² on the articular (head) sphere, within the 2000–3000 mm² reported for adult acetabula:
28.8 cm² bony articular area without the labrum in 55 cadaveric hips (Tan et al. 2001, Am J
Orthop 30:809) and 20–25 cm² measured on 3D CT (Am J Sports Med 2020, 48:1967, doi
10.1177/0363546520924038). The default opening (inclination 45°, anteversion 20°) is close to the
21° version and 48° inclination measured on 66 bony acetabula (Köhnlein et al. 2009, Clin Orthop
Relat Res 467:682), whose rim runs within about 20° of the hemispheric level; the default
coverage of 85° sits in that range. The mesh lies on the acetabular articular sphere, so its face
areas are those of the articular surface (scaled by :math:`((r+g)/r)^2` from the head's).

The mesh is a near-uniform triangulation: a Fibonacci lattice on the whole sphere, triangulated
by its convex hull, keeps the faces whose centroid lies in the lunate region. Its vertices lie on
the sphere; the face centroids sit slightly inside it (chord sag), so the contact points of the
faces are the centroids projected radially onto the sphere: every face's gap is then exactly the
clearance. Every face is oriented with its normal toward the head centre.
"""

from __future__ import annotations

import numpy as np

from hipocp.contact.foundation import Cartilage, SurfaceMesh

GOLDEN_ANGLE = np.pi * (3.0 - np.sqrt(5.0))

#: Default angles (degrees) of :func:`lunate_surface`.
DEFAULT_ANGLES = {
    "inclination_deg": 45.0,
    "anteversion_deg": 20.0,
    "coverage_deg": 85.0,
    "fossa_radius_deg": 40.0,
    "fossa_offset_deg": 35.0,
    "notch_half_width_deg": 20.0,
}

_QUADRATURE_POINTS = 20001
_MIN_FACES = 20


def opening_axis(inclination_deg: float = 45.0, anteversion_deg: float = 20.0) -> np.ndarray:
    """Unit acetabular opening axis (out of the cup) in the pelvis frame.

    Parameters
    ----------
    inclination_deg, anteversion_deg : float
        Radiographic inclination and anteversion (Murray 1993, J Bone Joint Surg Br 75:228).

    Returns
    -------
    numpy.ndarray
        ``(sin a, -cos a cos i, cos a sin i)``: anterior, inferior, lateral components.
    """
    i, a = np.radians(inclination_deg), np.radians(anteversion_deg)
    return np.array([np.sin(a), -np.cos(a) * np.cos(i), np.cos(a) * np.sin(i)])


def acetabular_frame(
    inclination_deg: float = 45.0, anteversion_deg: float = 20.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pole and azimuth reference directions of the cup.

    Parameters
    ----------
    inclination_deg, anteversion_deg : float
        Radiographic inclination and anteversion (degrees).

    Returns
    -------
    pole, e0, e1 : numpy.ndarray
        ``pole = -axis`` (cup apex); ``e0`` is :math:`-Y` projected perpendicular to the axis
        (azimuth 0, toward the notch); ``e1 = pole × e0`` completes a right-handed triad.

    Raises
    ------
    ValueError
        If the opening axis is vertical, so that the notch direction is undefined.
    """
    axis = opening_axis(inclination_deg, anteversion_deg)
    down = np.array([0.0, -1.0, 0.0])
    e0 = down - (down @ axis) * axis
    norm = np.linalg.norm(e0)
    if norm < 1e-9:
        raise ValueError(
            "the acetabular opening axis is vertical (inclination and anteversion both 0), so "
            "the notch direction is undefined"
        )
    e0 /= norm
    pole = -axis
    return pole, e0, np.cross(pole, e0)


def _check_angles(coverage, fossa_radius, fossa_offset, notch_half_width) -> None:
    if not 0.0 < coverage <= 180.0:
        raise ValueError(f"coverage_deg must be in (0, 180], got {coverage!r}")
    if not 0.0 < fossa_radius < 180.0:
        raise ValueError(f"fossa_radius_deg must be in (0, 180), got {fossa_radius!r}")
    if not 0.0 <= fossa_offset < 180.0:
        raise ValueError(f"fossa_offset_deg must be in [0, 180), got {fossa_offset!r}")
    if not 0.0 <= notch_half_width <= 180.0:
        raise ValueError(f"notch_half_width_deg must be in [0, 180], got {notch_half_width!r}")


def in_lunate(
    directions,
    *,
    inclination_deg: float = DEFAULT_ANGLES["inclination_deg"],
    anteversion_deg: float = DEFAULT_ANGLES["anteversion_deg"],
    coverage_deg: float = DEFAULT_ANGLES["coverage_deg"],
    fossa_radius_deg: float = DEFAULT_ANGLES["fossa_radius_deg"],
    fossa_offset_deg: float = DEFAULT_ANGLES["fossa_offset_deg"],
    notch_half_width_deg: float = DEFAULT_ANGLES["notch_half_width_deg"],
    fossa: bool = True,
) -> np.ndarray:
    """Whether directions from the head centre fall on the articular (lunate) surface.

    Parameters
    ----------
    directions : array_like, shape (N, 3)
        Directions from the head centre (need not be unit vectors).
    inclination_deg, anteversion_deg, coverage_deg, fossa_radius_deg, fossa_offset_deg, \
notch_half_width_deg, fossa
        As for :func:`lunate_surface`.

    Returns
    -------
    numpy.ndarray of bool, shape (N,)
    """
    _check_angles(coverage_deg, fossa_radius_deg, fossa_offset_deg, notch_half_width_deg)
    u = np.asarray(directions, dtype=float)
    u = u / np.linalg.norm(u, axis=1, keepdims=True)
    pole = -opening_axis(inclination_deg, anteversion_deg)
    cos_theta = u @ pole
    inside = cos_theta >= np.cos(np.radians(coverage_deg))
    if not fossa:
        return inside
    pole, e0, e1 = acetabular_frame(inclination_deg, anteversion_deg)
    off = np.radians(fossa_offset_deg)
    centre = np.cos(off) * pole + np.sin(off) * e0
    in_fossa = u @ centre > np.cos(np.radians(fossa_radius_deg))
    phi = np.arctan2(u @ e1, u @ e0)
    in_notch = (np.abs(phi) < np.radians(notch_half_width_deg)) & (cos_theta <= np.cos(off))
    return inside & ~in_fossa & ~in_notch


def lunate_solid_angle(
    *,
    coverage_deg: float = DEFAULT_ANGLES["coverage_deg"],
    fossa_radius_deg: float = DEFAULT_ANGLES["fossa_radius_deg"],
    fossa_offset_deg: float = DEFAULT_ANGLES["fossa_offset_deg"],
    notch_half_width_deg: float = DEFAULT_ANGLES["notch_half_width_deg"],
    fossa: bool = True,
) -> float:
    r"""Solid angle (sr) of the lunate region, independent of the cup orientation.

    The full cap is :math:`2\pi (1 - \cos\theta_c)`. With the fossa, for each polar angle the
    azimuth range inside the fossa cap is :math:`|\varphi| < \varphi_f(\theta)` with
    :math:`\cos\varphi_f = (\cos\rho - \cos\theta\cos\theta_f)/(\sin\theta\sin\theta_f)`
    (:math:`\rho` the fossa radius, :math:`\theta_f` its offset), and the notch removes
    :math:`\varphi_f < |\varphi| < \varphi_n` beyond :math:`\theta_f`; the remaining azimuth
    range is integrated over :math:`\theta` (trapezoidal rule, 20001 points).

    Parameters
    ----------
    coverage_deg, fossa_radius_deg, fossa_offset_deg, notch_half_width_deg, fossa
        As for :func:`lunate_surface`.

    Returns
    -------
    float
    """
    _check_angles(coverage_deg, fossa_radius_deg, fossa_offset_deg, notch_half_width_deg)
    cov = np.radians(coverage_deg)
    if not fossa:
        return float(2.0 * np.pi * (1.0 - np.cos(cov)))
    rho, off, half = np.radians([fossa_radius_deg, fossa_offset_deg, notch_half_width_deg])
    theta = np.linspace(0.0, cov, _QUADRATURE_POINTS)
    numerator = np.cos(rho) - np.cos(theta) * np.cos(off)
    denominator = np.sin(theta) * np.sin(off)
    # on the axis of the frame (theta = 0 or offset = 0) the fossa takes all or none of the circle
    safe = np.abs(denominator) > 1e-12
    ratio = np.where(
        safe,
        numerator / np.where(safe, denominator, 1.0),
        np.where(numerator < 0.0, -np.inf, np.inf),
    )
    phi_fossa = np.arccos(np.clip(ratio, -1.0, 1.0))
    notch = np.where(theta >= off, 2.0 * np.maximum(half - phi_fossa, 0.0), 0.0)
    width = 2.0 * np.pi - 2.0 * phi_fossa - notch
    return float(np.trapezoid(np.sin(theta) * width, theta))


def articular_area_mm2(*, radius_m: float = 0.025, **angles) -> float:
    """Analytic area (mm²) of the lunate region on a sphere of radius ``radius_m``.

    Parameters
    ----------
    radius_m : float
        Sphere radius; the femoral head radius gives the articular area comparable with
        anatomical measurements, ``head_radius_m + thickness_m`` the area of the spring mesh.
    **angles
        ``coverage_deg``, ``fossa_radius_deg``, ``fossa_offset_deg``, ``notch_half_width_deg``,
        ``fossa`` as for :func:`lunate_surface`.

    Returns
    -------
    float
    """
    return lunate_solid_angle(**angles) * (radius_m * 1e3) ** 2


def surface_fraction(**angles) -> float:
    """Fraction of the spherical cap (out to the rim) that is articular.

    Parameters
    ----------
    **angles
        ``coverage_deg``, ``fossa_radius_deg``, ``fossa_offset_deg``, ``notch_half_width_deg``,
        ``fossa`` as for :func:`lunate_surface`.

    Returns
    -------
    float
        1 without the fossa; about 0.72 for the defaults.
    """
    cap = {k: v for k, v in angles.items() if k != "fossa"}
    return lunate_solid_angle(**angles) / lunate_solid_angle(**cap, fossa=False)


def mesh_area_mm2(mesh: SurfaceMesh) -> float:
    """Total face area (mm²) of a mesh."""
    return float(mesh.areas_m2.sum() * 1e6)


def _fibonacci_sphere(n: int) -> np.ndarray:
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    r = np.sqrt(1.0 - z * z)
    phi = GOLDEN_ANGLE * k
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


#: Points of the lattice triangulated around the lunate, beyond its rim and into its fossa: this
#: many lattice spacings (``sqrt(4 pi / N)`` rad), several times the largest face's circumradius.
_HULL_MARGIN = 3.0


def _triangulate(n_points: int, keep, region=None) -> SurfaceMesh:
    """The faces of the convex hull of the ``n_points`` Fibonacci lattice whose centroid
    ``keep`` selects, oriented toward the centre.

    With ``region`` (pole, rim angle, fossa centre or None, fossa radius: the lunate's cap and
    its hole) only the lattice points within :data:`_HULL_MARGIN` spacings of the cap and
    out of the fossa are triangulated (:func:`_local_hull`, a third of the points for the
    default angles); the faces are those of the whole lattice's hull, in another order.
    """
    unit = _fibonacci_sphere(n_points)
    faces = None if region is None else _local_hull(unit, keep, region)
    if faces is None:
        from scipy.spatial import ConvexHull

        faces = ConvexHull(unit).simplices
        faces = faces[keep(unit[faces].mean(axis=1))]
    used, faces = np.unique(faces, return_inverse=True)
    faces = faces.reshape(-1, 3)
    pts = unit[used]
    # orient each face with its normal toward the centre: (b - a) x (c - a) . centroid < 0
    a, b, c = (pts[faces[:, k]] for k in range(3))
    outward = np.einsum("ij,ij->i", np.cross(b - a, c - a), a + b + c) > 0
    faces[outward] = faces[outward][:, [0, 2, 1]]
    return SurfaceMesh(points_m=pts, faces=faces)


def _local_hull(unit: np.ndarray, keep, region) -> np.ndarray | None:
    r"""The kept faces of the whole lattice's convex hull from the hull of the points near the
    lunate only, or None where that cannot be shown (then the whole lattice is triangulated).

    A facet of the hull of a subset :math:`S` of the lattice whose circumscribed spherical cap
    (the sphere beyond its plane: centre its outward normal :math:`n`, angular radius
    :math:`\alpha = \arccos(n \cdot x)`) lies where every lattice point is in :math:`S` has no
    lattice point beyond its plane, so it is a facet of the whole hull; every kept facet is
    checked so. Conversely a facet of the whole hull near the lunate has its vertices in
    :math:`S` and is a facet of the subset's hull, provided its cap is narrower than the
    margin (the lattice's caps are under a lattice spacing: facets with wider caps are the
    lids over the subset's rim and fossa hole, and are left out). Faces are given in a
    canonical order (by their sorted vertices), each starting at its smallest vertex index.
    """
    from scipy.spatial import ConvexHull

    pole, rim, fossa_centre, fossa_radius = region
    margin = _HULL_MARGIN * np.sqrt(4.0 * np.pi / len(unit))
    outer = min(rim + margin, np.pi)
    inner = fossa_radius - margin if fossa_centre is not None else 0.0
    chosen = unit @ pole >= np.cos(outer)
    if inner > 0:
        chosen &= unit @ fossa_centre <= np.cos(inner)
    index = np.flatnonzero(chosen)
    if not 4 <= index.size <= 0.8 * len(unit):
        return None
    hull = ConvexHull(unit[index])
    # the lids over the subset's rim and fossa hole are planes far inside the sphere
    small = -hull.equations[:, 3] > np.cos(margin)
    faces, planes = index[hull.simplices[small]], hull.equations[small]
    kept = keep(unit[faces].mean(axis=1))
    faces, planes = faces[kept], planes[kept]
    if faces.size == 0:
        return None
    normal, dist = planes[:, :3], -planes[:, 3]
    alpha = np.arccos(np.clip(dist, -1.0, 1.0))
    slack = 1e-9  # rad: a cap touching the border is not taken as inside it
    inside = np.arccos(np.clip(normal @ pole, -1.0, 1.0)) + alpha <= outer - slack
    if inner > 0:
        inside &= np.arccos(np.clip(normal @ fossa_centre, -1.0, 1.0)) - alpha >= inner + slack
    if not inside.all():
        return None
    first = np.argmin(faces, axis=1)  # rotate (orientation kept) to start at the smallest
    faces = np.take_along_axis(faces, (first[:, None] + np.arange(3)) % 3, axis=1)
    return faces[np.lexsort(np.sort(faces, axis=1).T[::-1])]


def lunate_surface(
    *,
    head_radius_m: float = 0.025,
    thickness_m: float = 0.004,
    inclination_deg: float = DEFAULT_ANGLES["inclination_deg"],
    anteversion_deg: float = DEFAULT_ANGLES["anteversion_deg"],
    coverage_deg: float = DEFAULT_ANGLES["coverage_deg"],
    fossa_radius_deg: float = DEFAULT_ANGLES["fossa_radius_deg"],
    fossa_offset_deg: float = DEFAULT_ANGLES["fossa_offset_deg"],
    notch_half_width_deg: float = DEFAULT_ANGLES["notch_half_width_deg"],
    n_faces: int = 2400,
    fossa: bool = True,
    radius_m: float | None = None,
) -> SurfaceMesh:
    """Triangulated generic acetabular lunate surface, normals facing the head centre.

    Parameters
    ----------
    head_radius_m : float
        Femoral head radius (about 25 mm in adults).
    thickness_m : float
        Combined acetabular + femoral cartilage thickness; without ``radius_m`` the mesh lies
        on the sphere of radius ``head_radius_m + thickness_m`` (the acetabular bone side of a
        congruent pair).
    inclination_deg, anteversion_deg : float
        Radiographic inclination and anteversion of the acetabular opening (Murray 1993).
    coverage_deg : float
        Polar angle of the rim from the cup apex (90 = hemisphere).
    fossa_radius_deg : float
        Angular radius of the acetabular fossa.
    fossa_offset_deg : float
        Polar angle of the fossa centre from the apex, toward the notch.
    notch_half_width_deg : float
        Half-width (azimuth) of the acetabular notch, which runs from the fossa centre to the rim.
    n_faces : int
        Target number of faces; the result is within a few per cent of it.
    fossa : bool
        ``False`` gives the full spherical cap (no fossa, no notch).
    radius_m : float, optional
        Radius of the sphere the mesh lies on (the articular surface: head radius plus
        clearance).

    Returns
    -------
    SurfaceMesh
        Vertices in metres, pelvis frame; every face normal points toward the origin.

    Raises
    ------
    ValueError
        For non-positive radius or thickness, angles out of range, a vertical opening axis or
        ``n_faces`` below 20.
    """
    for key, value in (("head_radius_m", head_radius_m), ("thickness_m", thickness_m)):
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"{key} must be positive, got {value!r}")
    if int(n_faces) != n_faces or n_faces < _MIN_FACES:
        raise ValueError(f"n_faces must be an integer >= {_MIN_FACES}, got {n_faces!r}")
    geometry = {
        "coverage_deg": coverage_deg,
        "fossa_radius_deg": fossa_radius_deg,
        "fossa_offset_deg": fossa_offset_deg,
        "notch_half_width_deg": notch_half_width_deg,
        "fossa": fossa,
    }
    orientation = {"inclination_deg": inclination_deg, "anteversion_deg": anteversion_deg}
    if fossa:
        acetabular_frame(**orientation)  # fail early on a vertical axis (no notch direction)

    def keep(directions):
        return in_lunate(directions, **orientation, **geometry)

    pole = -opening_axis(**orientation)
    fossa_centre = None
    if fossa:
        _, e0, _ = acetabular_frame(**orientation)
        off = np.radians(fossa_offset_deg)
        fossa_centre = np.cos(off) * pole + np.sin(off) * e0
    region = (pole, np.radians(coverage_deg), fossa_centre, np.radians(fossa_radius_deg))

    # a hull of N sphere points has 2N - 4 faces; aim at n_faces inside the region, then correct
    fraction = lunate_solid_angle(**geometry) / (4.0 * np.pi)
    n_points = max(int(round(n_faces / (2.0 * fraction))), 16)
    mesh = _triangulate(n_points, keep, region)
    if len(mesh.faces) and abs(len(mesh.faces) - n_faces) > 0.01 * n_faces:
        n_points = max(int(round(n_points * n_faces / len(mesh.faces))), 16)
        mesh = _triangulate(n_points, keep, region)
    if len(mesh.faces) == 0:
        raise ValueError("the lunate region is empty for these angles")
    radius = head_radius_m + thickness_m if radius_m is None else radius_m
    if not (np.isfinite(radius) and radius > 0):
        raise ValueError(f"radius_m must be positive, got {radius!r}")
    return SurfaceMesh(points_m=mesh.points_m * radius, faces=mesh.faces)


def generic_cartilage(
    *,
    head_radius_m: float = 0.025,
    thickness_m: float = 0.004,
    modulus_pa: float = 12.0e6,
    poisson: float = 0.49,
    law: str = "linear",
    clearance_m: float = 0.0,
    smoothing_m: float = 5.0e-9,
    name: str = "generic lunate cartilage",
    **geometry,
) -> Cartilage:
    """Generic adult acetabular cartilage: a spherical head in a concentric lunate surface.

    Parameters
    ----------
    head_radius_m : float
        Femoral head radius (the femoral articular surface), 25 mm: a typical adult value (head
        diameters of about 45–55 mm).
    thickness_m : float
        Combined acetabular + femoral thickness, 4 mm, the same at every face: each layer is
        about 1.3–2 mm thick in the loaded region (needle measurements of Shepherd & Seedhom
        1999, Ann Rheum Dis 58:27).
    modulus_pa, poisson : float
        Linear-elastic Young's modulus 12 MPa and Poisson's ratio 0.49 (the default of
        :class:`~hipocp.contact.Cartilage` too): the instantaneous response of cartilage under
        gait loading rates is nearly incompressible, as modelled in validated hip FE models
        (Anderson et al. 2008, J Biomech Eng 130:051008) and their discrete-element counterpart
        (Abraham et al. 2013, J Biomech 46:1121). The aggregate modulus of the foundation is
        then K = E(1-nu)/((1+nu)(1-2nu)) = 205 MPa. The foundation has no Poisson coupling
        between faces, so K, and with it the pressure, depends strongly on nu (see
        ``docs/contact.md`` for the sweep).
    law : str
        ``"linear"`` (default) or ``"log"``, the elastic-foundation laws of Bei & Fregly 2004
        (Med Eng Phys 26:777) after Blankevoort et al. 1991.
    clearance_m : float
        Radial clearance between the head and the acetabular articular surface at zero
        translation, >= 0. Default 0: the generic pair is congruent, because there is no
        agreed value for the unloaded radial mismatch of natural hips (they are known to be
        incongruent, Bullough et al. 1968, Nature 217:1290, but by an amount that
        varies between hips and across the surface). A clearance is a chosen number that sets
        the peak pressure (a larger mismatch concentrates the load at the dome); the segmented
        pairs of :func:`hipocp.contact.surfaces.load_pair` carry their own gaps instead.
    smoothing_m : float
        Width of the smooth positive part in the NLP, 5e-9 m: a congruent pair has many faces
        near zero penetration, each adding up to half the width (an absolute error, largest
        relative to the small joint load at toe-off); at this width the smoothed resultant
        stays within 0.03 % of the exact law over the default stance (2e-8 m gave 0.26 % at
        toe-off, where the joint load is 25 N with the capsule slack).
    name
        Passed to :class:`~hipocp.contact.Cartilage`.
    **geometry
        Angles, ``n_faces`` and ``fossa``, passed to :func:`lunate_surface`.

    Returns
    -------
    Cartilage
        Springs on the acetabular articular sphere of radius ``head_radius_m + clearance_m``;
        face contact points on that sphere, so the gap is the clearance at every face and the
        contact moment about the head centre is zero.
    """
    if not (np.isfinite(clearance_m) and clearance_m >= 0):
        raise ValueError(
            f"clearance_m must be >= 0, got {clearance_m!r} (a negative clearance would press "
            "the head into the acetabular surface at zero translation)"
        )
    radius = head_radius_m + clearance_m
    mesh = lunate_surface(
        head_radius_m=head_radius_m, thickness_m=thickness_m, radius_m=radius, **geometry
    )
    x = mesh.centroids_m
    points = radius * x / np.linalg.norm(x, axis=1, keepdims=True)
    return Cartilage(
        mesh=mesh,
        head_centre_m=(0.0, 0.0, 0.0),
        head_radius_m=head_radius_m,
        thickness_m=thickness_m,
        modulus_pa=modulus_pa,
        poisson=poisson,
        law=law,
        clearance_m=clearance_m,
        smoothing_m=smoothing_m,
        name=name,
        face_points_m=points,
    )
