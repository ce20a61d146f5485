"""Mesh convergence of the finite-element contact reference (needs gmsh and CalculiX).

Prints one row per element size: the thin bonded layer under a rigid sphere against its
closed form (``--case thin``), or the generic pair at the first HCF peak of the default stance
(``--case generic``)::

    python benchmarks/fe_convergence.py --case thin --sizes-mm 2 1.5 1 0.7
    python benchmarks/fe_convergence.py --case generic --sizes-mm 3 2
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from hipocp.contact.fe import loaded_area_m2, solve_fe
from hipocp.contact.fe_compare import (
    fe_metrics,
    fe_model,
    fe_start,
    generic_pair,
    stance_hcf,
    stance_instants,
)
from hipocp.contact.fe_verify import thin_layer_case


def thin(sizes):
    print(
        "size_mm tets nodes approach_err_pct peak_err_pct area_p10_err_pct area_mm2 load_n wall_s"
    )
    for s in sizes:
        t0 = time.perf_counter()
        r, c = thin_layer_case(size_m=s * 1e-3)
        a10 = loaded_area_m2(r, 0.1 * c["peak_pressure_pa"]) / (0.9 * c["contact_area_m2"])
        print(
            f"{s:g} {r.n_tets} {r.n_nodes} "
            f"{100 * (-r.translation_m[2] / c['approach_m'] - 1):+.2f} "
            f"{100 * (r.peak_pressure_pa / c['peak_pressure_pa'] - 1):+.2f} "
            f"{100 * (a10 - 1):+.2f} {r.contact_area_m2 * 1e6:.1f} "
            f"{r.info['contact_load_from_pressure_n']:.1f} {time.perf_counter() - t0:.0f}",
            flush=True,
        )


def generic(sizes):
    hcf = stance_hcf()
    k = stance_instants(np.linalg.norm(hcf, axis=1))["first_peak"]
    print("size_mm tets nodes peak_mpa mean_mpa area_mm2 area_p10_mm2 cop_xyz_mm wall_s")
    for s in sizes:
        t0 = time.perf_counter()
        pair = generic_pair(size_m=s * 1e-3)
        r = solve_fe(fe_model(pair, fe_start(pair, hcf[k])), hcf[k])
        m = fe_metrics(r)
        cop = m.pressure_centre_m * 1e3
        print(
            f"{s:g} {r.n_tets} {r.n_nodes} {m.peak_pressure_pa / 1e6:.3f} "
            f"{m.mean_pressure_pa / 1e6:.3f} {m.contact_area_m2 * 1e6:.0f} "
            f"{m.area_p10_m2 * 1e6:.0f} {cop[0]:.2f} {cop[1]:.2f} {cop[2]:.2f} "
            f"{time.perf_counter() - t0:.0f}",
            flush=True,
        )


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", choices=["thin", "generic"], default="thin")
    ap.add_argument("--sizes-mm", type=float, nargs="+", default=[2.0, 1.5, 1.0])
    args = ap.parse_args(argv)
    (thin if args.case == "thin" else generic)(args.sizes_mm)


if __name__ == "__main__":
    main()
