"""What sets the contact numbers: the coupled stance solved over a grid of clearance and Poisson's
ratio.

With the elastic foundation the pressure is set by the geometry (the gap between the articular
surfaces, their extent) and the aggregate modulus :math:`K = E(1-\\nu)/((1+\\nu)(1-2\\nu))`,
which near incompressibility depends steeply on :math:`\\nu`. The sweep makes that visible: each
cell is one coupled solve of the problem's stance with the generic pair rebuilt for that
clearance and ratio (its other parameters as given), one NLP per cell.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from hipocp.contact.foundation import Cartilage
from hipocp.problem import Problem

CLEARANCES_M = (0.0, 0.25e-3, 0.5e-3, 1.0e-3)
POISSONS = (0.45, 0.49)


def _generic(clearance_m: float, poisson: float, **params) -> Cartilage:
    from hipocp.generic.cartilage import generic_cartilage

    return generic_cartilage(clearance_m=clearance_m, poisson=poisson, **params)


def contact_sweep(
    problem: Problem,
    *,
    clearances_m: Sequence[float] = CLEARANCES_M,
    poissons: Sequence[float] = POISSONS,
    make_cartilage: Callable[..., Cartilage] | None = None,
    **params,
) -> list[dict]:
    """Solve ``problem`` coupled for every (clearance, Poisson's ratio).

    Parameters
    ----------
    problem : the stance, model and objective (its cartilage is replaced).
    clearances_m, poissons : the grid.
    make_cartilage : ``f(clearance_m, poisson, **params) -> Cartilage``; default the generic
        pair (:func:`hipocp.generic.cartilage.generic_cartilage`).
    **params : passed to ``make_cartilage`` (e.g. ``law``, ``thickness_m``, ``n_faces``).

    Returns
    -------
    list of dict
        One row per cell: ``clearance_mm``, ``poisson``, ``k_aggregate_mpa``,
        ``peak_pressure_mpa``, ``max_contact_area_mm2``, ``max_head_translation_mm``,
        ``peak_hcf_bw``, ``instants_solved``, ``n_instants``.
    """
    from hipocp.solve import solve

    make = _generic if make_cartilage is None else make_cartilage
    rows = []
    for clearance in clearances_m:
        for nu in poissons:
            cart = make(clearance, nu, **params)
            res = solve(problem.with_cartilage(cart).with_mode("coupled"), progress=False)
            ok = res.solved
            hcf = np.linalg.norm(res.hcf_pelvis_n, axis=1) / res.body_weight_n
            u = np.linalg.norm(res.translation_m, axis=1)
            rows.append(
                {
                    "clearance_mm": 1e3 * clearance,
                    "poisson": nu,
                    "k_aggregate_mpa": cart.aggregate_modulus_pa / 1e6,
                    "peak_pressure_mpa": float(res.peak_pressure_pa[ok].max() / 1e6),
                    "max_contact_area_mm2": float(res.contact_area_m2[ok].max() * 1e6),
                    "max_head_translation_mm": float(u[ok].max() * 1e3),
                    "peak_hcf_bw": float(hcf[ok].max()),
                    "instants_solved": int(ok.sum()),
                    "n_instants": int(len(ok)),
                }
            )
    return rows


def markdown_table(rows: list[dict]) -> str:
    """The sweep as a Markdown table."""
    head = (
        "| clearance (mm) | ν | K (MPa) | peak pressure (MPa) | max contact area (mm²) "
        "| max translation (mm) | peak HCF (BW) | solved |"
    )
    lines = [head, "|" + "---|" * 8]
    for r in rows:
        lines.append(
            f"| {r['clearance_mm']:g} | {r['poisson']:g} | {r['k_aggregate_mpa']:.0f} "
            f"| {r['peak_pressure_mpa']:.2f} | {r['max_contact_area_mm2']:.0f} "
            f"| {r['max_head_translation_mm']:.3f} | {r['peak_hcf_bw']:.3f} "
            f"| {r['instants_solved']}/{r['n_instants']} |"
        )
    return "\n".join(lines)
