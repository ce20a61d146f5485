r"""Import the TLEM 2.0 hip muscles into a hipocp :class:`~hipocp.model.Model`.

TLEM 2.0 (Carbone et al. 2015, "TLEM 2.0 - A comprehensive musculoskeletal geometry dataset for
subject-specific modeling of lower extremity", J Biomech 48:734-741) is the right leg of one
cadaver: muscle attachment and via points, wrapping cylinders, joint centres and axes, segment
inertia and muscle architecture, published as tables. :func:`tlem2_model` reads those tables
(CSV files in a folder, read at run time) and keeps the hip-crossing part of the leg: the 33
muscle parts with 100 line elements that have path points both on the pelvis and on the leg.

Tables read
-----------
``table1_muscle_list.csv`` (muscle parts, element counts, line type: ``WS`` = wrapping),
``tableA3_muscle_lines_of_action.csv`` (origin, via and insertion points per element, segment
and X Y Z in metres in the segment's own frame), ``tableA5_wrapping_surfaces.csv`` (cylinders),
``tableA6_joint_centres_axes.csv`` (joint centres and axes, per segment),
``tableA7_muscle_architecture.csv`` (PCSA, cm^2), ``tableA1_inertial_parameters.csv`` (segment
masses and centres of mass) and ``tableA2_bony_landmarks.csv`` (foot contact points).

TLEM's segment frames
---------------------
Read from the landmarks (table A2) and the joint table (A6):

* Pelvis: origin at the right hip joint centre (A6: hip centre ``(0, 0, 0)`` in the pelvis),
  X anterior (ASIS ahead of PSIS), Y superior, Z to the right (right ASIS at larger Z than the
  left one; both ASIS, and both PSIS, share X and Y, so the frame is the ISB pelvis frame).
* Femur: origin midway between the epicondyles (they sit at ``(0, +-e_y, +-e_z)``), Y towards
  the hip joint centre (which is on the Y axis, at ``(0, 0.359, 0)``), the epicondyles in the
  Y-Z plane, Z lateral: the ISB femur frame built from the epicondyles.
* Tibia: origin midway between the malleoli, Y towards the midpoint of the tibial condyles
  (both at X = 0), Z lateral. Foot: origin at the subtalar joint centre, X towards the toes,
  Y up (the contact landmarks below), Z lateral (fifth metatarsal at larger Z than the first).
  Patella and talus: their own origins, axes parallel to the others (next item).
* In TLEM's reference pose all segment frames are parallel: each joint axis of table A6 has the
  same components in both segments it joins. A point ``P`` of segment ``k`` is therefore at
  ``O_k + P`` in a common neutral frame (the pelvis frame shifted to the hip centre), with the
  segment origins chained through the joint centres given in both segments:
  ``O_femur = -hip_femur`` (hip centre in the pelvis at the origin),
  ``O_tibia = O_femur + knee_femur - knee_tibia``,
  ``O_patella = O_femur + patella_femur - patella_patella``,
  ``O_talus = O_tibia + talocrural_tibia - talocrural_talus``,
  ``O_foot = O_talus + subtalar_talus - subtalar_foot``.

Mapping to hipocp's frames
--------------------------
Frames of :mod:`hipocp.model` (ISB: X anterior, Y superior, Z right) placed at TLEM's neutral
pose; a point at ``w`` in the neutral frame has the coordinates ``R^T (w - o)`` in a hipocp
frame of origin ``o`` and axes the columns of ``R``:

* pelvis: TLEM's pelvis frame with the origin at the hip centre (``R = I``);
* femur: origin at the femoral-head (hip joint) centre; Y from the knee joint centre of A6 to
  the hip centre; Z the TLEM femur Z made perpendicular to Y (Gram-Schmidt); X = Y x Z. TLEM's
  knee centre is about 2 mm behind and 7 mm above the epicondyle midpoint, so this turns the
  TLEM femur by about 0.35 deg about Z; at hipocp's neutral pose the femur frame coincides with
  the pelvis frame, i.e. the knee-to-hip line is vertical in the pelvis;
* tibia: origin at the knee joint centre (A6, tibia side); Y from the talocrural (ankle) centre
  to the knee centre; Z from TLEM's tibia Z as for the femur (a turn of about 2.3 deg about Z and
  0.25 deg about X);
* foot: origin at the talocrural centre; axes those of the hipocp tibia frame, so that the
  foot keeps TLEM's neutral orientation relative to the shank at zero dorsiflexion.

``femur_length_m`` and ``tibia_length_m`` are the hip-knee and knee-ankle centre distances.

Approximations
--------------
* Knee and ankle flex about the hipocp Z axis (as everywhere in hipocp); TLEM's knee axis is
  tilted about 4 deg from it and its ankle axis much more; neither matters for the hip
  equilibrium except through the small shift of the leg's centre of mass and of the few
  attachments below the knee.
* The patella is fixed to the tibia (a rigid patellar tendon): the rectus femoris insertions,
  given in the patella frame, are expressed in the tibia frame at TLEM's neutral pose. Rotating
  with the shank about the knee centre, they stay in front of the knee like the real patella.
  The patella's mass joins the tibia, the talus's joins the foot.
* The psoas major origins lie on the lumbar spine (``Spine*``) without coordinates in table A3;
  their paths start at the pelvic via point over the pelvic brim, which is the last pelvis point
  and so the start of the hip-crossing segment anyway.
* Wrapping: each element of a ``WS`` part carries the cylinder it wraps on (gluteus maximus:
  the pelvis cylinder; iliacus and psoas: the femoral "iliopsoas" cylinder around the femoral
  head; rectus femoris: the femoral "quadriceps" cylinder at the knee), taken infinitely long,
  with the shortest wrapping direction (TLEM's AnyBody implementation uses finite cylinders and
  prescribed directions). Only the hip-crossing segment wraps
  (:func:`hipocp.wrapping.wrap_segment`). For the psoas major the two ways round the femoral
  cylinder become equally long at about 11 deg of hip extension (its pelvic via point lies
  just outside the cylinder); beyond that the shortest path passes behind the neck, which
  the psoas elements prevent with an imposed winding ``direction`` of -1 on their cylinder.
* The donor: 45 kg, leg length 0.813 m (as reported by Carbone et al. 2015); the height used for
  scaling is the leg length over Winter's (2009, Fig. 4.1) fraction 0.530 of height, about
  1.53 m. Segment masses of table A1 are the donor's and scale with the body mass.
* The specific tension is hipocp's default, 1 MPa; TLEM's fibre lengths, tendon slack lengths
  and pennation (table A7) are not used.
"""

