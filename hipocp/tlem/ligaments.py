"""The hip capsule ligaments of TLEM 2.0, read at run time from its tables.

``table2_ligament_list.csv`` lists the hip ligaments and ``tableA4_ligament_lines_of_action.csv``
gives, for every element, its origin on the pelvis and insertion on the femur in TLEM's segment
frames; both are mapped into hipocp's frames as the muscles are (:mod:`hipocp.tlem.model`).

TLEM names and the springs of :data:`hipocp.muscles.ligaments.ZOU_SPRINGS`: ischiofemoral ->
``ischiofemoral``, iliofemoral medial -> ``iliofemoral_inferior`` (the medial, inferior band of
the Y ligament), iliofemoral lateral -> ``iliofemoral_superior``, pubofemoral ->
``pubofemoral``, ligament of the head of the femur -> ``ligamentum_teres``. TLEM gives fewer
elements per ligament (2, 3, 3, 3 and 1) than the thesis's springs (8, 6, 6, 6 and 6); each
TLEM element carries its share of the ligament's total stiffness (number of springs times the
stiffness per spring, divided by TLEM's number of elements), so every ligament is as stiff in
all as in the thesis. Slack lengths: as for every model
(:func:`hipocp.muscles.ligaments.slack_at_pose`), from hipocp's neutral pose of the TLEM model.
"""

from __future__ import annotations

import numpy as np

from hipocp.muscles.ligaments import ZOU_SPRINGS, LigamentSet, slack_at_pose

LIGAMENT_FILES = {
    "ligaments": "table2_ligament_list.csv",
    "ligament_lines": "tableA4_ligament_lines_of_action.csv",
}

BUNDLE_OF = {
    "ischiofemoral": "ischiofemoral",
    "iliofemoral medial": "iliofemoral_inferior",
    "iliofemoral lateral": "iliofemoral_superior",
    "pubofemoral": "pubofemoral",
    "ligament of the head of the femur": "ligamentum_teres",
}


def tlem2_ligaments(listed, table, frames, *, slack: str = "gait_range") -> LigamentSet:
    """The hip ligaments of TLEM 2.0 in hipocp's frames, before any scaling.

    Parameters
    ----------
    listed, table : tables 2 and A4 as read by :mod:`hipocp.tlem.model` (their files are
        :data:`LIGAMENT_FILES`).
    frames : :func:`hipocp.tlem.model.tlem2_frames`.
    slack : the slack-length assumption (:data:`hipocp.muscles.ligaments.SLACK_ASSUMPTIONS`).

    Raises
    ------
    ValueError
        Naming the table, line and ligament (a hip ligament on a segment other than the pelvis
        or femur, an element without an origin or insertion, an unknown ligament).
    """
    hip_listed, section = {}, None
    for line, row in listed.rows:
        name = row["Ligament"].strip()
        if name and not row["# elements"]:
            section = name.upper()
        elif section == "HIP" and name:
            hip_listed[name.lower()] = (line, int(listed.number(line, row, "# elements")))
    pairs: dict[str, dict[str, dict[str, np.ndarray]]] = {}
    ligament = element = section = None
    for line, row in table.rows:
        name = row["Ligament"].strip()
        if name and not row["Ligament element"] and not row["Segment"]:
            section = name.upper()
            continue
        if section != "HIP JOINT":
            continue
        ligament = name.lower() or ligament
        element = row["Ligament element"].strip() or element
        if ligament not in BUNDLE_OF:
            raise ValueError(
                f"{table.path.name}: line {line}: unknown hip ligament {name!r} (known: "
                f"{sorted(BUNDLE_OF)})"
            )
        kind, segment = row["Type of Point"].strip().lower(), row["Segment"].strip()
        want = {"origin": "Pelvis", "insertion": "Femur"}.get(kind)
        if want is None or segment != want:
            raise ValueError(
                f"{table.path.name}: line {line}: ligament {element!r}: {kind or 'a point'} on "
                f"segment {segment!r}; a hip ligament runs from the Pelvis (origin) to the "
                "Femur (insertion)"
            )
        point = frames.local(segment.lower(), frames.neutral(segment, table.vector(line, row, "")))
        pairs.setdefault(ligament, {}).setdefault(element, {})[kind] = point
    bundles, springs = {}, {}
    for ligament, elements in pairs.items():
        bad = [e for e, p in elements.items() if set(p) != {"origin", "insertion"}]
        if bad:
            raise ValueError(
                f"{table.path.name}: ligament elements {bad} lack an origin or an insertion"
            )
        key = ligament if ligament in hip_listed else None
        if key is not None and hip_listed[key][1] != len(elements):
            raise ValueError(
                f"{listed.path.name}: line {hip_listed[key][0]}: {ligament!r} has "
                f"{hip_listed[key][1]} elements, {table.path.name} gives {len(elements)}"
            )
        bundle = BUNDLE_OF[ligament]
        n, k = ZOU_SPRINGS[bundle]
        springs[bundle] = (len(elements), n * k / len(elements))
        bundles[bundle] = (
            np.array([p["origin"] for p in elements.values()]),
            np.array([p["insertion"] for p in elements.values()]),
        )
    if not bundles:
        raise ValueError(f"{table.path.name}: no hip ligaments found")
    return slack_at_pose(
        bundles, np.eye(3), springs=springs, pose="the TLEM 2.0 model", slack=slack
    )
