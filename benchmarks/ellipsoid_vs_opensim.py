"""hipocp's WrapEllipsoid against OpenSim's on small models built here.

A link hinged to the ground about z; a muscle from the ground to the link over an ellipsoid on
the ground at the hinge. Cases vary the semi-axes, the ends (in the plane of the hinge or off
it), the quadrant and the PathWrap method. The model is written to a temporary folder; OpenSim
(``--opensim-python``, a Python with the ``opensim`` package and no casadi) computes the
muscle's length and moment arm over the hinge angle in a subprocess; hipocp computes the same;
prints, per case, how many angles wrap and the largest length and moment-arm differences.
Without ``--opensim-python`` it prints hipocp's values only::

    python benchmarks/ellipsoid_vs_opensim.py --opensim-python /work/osim-venv/bin/python
"""

from __future__ import annotations

import argparse
import json
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from hipocp.opensim.geometry import path_geometry
from hipocp.opensim.kinematics import read_osim

ANGLES = np.linspace(-0.6, 0.6, 121)
ELL, OFF = "0.07 0.04 0.06", ("-0.3 1.2 0.1", "0.3 -0.25 -0.12")
CASES = {  # name: (dimensions, origin on ground, insertion on link, quadrant, method, rotation)
    "sphere": ("0.05 0.05 0.05", "-0.3 1.2 0", "0.25 -0.3 0", "all", "hybrid", "0 0 0"),
    "planar": (ELL, "-0.3 1.2 0", "0.25 -0.3 0", "all", "hybrid", "0 0 0"),
    "off-plane": (ELL, *OFF, "all", "hybrid", "0 0 0"),
    "off-plane midpoint": (ELL, *OFF, "all", "midpoint", "0 0 0"),
    "off-plane axial": (ELL, *OFF, "all", "axial", "0 0 0"),
    "quadrant +x": (ELL, *OFF, "+x", "hybrid", "0 0 0"),
    "quadrant -y": (ELL, *OFF, "-y", "hybrid", "0 0 0"),
    "rotated": (ELL, *OFF, "all", "hybrid", "0.3 -0.2 0.5"),
    "rotated quadrant +y": (ELL, *OFF, "+y", "hybrid", "0.3 -0.2 0.5"),
}

OPENSIM_SIDE = """
import json, sys, opensim as osim
model = osim.Model(sys.argv[1]); state = model.initSystem()
q = model.getCoordinateSet().get("q"); m = model.getMuscles().get("m")
out = {"length": [], "arm": []}
for v in json.loads(sys.argv[2]):
    q.setValue(state, v); model.realizePosition(state)
    out["length"].append(m.getLength(state)); out["arm"].append(m.computeMomentArm(state, q))
print(json.dumps(out))
"""


def model_text(
    dims: str, origin: str, insertion: str, quadrant: str, method: str, rotation: str
) -> str:
    """An OpenSim 4 model: ground, one link on a pin at (0, 1, 0), one muscle, one ellipsoid."""

    def frame(name, parent, at):
        return (
            f'<PhysicalOffsetFrame name="{name}"><socket_parent>{parent}</socket_parent>'
            f"<translation>{at}</translation><orientation>0 0 0</orientation>"
            "</PhysicalOffsetFrame>"
        )

    def point(name, parent, at):
        return (
            f'<PathPoint name="{name}"><socket_parent_frame>{parent}</socket_parent_frame>'
            f"<location>{at}</location></PathPoint>"
        )

    return (
        '<?xml version="1.0" encoding="UTF-8" ?>\n<OpenSimDocument Version="40000">'
        '<Model name="ellipsoid"><Ground name="ground"><WrapObjectSet><objects>'
        f'<WrapEllipsoid name="ell"><xyz_body_rotation>{rotation}</xyz_body_rotation>'
        f"<translation>0 1 0</translation><active>true</active><quadrant>{quadrant}</quadrant>"
        f"<dimensions>{dims}</dimensions></WrapEllipsoid></objects></WrapObjectSet></Ground>"
        '<BodySet><objects><Body name="link"><mass>1</mass><mass_center>0 0 0</mass_center>'
        "<inertia>1 1 1 0 0 0</inertia></Body></objects></BodySet>"
        '<JointSet><objects><PinJoint name="pin"><socket_parent_frame>p</socket_parent_frame>'
        '<socket_child_frame>c</socket_child_frame><coordinates><Coordinate name="q">'
        "<default_value>0</default_value><range>-3 3</range></Coordinate></coordinates>"
        f"<frames>{frame('p', '/ground', '0 1 0')}{frame('c', '/bodyset/link', '0 0 0')}"
        "</frames></PinJoint></objects></JointSet>"
        '<ForceSet><objects><Millard2012EquilibriumMuscle name="m"><GeometryPath>'
        f"<PathPointSet><objects>{point('o', '/ground', origin)}"
        f"{point('i', '/bodyset/link', insertion)}</objects></PathPointSet>"
        '<PathWrapSet><objects><PathWrap name="pw"><wrap_object>ell</wrap_object>'
        f"<method>{method}</method><range>-1 -1</range></PathWrap></objects></PathWrapSet>"
        "</GeometryPath><max_isometric_force>1000</max_isometric_force>"
        "<optimal_fiber_length>0.1</optimal_fiber_length>"
        "<tendon_slack_length>0.2</tendon_slack_length></Millard2012EquilibriumMuscle>"
        "</objects></ForceSet></Model></OpenSimDocument>\n"
    )


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--opensim-python", help="a Python with the opensim package (and no casadi)")
    args = ap.parse_args(argv)
    print(f"{'case':<20} {'wrapped':>8} {'max |dL| mm':>12} {'max |dr| mm':>12}")
    with tempfile.TemporaryDirectory() as tmp:
        for name, spec in CASES.items():
            path = Path(tmp) / f"{name.replace(' ', '_')}.osim"
            path.write_text(model_text(*spec))
            geo = path_geometry(read_osim(path), {"q": ANGLES}, ["m"], ["q"])
            wrapped = int((geo.nodes["m"].n > 2).sum())
            if not args.opensim_python:
                print(f"{name:<20} {wrapped:>8} {'-':>12} {'-':>12}")
                continue
            proc = subprocess.run(
                [args.opensim_python, "-c", OPENSIM_SIDE, str(path), json.dumps(ANGLES.tolist())],
                capture_output=True,
                text=True,
                check=True,
            )
            ref = json.loads(proc.stdout.strip().splitlines()[-1])
            d_len = np.abs(geo.lengths_m[:, 0] - ref["length"]).max() * 1e3
            d_arm = np.abs(geo.moment_arms_m[:, 0, 0] - ref["arm"]).max() * 1e3
            print(f"{name:<20} {wrapped:>8} {d_len:>12.3f} {d_arm:>12.3f}")


if __name__ == "__main__":
    main()
