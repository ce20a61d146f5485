"""Hill-type muscles informed by EMG on a walking trial.

:func:`emg_walking` takes a walking trial with EMG (an OpenSim model, kinematics, GRF and EMG
``.mot`` files and no ExternalLoads file): the right foot's plate is inferred
(:func:`hipocp.opensim.plates.foot_plates`), then the right stance is solved with ideal
muscles, with Hill-type muscles and activation dynamics (effort only), and with a term that
tracks the EMG-derived activations. It writes its tables, figure and ``summary.json`` to a
folder and returns the summary, which reports the tracking error per channel and what tracking
costs in HCF; :func:`hipocp.muscles.walking.summary_lines` prints it.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from hipocp.export.loads import stance_geometry, write_stance_geometry
from hipocp.io import write_results, write_summary, write_table
from hipocp.muscles import emg, hill
from hipocp.muscles.measures import (
    equilibrium_summary,
    hcf_change,
    hill_state,
    major_muscles,
    write_activations,
    write_hip_angles,
)
from hipocp.objectives import builtin_term
from hipocp.problem import Problem
from hipocp.solve import solve

HIP_CHANNELS = {
    "GluMed_r": ["glut_med1_r", "glut_med2_r", "glut_med3_r"],
    "RF_r": ["rect_fem_r"],
    "HamM_r": ["semimem_r", "semiten_r"],
    "HamL_r": ["bifemlh_r"],
}
"""Right-side EMG channels of the walking recording with a hip-crossing muscle of gait2392."""

LEG_CHANNELS = {
    "VL_r": ["vas_lat_r"],
    "VM_r": ["vas_med_r"],
    "GL_r": ["lat_gas_r"],
    "Sol_r": ["soleus_r"],
    "TA_r": ["tib_ant_r"],
    "PerL_r": ["per_long_r"],
}
"""Right-side channels of muscles below the hip (tracked with whole-leg equilibrium)."""

CHANNEL_NAMES = {
    "GluMed": "gluteus medius",
    "RF": "rectus femoris",
    "HamM": "medial hamstrings",
    "HamL": "biceps femoris long head",
    "VL": "vastus lateralis",
    "VM": "vastus medialis",
    "GL": "lateral gastrocnemius",
    "Sol": "soleus",
    "TA": "tibialis anterior",
    "PerL": "peroneus longus",
}
"""The muscle each channel of the recording names (side suffix dropped)."""


def run_label(key: str) -> str:
    """A figure label of a run key: ``hill_emg_w10`` -> ``Hill-type + EMG tracking (w = 10)``."""
    if key == "hill":
        return "Hill-type, effort only"
    if key.startswith("hill_emg_w"):
        return f"Hill-type + EMG tracking (w = {key.removeprefix('hill_emg_w')})"
    return key


def emg_walking(
    data_dir,
    out,
    *,
    n_instants: int = 101,
    curves: str = "cardiff",
    tendon: str = "rigid",
    mode: str = "rigid",
    equilibrium: str = "leg",
    weights: tuple[float, ...] = (1.0, 10.0, 100.0),
    delay_s: float = 0.0,
    lowpass_hz: float = 20.0,
    progress: bool = True,
    figures: bool = True,
) -> dict:
    """Ideal, Hill-type and EMG-tracking solves of the right stance of an EMG walking trial.

    Parameters
    ----------
    data_dir : folder with ``ScaledModel.osim``, ``IK_gait.mot``, ``GRF_gait.mot`` and
        ``EMG_gait.mot``.
    out : output folder; the inferred ``external_loads_right.xml`` is written there too.
    n_instants : instants over the right stance.
    curves, tendon : Hill-type curve set and tendon (``"rigid"`` or ``"compliant"``).
    mode : ``"rigid"`` or ``"coupled"`` (generic cartilage).
    equilibrium : ``"hip"`` or ``"leg"`` (the leg's channels are tracked only with ``"leg"``).
    weights : weight of the EMG tracking term, one solve each.
    delay_s : electromechanical delay of the EMG (s).
    lowpass_hz : cut-off of the EMG envelope (Hz).
    progress : show a progress bar per solve.
    figures : draw the figures (false: tables and summary only).
    """
    from hipocp.generic.cartilage import generic_cartilage
    from hipocp.opensim.kinematics import read_osim
    from hipocp.opensim.plates import foot_plates, write_external_loads
    from hipocp.opensim.stance import opensim_stance
    from hipocp.plots import plot_emg_tracking, save

    data, out = Path(data_dir), Path(out)
    out.mkdir(parents=True, exist_ok=True)
    model_path, kin_path = data / "ScaledModel.osim", data / "IK_gait.mot"
    grf_path, emg_path = data / "GRF_gait.mot", data / "EMG_gait.mot"
    plates = foot_plates(model_path, kin_path, grf_path)
    xml = write_external_loads(out / "external_loads_right.xml", plates["r"], grf_path)
    muscles, stance, info = opensim_stance(
        model_path,
        kin_path,
        xml,
        grf_path=grf_path,
        n_instants=n_instants,
        equilibrium=equilibrium,
    )
    osim = read_osim(model_path)
    names = muscles.muscle_names
    curve_set = hill.curve_set(curves)
    params = hill.osim_parameters(osim, names)
    lengths = hill.osim_musculotendon_lengths(osim, kin_path, stance.time_s, names)
    hs = hill.hill_stance(params, lengths, stance.time_s, curves=curve_set, tendon=tendon)
    problem = Problem(
        model=muscles,
        trial=stance,
        cartilage=generic_cartilage() if mode == "coupled" else None,
        mode=mode,
        n_instants=n_instants,
        terms=(builtin_term("activation_squared"),),
        name=kin_path.stem,
    )
    if equilibrium == "leg":
        problem = problem.with_options(reserve_weight=1e6)

    recording = emg.read_emg(emg_path)
    mapping = HIP_CHANNELS | (LEG_CHANNELS if equilibrium == "leg" else {})
    cmap = emg.map_channels(mapping, names, available=recording.channels)
    envelope = emg.process_emg(recording, channels=cmap.channels, lowpass_hz=lowpass_hz)
    emg_a = emg.emg_activations(
        envelope, cmap.channels, stance.time_s, curves=curve_set, delay_s=delay_s
    )

    ideal = solve(problem, progress=progress)
    effort = hill.with_hill(problem, hs)
    runs = {"ideal": ideal}
    runs["hill"] = solve(effort, force_bounds=hill.HillBounds(hs, dynamics=True), progress=progress)
    targets = emg.emg_targets(cmap, emg_a)
    for w in weights:
        tracking = hill.with_hill(
            problem, hs, terms=(*effort.terms, emg.emg_tracking_term(cmap, weight=w))
        )
        tracking = replace(
            tracking,
            parameter_values=tracking.parameter_values | {"emg_target": targets},
            name=f"{problem.name}_hill_emg_w{w:g}",
        )
        bounds = hill.HillBounds(hs, dynamics=True)
        runs[f"hill_emg_w{w:g}"] = solve(tracking, force_bounds=bounds, progress=progress)

    act = {k: hs.activations(r.forces_n) for k, r in runs.items()}
    ideal_a = ideal.forces_n / np.array([ld.f_max_n for ld in stance.loads])
    hill_runs = [k for k in runs if k.startswith("hill")]
    errors = {"ideal (f / f_max)": emg.tracking_error(cmap, ideal_a, emg_a)}
    errors |= {k: emg.tracking_error(cmap, act[k], emg_a) for k in hill_runs}
    peak_grf_bw = max(ld.grf_n[1] for ld in stance.loads) / (muscles.body_mass_kg * 9.81)
    summary = {
        "study": "emg_walking",
        "stance": {
            "start_s": info.start_s,
            "end_s": info.end_s,
            "right_plate_prefix": plates["r"] or "(none)",
            "plate_distances_m": plates["distances_m"],
            "peak_vertical_grf_bw": float(peak_grf_bw),
            "equilibrium": equilibrium,
            "mode": mode,
            "n_instants": n_instants,
        },
        "curves": curve_set.name,
        "curves_source": curve_set.source,
        "tendon": tendon,
        "hill_state": hill_state(hs),
        "emg": {
            "channels": {c: list(m) for c, m in mapping.items()},
            "band_hz": envelope.band_hz,
            "lowpass_hz": envelope.lowpass_hz,
            "normalised_to": "maximum over the whole recording",
            "delay_s": delay_s,
            "tracking_weights": list(weights),
        },
        "tracking_error": errors,
        "mean_rms_tracking_error": {
            k: float(np.mean([e["rms_error"] for e in v.values()])) for k, v in errors.items()
        },
        "hcf": {"hill_vs_ideal": hcf_change(ideal, runs["hill"])}
        | {f"{k}_vs_hill": hcf_change(runs["hill"], runs[k]) for k in hill_runs[1:]},
        "major_muscles_vs_hill": {k: major_muscles(runs["hill"], runs[k]) for k in hill_runs[1:]},
        "instants_with_an_element_at_its_flv_maximum": {
            k: int(hill.at_bound(hs, runs[k].forces_n).any(axis=1).sum()) for k in hill_runs
        },
        "equilibrium": {k: equilibrium_summary(r) for k, r in runs.items()},
        "effort_term_mean": {
            k: float(np.mean([rec.terms["activation_squared"] for rec in r.records]))
            for k, r in runs.items()
        },
    }
    warnings = []
    if peak_grf_bw < 1.0:
        warnings.append(
            f"peak vertical GRF {peak_grf_bw:.2f} BW is below body weight (the data folder's "
            "README warns of it): loads may be under-estimated"
        )
    saturated = summary["instants_with_an_element_at_its_flv_maximum"]["hill"]
    if saturated:
        warnings.append(
            f"{saturated} of {n_instants} instants have a Hill-type element at its "
            "force-length-velocity maximum (effort only): the model is short of strength there"
        )
    summary["warnings"] = warnings
    for key, res in runs.items():
        write_results(res, out, prefix=f"{key}_")
        write_hip_angles(out, f"{key}_", res)
        write_activations(out, key, res, hs)
    write_table(
        out / "emg_activations.csv",
        ["time_s", "stance_pct"] + list(cmap.channels),
        np.column_stack([stance.time_s, stance.stance_pct, emg_a]).tolist(),
    )
    segments = []  # the body each hip-crossing element reaches the leg on ("none" below the hip)
    leg = osim.descendants(osim.joint("hip_r").child.body)
    for n, crosses in zip(names, muscles.crosses_hip, strict=True):
        body = next((p.frame.body for p in osim.muscle(n).path if p.frame.body in leg), "")
        segments.append("none" if not crosses else "femur" if body.startswith("femur") else body)
    write_stance_geometry(stance_geometry(stance, names, segments), out)
    tracked = {run_label(k): act[k] for k in hill_runs}
    if figures:
        titles = {c: CHANNEL_NAMES.get(c.rsplit("_", 1)[0], c) for c in cmap.channels}
        fig = plot_emg_tracking(stance.stance_pct, cmap, tracked, emg_a, titles=titles)
        save(fig, out / "emg_tracking.png")
    write_summary(summary, out / "summary.json")
    return summary
