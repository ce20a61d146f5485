r"""Closed-form check of the finite-element reference: a thin bonded layer under a rigid sphere.

A layer of thickness :math:`h`, bonded to a rigid base, pressed by a rigid sphere of radius
:math:`R` with a force :math:`F`. When the contact radius :math:`a` is large against :math:`h`
and the material is compressible (ν well below 0.5), each column of the layer is in confined
compression, :math:`p = K w / h` with the aggregate modulus
:math:`K = E(1-ν)/((1+ν)(1-2ν))`, and with the surface :math:`w = δ - r^2/(2R)`:

.. math::

   F = \frac{\pi K R δ^2}{h},\quad δ = \sqrt{\frac{F h}{\pi K R}},\quad p_0 = \frac{K δ}{h},
   \quad a^2 = 2 R δ,\quad \bar p = \frac{p_0}{2}.

The neglected shear coupling between columns changes these by a relative amount of order
:math:`(h/a)^2` (the first correction of the thin-layer expansion; Barber 1990, Proc R Soc A
430:1), about 2 % for the default case (:math:`a/h \approx 8`). The same elastic foundation is
the reduced model of :mod:`hipocp.contact.foundation`, so this case checks the FE route and the
reduced law against each other where both must agree.
"""

from __future__ import annotations

import numpy as np

from hipocp.contact.fe import FEModel, FEResult, solve_fe
from hipocp.contact.fe_mesh import flat_layer, spherical_indenter, tetrahedralise


def foundation_sphere(
    force_n: float, *, sphere_radius_m: float, thickness_m: float, aggregate_modulus_pa: float
) -> dict:
    """Closed-form elastic-foundation contact of a rigid sphere on a flat layer (SI units)."""
    delta = np.sqrt(force_n * thickness_m / (np.pi * aggregate_modulus_pa * sphere_radius_m))
    peak = aggregate_modulus_pa * delta / thickness_m
    area = 2.0 * np.pi * sphere_radius_m * delta
    return {
        "approach_m": float(delta),
        "peak_pressure_pa": float(peak),
        "contact_area_m2": float(area),
        "mean_pressure_pa": float(force_n / area),
        "contact_radius_m": float(np.sqrt(area / np.pi)),
    }


def thin_layer_case(
    *,
    size_m: float = 1.0e-3,
    thickness_m: float = 1.0e-3,
    sphere_radius_m: float = 0.25,
    modulus_pa: float = 10.0e6,
    poisson: float = 0.3,
    force_n: float = 200.0,
    disc_radius_m: float | None = None,
    workdir=None,
    reuse: bool = False,
) -> tuple[FEResult, dict]:
    """Solve the thin-layer case with the FE route; return its result and the closed form.

    The layer is a disc of radius ``disc_radius_m`` (default 1.1 a, a the closed-form
    contact radius: the compressible case's; a nearly incompressible layer spreads the
    contact wider and needs a larger disc) meshed with elements of about ``size_m``; the
    sphere is a rigid lens above it (as wide as the disc when ``disc_radius_m`` is given),
    started at 80 % of the closed-form approach so that contact is closed from the first
    increment. ``workdir`` and ``reuse`` are passed to :func:`~hipocp.contact.fe.solve_fe`.
    """
    nu = poisson
    k = modulus_pa * (1 - nu) / ((1 + nu) * (1 - 2 * nu))
    closed = foundation_sphere(
        force_n, sphere_radius_m=sphere_radius_m, thickness_m=thickness_m, aggregate_modulus_pa=k
    )
    a = closed["contact_radius_m"]
    disc, lens_radius = (1.1 * a, a) if disc_radius_m is None else (disc_radius_m,) * 2
    layer = flat_layer(radius_m=disc, thickness_m=thickness_m, size_m=size_m)
    lens = spherical_indenter(
        sphere_radius_m=sphere_radius_m,
        base_radius_m=lens_radius,
        height_m=thickness_m,
        z0_m=thickness_m,
        size_m=size_m,
    )
    model = FEModel(
        cup=tetrahedralise(layer, source="thin layer"),
        head=tetrahedralise(lens, source="rigid sphere"),
        centre_m=(0.0, 0.0, thickness_m + sphere_radius_m),
        modulus_pa=modulus_pa,
        poisson=poisson,
        head_rigid=True,
        penalty_thickness_m=thickness_m,
        start_translation_m=(0.0, 0.0, -0.8 * closed["approach_m"]),
        name="thin layer under a rigid sphere",
    )
    return solve_fe(model, (0.0, 0.0, force_n), workdir=workdir, reuse=reuse), closed


def touching_pair_case(
    *,
    size_m: float = 2.5e-3,
    radius_m: float = 0.025,
    thickness_m: float = 1.5e-3,
    cap_deg: float = 40.0,
    overlap_m: float = 0.005e-3,
    force_n: float = 300.0,
    modulus_pa: float = 12.0e6,
    poisson: float = 0.45,
    workdir=None,
) -> tuple[FEResult, dict]:
    """A small segmented-like pair that touches at zero translation, solved by the FE route.

    A spherical cap of cartilage (articular face the sphere ``radius_m``, ``thickness_m``
    thick, ``cap_deg`` half-angle about +Y) and a femoral face triangulated on its own (a
    finer Fibonacci lattice of the sphere ``radius_m + overlap_m``): the two surfaces touch,
    and interpenetrate by up to ``overlap_m`` plus their chord sags, as segmented layers do.
    The rigid head is the cup's articular face offset by the gap measured at its vertices
    (:func:`hipocp.contact.fe_master.offset_master`, clipped at zero), loaded by
    ``force_n`` along -Y (the cup pushes the head down). Returns the result and the measured
    vertex gaps (``{"gap_m": ..., "femoral": SurfaceMesh}``).
    """
    from hipocp.contact.fe_master import node_gaps, offset_master
    from hipocp.contact.fe_mesh import _sphere_sheet, spherical_layer
    from hipocp.contact.foundation import SurfaceMesh

    cos_cap = np.cos(np.radians(cap_deg))

    def cap(u):
        return u[:, 1] > cos_cap

    def femoral_region(u):
        return u[:, 1] > np.cos(np.radians(cap_deg + 10.0))

    layer = spherical_layer(
        cap, inner_radius_m=radius_m, outer_radius_m=radius_m + thickness_m, size_m=size_m
    )
    cup = tetrahedralise(layer, source="touching cap")
    n_points = int(4.0 * np.pi * radius_m**2 / (0.433 * (0.6 * size_m) ** 2))
    unit, faces = _sphere_sheet(n_points, femoral_region)
    femoral = SurfaceMesh(points_m=unit * (radius_m + overlap_m), faces=faces)
    head, _, gap = offset_master(cup, np.zeros(3), node_gaps(femoral), source="touching head")
    model = FEModel(
        cup=cup,
        head=head,
        modulus_pa=modulus_pa,
        poisson=poisson,
        head_rigid=True,
        penalty_thickness_m=thickness_m,
        name="touching segmented-like pair",
    )
    result = solve_fe(model, (0.0, -force_n, 0.0), workdir=workdir)
    return result, {"gap_m": gap, "femoral": femoral}
