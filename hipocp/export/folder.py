"""From a results folder to loads for finite-element models (FEBio, Abaqus, VTK).

:func:`read_results_folder` reads the tables one solve wrote (muscle forces, HCF, head
translation, and when present hip angles and the stance geometry) back into
:class:`~hipocp.results.Results`; :func:`export_loads` writes the hip joint load curves and,
given a bone surface, the muscle forces on it (:mod:`hipocp.export.loads`,
:mod:`hipocp.export.muscles`).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from hipocp.export import loads as fe
from hipocp.folders import output_folder
from hipocp.io import read_table, write_summary
from hipocp.results import Results


def _block(header, values, columns):
    missing = [c for c in columns if c not in header]
    if missing:
        raise ValueError(f"columns {missing} are missing")
    return values[:, [header.index(c) for c in columns]]


def read_results_folder(folder, prefix: str = "") -> tuple[Results, object]:
    """The results of one solve from its tables, and its stance geometry.

    The folder needs ``{prefix}muscle_forces.csv``, ``{prefix}hcf.csv`` and
    ``{prefix}head_translation.csv``. Hip angles come from ``{prefix}hip_angles.csv`` (or
    ``hip_angles.csv``) and the muscle geometry from ``geometry_points.csv`` /
    ``femur_rotation.csv`` when present; otherwise they are rebuilt from the default problem
    at the folder's instants, which must then be the default problem's.
    """
    folder = Path(folder)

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
        groups = tuple(m.muscle for m in problem.model.all_muscles)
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


def check_exportable(folder, prefix: str, res: Results, *, include_failed: bool) -> None:
    """Refuse failed instants (``PREFIXsolver.csv``) unless ``include_failed``, and any
    non-finite force: an FE model never receives ``nan``."""
    folder = Path(folder)
    solver = folder / f"{prefix}solver.csv"
    if solver.exists():
        with solver.open(newline="") as fh:
            rows = list(csv.DictReader(fh))
        failed = [r for r in rows if r.get("solved") != "1"]
        if failed and not include_failed:
            shown = ", ".join(f"{float(r['stance_pct']):.0f} %" for r in failed[:5])
            raise ValueError(
                f"{solver}: {len(failed)} of {len(rows)} instants were not solved ({shown}"
                f"{', ...' if len(failed) > 5 else ''}: {failed[0]['reason']}); export them "
                "anyway with --include-failed"
            )
    for name, values in (("muscle_forces.csv", res.forces_n), ("hcf.csv", res.hcf_pelvis_n)):
        bad = ~np.isfinite(values)
        if bad.any():
            k = int(np.argwhere(bad)[0][0])
            raise ValueError(
                f"{folder / (prefix + name)}: non-finite value at {res.stance_pct[k]:.0f} % of "
                "stance; nothing exported"
            )


def export_loads(
    results_dir,
    out,
    *,
    prefix: str = "",
    frame: str = "pelvis",
    on: str = "femur",
    mesh=None,
    mesh_unit: str = "mm",
    bone: str = "femur",
    loads: str = "distributed",
    elements: list[str] | None = None,
    patch_radius_mm: float = 10.0,
    tolerance_mm: float = 5.0,
    include_failed: bool = False,
) -> dict:
    """Write the FE loads of the solve in ``results_dir`` to ``out``; returns the summary.

    Parameters
    ----------
    results_dir, prefix : the results folder and its tables' prefix (``coupled_``, ...).
    out : output folder: ``hip_loads.feb``, ``abaqus/``, with ``mesh`` also
        ``muscle_loads.feb`` and ``vtk/``, and ``summary.json``.
    frame : frame of the HCF curves, ``"pelvis"`` or ``"femur"``.
    on : body the HCF acts on, ``"femur"`` or ``"pelvis"``.
    mesh, mesh_unit, bone : bone surface (any meshio format), its length unit and its bone
        (and frame, origin at the hip joint centre); ``None`` writes the hip curves only.
    loads : ``"point"`` (nearest nodes) or ``"distributed"`` (tractions over patches).
    elements : muscle elements or muscles to export (default: all that reach the bone).
    patch_radius_mm, tolerance_mm : attachment patch radius and attachment-to-surface limit.
    include_failed : export instants the solver did not solve (``solver.csv``) too; refused
        by default. A non-finite value is always refused: an FE input never holds ``nan``.

    ``out`` is written whole: into a fresh folder beside it, swapped in when complete
    (:func:`hipocp.folders.output_folder`).
    """
    fe.check_frame(frame)  # before any reading: a clear error for a wrong frame
    fe.check_frame(on, "body the force acts on")
    fe.check_frame(bone, "bone")
    res, geometry = read_results_folder(results_dir, prefix)
    check_exportable(results_dir, prefix, res, include_failed=include_failed)
    with output_folder(out) as fresh:  # swapped in for ``out`` once complete
        return _write_loads(
            res, geometry, fresh, Path(out).absolute(), results_dir=results_dir, prefix=prefix,
            frame=frame, on=on, mesh=mesh, mesh_unit=mesh_unit, bone=bone, loads=loads,
            elements=elements, patch_radius_mm=patch_radius_mm, tolerance_mm=tolerance_mm,
        )  # fmt: skip


def _write_loads(
    res, geometry, out: Path, final: Path, *, results_dir, prefix, frame, on, mesh, mesh_unit,
    bone, loads, elements, patch_radius_mm, tolerance_mm,
) -> dict:  # fmt: skip
    curves = fe.hip_load_curves(res, frame=frame, on=on)
    comment = f"hipocp hip loads from {results_dir} ({prefix}), {frame} frame, N and rad"
    written = [fe.write_febio_load_curves(curves, out / "hip_loads.feb", comment=comment)]
    written.append(fe.write_abaqus_amplitudes(curves, out / "abaqus", stem="hip_loads"))
    summary = {
        "results": str(results_dir),
        "prefix": prefix,
        "frame": frame,
        "hcf_on": on,
        "curves": list(curves),
        "n_instants": res.n_instants,
    }
    if mesh is not None:
        surface = fe.read_bone_surface(mesh, unit=mesh_unit)
        if elements:
            chosen = list(elements)
        elif bone == "femur":
            chosen = geometry.on("femur")
        else:
            segs = zip(geometry.names, geometry.leg_segments, strict=True)
            chosen = [n for n, seg in segs if seg != "none"]
        lines = fe.muscle_lines(res, geometry, bone=bone, elements=chosen)
        tol = tolerance_mm * 1e-3
        if loads == "point":
            nodal, patches = fe.point_loads(lines, surface, tolerance_m=tol), []
        else:
            nodal, patches = fe.distributed_loads(
                lines, surface, patch_radius_m=patch_radius_mm * 1e-3, tolerance_m=tol
            )
        written.append(fe.write_febio_nodal_loads(nodal, out / "muscle_loads.feb"))
        written += list(fe.write_abaqus_nodal_loads(nodal, out / "abaqus"))
        written.append(fe.write_vtk_series(nodal, out / "vtk"))
        total = lines.forces_n.sum(axis=1)
        err = np.linalg.norm(nodal.forces_n.sum(axis=1) - total, axis=1)
        summary |= {
            "mesh": str(mesh),
            "bone": bone,
            "loads": loads,
            "elements": list(lines.names),
            "loaded_nodes": int(len(nodal.nodes)),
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
    summary["written"] = [str(final / p.relative_to(out)) for p in written]
    write_summary(summary, out / "summary.json")
    return summary
