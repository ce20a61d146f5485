"""The reduced (elastic-foundation) contact against the finite-element reference.

For a cartilage pair and a list of hip contact forces (the HCF of chosen stance instants):

1. the reduced model finds the head translation whose contact force is the HCF
   (:func:`reduced_at_force`, exact positive part of the law) and reports peak and mean pressure,
   contact area (faces with positive penetration) and centre of pressure on the acetabular
   articular faces;
2. the FE reference (:func:`hipocp.contact.fe.solve_fe`) is solved for the same force;
3. an optional effective-modulus factor of the reduced model (the elastic foundation has no
   Poisson coupling between neighbouring springs; Abraham et al. 2013, J Biomech 46:1121) is
   fitted on ONE instant of ONE geometry (:func:`fit_modulus_factor`: the factor whose reduced
   peak pressure equals the FE peak there) and used unchanged everywhere else.

The reduced model is the elastic foundation or the thin bonded layer
(:mod:`hipocp.contact.thin_layer`: lateral flow of a nearly incompressible layer, no fitted
factor), chosen by ``reduced`` (:data:`REDUCED_MODELS`); the rows and the summary say which.

The script ``problems/contact_vs_fe.py`` is the thin front end.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import brentq, least_squares

from hipocp.contact.fe_master import offset_master, reduced_gaps
from hipocp.contact.foundation import Cartilage, contact_state

#: Quality gate of the FE reference: the resultant of its pressure field (the integral of the
#: pressure times the articular normal) within this many percent of the force it carries.
FE_QUALITY_GATE_PCT = 5.0

#: The instants of the default stance compared (name: how it is picked from the HCF curve).
INSTANT_NAMES = (
    "heel_strike",
    "loading_response",
    "first_peak",
    "mid_stance",
    "late_mid_stance",
    "second_peak",
    "push_off",
    "toe_off",
)


def stance_instants(hcf_magnitude_n) -> dict[str, int]:
    """Indices of the eight compared instants on an HCF magnitude curve over stance.

    Heel strike and toe-off are the first and last instants; the two peaks are the largest
    values in the first and second halves; mid-stance is the smallest value between them;
    loading response is halfway from heel strike to the first peak, late mid-stance halfway
    from mid-stance to the second peak, and push-off halfway from the second peak to toe-off.
    """
    m = np.asarray(hcf_magnitude_n, dtype=float)
    n = len(m)
    if n < 8:
        raise ValueError(f"need at least 8 instants over stance, got {n}")
    half = n // 2
    p1 = int(np.argmax(m[:half]))
    p2 = half + int(np.argmax(m[half:]))
    mid = p1 + int(np.argmin(m[p1 : p2 + 1]))
    picks = {
        "heel_strike": 0,
        "loading_response": p1 // 2,
        "first_peak": p1,
        "mid_stance": mid,
        "late_mid_stance": (mid + p2) // 2,
        "second_peak": p2,
        "push_off": (p2 + n - 1) // 2,
        "toe_off": n - 1,
    }
    if len(set(picks.values())) < len(picks):
        raise ValueError(f"the HCF curve gives coinciding instants {picks}; use more instants")
    return picks


@dataclass(frozen=True)
class ContactMetrics:
    """Peak and mean pressure (Pa), contact area (m²), centre of pressure (m, pelvis frame)
    and head translation (m) of one contact solution; ``area_p10_m2`` is the area where the
    pressure exceeds a tenth of the peak (less sensitive than the contact area to the
    low-pressure edge of the FE field); ``load_from_pressure_n`` is the force the pressure
    field carries (for the FE the magnitude of its resultant, the integral of the pressure
    times the articular normal: a measure of its discretisation, the force it carries being
    ``force_on_head_n``; ``resultant_err_pct`` their relative difference)."""

    peak_pressure_pa: float
    mean_pressure_pa: float
    contact_area_m2: float
    pressure_centre_m: np.ndarray
    translation_m: np.ndarray
    force_on_head_n: np.ndarray
    area_p10_m2: float = float("nan")
    load_from_pressure_n: float = float("nan")
    resultant_err_pct: float = float("nan")
    peak_all_nodes_pa: float = float("nan")
    midside_excess: float = float("nan")


def reduced_at_force(cartilage: Cartilage, force_n, *, u0=None) -> ContactMetrics:
    """Reduced-model contact carrying ``force_n`` (N, on the head): the translation solved
    with the exact (non-smoothed) law, to 1e-9 of the force.

    Solves with the positive part smoothed over 10, 1 and 0.1 µm (wide enough that the solver
    does not stall on the flat region of the exact law; each starting the next, so that a
    light load, whose penetrations are of the order of the smoothing, is followed down) start
    the exact one.
    """
    target = np.asarray(force_n, dtype=float).reshape(3)
    scale = max(np.linalg.norm(target), 1.0)

    def residual(u_mm, smooth):
        _, f, _ = contact_state(smooth, u_mm * 1e-3, smooth=smooth is not cartilage)
        return (f - target) / scale

    start = cartilage.translation_guess(target) if u0 is None else np.asarray(u0)
    x = start * 1e3
    for width in (1.0e-5, 1.0e-6, 1.0e-7):
        smooth = replace(cartilage, smoothing_m=width)
        x = least_squares(residual, x, args=(smooth,), xtol=1e-12, ftol=1e-12).x
    sol = least_squares(residual, x, args=(cartilage,), xtol=1e-14, ftol=1e-14, gtol=1e-14)
    if not np.linalg.norm(sol.fun) < 1e-9:
        raise RuntimeError(
            f"{cartilage.name}: the reduced contact did not carry the force {target.tolist()} N "
            f"(relative residual {np.linalg.norm(sol.fun):.2g})"
        )
    u = sol.x * 1e-3
    p, force, _ = contact_state(cartilage, u, smooth=False)
    area = cartilage.mesh.areas_m2
    loaded = p > 0
    a = float(area[loaded].sum())
    load = float(p @ area)
    centre = (p * area) @ cartilage.mesh.centroids_m / load
    return ContactMetrics(
        peak_pressure_pa=float(p.max()),
        mean_pressure_pa=load / a,
        contact_area_m2=a,
        pressure_centre_m=centre,
        translation_m=u,
        force_on_head_n=force,
        area_p10_m2=float(area[p > 0.1 * p.max()].sum()),
    )


#: The reduced models compared with the FE reference.
REDUCED_MODELS = ("foundation", "thin_layer")


def thin_layer_metrics(cartilage: Cartilage, force_n, *, u0=None, layer=None) -> ContactMetrics:
    """The thin bonded layer (:func:`hipocp.contact.thin_layer.thin_layer`, Padé model)
    carrying ``force_n``: the same metrics (contact area from the vertices' tributary areas,
    as for the FE). ``layer`` reuses a built layer of the same cartilage."""
    from hipocp.contact.thin_layer import contact_summary, thin_layer, thin_layer_at_force

    layer = thin_layer(cartilage) if layer is None else layer
    state = thin_layer_at_force(layer, force_n, u0=u0)
    m = contact_summary(layer, state)
    return ContactMetrics(
        peak_pressure_pa=m["peak_pressure_pa"],
        mean_pressure_pa=m["mean_pressure_pa"],
        contact_area_m2=m["contact_area_m2"],
        pressure_centre_m=m["pressure_centre_m"],
        translation_m=state.translation_m,
        force_on_head_n=state.force_n,
        area_p10_m2=m["area_p10_m2"],
        load_from_pressure_n=m["load_from_pressure_n"],
    )


def reduced_metrics(cartilage: Cartilage, force_n, *, reduced: str = "foundation", u0=None):
    """The reduced model ``reduced`` (one of :data:`REDUCED_MODELS`) carrying ``force_n``."""
    if reduced == "foundation":
        return reduced_at_force(cartilage, force_n, u0=u0)
    if reduced == "thin_layer":
        return thin_layer_metrics(cartilage, force_n, u0=u0)
    raise ValueError(f"unknown reduced model {reduced!r}; expected one of {REDUCED_MODELS}")


def fe_metrics(result) -> ContactMetrics:
    """The same metrics from a :class:`hipocp.contact.fe.FEResult`."""
    from hipocp.contact.fe import loaded_area_m2

    return ContactMetrics(
        peak_pressure_pa=result.peak_pressure_pa,
        mean_pressure_pa=result.mean_pressure_pa,
        contact_area_m2=result.contact_area_m2,
        pressure_centre_m=result.pressure_centre_m,
        translation_m=result.translation_m,
        force_on_head_n=result.force_on_head_n,
        area_p10_m2=loaded_area_m2(result, 0.1 * result.peak_pressure_pa),
        load_from_pressure_n=float(
            np.linalg.norm(result.info["pressure_resultant_n"])
            if "pressure_resultant_n" in result.info
            else result.info["contact_load_from_pressure_n"]
        ),
        resultant_err_pct=float(result.info.get("pressure_resultant_err_pct", float("nan"))),
        peak_all_nodes_pa=1e6
        * float(result.info.get("stress_field", {}).get("peak_pressure_mpa", np.nan)),
        midside_excess=float(result.info.get("stress_midside_excess", float("nan"))),
    )


def with_modulus_factor(cartilage: Cartilage, factor: float) -> Cartilage:
    """The cartilage with its Young's modulus scaled by ``factor`` (aggregate modulus too)."""
    return replace(cartilage, modulus_pa=cartilage.modulus_pa * factor)