from __future__ import annotations

import csv
import re
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from hipocp.model import Model, MuscleElement, PathPoint, Segment, WrapCylinder
from hipocp.tlem.ligaments import LIGAMENT_FILES, tlem2_ligaments

TABLE_FILES = {
    "muscles": "table1_muscle_list.csv",
    "inertia": "tableA1_inertial_parameters.csv",
    "landmarks": "tableA2_bony_landmarks.csv",
    "lines": "tableA3_muscle_lines_of_action.csv",
    "wrapping": "tableA5_wrapping_surfaces.csv",
    "joints": "tableA6_joint_centres_axes.csv",
    "architecture": "tableA7_muscle_architecture.csv",
    **LIGAMENT_FILES,
}

DONOR_MASS_KG = 45.0
DONOR_LEG_LENGTH_M = 0.813
LEG_LENGTH_PER_HEIGHT = 0.530  # Winter 2009, Fig. 4.1: greater trochanter height / height
DONOR_HEIGHT_M = DONOR_LEG_LENGTH_M / LEG_LENGTH_PER_HEIGHT

# TLEM segment -> hipocp segment; points of the spine have no coordinates (dropped)
SEGMENT_OF = {
    "Pelvis": "pelvis",
    "Femur": "femur",
    "Patella": "tibia",
    "Tibia": "tibia",
    "Talus": "foot",
    "Foot": "foot",
}
TRUNK_SEGMENTS = ("Spine",)

