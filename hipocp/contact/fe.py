r"""Finite-element reference of the cartilage contact, solved by CalculiX (``ccx``).

The slow, trusted route beside the elastic foundation of :mod:`hipocp.contact.foundation`:

* the acetabular cartilage layer (the *cup*) as 10-node tetrahedra (:mod:`hipocp.contact.fe_mesh`),
  linear elastic (E, ν of the reduced model), its bone-side face fixed;
* the femoral side (the *head*) either rigid (every node of its mesh in one ``*RIGID BODY``)
  or an elastic femoral cartilage layer whose bone-side face is the rigid body: the femoral
  bone;
* frictionless surface-to-surface contact (penalty, linear pressure-overclosure) between the
  acetabular articular face (slave: the pressures are reported there) and the femoral
  articular face (master);
* **force control**: the head's rigid-body reference node carries the load (minus the hip
  contact force: the force that pushes the head into the cup, so that the cup pushes back with
  the HCF), its rotation is held (the reduced model translates the head only), and three weak
  springs (:attr:`FEModel.spring_n_per_m`) tie the reference node to the ground so that the
  system is not singular before contact closes. Their force is subtracted: the contact force
  reported is the load less the spring force, checked against the reactions of the fixed
  bone side. The head starts from a guessed translation (:attr:`FEModel.start_translation_m`)
  so that contact is closed from the first increment.

Units inside the input file are mm, N and MPa. Results are read from the ``.frd`` file
(displacements, the cup's nodal stresses and the contact block) and the ``.dat`` file (head
displacement, total reactions).

The reported pressure at the articular nodes is the layer's compressive normal stress there
(:func:`normal_stress`, :attr:`FEModel.pressure`), not CalculiX's ``CPRESS`` (the penalty
times each slave node's own overclosure, which on touching faceted surfaces is not the
traction the contact transmits; kept in ``FEResult.info["contact_field"]``). By default it is
taken at the corner nodes of the 6-node articular faces and is linear between them
(:func:`corner_interpolated`): in a nearly incompressible layer (ν = 0.49) the 10-node
tetrahedra put an element-scale oscillation on the midside nodes' stresses (on a flat
bonded layer under a sphere the midside nodes carry 12-18 % more than the mean of their
edge's corners, and the all-node field integrates to 11-13 % more than the load; at
ν = 0.3 the two agree to 0.4 %; ``docs/fe_reference.md``); the contact area is still told at
every node (in contact, compressive). The all-node field stays in
``FEResult.info["stress_field"]`` with its midside excess. The field is interpolated linearly
over the four sub-triangles of each 6-node articular face (:func:`surface_integrals`): load,
resultant and centre of pressure integrate it; the contact area is the tributary area of the
loaded nodes in contact; mean pressure is load over area and peak pressure the largest nodal
pressure. ``info["pressure_resultant_err_pct"]`` compares the resultant with the force
carried (the quality gate of ``docs/fe_reference.md``).
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from hipocp.contact.fe_fields import (  # noqa: F401  (part of this module's interface)
    corner_interpolated,
    midside_excess,
    normal_stress,
    split_quadratic,
    surface_integrals,
)
from hipocp.contact.fe_mesh import _TET_FACES, TetMesh

CCX = "ccx"
MM = 1e3
#: The pressure fields an FE result can report (:attr:`FEModel.pressure`).
PRESSURE_FIELDS = ("corner_stress", "stress", "contact")


def ccx_available() -> str | None:
    """Path of the CalculiX executable, or ``None``."""
    return shutil.which(CCX)


@dataclass(frozen=True)
class FEModel:
    """Two bodies in contact, in metres and the pelvis frame.

    Parameters
    ----------
    cup, head : TetMesh
        The acetabular layer and the femoral side (layer or rigid indenter).
    centre_m : 3 floats
        Head centre: the boundary faces are sorted against it into articular (facing it on
        the cup, facing away on the head), bone side (the opposite) and rim (normals within
        ``rim_cos`` of tangential).
    modulus_pa, poisson : float
        Linear-elastic cartilage (both layers).
    head_rigid : bool
        Whole head rigid (True) or elastic with its bone side rigid (False).
    penalty_pa_per_m : float, optional
        Slope of the contact penalty; default 100 x the aggregate modulus over the combined
        thickness of the layers (:attr:`penalty_thickness_m`), so that the penalty adds about
        1 % compliance to the foundation's.
    start_translation_m : 3 floats
        Initial head translation (the head mesh is moved by it before the solve).
    spring_n_per_m : float
        Stiffness of each of the three stabilising springs on the head.
    spherical : bool
        The layers are spherical about ``centre_m`` (the generic pair): midside nodes of
        edges on a sphere are put on it, so that the faces are curved, not faceted.
    radial : bool
        Put every midside node at the mean distance of its edge's ends from ``centre_m``
        (segmented layers: their facets' chord sag, tens of µm, is of the order of the gap
        between two touching surfaces and would otherwise make them interpenetrate).
    adjust_m : float, optional
        CalculiX's ``ADJUST`` of the contact pair: acetabular nodes closer to the head face
        than this (penetrating ones for 0) are moved onto it, strain-free, before the load.
        For segmented surfaces that touch at zero translation, where the two triangulations
        interpenetrate by their chord sag; the start translation should then be zero.
    pressure : str
        The reported pressure field at the articular nodes: ``"corner_stress"`` (default)
        the compressive normal stress of the layer (CalculiX's nodal stresses, the traction
        the cartilage carries) at the corner nodes of the articular faces, linear between
        them (:func:`corner_interpolated`); ``"stress"`` the same at every node, midside
        nodes included (their element-scale oscillation in a nearly incompressible layer
        inflates the peak and the load); ``"contact"`` CalculiX's contact pressure
        ``CPRESS`` (the penalty times each slave node's own overclosure; see
        ``docs/fe_reference.md`` for why it misreports the load on segmented surfaces).
    """

    cup: TetMesh
    head: TetMesh
    centre_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    modulus_pa: float = 12.0e6
    poisson: float = 0.49
    head_rigid: bool = False
    penalty_thickness_m: float = 0.004
    penalty_pa_per_m: float | None = None
    start_translation_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    spring_n_per_m: float = 100.0
    rim_cos: float = 0.5
    spherical: bool = False
    radial: bool = False
    adjust_m: float | None = None
    pressure: str = "corner_stress"
    name: str = "fe"

    def __post_init__(self):
        if self.pressure not in PRESSURE_FIELDS:
            raise ValueError(
                f"{self.name}: pressure must be one of {PRESSURE_FIELDS}, got {self.pressure!r}"
            )
        if not (self.modulus_pa > 0 and 0 <= self.poisson < 0.5):
            raise ValueError(
                f"{self.name}: need E > 0 and 0 <= nu < 0.5, got {self.modulus_pa}, {self.poisson}"
            )

    @property
    def aggregate_modulus_pa(self) -> float:
        nu = self.poisson
        return self.modulus_pa * (1 - nu) / ((1 + nu) * (1 - 2 * nu))

    @property
    def penalty(self) -> float:
        if self.penalty_pa_per_m is not None:
            return self.penalty_pa_per_m
        return 100.0 * self.aggregate_modulus_pa / self.penalty_thickness_m


@dataclass(frozen=True)
class FEResult:
    """Contact of one FE solve (SI units); pressures at the cup's articular nodes."""

    load_n: np.ndarray
    force_on_head_n: np.ndarray
    reaction_n: np.ndarray
    translation_m: np.ndarray
    surface_points_m: np.ndarray
    surface_faces: np.ndarray
    node_pressure_pa: np.ndarray
    peak_pressure_pa: float
    mean_pressure_pa: float
    contact_area_m2: float
    pressure_centre_m: np.ndarray
    n_tets: int
    n_nodes: int
    wall_time_s: float
    info: dict = field(default_factory=dict)