def fit_modulus_factor(
    cartilage: Cartilage,
    force_n,
    fe_peak_pressure_pa: float,
    *,
    bounds=(0.02, 5.0),
    reduced: str = "foundation",
) -> float:
    """The one modulus factor whose reduced peak pressure under ``force_n`` equals the FE peak.

    The reduced peak grows with the factor; the factor is bracketed by halving or doubling
    from 1 (each solve started from the last translation) and then found by Brent's method.
    Raises ``ValueError`` when no factor within ``bounds`` matches.
    """
    last = {"u": None}

    def gap(log_factor):
        c = with_modulus_factor(cartilage, float(np.exp(log_factor)))
        m = reduced_metrics(c, force_n, reduced=reduced, u0=last["u"])
        last["u"] = m.translation_m
        return np.log(m.peak_pressure_pa / fe_peak_pressure_pa)

    x, g = 0.0, gap(0.0)
    step = -np.log(2.0) if g > 0 else np.log(2.0)  # too high a peak: softer
    while True:
        x_next = x + step
        if not np.log(bounds[0]) - 1e-9 <= x_next <= np.log(bounds[1]) + 1e-9:
            raise ValueError(
                f"no modulus factor in {bounds} matches the FE peak pressure "
                f"{fe_peak_pressure_pa / 1e6:.3g} MPa"
            )
        g_next = gap(x_next)
        if g_next * g <= 0:
            lo, hi = sorted((x, x_next))
            break
        x, g = x_next, g_next
    return float(np.exp(brentq(gap, lo, hi, xtol=1e-7)))