# Table A3 element -> table A7 element, where the names differ. Rectus femoris 1 inserts on
# the lateral side of the patella (larger Z), 2 on the medial side; the order of both tables
# agrees with that.
ARCHITECTURE_NAME = {
    "Rectus Femoris 1": "RectusFemorisLateralis1",
    "Rectus Femoris 2": "RectusFemorisMedialis1",
}

# Muscle part (name prefix) -> the wrapping cylinder of table A5 it wraps on
CYLINDER_OF_PART = {
    "Gluteus Maximus": "Gluteus Maximus",
    "Iliacus": "Iliopsoas",
    "Psoas": "Iliopsoas",
    "Rectus Femoris": "Quadriceps Femoris",
    "Vastus": "Quadriceps Femoris",
    "Gastrocnemius": "Gastrocnemius",
    "Plantaris": "Gastrocnemius",
}

# hipocp foot point -> table A2 foot landmark
FOOT_POINTS = {
    "heel": "Heel Contact",
    "toe": "Big Toe",
    "first_metatarsal_head": "First Metatarsal Contact",
    "fifth_metatarsal_head": "Fifth Metatarsal Contact",
}

XYZ = ("X", "Y", "Z")


# --------------------------------------------------------------------------- tables


@dataclass(frozen=True)
class _Table:
    """A CSV table: column names (two header rows joined) and rows as dicts of strings."""

    path: Path
    columns: tuple[str, ...]
    rows: tuple[tuple[int, dict[str, str]], ...]  # (line number, row)

    def number(self, line: int, row: dict[str, str], column: str) -> float:
        text = row.get(column, "")
        try:
            value = float(text)
        except ValueError:
            value = None
        if value is None or not np.isfinite(value):
            raise ValueError(
                f"{self.path.name}: line {line}: column {column!r}: {text!r} is not a finite number"
            )
        return value

    def vector(self, line: int, row: dict[str, str], prefix: str) -> np.ndarray:
        sep = " " if prefix else ""
        return np.array([self.number(line, row, f"{prefix}{sep}{c}") for c in XYZ])


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _read_table(folder: Path, key: str, required: list[str]) -> _Table:
    """Read one table; a second header row (``X, Y, Z`` under a group name) is joined to the
    first: ``"Center (m)"`` over ``X`` becomes ``"Center (m) X"``."""
    path = folder / TABLE_FILES[key]
    if not path.is_file():
        raise FileNotFoundError(f"TLEM 2.0 table {path.name} not found in {folder}")
    with path.open(newline="", encoding="utf-8-sig") as fh:
        lines = [[c.strip() for c in r] for r in csv.reader(fh)]
    if not lines:
        raise ValueError(f"{path.name}: empty file")
    top, start = lines[0], 1
    names = list(top)
    if len(lines) > 1:
        second = lines[1]
        cells = [c for c in second if c]
        if cells and not second[0] and not any(_is_number(c) for c in cells):
            group, names = "", []
            for j in range(max(len(top), len(second))):
                t = top[j] if j < len(top) else ""
                sub = second[j] if j < len(second) else ""
                group = t or (group if sub else "")
                names.append(f"{group} {sub}".strip() if sub else t)
            start = 2
    missing = [c for c in required if c not in names]
    if missing:
        raise ValueError(f"{path.name}: missing column(s) {missing}")
    rows = []
    for k, cells in enumerate(lines[start:], start=start + 1):
        if not any(cells):
            continue
        rows.append((k, {n: (cells[j] if j < len(cells) else "") for j, n in enumerate(names)}))
    return _Table(path, tuple(names), tuple(rows))


def _xyz_columns(prefix: str) -> list[str]:
    return [f"{prefix} {c}" if prefix else c for c in XYZ]