# --------------------------------------------------------------------------- sorting faces


def sort_boundary(mesh: TetMesh, centre, *, articular: str, rim_cos: float = 0.5):
    """Boundary faces of ``mesh`` as (tet, local face) arrays for the articular sheet and the
    bone-side sheet. ``articular`` is ``"inner"`` (faces whose outward normal points to the
    centre: the acetabular layer) or ``"outer"`` (the femoral layer)."""
    tet, local = mesh.boundary
    tri = mesh.boundary_triangles()
    a, b, c = (mesh.points_m[tri[:, k]] for k in range(3))
    n = np.cross(b - a, c - a)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    radial = (a + b + c) / 3.0 - np.asarray(centre, dtype=float)
    radial /= np.linalg.norm(radial, axis=1, keepdims=True)
    cos = np.einsum("ij,ij->i", n, radial)
    inner, outer = cos < -rim_cos, cos > rim_cos
    art, bone = (inner, outer) if articular == "inner" else (outer, inner)
    return (tet[art], local[art]), (tet[bone], local[bone])


def _quadratic(mesh: TetMesh, centre=None, radial: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Points and C3D10 connectivity of a linear tet mesh. Edges are straight, except, with
    ``centre``, those whose two ends are equally far from it (to 1e-9 relative): their
    midside node goes onto that sphere (the generic layers are spherical); with ``radial`` as
    well, every edge's midside node goes to the mean distance of its ends, along the
    direction of its midpoint (faces curved as a locally spherical surface about the centre,
    for segmented layers)."""
    pairs = np.array([[0, 1], [1, 2], [2, 0], [0, 3], [1, 3], [2, 3]])
    edges = mesh.tets[:, pairs].reshape(-1, 2)
    key = np.sort(edges, axis=1)
    unique, inverse = np.unique(key, axis=0, return_inverse=True)
    mid = 0.5 * (mesh.points_m[unique[:, 0]] + mesh.points_m[unique[:, 1]])
    if centre is not None:
        c = np.asarray(centre, dtype=float)
        ra = np.linalg.norm(mesh.points_m[unique[:, 0]] - c, axis=1)
        rb = np.linalg.norm(mesh.points_m[unique[:, 1]] - c, axis=1)
        on = np.ones(len(ra), dtype=bool) if radial else np.abs(ra - rb) <= 1e-9 * ra
        rel = mid[on] - c
        mid[on] = c + rel * (0.5 * (ra[on] + rb[on]) / np.linalg.norm(rel, axis=1))[:, None]
    points = np.concatenate([mesh.points_m, mid])
    conn = np.hstack([mesh.tets, len(mesh.points_m) + inverse.reshape(-1, 6)])
    return points, conn


# ccx numbering of the 6 nodes of each C3D10 face (S1..S4), in the order of _TET_FACES
_FACE_NODES = np.array(
    [[0, 1, 2, 4, 5, 6], [0, 3, 1, 7, 8, 4], [1, 3, 2, 8, 9, 5], [2, 3, 0, 9, 7, 6]]
)
assert _TET_FACES.shape == (4, 3)


# --------------------------------------------------------------------------- input file


def _lines(rows, fmt) -> str:
    return "\n".join(fmt % tuple(r) for r in rows)


def write_input(model: FEModel, load_n, path: Path) -> dict:
    """Write the CalculiX input deck; return the node numbering used to read the results."""
    centre = np.asarray(model.centre_m, dtype=float)
    shift = np.asarray(model.start_translation_m, dtype=float)
    curve = centre if (model.spherical or model.radial) else None
    cup_pts, cup_conn = _quadratic(model.cup, curve, model.radial)
    head_pts, head_conn = _quadratic(model.head, curve, model.radial)
    head_pts = head_pts + shift
    n_cup = len(cup_pts)
    pts = np.concatenate([cup_pts, head_pts]) * MM
    node_id = np.arange(1, len(pts) + 1)
    ref, rot = len(pts) + 1, len(pts) + 2
    ground = [len(pts) + 3 + k for k in range(3)]
    c_mm = (centre + shift) * MM
    e_cup = np.arange(1, len(cup_conn) + 1)
    e_head = len(cup_conn) + np.arange(1, len(head_conn) + 1)
    cup_art, cup_bone = sort_boundary(model.cup, centre, articular="inner", rim_cos=model.rim_cos)
    head_art, head_bone = sort_boundary(
        model.head, centre, articular="outer", rim_cos=model.rim_cos
    )
    if len(cup_art[0]) == 0 or len(cup_bone[0]) == 0 or len(head_art[0]) == 0:
        raise ValueError(
            f"{model.name}: no articular or bone-side faces found about the head centre "
            f"{centre.tolist()} m; do the layers surround it?"
        )
    cup_fixed = np.unique(cup_conn[cup_bone[0][:, None], _FACE_NODES[cup_bone[1]]])
    if model.head_rigid:
        head_rigid = np.arange(len(head_pts))
    else:
        head_rigid = np.unique(head_conn[head_bone[0][:, None], _FACE_NODES[head_bone[1]]])
    load = np.asarray(load_n, dtype=float)
    k_spring = model.spring_n_per_m / MM
    ground_pts = c_mm + 10.0 * np.eye(3)
    e_spring = e_head[-1] + 1 + np.arange(3)
    deck = [
        "*HEADING",
        f"hipocp finite-element contact reference: {model.name}",
        "*NODE, NSET=NALL",
        _lines(np.column_stack([node_id, pts]), "%d, %.9g, %.9g, %.9g"),
        "*NODE, NSET=NREF",
        f"{ref}, {c_mm[0]:.9g}, {c_mm[1]:.9g}, {c_mm[2]:.9g}",
        "*NODE, NSET=NROT",
        f"{rot}, {c_mm[0]:.9g}, {c_mm[1]:.9g}, {c_mm[2]:.9g}",
        "*NODE, NSET=NGROUND",
        _lines([(g, *p) for g, p in zip(ground, ground_pts, strict=True)], "%d, %.9g, %.9g, %.9g"),
        "*ELEMENT, TYPE=C3D10, ELSET=CUP",
        _lines(np.column_stack([e_cup, cup_conn + 1]), "%d" + ", %d" * 10),
        "*ELEMENT, TYPE=C3D10, ELSET=HEAD",
        _lines(np.column_stack([e_head, head_conn + 1 + n_cup]), "%d" + ", %d" * 10),
        "*ELEMENT, TYPE=SPRINGA, ELSET=SPRINGS",
        _lines([(e, ref, g) for e, g in zip(e_spring, ground, strict=True)], "%d, %d, %d"),
        "*SPRING, ELSET=SPRINGS",
        "",
        f"{k_spring:.9g}",
        "*NSET, NSET=CUPBONE",
        _lines((cup_fixed + 1).reshape(-1, 1), "%d"),
        "*NSET, NSET=HEADRIGID",
        _lines((head_rigid + 1 + n_cup).reshape(-1, 1), "%d"),
        "*SURFACE, NAME=CUPART, TYPE=ELEMENT",
        _lines([(e_cup[t], k + 1) for t, k in zip(*cup_art, strict=True)], "%d, S%d"),
        "*SURFACE, NAME=HEADART, TYPE=ELEMENT",
        _lines([(e_head[t], k + 1) for t, k in zip(*head_art, strict=True)], "%d, S%d"),
        "*MATERIAL, NAME=CARTILAGE",
        "*ELASTIC",
        f"{model.modulus_pa / 1e6:.9g}, {model.poisson:.9g}",
        "*SOLID SECTION, ELSET=CUP, MATERIAL=CARTILAGE",
        "*SOLID SECTION, ELSET=HEAD, MATERIAL=CARTILAGE",
        f"*RIGID BODY, NSET=HEADRIGID, REF NODE={ref}, ROT NODE={rot}",
        "*SURFACE INTERACTION, NAME=FRICTIONLESS",
        "*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=LINEAR",
        f"{model.penalty / 1e6 / MM:.9g}",
        "*CONTACT PAIR, INTERACTION=FRICTIONLESS, TYPE=SURFACE TO SURFACE"
        + ("" if model.adjust_m is None else f", ADJUST={model.adjust_m * MM:.9g}"),
        "CUPART, HEADART",
        "*BOUNDARY",
        "CUPBONE, 1, 3",
        "NROT, 1, 3",
        "NGROUND, 1, 3",
        "*STEP, INC=200",
        "*STATIC",
        "1.0, 1.0, 1e-4, 1.0",
        "*CLOAD",
        _lines([(ref, k + 1, -load[k]) for k in range(3)], "%d, %d, %.9g"),
        "*NODE FILE, NSET=NALL",
        "U",
        "*EL FILE, ELSET=CUP",
        "S",
        "*NODE PRINT, NSET=NREF",
        "U",
        "*NODE PRINT, NSET=CUPBONE, TOTALS=ONLY",
        "RF",
        "*CONTACT FILE",
        "CSTR",
        "*END STEP",
        "",
    ]
    path.write_text("\n".join(deck))
    return {
        "n_cup_nodes": n_cup,
        "ref": ref,
        "cup_points_mm": cup_pts * MM,
        "cup_art_faces": cup_conn[cup_art[0][:, None], _FACE_NODES[cup_art[1]]],
        "n_tets": len(cup_conn) + len(head_conn),
        "n_nodes": len(pts),
    }


# --------------------------------------------------------------------------- results


def read_frd_block(path: Path, name: str) -> dict[int, np.ndarray]:
    """Nodal values of the last result block ``name`` (``DISP``, ``CONTACT``, ...) of an ASCII
    ``.frd`` file: node number to its components."""
    values: dict[int, np.ndarray] = {}
    current = None
    with open(path) as fh:
        for line in fh:
            if line.startswith(" -4"):
                current = {} if line.split()[1] == name else None
                if current is not None:
                    values = current
            elif current is not None and line.startswith(" -1"):
                node = int(line[3:13])
                rest = line[13:].rstrip("\n")
                current[node] = np.array(
                    [float(rest[i : i + 12]) for i in range(0, len(rest) - 11, 12)]
                )
            elif current is not None and line.startswith(" -3"):
                current = None
    return values


def read_dat_last(dat: Path, heading: str) -> np.ndarray | None:
    """The three values after the last block of a ``.dat`` file whose title starts with
    ``heading`` (``"total force"``, ``"displacements"``); a leading node number is dropped."""
    found = None
    lines = dat.read_text().splitlines() if dat.is_file() else []
    for i, line in enumerate(lines):
        if line.strip().startswith(heading):
            for row in lines[i + 1 : i + 4]:
                parts = row.split()
                if len(parts) in (3, 4):
                    found = np.array([float(v) for v in parts[-3:]])
                    break
    return found


def loaded_area_m2(result: FEResult, threshold_pa: float = 0.0) -> float:
    """Tributary area (m²) of the articular nodes whose pressure exceeds ``threshold_pa``."""
    x = result.surface_points_m[result.surface_faces]
    a = 0.5 * np.linalg.norm(np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0]), axis=1)
    tributary = np.bincount(
        result.surface_faces.ravel(),
        weights=np.repeat(a / 3.0, 3),
        minlength=len(result.node_pressure_pa),
    )
    return float(tributary[result.node_pressure_pa > threshold_pa].sum())


def read_finished(model: FEModel, workdir) -> FEResult:
    """The result of a finished run in ``workdir`` of ``model`` (its meshes; the load is read
    back from the deck), e.g. to evaluate another reduced model against it without solving
    again. Raises ``FileNotFoundError`` when the folder holds no finished run."""
    work = Path(workdir)
    job, log = work / "contact", work / "ccx.log"
    if not (log.is_file() and "Job finished" in log.read_text()):
        raise FileNotFoundError(f"{work}: no finished CalculiX run")
    lines = job.with_suffix(".inp").read_text().split("*CLOAD\n", 1)[1].splitlines()[:3]
    load = -np.array([float(line.split(",")[2]) for line in lines])
    with tempfile.TemporaryDirectory(prefix="hipocp_fe_read_") as tmp:
        numbering = write_input(model, load, Path(tmp) / "contact.inp")
    # the start translation: the deck's first head node against the mesh's
    first_head = numbering["n_cup_nodes"] + 1
    text = job.with_suffix(".inp").read_text()
    line = next(
        row
        for row in text.split("*NODE, NSET=NALL\n", 1)[1].splitlines()
        if int(row.split(",")[0]) == first_head
    )
    start = np.array([float(v) for v in line.split(",")[1:4]]) / MM - model.head.points_m[0]
    model = replace(model, start_translation_m=tuple(float(v) for v in start))
    return _collect(model, load, job, numbering, float("nan"))


def run_key(model: FEModel, load_n) -> str:
    """Digest of what an FE solution depends on: the input deck written with the head at
    its zero translation (the start translation only changes the path of the iterations)."""
    import hashlib

    with tempfile.TemporaryDirectory(prefix="hipocp_fe_key_") as tmp:
        path = Path(tmp) / "key.inp"
        write_input(replace(model, start_translation_m=(0.0, 0.0, 0.0)), load_n, path)
        return hashlib.sha256(path.read_bytes()).hexdigest()


def solve_fe(
    model: FEModel,
    load_n,
    *,
    workdir: str | Path | None = None,
    timeout_s: float = 3600.0,
    keep: bool = False,
    reuse: bool = False,
) -> FEResult:
    """Solve the contact under the hip contact force ``load_n`` (N, force of the cup on the
    head, pelvis frame) with CalculiX.

    Parameters
    ----------
    model : FEModel
    load_n : 3 floats
        Target contact force on the head.
    workdir : path, optional
        Folder for the input and result files (default: a temporary folder, removed unless
        ``keep``).
    timeout_s : float
        Wall-time limit of the ``ccx`` run.
    reuse : bool
        With ``workdir``: when it already holds a finished run of the same problem (same
        :func:`run_key`: meshes, material, contact, load; the start may differ), read its
        results instead of solving again.

    Raises
    ------
    RuntimeError
        Without ``ccx``, or when it fails or does not converge (its last output lines quoted).
    """
    exe = ccx_available()
    if exe is None:
        raise RuntimeError(
            "CalculiX (ccx) not found on PATH: install it (Debian: apt-get install calculix-ccx)"
        )
    load = np.asarray(load_n, dtype=float).reshape(3)
    tmp = None
    if workdir is None:
        tmp = tempfile.TemporaryDirectory(prefix="hipocp_fe_")
        work = Path(tmp.name)
    else:
        work = Path(workdir)
        work.mkdir(parents=True, exist_ok=True)
    try:
        job = work / "contact"
        inp = job.with_suffix(".inp")
        key = run_key(model, load)
        numbering = write_input(model, load, inp)
        done, key_file = work / "ccx.log", work / "key.txt"
        if (
            reuse
            and key_file.is_file()
            and key_file.read_text() == key
            and done.is_file()
            and "Job finished" in done.read_text()
            and job.with_suffix(".frd").is_file()
        ):
            return _collect(model, load, job, numbering, float("nan"))
        key_file.unlink(missing_ok=True)
        t0 = time.perf_counter()
        run = subprocess.run(
            [exe, "-i", job.name],
            cwd=work,
            capture_output=True,
            text=True,
            timeout=timeout_s,
            env={"OMP_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"},
        )
        elapsed = time.perf_counter() - t0
        log = run.stdout + run.stderr
        (work / "ccx.log").write_text(log)
        if run.returncode != 0 or "*ERROR" in log or "Job finished" not in log:
            tail = " | ".join(line.strip() for line in log.splitlines()[-6:] if line.strip())
            raise RuntimeError(f"{model.name}: ccx failed (exit {run.returncode}): {tail}")
        result = _collect(model, load, job, numbering, elapsed)
        key_file.write_text(key)
        return result
    finally:
        if tmp is not None and not keep:
            tmp.cleanup()


def _collect(model: FEModel, load, job: Path, numbering: dict, elapsed: float) -> FEResult:
    frd = job.with_suffix(".frd")
    disp = read_frd_block(frd, "DISP")
    contact = read_frd_block(frd, "CONTACT")
    dat = job.with_suffix(".dat")
    u_ref = read_dat_last(dat, "displacements")
    if u_ref is None or not contact:
        raise RuntimeError(f"{model.name}: no head displacement or contact block in {frd}")
    u_ref = u_ref / MM
    translation = np.asarray(model.start_translation_m, dtype=float) + u_ref
    spring = model.spring_n_per_m * u_ref  # springs pull the head back by k u
    force = load + spring  # contact on head = HCF + k u (load on head: -HCF - k u)
    reaction = read_dat_last(dat, "total force")  # support on cup = cup on head
    n_cup = numbering["n_cup_nodes"]
    pts = numbering["cup_points_mm"] / MM + np.zeros((n_cup, 3))
    cup_disp = np.zeros((n_cup, 3))
    for node, val in disp.items():
        if node <= n_cup:
            cup_disp[node - 1] = val[:3] / MM
    tris = split_quadratic(numbering["cup_art_faces"])  # normals into the cup
    used = np.unique(tris)
    remap = np.full(n_cup, -1)
    remap[used] = np.arange(len(used))
    sub, faces = pts[used], remap[tris]
    p_contact = np.zeros(len(used))
    for node, val in contact.items():
        if node <= n_cup and remap[node - 1] >= 0 and len(val) >= 4:
            p_contact[remap[node - 1]] = max(val[3], 0.0) * 1e6
    fields = {"contact": p_contact}
    closed = p_contact > 0  # CalculiX: the node is in contact (overclosure > 0)
    stress = read_frd_block(frd, "STRESS")
    faces6 = remap[numbering["cup_art_faces"]]
    if stress:
        fields["stress"] = np.maximum(normal_stress(sub, faces, used + 1, stress), 0.0)
        # no traction where CalculiX has the node open (the linear ramp from a loaded
        # corner would otherwise run past the contact edge)
        fields["corner_stress"] = np.where(
            closed, corner_interpolated(faces6, fields["stress"]), 0.0
        )
    if model.pressure not in fields:
        raise RuntimeError(f"{model.name}: no {model.pressure!r} field in {frd}")
    p = fields[model.pressure]
    integrals = {
        name: surface_integrals(sub, faces, f, loaded=closed) for name, f in fields.items()
    }
    integ = dict(integrals[model.pressure])
    if model.pressure == "corner_stress":
        # where the layer is in contact is told at every node (closed, compressive normal
        # stress): the corner field's linear ramps would move the edge by half an element
        integ["area"] = integrals["stress"]["area"]
        integ["mean"] = integ["load"] / integ["area"] if integ["area"] > 0 else 0.0
    info = {
        "spring_force_n": spring.tolist(),
        "penalty_pa_per_m": model.penalty,
        "pressure_field": model.pressure,
        "contact_load_from_pressure_n": integ["load"],
        "pressure_resultant_n": (-integ["resultant"]).tolist(),
        "pressure_resultant_err_pct": float(
            100 * np.linalg.norm(-integ["resultant"] - force) / np.linalg.norm(force)
        ),
        "max_cup_displacement_mm": float(np.abs(cup_disp).max() * MM),
    }
    if "stress" in fields:
        info["stress_midside_excess"] = midside_excess(faces6, fields["stress"])
    for name, other in integrals.items():
        info[f"{name}_field"] = {
            "peak_pressure_mpa": other["peak"] / 1e6,
            "contact_area_mm2": other["area"] * 1e6,
            "load_from_pressure_n": other["load"],
            "resultant_err_pct": float(
                100 * np.linalg.norm(-other["resultant"] - force) / np.linalg.norm(force)
            ),
        }
    return FEResult(
        load_n=load,
        force_on_head_n=force,
        reaction_n=reaction,
        translation_m=translation,
        surface_points_m=sub,
        surface_faces=faces,
        node_pressure_pa=p,
        peak_pressure_pa=integ["peak"],
        mean_pressure_pa=integ["mean"],
        contact_area_m2=integ["area"],
        pressure_centre_m=integ["centre"],
        n_tets=numbering["n_tets"],
        n_nodes=numbering["n_nodes"],
        wall_time_s=elapsed,
        info=info,
    )