def compare_row(name: str, index: int, reduced: ContactMetrics, fe: ContactMetrics) -> dict:
    """One table row: both models' metrics in reporting units and their differences."""
    row = {"instant": name, "index": index}
    for label, m in (("reduced", reduced), ("fe", fe)):
        row[f"{label}_peak_pressure_mpa"] = m.peak_pressure_pa / 1e6
        row[f"{label}_mean_pressure_mpa"] = m.mean_pressure_pa / 1e6
        row[f"{label}_contact_area_mm2"] = m.contact_area_m2 * 1e6
        row[f"{label}_area_p10_mm2"] = m.area_p10_m2 * 1e6
        for k, axis in enumerate("xyz"):
            row[f"{label}_cop_{axis}_mm"] = m.pressure_centre_m[k] * 1e3
        row[f"{label}_translation_mm"] = float(np.linalg.norm(m.translation_m) * 1e3)
        row[f"{label}_force_n"] = float(np.linalg.norm(m.force_on_head_n))
    row["fe_load_from_pressure_n"] = float(fe.load_from_pressure_n)
    row["fe_resultant_err_pct"] = float(fe.resultant_err_pct)
    # the FE's normal stress at every articular node, midside nodes included (not the
    # reported field: their oscillation at nu -> 1/2 inflates it; docs/fe_reference.md)
    row["fe_peak_pressure_all_nodes_mpa"] = fe.peak_all_nodes_pa / 1e6
    row["fe_midside_excess"] = float(fe.midside_excess)
    row["peak_pressure_all_nodes_err_pct"] = 100 * (
        row["reduced_peak_pressure_mpa"] / row["fe_peak_pressure_all_nodes_mpa"] - 1
    )
    for key in ("peak_pressure", "mean_pressure"):
        row[f"{key}_err_pct"] = 100 * (row[f"reduced_{key}_mpa"] / row[f"fe_{key}_mpa"] - 1)
    row["contact_area_err_pct"] = 100 * (
        row["reduced_contact_area_mm2"] / row["fe_contact_area_mm2"] - 1
    )
    row["area_p10_err_pct"] = 100 * (row["reduced_area_p10_mm2"] / row["fe_area_p10_mm2"] - 1)
    row["cop_err_mm"] = float(
        np.linalg.norm(reduced.pressure_centre_m - fe.pressure_centre_m) * 1e3
    )
    return row