# --------------------------------------------------------------------------- reading


@dataclass(frozen=True)
class _Element:
    part: str
    name: str
    points: tuple[tuple[str, np.ndarray], ...]  # (TLEM segment, xyz in its frame)


def _read_lines(table: _Table) -> dict[str, list[_Element]]:
    """Table A3: elements per muscle part, in file order."""
    parts: dict[str, list[_Element]] = {}
    part = element = None
    points: dict[tuple[str, str], list[tuple[str, np.ndarray]]] = {}
    order: list[tuple[str, str]] = []
    for line, row in table.rows:
        part = row["Muscle part"] or part
        element = row["Muscle-tendon element"] or element
        if part is None or element is None:
            raise ValueError(f"{table.path.name}: line {line}: a point before any muscle part")
        segment = row["Segment"].rstrip("*").strip()
        if segment in TRUNK_SEGMENTS:
            continue
        if segment not in SEGMENT_OF:
            raise ValueError(
                f"{table.path.name}: line {line}: element {element!r}: unknown segment "
                f"{row['Segment']!r} (known: {sorted(SEGMENT_OF)})"
            )
        key = (part, element)
        if key not in points:
            points[key] = []
            order.append(key)
        try:
            xyz = table.vector(line, row, "")
        except ValueError as err:
            raise ValueError(f"{err} (muscle part {part!r}, element {element!r})") from None
        points[key].append((segment, xyz))
    for part, element in order:
        parts.setdefault(part, []).append(_Element(part, element, tuple(points[(part, element)])))
    return parts


def _crosses_hip(e: _Element) -> bool:
    segs = [s for s, _ in e.points]
    return "Pelvis" in segs and any(s != "Pelvis" for s in segs)


@dataclass(frozen=True)
class TlemFrames:
    """TLEM's segment origins in the neutral frame, and hipocp's frames placed in it.

    The neutral frame has the pelvis axes and its origin at the hip joint centre; every TLEM
    segment frame is parallel to it at TLEM's reference pose (see the module docstring).

    Attributes
    ----------
    tlem_origin : TLEM segment name -> its frame origin in the neutral frame.
    origin, axes : hipocp segment -> its frame origin, and its axes as the columns of a
        rotation matrix, in the neutral frame.
    femur_length_m, tibia_length_m : hip-knee and knee-ankle centre distances.
    """

    tlem_origin: dict[str, np.ndarray]
    origin: dict[str, np.ndarray]
    axes: dict[str, np.ndarray]
    femur_length_m: float
    tibia_length_m: float

    def neutral(self, tlem_segment: str, xyz) -> np.ndarray:
        """A TLEM point of ``tlem_segment`` in the neutral frame (pelvis axes, hip origin)."""
        return self.tlem_origin[tlem_segment] + np.asarray(xyz, dtype=float)

    def local(self, segment: str, w: np.ndarray) -> np.ndarray:
        """Neutral-frame point ``w`` in the hipocp frame of ``segment``."""
        return self.axes[segment].T @ (w - self.origin[segment])

    def point(self, tlem_segment: str, xyz) -> PathPoint:
        segment = SEGMENT_OF[tlem_segment]
        return PathPoint(
            segment, tuple(float(c) for c in self.local(segment, self.neutral(tlem_segment, xyz)))
        )


def _frame(y: np.ndarray, z_ref: np.ndarray) -> np.ndarray:
    """Axes (columns X, Y, Z) with Y along ``y`` and Z the part of ``z_ref`` normal to it."""
    y = y / np.linalg.norm(y)
    z = z_ref - (z_ref @ y) * y
    z /= np.linalg.norm(z)
    return np.column_stack([np.cross(y, z), y, z])


