"""hipocp against OpenSim's static optimisation plus joint reaction on a Rajagopal-family model.

``RajagopalLaiUhlrich2023.osim`` under the gait2392 tutorial's subject01 walk 1 (its IK file at
60 Hz, knee angles negated into the model's convention: gait2392 counts knee flexion negative,
this model positive). Everything is written to a temporary folder:

1. the knee-negated IK file;
2. the tutorial's two setup files with the Rajagopal model, that IK file, 6 Hz filtering, the
   window ``--start``-``--end`` and ``step_interval`` 1 (the tutorial's 10 is meant for its
   1 kHz ``Kinematics.sto``; on the 60 Hz IK file it would write every 10th frame, five or six
   samples over stance); OpenSim runs them in ``--opensim-python`` (a Python with the
   ``opensim`` package and no casadi);
3. hipocp, rigid, sum of squared activations, whole-leg and hip-only equilibrium with the leg's
   inertia, 101 instants over the stance it detects.

Prints, per variant, the instants solved, the largest reserve and the agreement with OpenSim's
right hip reaction on the femur (RMS difference as % of OpenSim's peak, peaks)::

    python benchmarks/rajagopal_vs_opensim.py --opensim-python /work/osim-venv/bin/python \\
        [--data-dir ../shared/data]
"""

from __future__ import annotations

import argparse
import subprocess
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from hipocp.objectives import builtin_term
from hipocp.opensim.files import read_storage, write_sto
from hipocp.opensim.stance import opensim_stance
from hipocp.problem import Problem
from hipocp.solve import solve
from hipocp.studies.validation import reaction_agreement, read_reference_reaction

ROOT = Path(__file__).resolve().parents[1]
MODEL = "opensim-rajagopal-lai-uhlrich2023/RajagopalLaiUhlrich2023.osim"
TUTORIAL = "opensim-gait2392"
OPENSIM_SIDE = """
import sys, opensim as osim
for setup in sys.argv[1:]:
    osim.AnalyzeTool(setup).run()
"""


def negate_knees(src: Path, out: Path) -> Path:
    """The IK file with ``knee_angle_r`` and ``knee_angle_l`` negated."""
    table = read_storage(src, require_in_degrees=True)
    data = table.data.copy()
    for name in ("knee_angle_r", "knee_angle_l"):
        data[:, table.columns.index(name)] *= -1.0
    return write_sto(
        out,
        time_s=table.time_s,
        columns=table.columns,
        data=data,
        name="knee_positive",
        in_degrees=bool(table.in_degrees),
    )


def rewrite(setup: Path, work: Path, *, model, kinematics, window, forces=None) -> Path:
    """The tutorial's setup with the Rajagopal model and every path absolute, into ``work``."""
    tree = ET.parse(setup)
    tool = tree.getroot().find("AnalyzeTool")
    tool.find("model_file").text = str(model)
    tool.find("coordinates_file").text = str(kinematics)
    tool.find("external_loads_file").text = str((setup.parent / "foot_floor_loads.xml").resolve())
    node = tool.find("force_set_files")
    node.text = " ".join(str((setup.parent / f).resolve()) for f in node.text.split())
    tool.find("results_directory").text = str(work / "results")
    tool.find("lowpass_cutoff_frequency_for_coordinates").text = "6"
    tool.find("initial_time").text, tool.find("final_time").text = (str(w) for w in window)
    for tag, value in (("step_interval", "1"), ("start_time", window[0]), ("end_time", window[1])):
        for node in tool.iter(tag):
            node.text = str(value)
    if forces is not None:
        for node in tool.iter("forces_file"):
            node.text = str(forces)
    out = work / setup.name
    tree.write(out, encoding="UTF-8", xml_declaration=True)
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--opensim-python", required=True, help="a Python with opensim, no casadi")
    ap.add_argument("--data-dir", type=Path, default=ROOT.parent / "shared" / "data")
    ap.add_argument("--start", type=float, default=0.58, help="OpenSim's first time (s)")
    ap.add_argument("--end", type=float, default=1.45, help="OpenSim's last time (s)")
    args = ap.parse_args(argv)
    data = args.data_dir.resolve()
    tutorial, model = data / TUTORIAL, data / MODEL
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        kin = negate_knees(tutorial / "subject01_walk1_ik.mot", work / "ik_knee_positive.mot")
        window = (args.start, args.end)
        so = rewrite(
            tutorial / "setup_static_optimization.xml",
            work,
            model=model,
            kinematics=kin,
            window=window,
        )
        forces = work / "results" / "subject01_StaticOptimization_force.sto"
        jr = rewrite(
            tutorial / "setup_JointReaction.xml",
            work,
            model=model,
            kinematics=kin,
            window=window,
            forces=forces,
        )
        subprocess.run(
            [args.opensim_python, "-c", OPENSIM_SIDE, str(so), str(jr)],
            cwd=work,
            check=True,
            capture_output=True,
        )
        ref_t, ref_f = read_reference_reaction(
            work / "results" / "subject01_JointReaction_ReactionLoads.sto"
        )
        print(f"OpenSim: {len(ref_t)} frames, {ref_t[0]:.3f}-{ref_t[-1]:.3f} s")
        print(
            f"{'variant':<22} {'solved':>7} {'reserve N·m':>12} {'RMS % peak':>11} "
            f"{'peak BW':>8} {'OpenSim BW':>11}"
        )
        for label, equilibrium in (("rigid, whole leg", "leg"), ("rigid, hip only", "hip")):
            muscles, stance, _ = opensim_stance(
                model,
                kin,
                tutorial / "foot_floor_loads.xml",
                n_instants=101,
                kinematics_cutoff_hz=6.0,
                equilibrium=equilibrium,
                inertia=True,
            )
            problem = Problem(
                model=muscles,
                trial=stance,
                cartilage=None,
                mode="rigid",
                n_instants=101,
                terms=(builtin_term("activation_squared"),),
                name="rajagopal",
            ).with_options(reserve_weight=1e6)
            res = solve(problem, progress=False)
            a = reaction_agreement(res, ref_t, ref_f)
            print(
                f"{label:<22} {int(res.solved.sum()):>4}/{res.n_instants:<3}"
                f"{float(np.abs(res.reserve_nm).max()):>12.3f} {a['rms_diff_pct_of_peak']:>11.2f}"
                f"{a['peak_bw']:>9.3f} {a['reference_peak_bw']:>11.3f}"
            )


if __name__ == "__main__":
    main()