def _nanmax(values) -> float:
    v = np.asarray(list(values), dtype=float)
    return float(np.nanmax(v)) if np.any(np.isfinite(v)) else float("nan")


def summarise(rows: list[dict], calibration: dict) -> dict:
    """Largest absolute errors over the rows not used for calibration, and the FE reference's
    quality: the largest error of its pressure resultant against the force it carries, over
    all rows, against :data:`FE_QUALITY_GATE_PCT`."""
    valid = [r for r in rows if r["instant"] != calibration.get("instant")]

    def worst(key):
        return float(max(abs(r[key]) for r in valid)) if valid else float("nan")

    # the FE's own quality over every instant (calibration included)
    fe_err = max((r.get("fe_resultant_err_pct", np.nan) for r in rows), default=np.nan)
    fe_err = float(fe_err)
    return {
        "peak_pressure_err_pct_max": worst("peak_pressure_err_pct"),
        "mean_pressure_err_pct_max": worst("mean_pressure_err_pct"),
        "contact_area_err_pct_max": worst("contact_area_err_pct"),
        "area_p10_err_pct_max": worst("area_p10_err_pct"),
        "cop_err_mm_max": worst("cop_err_mm"),
        "peak_pressure_all_nodes_err_pct_max": worst("peak_pressure_all_nodes_err_pct"),
        "fe_midside_excess_max": _nanmax(r.get("fe_midside_excess", np.nan) for r in rows),
        "fe_resultant_err_pct_max": fe_err,
        "fe_quality_gate_pct": FE_QUALITY_GATE_PCT,
        "fe_quality_ok": bool(fe_err <= FE_QUALITY_GATE_PCT),
        "validation_instants": [r["instant"] for r in valid],
        "calibration": calibration,
    }


# --------------------------------------------------------------------------- the two pairs


@dataclass(frozen=True)
class Pair:
    """A cartilage pair as both models see it: the reduced cartilage and the FE bodies."""

    name: str
    cartilage: Cartilage
    cup: object
    head: object
    spherical: bool
    description: str
    head_surface: object = None
    adjust_m: float | None = None
    stance_cartilage: Cartilage | None = None
    radial: bool = False


