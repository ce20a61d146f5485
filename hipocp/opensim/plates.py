"""Force plates of a gait trial: which plate carries which foot, and an ExternalLoads file.

A trial folder that has ground-reaction columns for two plates but no ExternalLoads file does
not say which foot stood on which plate. :func:`foot_plates` tells them apart by where the
centre of pressure lies: during a plate's stance it lies under one calcaneus and far from the
other. :func:`write_external_loads` then writes the OpenSim ExternalLoads file that applies a
plate to a body, which :func:`hipocp.opensim.stance.opensim_stance` reads.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np


def foot_plates(model_path, kinematics_path, grf_path, *, threshold_n: float = 20.0) -> dict:
    """Which force plate carries which foot.

    For every plate (columns ``{prefix}ground_force_v*``), the mean horizontal distance of its
    centre of pressure, while its vertical force exceeds ``threshold_n``, from each calcaneus
    origin (at the trial's kinematics).

    Returns
    -------
    dict
        ``{"r": prefix, "l": prefix, "distances_m": {prefix: {"r": m, "l": m}}}``.

    Raises
    ------
    ValueError
        Fewer than two plates, a plate never loaded, or an ambiguous assignment (both plates
        nearer the same foot).
    """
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


def write_external_loads(path, prefix: str, grf_path, *, body: str = "calcn_r") -> Path:
    """Write an OpenSim ExternalLoads file applying plate ``prefix`` of ``grf_path`` to
    ``body`` (force and point expressed in ground). Returns ``path``."""
    path, grf_path = Path(path), Path(grf_path)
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
