"""Hill-type muscles on the default walking stance against ideal muscles, and a terminal
summary of the walking studies.

:func:`hill_vs_ideal` solves the default stance with ideal muscles (static optimisation, force
bounded by ``f_max``) and with Hill-type muscles with a rigid and a compliant tendon, without
and with activation dynamics; it writes its tables, figure and ``summary.json`` to a folder and
returns the summary, which reports how the HCF and the major muscles change, the instants at a
force-length-velocity bound, the smoothness of the activations and the equilibrium at every
instant. The EMG-informed study of a walking trial is :func:`hipocp.muscles.tracking.
emg_walking`. :func:`summary_lines` turns either summary into a few lines for a terminal.
"""

from __future__ import annotations

from pathlib import Path

from hipocp.export.loads import leg_segments, stance_geometry, write_stance_geometry
from hipocp.io import write_results, write_summary
from hipocp.muscles import hill
from hipocp.muscles.measures import (
    dynamics_activity,
    equilibrium_summary,
    hcf_change,
    hill_state,
    major_muscles,
    smoothness,
    write_activations,
    write_hip_angles,
)
from hipocp.objectives import builtin_term
from hipocp.problem import default_problem
from hipocp.solve import solve

HILL_RUNS = ("hill_rigid", "hill_rigid_dynamics", "hill_compliant", "hill_compliant_dynamics")
"""The Hill-type runs of :func:`hill_vs_ideal`: rigid or compliant tendon, with or without
activation dynamics."""


# --------------------------------------------------------------------------- default stance


def hill_vs_ideal(
    out,
    *,
    n_instants: int = 101,
    curves: str = "cardiff",
    mode: str = "rigid",
    reference: str = "walking",
    progress: bool = True,
    figures: bool = True,
) -> dict:
    """Ideal against Hill-type muscles on the default stance; writes to ``out``.

    Parameters
    ----------
    out : output folder (tables per run, activations, hip angles, geometry, ``hcf.png``,
        ``summary.json``).
    n_instants : instants over stance.
    curves : Hill-type curve set (:data:`hipocp.muscles.hill.CURVE_SETS`).
    mode : ``"rigid"`` or ``"coupled"``.
    reference : pose at which the generic model's optimal fibre lengths are set: ``"walking"``
        (15° hip and knee flexion) or ``"neutral"`` (standing).
    progress : show a progress bar per solve.
    figures : draw the figures (false: tables and summary only).
    """
    from hipocp.plots import plot_hcf, save

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    curve_set = hill.curve_set(curves)
    problem = default_problem(n_instants=n_instants, mode=mode)
    trial = problem.trial.resampled(n_instants)
    pose = None if reference == "walking" else ((0.0, 0.0, 0.0), 0.0, 0.0)
    params = hill.generic_parameters(problem.model, reference_pose=pose)
    lengths = hill.generic_musculotendon_lengths(problem.model, trial)
    ideal = solve(problem.with_objective(builtin_term("activation_squared")), progress=progress)
    summary = {
        "study": "hill_vs_ideal",
        "n_instants": n_instants,
        "mode": mode,
        "curves": curve_set.name,
        "curves_source": curve_set.source,
        "muscle_parameters": params.source,
        "ideal": equilibrium_summary(ideal),
    }
    runs = {"ideal": ideal}
    for tendon in ("rigid", "compliant"):
        hs = hill.hill_stance(params, lengths, trial.time_s, curves=curve_set, tendon=tendon)
        hp = hill.with_hill(problem, hs)
        for dynamics in (False, True):
            key = f"hill_{tendon}{'_dynamics' if dynamics else ''}"
            bounds = hill.HillBounds(hs, dynamics=dynamics)
            res = solve(hp, force_bounds=bounds, progress=progress)
            runs[key] = res
            a = hs.activations(res.forces_n)
            at_max = hill.at_bound(hs, res.forces_n)
            summary[key] = {
                "max_fraction_of_flv_maximum": float((res.forces_n / hs.upper_n).max()),
                "element_instants_at_dynamics_bounds": dynamics_activity(bounds, a),
                "equilibrium": equilibrium_summary(res),
                "vs_ideal_hcf": hcf_change(ideal, res),
                "vs_ideal_major_muscles": major_muscles(ideal, res),
                "instants_with_an_element_at_its_flv_maximum": int(at_max.any(axis=1).sum()),
                "element_instants_at_flv_maximum": int(at_max.sum()),
                "element_instants_at_passive_force": int((a < 1e-6).sum()),
                "hill_state": hill_state(hs),
                "smoothness": smoothness(a, hs.time_s),
            }
            write_results(res, out, prefix=f"{key}_")
            write_activations(out, key, res, hs)
    write_results(ideal, out, prefix="ideal_")
    write_hip_angles(out, "", ideal)
    segments = leg_segments(problem.model)
    loads = hill.stance_loads(problem)
    write_stance_geometry(
        stance_geometry(loads, ideal.muscle_names, segments, ideal.muscle_groups), out
    )
    shown = {
        "ideal muscles": runs["ideal"],
        "Hill-type, rigid tendon": runs["hill_rigid"],
        "Hill-type, rigid tendon, activation dynamics": runs["hill_rigid_dynamics"],
    }
    if figures:
        save(plot_hcf(list(shown.values()), labels=list(shown)), out / "hcf.png")
    write_summary(summary, out / "summary.json")
    return summary


# --------------------------------------------------------------------------- terminal


def summary_lines(summary: dict) -> list[str]:
    """A few lines for a terminal of a :func:`hill_vs_ideal` or
    :func:`~hipocp.muscles.tracking.emg_walking` summary."""
    lines = []
    if summary.get("study") == "hill_vs_ideal":
        ideal = summary["ideal"]
        lines.append(
            f"{summary['n_instants']} instants, {summary['mode']}, curves {summary['curves']}; "
            f"ideal muscles: {ideal['instants_solved']} solved"
        )
        for key in (
            "hill_rigid",
            "hill_rigid_dynamics",
            "hill_compliant",
            "hill_compliant_dynamics",
        ):
            run = summary[key]
            change = run["vs_ideal_hcf"]
            lines.append(
                f"  {key:<24} peak HCF {change['peak_hcf_bw'][1]:.2f} BW "
                f"({change['peak_change_pct']:+.1f} % vs ideal), "
                f"{run['instants_with_an_element_at_its_flv_maximum']} instants at an FLV maximum, "
                f"{run['equilibrium']['instants_solved']} solved"
            )
    else:
        stance = summary["stance"]
        lines.append(
            f"right stance {stance['start_s']:.3f}-{stance['end_s']:.3f} s, "
            f"{stance['n_instants']} instants, {stance['mode']}, {stance['equilibrium']} "
            f"equilibrium, {len(summary['emg']['channels'])} EMG channels"
        )
        for key, err in summary["mean_rms_tracking_error"].items():
            solved = summary["equilibrium"].get(key, {}).get("instants_solved")
            tail = f", {solved} solved" if solved is not None else ""
            lines.append(f"  {key:<20} mean RMS tracking error {err:.3f}{tail}")
        for key, change in summary["hcf"].items():
            lines.append(f"  HCF {key:<20} peak {change['peak_change_pct']:+.1f} %")
    lines += [f"warning: {w}" for w in summary.get("warnings", [])]
    return lines