def generic_pair(
    *,
    head_radius_m: float = 0.025,
    gap_m: float = 0.5e-3,
    thickness_m: float = 4.0e-3,
    modulus_pa: float = 12.0e6,
    poisson: float = 0.49,
    size_m: float = 3.0e-3,
    n_faces: int = 2400,
    master: str = "offset",
) -> Pair:
    """The generic pair: a rigid spherical head of radius ``r`` in the lunate layer of
    thickness ``h`` (the reduced model's combined thickness) whose articular face is the
    sphere ``r + gap``; the reduced model's faces lie on that articular face with the radial
    clearance ``gap``, so that both models see the same gap, thickness and material.

    ``master`` is how the FE head's articular face is meshed: ``"offset"`` (default) the
    cup's articular face put on the sphere ``r`` (:func:`offset_master`: the two FE surfaces
    share one triangulation), ``"own"`` a triangulation of its own (a Fibonacci lattice of
    the femoral region, as the stored runs before the offset master were made)."""
    if master not in ("offset", "own"):
        raise ValueError(f"master must be 'offset' or 'own', got {master!r}")
    from hipocp.contact.fe_mesh import generic_layers, tetrahedralise
    from hipocp.generic.cartilage import lunate_surface

    ac, fc = generic_layers(
        head_radius_m=head_radius_m,
        gap_m=gap_m,
        acetabular_thickness_m=thickness_m,
        femoral_thickness_m=1.0e-3,
        size_m=size_m,
    )
    cartilage = Cartilage(
        mesh=lunate_surface(head_radius_m=head_radius_m, thickness_m=gap_m, n_faces=n_faces),
        head_radius_m=head_radius_m,
        thickness_m=thickness_m,
        modulus_pa=modulus_pa,
        poisson=poisson,
        clearance_m=gap_m,
        name="generic pair",
    )
    cup = tetrahedralise(ac, source="generic acetabular layer")
    if master == "offset":
        head, _, _ = offset_master(
            cup,
            cartilage.head_centre_m,
            lambda points, normals: np.full(len(points), gap_m),
            radius_m=head_radius_m,
            source="generic femoral head",
        )
    else:
        head = tetrahedralise(fc, source="generic femoral head")
    return Pair(
        name="generic",
        cartilage=cartilage,
        cup=cup,
        head=head,
        spherical=True,
        description=(
            f"rigid sphere r = {head_radius_m * 1e3:g} mm in a lunate layer "
            f"{thickness_m * 1e3:g} mm thick, radial gap {gap_m * 1e3:g} mm, "
            f"E = {modulus_pa / 1e6:g} MPa, nu = {poisson:g}; FE element size {size_m * 1e3:g} mm, "
            f"master {master}"
        ),
    )