def _read_frames(table: _Table) -> TlemFrames:
    """Table A6: chain the segment origins through the joint centres; build hipocp frames."""
    centres: dict[tuple[str, str], np.ndarray] = {}
    joint = None
    for line, row in table.rows:
        joint = row["Joint"] or joint
        centres[(joint, row["Segment"])] = table.vector(line, row, "Center of Rotation (m)")

    def centre(joint: str, segment: str) -> np.ndarray:
        if (joint, segment) not in centres:
            raise ValueError(
                f"{table.path.name}: no centre of the {joint.lower()} joint in segment {segment!r}"
            )
        return centres[(joint, segment)]

    hip_p = centre("Hip", "Pelvis")
    o = {"Pelvis": -hip_p}
    o["Femur"] = o["Pelvis"] + hip_p - centre("Hip", "Femur")
    o["Tibia"] = o["Femur"] + centre("Knee", "Femur") - centre("Knee", "Tibia")
    o["Patella"] = o["Femur"] + centre("Patella", "Femur") - centre("Patella", "Patella")
    o["Talus"] = o["Tibia"] + centre("Talocrural", "Tibia") - centre("Talocrural", "Talus")
    o["Foot"] = o["Talus"] + centre("Subtalar", "Talus") - centre("Subtalar", "Foot")

    hip = np.zeros(3)
    knee = o["Femur"] + centre("Knee", "Femur")
    ankle = o["Tibia"] + centre("Talocrural", "Tibia")
    z = np.array([0.0, 0.0, 1.0])
    r_femur, r_tibia = _frame(hip - knee, z), _frame(knee - ankle, z)
    return TlemFrames(
        tlem_origin=o,
        origin={"pelvis": hip, "femur": hip, "tibia": knee, "foot": ankle},
        axes={"pelvis": np.eye(3), "femur": r_femur, "tibia": r_tibia, "foot": r_tibia},
        femur_length_m=float(np.linalg.norm(hip - knee)),
        tibia_length_m=float(np.linalg.norm(knee - ankle)),
    )


def _read_segments(table: _Table, frames: TlemFrames) -> dict[str, Segment]:
    """Table A1: masses and centres of mass; patella joins the tibia, talus the foot."""
    found: dict[str, tuple[float, np.ndarray]] = {}
    for line, row in table.rows:
        name = row["Segment"].rstrip("*").strip()
        if name in SEGMENT_OF and row["Mass (Kg)"]:
            com = table.vector(line, row, "Center of mass (m)")
            found[name] = (table.number(line, row, "Mass (Kg)"), com)
    segments = {}
    for segment, members in (
        ("femur", ("Femur",)),
        ("tibia", ("Tibia", "Patella")),
        ("foot", ("Foot", "Talus")),
    ):
        missing = [m for m in members if m not in found]
        if missing:
            raise ValueError(f"{table.path.name}: no mass for segment(s) {missing}")
        mass = sum(found[m][0] for m in members)
        com = sum(found[m][0] * frames.neutral(m, found[m][1]) for m in members) / mass
        segments[segment] = Segment(
            float(mass), tuple(float(c) for c in frames.local(segment, com))
        )
    return segments


def _read_foot_points(table: _Table, frames: TlemFrames) -> dict[str, tuple[float, float, float]]:
    """Table A2: the foot's contact landmarks in the hipocp foot frame."""
    section, found = None, {}
    for line, row in table.rows:
        name = row["Bony Landmark"]
        if not row["Position (m) X"]:
            section = name.title()
            continue
        if section == "Foot":
            found[name] = table.vector(line, row, "Position (m)")
    points = {}
    for key, landmark in FOOT_POINTS.items():
        if landmark not in found:
            raise ValueError(f"{table.path.name}: foot landmark {landmark!r} not found")
        w = frames.neutral("Foot", found[landmark])
        points[key] = tuple(float(c) for c in frames.local("foot", w))
    return points


