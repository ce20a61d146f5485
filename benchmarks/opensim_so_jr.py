"""OpenSim's static optimisation plus joint reaction on its gait2392 tutorial, timed.

Run by an OpenSim-only Python (``pip install opensim`` in its own venv: the ``opensim`` and
``casadi`` wheels cannot share a process), normally from ``bench_vs_opensim.py``::

    /path/to/osim-venv/bin/python benchmarks/opensim_so_jr.py --data-dir DIR --work TMP

It rewrites the tutorial's ``setup_static_optimization.xml`` and ``setup_JointReaction.xml``
into ``TMP`` with every input as an absolute path into ``DIR`` and every output in ``TMP``,
runs both tools one after the other and prints one JSON line: the import time of ``opensim``,
the run time (wall and CPU) of each tool and the number of frames the static optimisation
wrote. Nothing is written outside ``TMP``. This script imports neither hipocp nor casadi.
"""

from __future__ import annotations

import argparse
import json
import time
import xml.etree.ElementTree as ET
from pathlib import Path

SETUPS = ("setup_static_optimization.xml", "setup_JointReaction.xml")
INPUTS = ("model_file", "coordinates_file", "external_loads_file")


def rewrite_setup(setup: Path, work: Path, so_forces: Path | None) -> Path:
    """The setup with absolute inputs, results in ``work``; the copy's path."""
    tree = ET.parse(setup)
    tool = tree.getroot().find("AnalyzeTool")
    for tag in INPUTS:
        node = tool.find(tag)
        if node is not None and node.text and node.text.strip():
            node.text = str((setup.parent / node.text.strip()).resolve())
    node = tool.find("force_set_files")
    if node is not None and node.text and node.text.strip():
        node.text = " ".join(str((setup.parent / f).resolve()) for f in node.text.split())
    tool.find("results_directory").text = str(work / "results")
    if so_forces is not None:
        for forces in tool.iter("forces_file"):
            forces.text = str(so_forces)
    out = work / setup.name
    tree.write(out, encoding="UTF-8", xml_declaration=True)
    return out


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data-dir", type=Path, required=True, help="the tutorial's folder")
    ap.add_argument("--work", type=Path, required=True, help="temporary folder for every output")
    args = ap.parse_args(argv)
    data, work = args.data_dir.resolve(), args.work.resolve()
    work.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    import opensim

    timings = {"opensim_version": opensim.__version__, "import_s": time.perf_counter() - t0}
    so_setup = rewrite_setup(data / SETUPS[0], work, None)
    c0, t0 = time.process_time(), time.perf_counter()
    opensim.AnalyzeTool(str(so_setup)).run()
    timings["static_optimization_s"] = time.perf_counter() - t0
    timings["static_optimization_cpu_s"] = time.process_time() - c0
    forces = work / "results" / "subject01_StaticOptimization_force.sto"
    if not forces.exists():
        raise SystemExit(f"static optimisation wrote no {forces}")
    jr_setup = rewrite_setup(data / SETUPS[1], work, forces)
    c0, t0 = time.process_time(), time.perf_counter()
    opensim.AnalyzeTool(str(jr_setup)).run()
    timings["joint_reaction_s"] = time.perf_counter() - t0
    timings["joint_reaction_cpu_s"] = time.process_time() - c0
    reaction = work / "results" / "subject01_JointReaction_ReactionLoads.sto"
    if not reaction.exists():
        raise SystemExit(f"joint reaction wrote no {reaction}")
    lines = forces.read_text().splitlines()
    header_end = next(i for i, line in enumerate(lines) if line.strip() == "endheader")
    timings["frames"] = len(lines) - header_end - 2  # the column-name row, then the frames
    print(json.dumps(timings))
    return timings


if __name__ == "__main__":
    main()