def file_pair(
    cartilage_path,
    femoral_path,
    *,
    size_m: float | None = None,
    frame="LPS",
    units: str = "mm",
) -> Pair:
    """A segmented pair: the acetabular layer elastic (tetrahedralised from its closed
    surface, remeshed to ``size_m`` when given), the femoral side rigid. Segmented layers
    touch at zero translation and two triangulations of them interpenetrate by the chord sag
    of their facets (tens of µm), which the FE reads as initial overclosure; so the rigid
    femoral face is the acetabular articular face offset by the reduced model's gaps
    (:func:`hipocp.contact.fe_master.offset_master` with
    :func:`~hipocp.contact.fe_master.reduced_gaps`): one triangulation, no interpenetration.

    The reduced model is the two-surface cartilage of
    :func:`hipocp.contact.surfaces.load_cartilage` (per-face gaps between the two articular
    faces, no added clearance, its material) with, to match the rigid femoral face, each
    face's local thickness the acetabular layer's alone (along the face normal to the
    acetabular bone side). The stance HCF comes from the cartilage as ``load_cartilage``
    gives it (``Pair.stance_cartilage``), so that the loads do not depend on this choice.
    """
    from hipocp.contact.checks import _submesh
    from hipocp.contact.fe_mesh import tetrahedralise
    from hipocp.contact.foundation import SurfaceMesh
    from hipocp.contact.pair import cast_rays
    from hipocp.contact.surfaces import load_cartilage, read_surface

    imp = load_cartilage(cartilage_path, head_path=femoral_path, frame=frame, units=units)
    stance = imp.cartilage
    centre = imp.head_fit[0]
    rot = imp.rotation
    hjc = np.asarray(stance.head_centre_m)

    def register(points):
        return (points - centre) @ rot.T + hjc

    layer = read_surface(cartilage_path, units=units)
    flip = np.linalg.det(rot) < 0
    faces = layer.faces[:, ::-1] if flip else layer.faces
    ac = SurfaceMesh(points_m=register(layer.points_m), faces=faces)
    bone = _submesh(layer, imp.split.opposite_faces)
    bone = SurfaceMesh(points_m=register(bone.points_m), faces=bone.faces)
    t_ac, _, _ = cast_rays(
        stance.face_x_m, -stance.mesh.normals, bone, max_distance=6e-3, forward=True
    )
    ok = np.isfinite(t_ac)
    if ok.mean() < 0.5:
        raise ValueError(
            f"{cartilage_path}: the acetabular bone side is found behind only {ok.mean():.0%} "
            "of the articular faces; cannot measure the local acetabular thickness"
        )
    area = stance.mesh.areas_m2
    t_ac = np.where(ok, t_ac, np.median(t_ac[ok]))
    thickness = float(np.average(t_ac, weights=area))
    cartilage = replace(stance, face_thickness_m=t_ac, thickness_m=thickness, clearance_m=0.0)
    cup = tetrahedralise(ac, size_m=size_m, source=str(cartilage_path))
    head, head_surface, node_gap = offset_master(
        cup, hjc, reduced_gaps(stance), source=f"{femoral_path} (offset articular face)"
    )
    gap = stance.gap_m if stance.gap_m is not None else np.zeros(len(area))
    return Pair(
        name=str(cartilage_path),
        cartilage=cartilage,
        cup=cup,
        head=head,
        spherical=False,
        head_surface=head_surface,
        stance_cartilage=stance,
        description=(
            f"acetabular layer {cartilage_path} elastic (local thickness, mean "
            f"{thickness * 1e3:.2f} mm), femoral articular face {femoral_path} rigid; reduced: "
            f"per-face gaps (area-weighted mean {np.average(gap, weights=area) * 1e3:.3f} mm), "
            f"no added clearance, E = {stance.modulus_pa / 1e6:g} MPa, nu = {stance.poisson:g}; "
            "FE master: the acetabular articular face offset by the reduced model's gaps "
            f"carried to its vertices (median {np.median(node_gap) * 1e3:.3f} mm, "
            f"{np.mean(node_gap == 0):.0%} touching)"
        ),
    )


def first_contact_m(pair: Pair, direction) -> float:
    """How far the head moves along the unit ``direction`` before its articular face first
    touches the acetabular one (the gap along the rays from the head centre through the
    acetabular faces, over their cosine with the direction). For the generic pair it is the
    radial gap; for a segmented pair it is measured on the FE surfaces, whose real,
    non-uniform gap the reduced model replaces by a uniform clearance."""
    from hipocp.contact.checks import radial_hits

    c = pair.cartilage
    if pair.head_surface is None:
        return c.clearance_m
    centre = np.asarray(c.head_centre_m, dtype=float)
    rel = c.mesh.centroids_m - centre
    dist = np.linalg.norm(rel, axis=1)
    rays = rel / dist[:, None]
    gap = dist - radial_hits(pair.head_surface, centre, rays)
    cos = rays @ np.asarray(direction, dtype=float)
    ok = np.isfinite(gap) & (cos > 0.2)
    return float(max(np.min(gap[ok] / cos[ok]), 0.0)) if ok.any() else c.clearance_m