def _read_cylinders(table: _Table, frames: TlemFrames) -> dict[str, WrapCylinder]:
    """Table A5: cylinders in the hipocp frame of the segment they are fixed to."""
    cylinders = {}
    for line, row in table.rows:
        name, tlem_segment = row["Cylinder"], row["Segment"]
        if not name:
            continue
        if tlem_segment not in SEGMENT_OF:
            raise ValueError(
                f"{table.path.name}: line {line}: cylinder {name!r}: unknown segment "
                f"{tlem_segment!r}"
            )
        segment = SEGMENT_OF[tlem_segment]
        centre = frames.local(
            segment, frames.neutral(tlem_segment, table.vector(line, row, "Center (m)"))
        )
        axis = frames.axes[segment].T @ table.vector(line, row, "Axis")
        cylinders[name] = WrapCylinder(
            name=_snake(name),
            segment=segment,
            centre_m=tuple(float(c) for c in centre),
            axis=tuple(float(c) for c in axis / np.linalg.norm(axis)),
            radius_m=table.number(line, row, "Radius"),
        )
    return cylinders


def _snake(name: str) -> str:
    return re.sub(r"[^0-9a-z]+", "_", name.lower()).strip("_")


def _cylinder_for(part: str) -> str | None:
    return next((c for prefix, c in CYLINDER_OF_PART.items() if part.startswith(prefix)), None)


# --------------------------------------------------------------------------- model


def _read_ligaments(folder: Path, frames: TlemFrames, slack: str):
    listed = _read_table(folder, "ligaments", ["Ligament", "# elements"])
    lines = _read_table(
        folder,
        "ligament_lines",
        ["Ligament", "Ligament element", "Type of Point", "Segment", *XYZ],
    )
    return tlem2_ligaments(listed, lines, frames, slack=slack)


def tlem2_frames(folder) -> TlemFrames:
    """TLEM's segment frames and hipocp's, from the joint table of ``folder`` (table A6)."""
    folder = Path(folder)
    return _read_frames(
        _read_table(folder, "joints", ["Joint", "Segment", *_xyz_columns("Center of Rotation (m)")])
    )


