r"""Loads for finite-element models: hip joint load curves and muscle boundary conditions.

**Hip joint loads** (:func:`hip_load_curves`): per instant, the HCF components in the pelvis
or femur frame and the hip rotations, as load curves (time from the first instant, value):
``hcf_{x,y,z}_n`` (N; by default the force of the pelvis on the femur, ``on="pelvis"`` for
the opposite), ``hip_{flexion,adduction,rotation}_rad`` (the joint angles, Z-X-Y order) and
``rotvec_{x,y,z}_rad`` (the rotation vector of the femur relative to the pelvis, the same in
both frames since :math:`R\theta = \theta`). Written as FEBio load controllers
(:func:`write_febio_load_curves`) and as Abaqus amplitudes (:func:`write_abaqus_amplitudes`:
one ``time, value`` text file per curve and an include file of ``*AMPLITUDE, INPUT=``).

**Muscle forces on a bone surface** the user gives: point loads at the nearest nodes or
tractions over attachment patches with polar-mapped fibre directions, computed in
:mod:`hipocp.export.muscles` (re-exported here).

Both are written as FEBio nodal forces, Abaqus concentrated loads (one load curve per loaded
node and component, since magnitude and direction change over stance) and a VTK series
(:func:`write_vtk_series`) with the traction vectors for ParaView. Node numbers in the FE
files are 1-based positions in the mesh's point list; coordinates and tractions are in the
mesh's length unit (N/mm², i.e. MPa, for a mesh in mm).
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import meshio
import numpy as np
from scipy.spatial.transform import Rotation

from hipocp.export.muscles import (  # noqa: F401  (re-exported: the muscle half of the API)
    FRAMES,
    UNITS,
    BoneSurface,
    MuscleLines,
    NodalLoads,
    PatchTractions,
    PolarPatch,
    StanceGeometry,
    check_frame,
    closest_points,
    distributed_loads,
    leg_segments,
    mapped_directions,
    muscle_lines,
    patch_from_faces,
    patch_from_points,
    patch_tractions,
    point_loads,
    read_bone_surface,
    read_stance_geometry,
    stance_geometry,
    write_stance_geometry,
)
from hipocp.folders import atomic_file, atomic_target
from hipocp.results import Results
from hipocp.vocab import rot_zxy


def _atomic_write(path: Path, text: str) -> Path:
    with atomic_file(path) as fh:
        fh.write(text)
    return path


def _num(v: float) -> str:
    value = float(v)
    if value != value or abs(value) == float("inf"):
        raise ValueError(f"refusing to write a non-finite value ({value}) into an FE input file")
    return f"{value:.17g}"


# --------------------------------------------------------------------------- hip load curves


def hip_load_curves(results: Results, *, frame: str = "pelvis", on: str = "femur") -> dict:
    """Hip joint load curves ``name -> (N, 2) [time_s, value]`` (module docstring).

    ``frame``: ``"pelvis"`` or ``"femur"``, the frame of the HCF components. ``on``: the
    body the force acts on, ``"femur"`` (the results' convention) or ``"pelvis"``.
    """
    check_frame(frame)
    check_frame(on, "body the force acts on")
    force = results.hcf_pelvis_n if frame == "pelvis" else results.hcf_femur_n
    force = force if on == "femur" else -force
    t = results.time_s - results.time_s[0]
    curves = {f"hcf_{a}_n": np.column_stack([t, force[:, i]]) for i, a in enumerate("xyz")}
    angles = np.asarray(results.hip_angles_rad, dtype=float)
    if not np.all(np.isfinite(angles)):
        raise ValueError(
            f"results {results.problem_name!r} have no hip angles at every instant; cannot "
            "export hip rotations"
        )
    for i, name in enumerate(("flexion", "adduction", "rotation")):
        curves[f"hip_{name}_rad"] = np.column_stack([t, angles[:, i]])
    rotvec = Rotation.from_matrix(np.array([rot_zxy(*q) for q in angles])).as_rotvec()
    for i, a in enumerate("xyz"):
        curves[f"rotvec_{a}_rad"] = np.column_stack([t, rotvec[:, i]])
    return curves


def _controllers(curves: dict, start_id: int = 1) -> list[str]:
    lines = []
    for i, (name, pts) in enumerate(curves.items(), start=start_id):
        lines += [
            f'    <load_controller id="{i}" name="{name}" type="loadcurve">',
            "      <interpolate>LINEAR</interpolate>",
            "      <extend>CONSTANT</extend>",
            "      <points>",
        ]
        lines += [f"        <pt>{_num(t)},{_num(v)}</pt>" for t, v in pts]
        lines += ["      </points>", "    </load_controller>"]
    return lines


def write_febio_load_curves(curves: dict, path, *, comment: str = "") -> Path:
    """The curves as FEBio 4.0 load controllers (``<LoadData>``, ids in curve order), in a
    ``.feb`` fragment to merge into a model: a prescribed rigid-body force or rotation then
    takes ``lc="id"`` with a scale of 1."""
    lines = ['<?xml version="1.0" encoding="ISO-8859-1"?>', '<febio_spec version="4.0">']
    if comment:
        lines.append(f"  <!-- {comment.replace('--', '-')} -->")
    lines += ["  <LoadData>", *_controllers(curves), "  </LoadData>", "</febio_spec>"]
    return _atomic_write(Path(path), "\n".join(lines) + "\n")


def read_febio_load_curves(path) -> dict:
    """The load controllers of a ``.feb`` file, ``name -> (N, 2)``."""
    root = ET.parse(path).getroot()
    out = {}
    for lc in root.iter("load_controller"):
        pts = [[float(x) for x in p.text.split(",")] for p in lc.iter("pt")]
        out[lc.get("name") or lc.get("id")] = np.array(pts, dtype=float).reshape(-1, 2)
    return out


_ABAQUS_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]{0,79}$")


def _check_abaqus_name(name: str) -> None:
    if not _ABAQUS_NAME.match(name):
        raise ValueError(
            f"{name!r} is not a valid Abaqus name (a letter, then letters, digits or _, up to "
            "80 characters)"
        )


def write_abaqus_amplitudes(curves: dict, out_dir, *, stem: str = "hip_loads") -> Path:
    """One ``time, value`` text file per curve and an include file ``{stem}_amplitudes.inp``
    of ``*AMPLITUDE, NAME=..., DEFINITION=TABULAR, INPUT=file`` lines (model data: include it
    before the first ``*STEP``; a ``*CLOAD, AMPLITUDE=name`` of magnitude 1 then applies it).
    Returns the include file."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    lines = [f"** {stem}: hipocp load curves (time s, value in the curve's unit)"]
    for name, pts in curves.items():
        _check_abaqus_name(name)
        data = out / f"{stem}_{name}.txt"
        _atomic_write(data, "".join(f"{_num(t)}, {_num(v)}\n" for t, v in pts))
        lines.append(f"*AMPLITUDE, NAME={name}, DEFINITION=TABULAR, INPUT={data.name}")
    return _atomic_write(out / f"{stem}_amplitudes.inp", "\n".join(lines) + "\n")


def _keyword_options(line: str) -> dict:
    """``*KEYWORD, A=1, B`` -> ``{"A": "1", "B": ""}`` (keys upper case)."""
    out = {}
    for item in line.split(",")[1:]:
        key, _, value = item.partition("=")
        out[key.strip().upper()] = value.strip()
    return out


def read_abaqus_amplitudes(path) -> dict:
    """``*AMPLITUDE`` definitions of an include file (``INPUT=`` files or inline data lines),
    ``name -> (N, 2)``."""
    path = Path(path)
    values: dict[str, list[float]] = {}
    name = None
    for raw in path.read_text().splitlines():
        line = raw.strip()
        if not line or line.startswith("**"):
            continue
        if line.startswith("*"):
            name = None
            if line.upper().startswith("*AMPLITUDE"):
                opts = _keyword_options(line)
                name = opts["NAME"]
                values[name] = []
                if opts.get("INPUT"):
                    text = (path.parent / opts["INPUT"]).read_text()
                    values[name] = [float(x) for x in re.split(r"[,\s]+", text.strip()) if x]
            continue
        if name is not None:
            values[name] += [float(x) for x in line.split(",") if x.strip()]
    return {k: np.array(v, dtype=float).reshape(-1, 2) for k, v in values.items()}


# --------------------------------------------------------------------------- writers


def _node_curves(loads: NodalLoads) -> dict:
    t = loads.time_s - loads.time_s[0]
    return {
        f"n{node + 1}_{a}": np.column_stack([t, loads.forces_n[:, i, c]])
        for i, node in enumerate(loads.nodes)
        for c, a in enumerate("xyz")
    }


def write_febio_nodal_loads(loads: NodalLoads, path) -> Path:
    """FEBio 4.0 fragment: a one-node ``NodeSet`` per loaded node, three ``nodal_force``
    loads per node (unit vectors along x, y, z, each scaled by its own load controller holding
    that force component in N over stance) and the controllers."""
    curves = _node_curves(loads)
    lines = ['<?xml version="1.0" encoding="ISO-8859-1"?>', '<febio_spec version="4.0">']
    lines.append(f"  <!-- muscle forces from hipocp on {Path(loads.surface.source).name} -->")
    lines.append("  <Mesh>")
    lines += [f'    <NodeSet name="hipocp_n{n + 1}">{n + 1}</NodeSet>' for n in loads.nodes]
    lines += ["  </Mesh>", "  <Loads>"]
    unit = {"x": "1,0,0", "y": "0,1,0", "z": "0,0,1"}
    for lc, name in enumerate(curves, start=1):
        node, axis = name[1:].split("_")
        lines.append(
            f'    <nodal_load name="{name}" type="nodal_force" node_set="hipocp_n{node}">'
            f'<value lc="{lc}">{unit[axis]}</value></nodal_load>'
        )
    lines += ["  </Loads>", "  <LoadData>", *_controllers(curves), "  </LoadData>"]
    lines.append("</febio_spec>")
    return _atomic_write(Path(path), "\n".join(lines) + "\n")


def write_abaqus_nodal_loads(loads: NodalLoads, out_dir, *, stem: str = "muscle_loads"):
    """Abaqus include files: ``{stem}_amplitudes.inp`` (model data, ``*AMPLITUDE`` with inline
    ``time, value`` lines, one per node and component) and ``{stem}_cloads.inp`` (to include in
    the step: ``*CLOAD, AMPLITUDE=...`` of magnitude 1 on node, dof). Returns both paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    curves = _node_curves(loads)
    amp = [f"** {stem}: hipocp muscle forces (N) per node and component over stance"]
    cload = [f"** {stem}: include inside the *STEP; node numbers are 1-based mesh positions"]
    for name, pts in curves.items():
        node, axis = name[1:].split("_")
        amp.append(f"*AMPLITUDE, NAME={name.upper()}, DEFINITION=TABULAR")
        amp += [f"{_num(t)}, {_num(v)}" for t, v in pts]
        cload += [f"*CLOAD, AMPLITUDE={name.upper()}", f"{node}, {'xyz'.index(axis) + 1}, 1."]
    a = _atomic_write(out / f"{stem}_amplitudes.inp", "\n".join(amp) + "\n")
    c = _atomic_write(out / f"{stem}_cloads.inp", "\n".join(cload) + "\n")
    return a, c


def write_vtk_series(loads: NodalLoads, out_dir, *, stem: str = "muscle_loads") -> Path:
    """The bone surface at every instant (``.vtu``, meshio) with point data ``force_n`` (nodal
    forces) and, for distributed loads, cell data ``traction`` (N per squared mesh unit) and
    ``patch`` (muscle index, -1 outside), plus a ``.pvd`` collection ordered by time."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    s = loads.surface
    points = s.points_m / s.scale
    entries = []
    for k, t in enumerate(loads.time_s):
        force = np.zeros((len(points), 3))
        force[loads.nodes] = loads.forces_n[k]
        cell_data = {}
        if loads.tractions_pa is not None:
            cell_data = {
                "traction": [loads.tractions_pa[k] * s.scale**2],
                "patch": [loads.patch_id.astype(np.int32)],
            }
        mesh = meshio.Mesh(
            points, [("triangle", s.faces)], point_data={"force_n": force}, cell_data=cell_data
        )
        name = f"{stem}_{k:04d}.vtu"
        with atomic_target(out / name) as tmp:
            meshio.write(tmp, mesh, file_format="vtu", binary=True)
        entries.append((t - loads.time_s[0], name))
    lines = ['<?xml version="1.0"?>', '<VTKFile type="Collection" version="0.1">', "<Collection>"]
    lines += [f'<DataSet timestep="{t:.9g}" file="{f}"/>' for t, f in entries]
    lines += ["</Collection>", "</VTKFile>"]
    return _atomic_write(out / f"{stem}.pvd", "\n".join(lines) + "\n")