def fe_start(pair: Pair, force_n) -> np.ndarray:
    """Start of the FE head translation: the reduced model's translation under ``force_n``
    (stated modulus), shifted along the load by the difference between the FE surfaces' first
    contact and the reduced clearance, so that the FE starts about as far into contact as the
    reduced model ends (a start only: the FE equilibrium does not depend on it). Zero for a
    pair whose initial interpenetration is removed (``adjust_m``): its surfaces touch. Where
    the reduced model cannot carry the force (a light load in a direction few faces face),
    the head starts where the FE surfaces first touch along the load."""
    if pair.adjust_m is not None:  # touching surfaces, their interpenetration removed
        return np.zeros(3)
    e = -np.asarray(force_n, dtype=float) / np.linalg.norm(force_n)
    try:
        u = reduced_at_force(pair.cartilage, force_n).translation_m
    except RuntimeError:
        return e * first_contact_m(pair, e)
    return u - e * (pair.cartilage.clearance_m - first_contact_m(pair, e))


def fe_model(pair: Pair, start_translation_m):
    """The FE model of ``pair`` with the head started at ``start_translation_m``."""
    from hipocp.contact.fe import FEModel

    c = pair.cartilage
    return FEModel(
        cup=pair.cup,
        head=pair.head,
        centre_m=c.head_centre_m,
        modulus_pa=c.modulus_pa,
        poisson=c.poisson,
        head_rigid=True,
        penalty_thickness_m=c.thickness_m,
        start_translation_m=tuple(float(v) for v in start_translation_m),
        spherical=pair.spherical,
        adjust_m=pair.adjust_m,
        radial=pair.radial,
        name=pair.name,
    )


