"""Hill-type muscles with activation dynamics, informed by EMG, on a walking trial with EMG.

    python problems/hill_emg_walking.py --data-dir ../shared/data/emg-walking-gait2392
    python problems/hill_emg_walking.py --default-trial       # Hill vs ideal, default stance

EMG trial (a folder with ``ScaledModel.osim``, ``IK_gait.mot``, ``GRF_gait.mot`` and
``EMG_gait.mot``): the folder has no ExternalLoads file, so the right foot's plate is inferred
(its centre of pressure during its stance lies nearest the right calcaneus) and an
ExternalLoads file applying it to ``calcn_r`` is written to the output folder. The right
stance is then solved three times, all with the same equilibrium: ideal muscles (static
optimisation), Hill-type muscles with activation dynamics and the effort term only, and the
same plus a term tracking the EMG-derived activations of the muscles with channels. The
summary reports the tracking error per channel with and without tracking and what tracking
costs in HCF.

Default trial (``--default-trial``): ideal muscles against Hill-type muscles without and with
activation dynamics (and a compliant tendon), instants at a force-length-velocity bound, the
smoothness of the activations, and equilibrium at every instant.
"""

from __future__ import annotations

import argparse
import json
import xml.etree.ElementTree as ET
from dataclasses import replace
from pathlib import Path

import numpy as np

from hipocp import cli
from hipocp.export.loads import stance_geometry, write_stance_geometry
from hipocp.io import write_results, write_summary, write_table
from hipocp.muscles import emg, hill
from hipocp.objectives import builtin_term
from hipocp.plots import save
from hipocp.problem import Problem, default_problem
from hipocp.results import Results
from hipocp.solve import solve

ROOT = Path(__file__).resolve().parents[1]

HIP_CHANNELS = {
    "GluMed_r": ["glut_med1_r", "glut_med2_r", "glut_med3_r"],
    "RF_r": ["rect_fem_r"],
    "HamM_r": ["semimem_r", "semiten_r"],
    "HamL_r": ["bifemlh_r"],
}
"""Right-side channels of the recording with a hip-crossing muscle of gait2392."""

LEG_CHANNELS = {
    "VL_r": ["vas_lat_r"],
    "VM_r": ["vas_med_r"],
    "GL_r": ["lat_gas_r"],
    "Sol_r": ["soleus_r"],
    "TA_r": ["tib_ant_r"],
    "PerL_r": ["per_long_r"],
}
"""Right-side channels of muscles below the hip (tracked with ``--equilibrium leg``)."""


