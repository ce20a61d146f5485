"""The reduced model's answer to one head load: translation, pressure field, peak, mean, area,
centre of pressure and contact moment (what a finite-element reference of the same contact
reports).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hipocp.contact.foundation import Cartilage, contact_state
from hipocp.contact.inverse import contact_only_solver


@dataclass(frozen=True)
class ContactResponse:
    """The contact under one load (pelvis frame, SI; ``pressures_pa`` per face of
    ``cartilage.mesh``, exact positive part). ``moment_nm`` is the contact moment about the
    displaced head centre, which a translation-only head leaves unbalanced."""

    translation_m: np.ndarray
    pressures_pa: np.ndarray
    force_n: np.ndarray
    moment_nm: np.ndarray
    peak_pressure_pa: float
    mean_pressure_pa: float
    contact_area_m2: float
    pressure_centre_m: np.ndarray


def contact_response(
    cartilage: Cartilage,
    force_on_head_n,
    *,
    bound_fraction: float = 0.5,
    start_m=None,
) -> ContactResponse:
    """Solve :math:`F_c(u) = F` for the translation and report the contact there.

    Parameters
    ----------
    cartilage : the contact (generic pair or segmented pair).
    force_on_head_n : the force the acetabulum exerts on the femoral head (N, pelvis frame):
        the hip contact force (pelvis on femur), as in the results' ``hcf_pelvis_n``.
    bound_fraction : translation bound per component, as a fraction of the mean thickness.
    start_m : first iterate (default :meth:`Cartilage.translation_guess`).

    Raises
    ------
    RuntimeError
        If the contact-only solve does not converge (its reason in the message).
    """
    force = np.asarray(force_on_head_n, dtype=float).reshape(3)
    scale = max(float(np.linalg.norm(force)), 1.0)
    solver = contact_only_solver(cartilage, scale)
    start = cartilage.translation_guess(force) if start_m is None else start_m
    out = solver(force, start_m=start, bound_mm=bound_fraction * cartilage.thickness_m * 1e3)
    if not out.success:
        raise RuntimeError(f"{cartilage.name}: contact-only solve failed: {out.reason}")
    u = out.translation_m
    p, f, m = contact_state(cartilage, u, smooth=False)
    area = cartilage.mesh.areas_m2
    loaded = p > 0
    contact_area = float(area[loaded].sum())
    load = float(p @ area)
    return ContactResponse(
        translation_m=u,
        pressures_pa=p,
        force_n=f,
        moment_nm=m,
        peak_pressure_pa=float(p.max()),
        mean_pressure_pa=load / contact_area if contact_area > 0 else 0.0,
        contact_area_m2=contact_area,
        pressure_centre_m=(p * area) @ cartilage.face_x_m / load
        if load > 0
        else np.full(3, np.nan),
    )