def compare_stance(
    pair: Pair,
    hcf_n,
    instants: dict[str, int],
    *,
    calibrate_on: str | None = "first_peak",
    modulus_factor: float | None = None,
    workdir=None,
    finished: bool = False,
    reduced: str = "foundation",
    log=print,
) -> tuple[list[dict], dict, dict]:
    """Both models at the HCF of each named instant; returns the table rows, the summary and
    the FE results by instant name. FE runs are kept in ``workdir/<instant>`` (when given)
    and reused when the problem is unchanged. With ``finished``, the FE results are read from
    the finished runs in ``workdir`` as they are, and both models are compared at the load
    each run was solved for (which may differ from ``hcf_n`` if the stance has changed since).

    With ``modulus_factor`` given, it is used as is (fitted elsewhere; every instant is a
    validation instant). Otherwise, with ``calibrate_on`` an instant name, the factor is fitted
    there (:func:`fit_modulus_factor`) and that instant is left out of the summary; with
    neither, the reduced model runs with the stated modulus (factor 1).

    ``reduced`` is the reduced model (:data:`REDUCED_MODELS`): the elastic foundation, or the
    thin bonded layer, which needs no factor (pass ``calibrate_on=None``).
    """
    from pathlib import Path

    from hipocp.contact.fe import solve_fe

    if reduced not in REDUCED_MODELS:
        raise ValueError(f"unknown reduced model {reduced!r}; expected one of {REDUCED_MODELS}")
    hcf_n = np.asarray(hcf_n, dtype=float)
    fe_results, order = {}, list(instants)
    calibration = {"modulus_factor": 1.0, "instant": None, "geometry": None}
    if modulus_factor is not None:
        calibration |= {"modulus_factor": float(modulus_factor), "source": "given"}
    elif calibrate_on is not None:
        if calibrate_on not in instants:
            raise ValueError(f"calibration instant {calibrate_on!r} not in {order}")
        order.remove(calibrate_on)
        order.insert(0, calibrate_on)

    loads = {name: hcf_n[k] for name, k in instants.items()}

    def run_fe(name):
        if finished:
            from hipocp.contact.fe import read_finished

            res = read_finished(fe_model(pair, np.zeros(3)), Path(workdir) / name)
            loads[name] = res.load_n
            return res
        # the start only: the stated modulus, so that the FE input does not depend on the
        # calibration and finished runs in ``workdir`` are reused
        start = fe_start(pair, hcf_n[instants[name]])
        work = None if workdir is None else Path(workdir) / name
        res = solve_fe(
            fe_model(pair, start), hcf_n[instants[name]], workdir=work, reuse=work is not None
        )
        log(
            f"{pair.name} {name}: FE peak {res.peak_pressure_pa / 1e6:.2f} MPa, area "
            f"{res.contact_area_m2 * 1e6:.0f} mm2 ({res.wall_time_s:.0f} s)"
        )
        return res

    for name in order:
        fe_results[name] = run_fe(name)
        if name == calibrate_on and modulus_factor is None:
            factor = fit_modulus_factor(
                pair.cartilage, loads[name], fe_results[name].peak_pressure_pa, reduced=reduced
            )
            calibration |= {
                "modulus_factor": factor,
                "instant": name,
                "geometry": pair.name,
                "fitted_to": "FE peak pressure",
            }
    cart = with_modulus_factor(pair.cartilage, calibration["modulus_factor"])
    rows = []
    layer = None
    if reduced == "thin_layer":
        from hipocp.contact.thin_layer import thin_layer

        layer = thin_layer(cart)
    for name, k in instants.items():
        if layer is None:
            m = reduced_at_force(cart, loads[name])
        else:
            m = thin_layer_metrics(cart, loads[name], layer=layer)
        row = compare_row(name, k, m, fe_metrics(fe_results[name]))
        rows.append({"instant": name, "index": k, "reduced_model": reduced} | row)
    summary = summarise(rows, calibration)
    summary["reduced_model"] = reduced
    if layer is not None:
        summary["thin_layer"] = {
            "model": layer.model,
            "lateral_length_mm": layer.lateral_length_m * 1e3,
            "n_pressure_vertices": len(layer.vertices),
            "shell_symbols": [dict(v) for v in layer.symbols],
            "set_by": "E, nu, the local thickness and the articular radius; nothing fitted",
        }
    summary["pair"] = pair.description
    return rows, summary, fe_results


def write_comparison(rows: list[dict], summary: dict, out) -> None:
    """``contact_vs_fe.csv`` and ``summary.json`` in ``out``, each written to a temporary
    name and renamed, so that a folder never holds a partial table."""
    import csv
    import json
    import os
    from pathlib import Path

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    table, tmp = out / "contact_vs_fe.csv", out / ".contact_vs_fe.csv.part"
    with open(tmp, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        for row in rows:
            writer.writerow(
                {k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()}
            )
    os.replace(tmp, table)
    tmp = out / ".summary.json.part"
    tmp.write_text(json.dumps(summary, indent=2) + "\n")
    os.replace(tmp, out / "summary.json")


def stance_hcf(cartilage: Cartilage | None = None, *, n_instants: int = 101):
    """HCF (N, pelvis frame) of the default stance solved coupled, with ``cartilage`` in
    place of the generic one when given; refuses a stance with failed instants."""
    from hipocp.problem import default_problem
    from hipocp.solve import solve

    problem = default_problem(n_instants=n_instants)
    if cartilage is not None:
        problem = problem.with_cartilage(cartilage)
    res = solve(problem, progress=False)
    if not np.all(res.solved):
        bad = np.flatnonzero(~np.asarray(res.solved))
        raise RuntimeError(f"the default stance failed at instants {bad.tolist()}")
    return res.hcf_pelvis_n