def parse_args(argv=None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data-dir", type=Path, help="folder of the EMG walking trial")
    ap.add_argument("--default-trial", action="store_true", help="Hill vs ideal, default stance")
    ap.add_argument("--out", type=Path, help="output folder (default under results/)")
    cli.add_instants(ap, default=101)
    ap.add_argument("--curves", choices=sorted(hill.CURVE_SETS), default="cardiff")
    ap.add_argument("--tendon", choices=hill.TENDONS, default="rigid")
    ap.add_argument(
        "--reference",
        choices=["walking", "neutral"],
        default="walking",
        help="pose of the generic architecture: 15° hip and knee flexion, or standing",
    )
    cli.add_mode(ap, default="rigid", choices=("coupled", "rigid"))
    cli.add_equilibrium(ap, default="leg")
    ap.add_argument(
        "--weights",
        default="1,10,100",
        help="weights of the EMG tracking term, comma separated (one solve each)",
    )
    ap.add_argument("--delay", type=float, default=0.0, help="electromechanical delay (s)")
    ap.add_argument("--lowpass", type=float, default=20.0, help="EMG envelope cut-off (Hz)")
    cli.add_progress(ap)
    cli.add_debug(ap)
    return ap.parse_args(argv)


# --------------------------------------------------------------------------- measures


def smoothness(activations: np.ndarray, time_s: np.ndarray) -> dict:
    """Measures of how smooth activation time series are, over all elements and instants."""
    dt = np.diff(time_s)[:, None]
    rate = np.diff(activations, axis=0) / dt
    second = np.diff(rate, axis=0) / dt[1:]
    return {
        "total_variation_per_element": float(np.abs(np.diff(activations, axis=0)).sum(0).mean()),
        "rms_rate_per_s": float(np.sqrt(np.mean(rate**2))),
        "p99_abs_rate_per_s": float(np.percentile(np.abs(rate), 99)),
        "max_rise_rate_per_s": float(rate.max()),
        "max_decay_rate_per_s": float(-rate.min()),
        "rms_second_difference_per_s2": float(np.sqrt(np.mean(second**2))),
    }


def hill_state(hs: hill.HillStance) -> dict:
    """Ranges of the fibre state over the stance, and the largest total passive force."""
    return {
        "fibre_length_norm_range": [
            float(hs.fibre_length_norm.min()),
            float(hs.fibre_length_norm.max()),
        ],
        "fibre_velocity_norm_range": [
            float(hs.fibre_velocity_norm.min()),
            float(hs.fibre_velocity_norm.max()),
        ],
        "force_velocity_range": [float(hs.force_velocity.min()), float(hs.force_velocity.max())],
        "passive_force_total_max_n": float(hs.passive_n.sum(axis=1).max()),
        "notes": list(hs.notes),
    }


def dynamics_activity(bounds: hill.HillBounds, activations, *, tol: float = 1e-6) -> dict:
    """Element-instants whose activation sits at the lower or upper activation-dynamics bound
    (bounds tighter than [a_min, 1] only)."""
    lo = np.array([entry[1] for entry in bounds.log])
    hi = np.array([entry[2] for entry in bounds.log])
    a = np.asarray(activations)
    at_lo = (lo > bounds.a_min + tol) & (a <= lo + tol)
    at_hi = (hi < 1 - tol) & (a >= hi - tol)
    return {"lower": int(at_lo.sum()), "upper": int(at_hi.sum())}


def hcf_change(a: Results, b: Results) -> dict:
    """|HCF| of ``b`` against ``a``: peak change and largest change over stance (% of a's
    peak, BW)."""
    bw = a.body_weight_n
    peak_a, peak_b = a.hcf_magnitude_n.max(), b.hcf_magnitude_n.max()
    diff = np.linalg.norm(b.hcf_pelvis_n - a.hcf_pelvis_n, axis=1)
    return {
        "peak_hcf_bw": [float(peak_a / bw), float(peak_b / bw)],
        "peak_change_pct": float(100 * (peak_b / peak_a - 1)),
        "max_vector_change_pct_of_peak": float(100 * diff.max() / peak_a),
        "max_vector_change_bw": float(diff.max() / bw),
    }


def major_muscles(a: Results, b: Results, *, share: float = 0.05) -> dict:
    """Peak force (N) of each muscle part above ``share`` of body weight in either run."""
    fa, fb = a.group_forces_n(), b.group_forces_n()
    out = {}
    for j, name in enumerate(a.group_names):
        pa, pb = fa[:, j].max(), fb[:, j].max()
        if max(pa, pb) > share * a.body_weight_n:
            out[name] = {"peak_n": [float(pa), float(pb)], "change_pct": float(100 * (pb / pa - 1))}
    return out


def equilibrium(res: Results) -> dict:
    s = res.summary()
    return {
        "instants_solved": s["instants_solved"],
        "instants_failed": s["instants_failed"],
        "max_force_residual_bw": s["max_force_residual_bw"],
        "max_moment_residual_bwm": s["max_moment_residual_bwm"],
    }


def write_activations(out: Path, name: str, res: Results, hs: hill.HillStance) -> None:
    a = hs.activations(res.forces_n)
    write_table(
        out / f"{name}_activations.csv",
        ["time_s", "stance_pct"] + list(res.muscle_names),
        np.column_stack([res.time_s, res.stance_pct, a]).tolist(),
    )


def write_hip_angles(out: Path, prefix: str, res: Results) -> None:
    write_table(
        out / f"{prefix}hip_angles.csv",
        ["time_s", "stance_pct", "hip_flexion_rad", "hip_adduction_rad", "hip_rotation_rad"],
        np.column_stack([res.time_s, res.stance_pct, res.hip_angles_rad]).tolist(),
    )


# --------------------------------------------------------------------------- default trial


def default_trial(args) -> dict:
    out = args.out or ROOT / "results" / "hill_default"
    out.mkdir(parents=True, exist_ok=True)
    progress = not args.no_progress
    curves = hill.curve_set(args.curves)
    problem = default_problem(n_instants=args.instants, mode=args.mode)
    trial = problem.trial.resampled(args.instants)
    pose = None if args.reference == "walking" else ((0.0, 0.0, 0.0), 0.0, 0.0)
    params = hill.generic_parameters(problem.model, reference_pose=pose)
    lengths = hill.generic_musculotendon_lengths(problem.model, trial)
    ideal = solve(problem.with_objective(builtin_term("activation_squared")), progress=progress)
    summary = {"curves": curves.name, "curves_unverified": list(curves.unverified)}
    summary["muscle_parameters"] = params.source
    runs = {"ideal": ideal}
    for tendon in ("rigid", "compliant"):
        hs = hill.hill_stance(params, lengths, trial.time_s, curves=curves, tendon=tendon)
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
                "equilibrium": equilibrium(res),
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
    write_stance_geometry(
        stance_geometry(
            hill.stance_loads(problem),
            ideal.muscle_names,
            [m.path[m.crossing_index].segment for m in problem.model.muscles],
            ideal.muscle_groups,
        ),
        out,
    )
    from hipocp.plots import plot_hcf

    save(
        plot_hcf([runs["ideal"], runs["hill_rigid"], runs["hill_rigid_dynamics"]]), out / "hcf.png"
    )
    write_summary(summary, out / "summary.json")
    return summary


# --------------------------------------------------------------------------- EMG trial


def foot_plates(model_path, kinematics_path, grf_path, *, threshold_n: float = 20.0) -> dict:
    """Which force plate carries which foot: for every plate (columns ``{p}ground_force_v*``),
    the mean horizontal distance of its centre of pressure during its stance from each
    calcaneus origin. Returns ``{"r": prefix, "l": prefix, "distances_m": ...}``; raises when
    the assignment is ambiguous."""
    from hipocp.opensim.files import read_storage
    from hipocp.opensim.kinematics import body_poses, coordinates_from_storage, read_osim

    osim = read_osim(model_path)
    kin = read_storage(kinematics_path, require_in_degrees=True)
    q = coordinates_from_storage(osim, kin)
    grf = read_storage(grf_path)
    prefixes = sorted(
        {c[: -len("ground_force_vy")] for c in grf.columns if c.endswith("ground_force_vy")}
    )
    if len(prefixes) < 2:
        raise ValueError(f"{grf_path}: expected two plates, found column prefixes {prefixes}")
    distances = {}
    for p in prefixes:
        fy = grf.column(f"{p}ground_force_vy")
        on = (fy > threshold_n) & (grf.time_s >= kin.time_s[0]) & (grf.time_s <= kin.time_s[-1])
        if not on.any():
            raise ValueError(f"{grf_path}: plate {p or '(no prefix)'} is never loaded")
        times = grf.time_s[on][:: max(1, on.sum() // 25)]
        cop = np.column_stack(
            [np.interp(times, grf.time_s, grf.column(f"{p}ground_force_p{a}")) for a in "xz"]
        )
        d = {}
        for side in ("r", "l"):
            heel = []
            for t in times:
                coords = {c: float(np.interp(t, kin.time_s, v)) for c, v in q.items()}
                heel.append(body_poses(osim, coords)[f"calcn_{side}"][1][[0, 2]])
            d[side] = float(np.linalg.norm(cop - np.array(heel), axis=1).mean())
        distances[p] = d
    right = min(prefixes, key=lambda p: distances[p]["r"] - distances[p]["l"])
    left = min(prefixes, key=lambda p: distances[p]["l"] - distances[p]["r"])
    if right == left or not distances[right]["r"] < distances[right]["l"]:
        raise ValueError(f"{grf_path}: cannot tell the plates' feet apart: {distances}")
    return {"r": right, "l": left, "distances_m": distances}


def write_external_loads(path: Path, prefix: str, grf_path: Path, *, body: str = "calcn_r"):
    """An OpenSim ExternalLoads file applying plate ``prefix`` to ``body`` (ground frames)."""
    doc = ET.Element("OpenSimDocument", Version="40000")
    loads = ET.SubElement(doc, "ExternalLoads", name="externalloads")
    objects = ET.SubElement(loads, "objects")
    force = ET.SubElement(objects, "ExternalForce", name=f"{body}_grf")
    for tag, text in (
        ("applied_to_body", body),
        ("force_expressed_in_body", "ground"),
        ("point_expressed_in_body", "ground"),
        ("force_identifier", f"{prefix}ground_force_v"),
        ("point_identifier", f"{prefix}ground_force_p"),
        ("torque_identifier", f"{prefix}ground_torque_"),
        ("data_source_name", grf_path.name),
    ):
        ET.SubElement(force, tag).text = text
    ET.SubElement(loads, "groups")
    ET.SubElement(loads, "datafile").text = str(grf_path.resolve())
    ET.indent(doc)
    ET.ElementTree(doc).write(path, xml_declaration=True, encoding="UTF-8")
    return path


def emg_trial(args) -> dict:
    from hipocp.generic.cartilage import generic_cartilage
    from hipocp.opensim.kinematics import read_osim
    from hipocp.opensim.stance import opensim_stance

    data = args.data_dir
    out = args.out or ROOT / "results" / "hill_emg_walking"
    out.mkdir(parents=True, exist_ok=True)
    progress = not args.no_progress
    model_path, kin_path = data / "ScaledModel.osim", data / "IK_gait.mot"
    grf_path, emg_path = data / "GRF_gait.mot", data / "EMG_gait.mot"
    plates = foot_plates(model_path, kin_path, grf_path)
    xml = write_external_loads(out / "external_loads_right.xml", plates["r"], grf_path)
    muscles, stance, info = opensim_stance(
        model_path,
        kin_path,
        xml,
        grf_path=grf_path,
        n_instants=args.instants,
        equilibrium=args.equilibrium,
    )
    osim = read_osim(model_path)
    names = muscles.muscle_names
    curves = hill.curve_set(args.curves)
    params = hill.osim_parameters(osim, names)
    lengths = hill.osim_musculotendon_lengths(osim, kin_path, stance.time_s, names)
    hs = hill.hill_stance(params, lengths, stance.time_s, curves=curves, tendon=args.tendon)
    problem = Problem(
        model=muscles,
        trial=stance,
        cartilage=generic_cartilage() if args.mode == "coupled" else None,
        mode=args.mode,
        n_instants=args.instants,
        terms=(builtin_term("activation_squared"),),
        name=kin_path.stem,
    )
    if args.equilibrium == "leg":
        problem = problem.with_options(reserve_weight=1e6)

    recording = emg.read_emg(emg_path)
    mapping = HIP_CHANNELS | (LEG_CHANNELS if args.equilibrium == "leg" else {})
    cmap = emg.map_channels(mapping, names, available=recording.channels)
    envelope = emg.process_emg(recording, channels=cmap.channels, lowpass_hz=args.lowpass)
    emg_a = emg.emg_activations(
        envelope, cmap.channels, stance.time_s, curves=curves, delay_s=args.delay
    )

    ideal = solve(problem, progress=progress)
    effort = hill.with_hill(problem, hs)
    weights = [float(w) for w in args.weights.split(",") if w.strip()]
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
    summary = {
        "stance": {
            "start_s": info.start_s,
            "end_s": info.end_s,
            "right_plate_prefix": plates["r"] or "(none)",
            "plate_distances_m": plates["distances_m"],
            "peak_vertical_grf_bw": float(
                max(ld.grf_n[1] for ld in stance.loads) / (muscles.body_mass_kg * 9.81)
            ),
            "equilibrium": args.equilibrium,
            "mode": args.mode,
            "n_instants": args.instants,
        },
        "curves": curves.name,
        "curves_unverified": list(curves.unverified),
        "tendon": args.tendon,
        "hill_state": hill_state(hs),
        "emg": {
            "channels": {c: list(m) for c, m in mapping.items()},
            "band_hz": envelope.band_hz,
            "lowpass_hz": envelope.lowpass_hz,
            "normalised_to": "maximum over the whole recording",
            "delay_s": args.delay,
            "tracking_weights": weights,
        },
        "tracking_error": {"ideal (f / f_max)": emg.tracking_error(cmap, ideal_a, emg_a)}
        | {k: emg.tracking_error(cmap, act[k], emg_a) for k in hill_runs},
        "mean_rms_tracking_error": {
            "ideal (f / f_max)": _mean_rms(emg.tracking_error(cmap, ideal_a, emg_a))
        }
        | {k: _mean_rms(emg.tracking_error(cmap, act[k], emg_a)) for k in hill_runs},
        "hcf": {"hill_vs_ideal": hcf_change(ideal, runs["hill"])}
        | {f"{k}_vs_hill": hcf_change(runs["hill"], runs[k]) for k in hill_runs[1:]},
        "major_muscles_vs_hill": {k: major_muscles(runs["hill"], runs[k]) for k in hill_runs[1:]},
        "instants_with_an_element_at_its_flv_maximum": {
            k: int(hill.at_bound(hs, runs[k].forces_n).any(axis=1).sum()) for k in hill_runs
        },
        "equilibrium": {k: equilibrium(r) for k, r in runs.items()},
        "effort_term_mean": {
            k: float(np.mean([rec.terms["activation_squared"] for rec in r.records]))
            for k, r in runs.items()
        },
    }
    warnings = []
    if summary["stance"]["peak_vertical_grf_bw"] < 1.0:
        warnings.append(
            f"peak vertical GRF {summary['stance']['peak_vertical_grf_bw']:.2f} BW is below body "
            "weight (the data folder's README warns of it): loads may be under-estimated"
        )
    saturated = summary["instants_with_an_element_at_its_flv_maximum"]["hill"]
    if saturated:
        warnings.append(
            f"{saturated} of {args.instants} instants have a Hill-type element at its "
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
    save(plot_tracking(stance.stance_pct, cmap, act, emg_a), out / "emg_tracking.png")
    write_summary(summary, out / "summary.json")
    return summary


def _mean_rms(errors: dict) -> float:
    return float(np.mean([e["rms_error"] for e in errors.values()]))


def plot_tracking(stance_pct, cmap, activations, emg_a):
    import matplotlib.pyplot as plt

    n = len(cmap.channels)
    cols = min(n, 5)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.6 * rows), squeeze=False)
    for c, (channel, elements) in enumerate(zip(cmap.channels, cmap.elements, strict=True)):
        ax = axes.flat[c]
        ax.plot(stance_pct, emg_a[:, c], "k", lw=2, label="EMG")
        for i, key in enumerate(k for k in activations if k.startswith("hill")):
            mean = activations[key][:, list(elements)].mean(axis=1)
            ax.plot(stance_pct, mean, f"C{i}", ls="-" if i == 0 else "--", label=key)
        ax.set_title(channel, fontsize=9)
        ax.set_ylim(-0.02, 1.02)
        ax.set_xlabel("stance (%)")
    for ax in axes.flat[n:]:
        ax.axis("off")
    axes.flat[0].set_ylabel("activation")
    axes.flat[0].legend(fontsize=7)
    fig.tight_layout()
    return fig


def main(argv=None) -> dict:
    args = parse_args(argv)
    if args.default_trial:
        summary = default_trial(args)
    elif args.data_dir is None:
        raise SystemExit("give --data-dir (the EMG walking trial) or --default-trial")
    else:
        summary = emg_trial(args)
    print(json.dumps(summary, indent=2, default=float))
    return summary


if __name__ == "__main__":
    raise SystemExit(cli.run(main))
