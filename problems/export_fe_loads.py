"""From a results folder to loads for finite-element models (FEBio, Abaqus, VTK).

    python problems/export_fe_loads.py --results results/walking_default --prefix coupled_ \\
        --frame femur --out results/fe_loads
    python problems/export_fe_loads.py --results results/hill_emg_walking --prefix hill_ \\
        --mesh femur.stl --mesh-unit mm --loads distributed --out results/fe_loads_emg

Always written: the hip joint load curves (HCF components in the chosen frame, hip angles,
rotation vector) as ``hip_loads.feb`` (FEBio load controllers) and Abaqus amplitudes
(``abaqus/hip_loads_amplitudes.inp`` plus one ``time, value`` file per curve). With
``--mesh``: the muscle forces on that bone surface (in the bone's frame: femur or pelvis,
origin at the hip joint centre), as point loads at the nearest nodes or as tractions over the
attachment patches (``--loads distributed``), written as ``muscle_loads.feb``, Abaqus include
files and a VTK series (``vtk/muscle_loads.pvd``).

The folder needs ``{prefix}muscle_forces.csv``, ``{prefix}hcf.csv`` and
``{prefix}head_translation.csv``. Hip angles come from ``{prefix}hip_angles.csv`` (or
``hip_angles.csv``) and the muscle geometry from ``geometry_points.csv`` /
``femur_rotation.csv`` when present (written by ``problems/hill_emg_walking.py``); otherwise
they are rebuilt from the default problem (generic model, representative stance) at the
folder's instants, which must then be the default problem's.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from hipocp import cli
from hipocp.export import loads as fe
from hipocp.io import read_table, write_summary
from hipocp.results import Results


def parse_args(argv=None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", type=Path, required=True, help="results folder")
    ap.add_argument("--prefix", default="", help="table prefix, e.g. coupled_ or hill_")
    cli.add_out(ap)
    ap.add_argument("--frame", default="pelvis", help="frame of the HCF curves: pelvis, femur")
    ap.add_argument("--on", default="femur", help="body the HCF acts on: femur (default), pelvis")
    ap.add_argument("--mesh", type=Path, help="bone surface mesh (any meshio format)")
    ap.add_argument("--mesh-unit", default="mm", help="length unit of the mesh: mm or m")
    ap.add_argument("--bone", default="femur", help="the mesh's bone and frame: femur, pelvis")
    ap.add_argument("--loads", choices=["point", "distributed"], default="distributed")
    ap.add_argument(
        "--elements",
        help="comma-separated elements or muscles to export (default: all on the bone)",
    )
    ap.add_argument("--patch-radius-mm", type=float, default=10.0, help="attachment patch radius")
    ap.add_argument("--tolerance-mm", type=float, default=5.0, help="attachment-to-surface limit")
    cli.add_debug(ap)
    return ap.parse_args(argv)


def _block(header, values, columns):
    missing = [c for c in columns if c not in header]
    if missing:
        raise ValueError(f"columns {missing} are missing")
    return values[:, [header.index(c) for c in columns]]


def read_results_folder(folder: Path, prefix: str = "") -> tuple[Results, object]:
    """The results of one solve from its tables, and its stance geometry."""

    def table(name):
        path = folder / f"{prefix}{name}"
        if not path.exists():
            raise FileNotFoundError(f"{path} not found (wrong --results or --prefix?)")
        return read_table(path)

    h_f, forces = table("muscle_forces.csv")
    names = tuple(c[: -len("_n")] for c in h_f[2:])
    time_s, stance_pct = forces[:, 0], forces[:, 1]
    h_c, hcf = table("hcf.csv")
    pelvis = _block(h_c, hcf, [f"hcf_pelvis_{a}_n" for a in "xyz"])
    femur = _block(h_c, hcf, [f"hcf_femur_{a}_n" for a in "xyz"])
    bw_ratio = _block(h_c, hcf, ["hcf_pelvis_mag_n", "hcf_pelvis_mag_bw"])
    k = int(np.argmax(bw_ratio[:, 0]))
    body_weight = float(bw_ratio[k, 0] / bw_ratio[k, 1])
    h_u, u = table("head_translation.csv")
    translation = _block(h_u, u, [f"u_{a}_mm" for a in "xyz"]) * 1e-3

    geometry, hip = None, None
    if (folder / "geometry_points.csv").exists():
        geometry = fe.read_stance_geometry(folder)
    for name in (f"{prefix}hip_angles.csv", "hip_angles.csv"):
        if (folder / name).exists():
            h_a, a = read_table(folder / name)
            hip = _block(h_a, a, ["hip_flexion_rad", "hip_adduction_rad", "hip_rotation_rad"])
            break
    groups = names
    if geometry is None or hip is None:
        from hipocp.muscles.hill import stance_loads
        from hipocp.problem import default_problem

        problem = default_problem(n_instants=len(time_s), mode="rigid")
        trial = problem.trial.resampled(len(time_s))
        if tuple(problem.model.muscle_names) != names or not np.allclose(trial.time_s, time_s):
            raise ValueError(
                f"{folder}: no geometry_points.csv / hip_angles.csv and the results are not "
                "the default problem's: cannot rebuild the muscle geometry or hip angles"
            )
        groups = tuple(m.muscle for m in problem.model.muscles)
        if geometry is None:
            geometry = fe.stance_geometry(
                stance_loads(problem), names, fe.leg_segments(problem.model), groups
            )
        if hip is None:
            hip = trial.hip_rad
    else:
        groups = geometry.groups
    if not np.allclose(geometry.time_s, time_s):
        raise ValueError(f"{folder}: the geometry's instants differ from the results'")
    n = len(time_s)
    res = Results(
        problem_name=folder.name,
        mode=prefix.rstrip("_") or "unknown",
        model_name="",
        trial_name="",
        trial_source=str(folder),
        muscle_names=names,
        muscle_groups=tuple(groups),
        time_s=time_s,
        stance_pct=stance_pct,
        body_weight_n=body_weight,
        forces_n=forces[:, 2:],
        hcf_pelvis_n=pelvis,
        hcf_femur_n=femur,
        translation_m=translation,
        hip_angles_rad=np.asarray(hip, float),
        records=(),
        force_residual_n=np.zeros((n, 3)),
        moment_residual_nm=np.zeros((n, 3)),
    )
    return res, geometry


def main(argv=None) -> dict:
    args = parse_args(argv)
    fe.check_frame(args.frame)  # before any reading: a clear error for a wrong frame
    fe.check_frame(args.on, "body the force acts on")
    fe.check_frame(args.bone, "bone")
    res, geometry = read_results_folder(args.results, args.prefix)
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    curves = fe.hip_load_curves(res, frame=args.frame, on=args.on)
    comment = f"hipocp hip loads from {args.results} ({args.prefix}), {args.frame} frame, N and rad"
    written = [fe.write_febio_load_curves(curves, out / "hip_loads.feb", comment=comment)]
    written.append(fe.write_abaqus_amplitudes(curves, out / "abaqus", stem="hip_loads"))
    summary = {
        "results": str(args.results),
        "prefix": args.prefix,
        "frame": args.frame,
        "hcf_on": args.on,
        "curves": list(curves),
        "n_instants": res.n_instants,
    }
    if args.mesh is not None:
        surface = fe.read_bone_surface(args.mesh, unit=args.mesh_unit)
        if args.elements:
            elements = [e.strip() for e in args.elements.split(",") if e.strip()]
        elif args.bone == "femur":
            elements = geometry.on("femur")
        else:
            segs = zip(geometry.names, geometry.leg_segments, strict=True)
            elements = [n for n, seg in segs if seg != "none"]
        lines = fe.muscle_lines(res, geometry, bone=args.bone, elements=elements)
        tol = args.tolerance_mm * 1e-3
        if args.loads == "point":
            loads, patches = fe.point_loads(lines, surface, tolerance_m=tol), []
        else:
            loads, patches = fe.distributed_loads(
                lines, surface, patch_radius_m=args.patch_radius_mm * 1e-3, tolerance_m=tol
            )
        written.append(fe.write_febio_nodal_loads(loads, out / "muscle_loads.feb"))
        written += list(fe.write_abaqus_nodal_loads(loads, out / "abaqus"))
        written.append(fe.write_vtk_series(loads, out / "vtk"))
        total = lines.forces_n.sum(axis=1)
        err = np.linalg.norm(loads.forces_n.sum(axis=1) - total, axis=1)
        summary |= {
            "mesh": str(args.mesh),
            "bone": args.bone,
            "loads": args.loads,
            "elements": list(lines.names),
            "loaded_nodes": int(len(loads.nodes)),
            "max_resultant_error_rel": float(
                (err / np.linalg.norm(total, axis=1).clip(1e-300)).max()
            ),
            "patches": {
                p.group: {
                    "faces": int(len(p.faces)),
                    "max_alignment_deg": float(np.rad2deg(p.alignment_rad.max())),
                }
                for p in patches
            },
        }
    summary["written"] = [str(p) for p in written]
    write_summary(summary, out / "summary.json")
    print(json.dumps({k: v for k, v in summary.items() if k != "patches"}, indent=2))
    return summary


if __name__ == "__main__":
    raise SystemExit(cli.run(main))