def tlem2_model(
    folder,
    *,
    side: str = "r",
    height_m: float | None = None,
    body_mass_kg: float | None = None,
    ligaments: bool = True,
    ligament_slack: str = "gait_range",
) -> Model:
    """The hip-crossing muscles, hip capsule ligaments and leg of TLEM 2.0 as a hipocp model.

    Parameters
    ----------
    folder : directory holding the TLEM 2.0 tables as CSV (see :data:`TABLE_FILES`).
    side : ``"r"``; TLEM 2.0 is a right leg and hipocp models a right limb (mirror a left
        stance into the right-limb frames instead).
    height_m, body_mass_kg : scale the donor's model (:data:`DONOR_HEIGHT_M`,
        :data:`DONOR_MASS_KG`) linearly to this subject with :meth:`Model.scaled` (lengths with
        height, masses with mass, PCSA with mass / height); wrapping cylinders scale with the
        lengths.
    ligaments : read the hip ligaments of tables 2 and A4 (:mod:`hipocp.tlem.ligaments`).
    ligament_slack : their slack-length assumption
        (:data:`hipocp.muscles.ligaments.SLACK_ASSUMPTIONS`).

    Returns
    -------
    Model
        Named ``"tlem2"``: 100 elements of 33 muscle parts, frames and approximations as in the
        module docstring.

    Raises
    ------
    FileNotFoundError, ValueError
        Naming the table file and the missing column, muscle, element or segment.
    """
    if str(side).lower() not in ("r", "right"):
        raise ValueError(
            f"side {side!r}: TLEM 2.0 describes a right leg and hipocp models a right limb; "
            "use side='r' (and mirror a left-side trial)"
        )
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"TLEM 2.0 folder {folder} not found")
    muscles_t = _read_table(folder, "muscles", ["Muscle", "# elements", "Type line"])
    lines_t = _read_table(
        folder,
        "lines",
        ["Muscle part", "Muscle-tendon element", "Type of Point", "Segment", *XYZ],
    )
    wrap_t = _read_table(
        folder,
        "wrapping",
        ["Cylinder", "Segment", *_xyz_columns("Center (m)"), *_xyz_columns("Axis"), "Radius"],
    )
    joints_t = _read_table(
        folder, "joints", ["Joint", "Segment", *_xyz_columns("Center of Rotation (m)")]
    )
    arch_t = _read_table(folder, "architecture", ["Muscle part", "PCSA (cm2)"])
    inertia_t = _read_table(
        folder, "inertia", ["Segment", "Mass (Kg)", *_xyz_columns("Center of mass (m)")]
    )
    marks_t = _read_table(folder, "landmarks", ["Bony Landmark", *_xyz_columns("Position (m)")])

    frames = _read_frames(joints_t)
    cylinders = _read_cylinders(wrap_t, frames)
    parts = _read_lines(lines_t)
    listed = {row["Muscle"]: (line, row) for line, row in muscles_t.rows if row["Muscle"]}
    pcsa_cm2 = {
        row["Muscle part"]: arch_t.number(line, row, "PCSA (cm2)")
        for line, row in arch_t.rows
        if row["Muscle part"]
    }

    elements = []
    for part, part_elements in parts.items():
        crossing = [e for e in part_elements if _crosses_hip(e)]
        if not crossing:
            continue
        if part not in listed:
            raise ValueError(
                f"{muscles_t.path.name}: muscle part {part!r} (of {lines_t.path.name}) not listed"
            )
        line, row = listed[part]
        n_listed = int(muscles_t.number(line, row, "# elements"))
        if n_listed != len(part_elements):
            raise ValueError(
                f"{muscles_t.path.name}: line {line}: {part!r} has {n_listed} elements, "
                f"{lines_t.path.name} gives {len(part_elements)}"
            )
        wrap = None
        if row["Type line"].upper() == "WS":
            cyl = _cylinder_for(part)
            if cyl is None or cyl not in cylinders:
                raise ValueError(
                    f"{wrap_t.path.name}: no wrapping cylinder for muscle part {part!r} "
                    f"(line type WS in {muscles_t.path.name})"
                )
            wrap = cylinders[cyl]
            if part.startswith("Psoas"):
                # pass in front of the femoral head: the shorter way round flips behind the
                # neck beyond about 11 deg of hip extension
                wrap = replace(wrap, direction=-1)
        muscle = _snake(part)
        for e in crossing:
            segs = [s for s, _ in e.points]
            first_leg = next(i for i, s in enumerate(segs) if s != "Pelvis")
            if segs[0] != "Pelvis" or "Pelvis" in segs[first_leg:]:
                raise ValueError(
                    f"{lines_t.path.name}: element {e.name!r}: the path must run from the "
                    f"pelvis to the leg, got segments {segs}"
                )
            key = ARCHITECTURE_NAME.get(e.name, e.name.replace(" ", ""))
            if key not in pcsa_cm2:
                raise ValueError(
                    f"{arch_t.path.name}: no architecture for muscle element {e.name!r} "
                    f"(looked up as {key!r})"
                )
            elements.append(
                MuscleElement(
                    name=_snake(e.name),
                    muscle=muscle,
                    path=tuple(frames.point(s, xyz) for s, xyz in e.points),
                    pcsa_m2=pcsa_cm2[key] * 1e-4,
                    wrap=wrap,
                )
            )

    model = Model(
        name="tlem2",
        body_mass_kg=DONOR_MASS_KG,
        height_m=DONOR_HEIGHT_M,
        femur_length_m=frames.femur_length_m,
        tibia_length_m=frames.tibia_length_m,
        segments=_read_segments(inertia_t, frames),
        muscles=tuple(elements),
        foot_points_m=_read_foot_points(marks_t, frames),
        ligaments=_read_ligaments(folder, frames, ligament_slack) if ligaments else None,
    )
    if height_m is None and body_mass_kg is None:
        return model
    return model.scaled(
        height_m=height_m or model.height_m, body_mass_kg=body_mass_kg or model.body_mass_kg
    )
