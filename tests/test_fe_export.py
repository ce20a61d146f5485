"""FE exports: load curves read back equal, tractions integrate to the forces, the polar mapping
on a patch known by hand, lines of action from a solve, bad input."""

from __future__ import annotations

from dataclasses import replace

import meshio
import numpy as np
import pytest

from hipocp.export import loads as fe
from hipocp.vocab import rot_zxy


@pytest.fixture(scope="module")
def rigid_default():
    from hipocp.muscles.hill import stance_loads
    from hipocp.problem import default_problem
    from hipocp.solve import solve

    problem = default_problem(n_instants=9, mode="rigid")
    return problem, stance_loads(problem), solve(problem, progress=False)


def test_whole_leg_default_exports_its_hip_crossing_elements():
    from hipocp.problem import default_problem
    from hipocp.solve import solve

    problem = default_problem(n_instants=3, mode="rigid")
    res = solve(problem, progress=False)
    stance = problem.stance_loads()
    with pytest.raises(ValueError, match=r"\['vastus_lateralis_1'.*no hip-crossing segment"):
        fe.muscle_lines(res, stance)
    segments = fe.leg_segments(problem.model)
    geometry = fe.stance_geometry(stance, res.muscle_names, segments, res.muscle_groups)
    keep = [n for n, s in zip(res.muscle_names, segments, strict=True) if s != "none"]
    assert len(keep) == len(problem.model.muscles)
    lines = fe.muscle_lines(res, geometry, bone="pelvis", elements=keep)
    assert lines.names == tuple(keep)


def test_hip_load_curves_round_trip_febio_and_abaqus(rigid_default, tmp_path):
    _, _, res = rigid_default
    for frame in ("pelvis", "femur"):
        curves = fe.hip_load_curves(res, frame=frame)
        hcf = res.hcf_pelvis_n if frame == "pelvis" else res.hcf_femur_n
        assert np.array_equal(curves["hcf_y_n"][:, 1], hcf[:, 1])
        assert np.array_equal(curves["hcf_x_n"][:, 0], res.time_s - res.time_s[0])
        assert np.array_equal(curves["hip_flexion_rad"][:, 1], res.hip_angles_rad[:, 0])
        feb = fe.write_febio_load_curves(curves, tmp_path / f"hip_{frame}.feb")
        inp = fe.write_abaqus_amplitudes(curves, tmp_path / "abaqus", stem=f"hip_{frame}")
        for back in (fe.read_febio_load_curves(feb), fe.read_abaqus_amplitudes(inp)):
            assert list(back) == list(curves)
            for name, pts in curves.items():
                assert np.array_equal(back[name], pts), name
    on_pelvis = fe.hip_load_curves(res, frame="pelvis", on="pelvis")
    assert np.array_equal(on_pelvis["hcf_z_n"][:, 1], -res.hcf_pelvis_n[:, 2])


def test_rotation_vector_is_the_same_in_both_frames(rigid_default):
    _, _, res = rigid_default
    curves = fe.hip_load_curves(res, frame="femur")
    theta = np.column_stack([curves[f"rotvec_{a}_rad"][:, 1] for a in "xyz"])
    for q, th in zip(res.hip_angles_rad, theta, strict=True):
        r = rot_zxy(*q)
        assert r @ th == pytest.approx(th, abs=1e-12)  # R theta = theta


def test_unknown_export_frame_is_refused(rigid_default):
    _, _, res = rigid_default
    with pytest.raises(ValueError, match=r"unknown export frame 'ground'; expected one of"):
        fe.hip_load_curves(res, frame="ground")
    with pytest.raises(ValueError, match=r"is not a valid Abaqus name"):
        fe.write_abaqus_amplitudes({"1st": np.zeros((2, 2))}, "/tmp")


def _square(a=0.02, n=8):
    """A triangulated square [-a, a]^2 in z = 0 (diagonals all one way: centrally symmetric)."""
    x = np.linspace(-a, a, n + 1)
    gx, gy = np.meshgrid(x, x, indexing="ij")
    pts = np.column_stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)])
    faces = []
    for i in range(n):
        for j in range(n):
            p = i * (n + 1) + j
            faces += [[p, p + n + 1, p + n + 2], [p, p + n + 2, p + 1]]
    return fe.BoneSurface("square", pts, np.array(faces), unit="m")


def _square_lines(a=0.02, b=0.01, h=0.1, force=100.0, n_t=2):
    corners = np.array([[1, 1], [1, -1], [-1, 1], [-1, -1]], dtype=float)
    pts = np.column_stack([a * corners, np.zeros(4)])
    other = np.column_stack([b * corners, np.full(4, h)])
    e = (other - pts) / np.linalg.norm(other - pts, axis=1, keepdims=True)
    scale = np.linspace(1.0, 2.0, n_t)[:, None, None]
    return fe.MuscleLines(
        bone="femur",
        time_s=np.linspace(0.0, 0.1, n_t),
        names=tuple(f"m_{i}" for i in range(4)),
        groups=("m",) * 4,
        points_m=np.repeat(pts[None], n_t, axis=0),
        other_points_m=np.repeat(other[None], n_t, axis=0),
        forces_n=scale * force * e[None],
    )


def test_polar_mapping_of_a_square_patch_known_by_hand():
    a, b, h = 0.02, 0.01, 0.1
    surface = _square(a)
    lines = _square_lines(a, b, h)
    loads, (pt,) = fe.distributed_loads(
        lines, surface, patches={"m": np.arange(len(surface.faces))}
    )
    x = surface.centroids_m
    # square to square by polar coordinates is the scaling by b / a: y = (b / a) x + h e_z
    d = np.column_stack([(b / a - 1) * x[:, 0], (b / a - 1) * x[:, 1], np.full(len(x), h)])
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    assert pt.directions[0] == pytest.approx(d, abs=1e-12)
    assert pt.alignment_rad == pytest.approx(np.zeros(2), abs=1e-12)  # Q is the identity
    t = pt.tractions_pa[1]
    mag = np.linalg.norm(t, axis=1)
    assert t / mag[:, None] == pytest.approx(d, abs=1e-12)
    assert np.ptp(mag) < 1e-9 * mag.max()  # uniform fibre stress
    area = surface.areas_m2
    for k in range(2):
        total = lines.forces_n[k].sum(axis=0)
        assert np.linalg.norm(area @ pt.tractions_pa[k] - total) < 1e-12 * np.linalg.norm(total)
        assert np.linalg.norm(loads.forces_n[k].sum(axis=0) - total) < 1e-12 * np.linalg.norm(total)


def _bumpy(n=24, r=0.05):
    x = np.linspace(-r, r, n + 1)
    gx, gy = np.meshgrid(x, x, indexing="ij")
    gz = 0.2 * (gx**2 + gy**2) + 0.003 * np.sin(60 * gx) * np.cos(40 * gy)
    pts = np.column_stack([gx.ravel(), gy.ravel(), gz.ravel()])
    faces = []
    for i in range(n):
        for j in range(n):
            p = i * (n + 1) + j
            faces += [[p, p + n + 1, p + n + 2], [p, p + n + 2, p + 1]]
    return fe.BoneSurface("bumpy", pts * 1e3, np.array(faces), unit="mm")


def test_distributed_tractions_integrate_to_each_muscle_force_on_a_curved_surface(tmp_path):
    surface = _bumpy()
    surface = fe.BoneSurface("bumpy", surface.points_m * 1e-3, surface.faces, unit="mm")
    rng = np.random.default_rng(3)
    n_t, m = 5, 5
    xy = np.array([[0.0, 0.0], [0.01, 0.004], [-0.008, 0.01], [0.03, -0.02], [0.028, -0.012]])
    _, on = fe.closest_points(surface, np.column_stack([xy, np.zeros(m)]))
    pts = on + np.array([0, 0, 1e-4])  # 0.1 mm off the surface, within tolerance
    other = pts + np.array([0.02, 0.05, 0.12]) + 0.02 * rng.standard_normal((n_t, m, 3))
    e = other - pts
    e /= np.linalg.norm(e, axis=2, keepdims=True)
    forces = (50 + 400 * rng.random((n_t, m)))[:, :, None] * e
    lines = fe.MuscleLines(
        "femur",
        np.linspace(0, 0.4, n_t),
        tuple(f"e{i}" for i in range(m)),
        ("gmed", "gmed", "gmed", "gmin", "gmin"),
        np.repeat(pts[None], n_t, axis=0),
        other,
        forces,
    )
    loads, patches = fe.distributed_loads(lines, surface, patch_radius_m=0.012)
    area = surface.areas_m2
    for pt in patches:
        idx = [j for j, g in enumerate(lines.groups) if g == pt.group]
        for k in range(n_t):
            total = forces[k, idx].sum(axis=0)
            got = area[pt.faces] @ pt.tractions_pa[k]
            assert np.linalg.norm(got - total) <= 1e-9 * np.linalg.norm(total)
        assert pt.alignment_rad.max() < np.deg2rad(20)
    assert loads.forces_n.sum(axis=1) == pytest.approx(forces.sum(axis=1), rel=1e-12)

    # writers: FEBio and Abaqus nodal loads read back; VTK tractions integrate too
    feb = fe.write_febio_nodal_loads(loads, tmp_path / "muscles.feb")
    curves = fe.read_febio_load_curves(feb)
    assert len(curves) == 3 * len(loads.nodes)
    node, i = loads.nodes[0], 0
    assert np.array_equal(curves[f"n{node + 1}_y"][:, 1], loads.forces_n[:, i, 1])
    amp, cload = fe.write_abaqus_nodal_loads(loads, tmp_path / "abaqus")
    back = fe.read_abaqus_amplitudes(amp)
    assert np.array_equal(back[f"N{node + 1}_Z"][:, 1], loads.forces_n[:, i, 2])
    assert cload.read_text().count("*CLOAD") == 3 * len(loads.nodes)
    pvd = fe.write_vtk_series(loads, tmp_path / "vtk")
    mesh = meshio.read(pvd.parent / "muscle_loads_0003.vtu")
    traction = mesh.cell_data["traction"][0]  # N/mm²
    area_mm2 = area * 1e6
    assert area_mm2 @ traction == pytest.approx(forces[3].sum(axis=0), rel=1e-9)
    assert mesh.points == pytest.approx(surface.points_m * 1e3)


def test_point_loads_at_the_nearest_nodes():
    surface = _square(0.02, n=4)
    lines = _square_lines()
    loads = fe.point_loads(lines, surface)
    corners = {
        int(np.argmin(np.linalg.norm(surface.points_m - p, axis=1))) for p in lines.points_m[0]
    }
    assert set(loads.nodes.tolist()) == corners
    assert loads.forces_n.sum(axis=1) == pytest.approx(lines.forces_n.sum(axis=1), rel=1e-14)


def test_attachment_too_far_from_the_surface():
    surface = _square()
    lines = _square_lines()
    far = fe.MuscleLines(
        lines.bone,
        lines.time_s,
        lines.names,
        lines.groups,
        lines.points_m + np.array([0.0, 0.0, 0.008]),
        lines.other_points_m,
        lines.forces_n,
    )
    with pytest.raises(ValueError, match=r"the attachment point of 'm_0' lies 8 mm from the bone"):
        fe.point_loads(far, surface, tolerance_m=0.005)
    with pytest.raises(ValueError, match=r"beyond the tolerance of 5 mm \(4 elements in all"):
        fe.distributed_loads(far, surface)
    with pytest.raises(ValueError, match=r"no face within 1 mm of the attachment of 'm'"):
        fe.distributed_loads(
            fe.MuscleLines(
                lines.bone,
                lines.time_s,
                lines.names,
                lines.groups,
                lines.points_m + np.array([0.003, 0.003, 0.0]),
                lines.other_points_m,
                lines.forces_n,
            ),
            surface,
            patch_radius_m=0.001,
        )


def test_closest_points_by_hand():
    surface = _square(0.02, n=2)
    d, p = fe.closest_points(surface, [[0.005, 0.005, 0.01], [0.03, 0.0, 0.0], [0.03, 0.03, -0.01]])
    assert d == pytest.approx([0.01, 0.01, np.sqrt(2e-4 + 1e-4)])
    assert p[1] == pytest.approx([0.02, 0.0, 0.0])


def test_muscle_lines_of_a_solve(rigid_default, tmp_path):
    problem, stance, res = rigid_default
    geometry = fe.stance_geometry(
        stance, res.muscle_names, fe.leg_segments(problem.model), res.muscle_groups
    )
    on_femur = geometry.on("femur")
    lines = fe.muscle_lines(res, geometry, bone="femur", elements=on_femur)
    assert lines.names == tuple(on_femur)
    model = problem.model
    fixed = np.array(
        [m.path[m.crossing_index].xyz_m for m in model.muscles if m.name in set(on_femur)]
    )
    assert lines.points_m == pytest.approx(
        np.repeat(fixed[None], res.n_instants, axis=0), abs=1e-12
    )
    idx = [res.muscle_names.index(n) for n in on_femur]
    assert np.linalg.norm(lines.forces_n, axis=2) == pytest.approx(
        np.maximum(res.forces_n[:, idx], 0)
    )
    hip = [n for n, s in zip(res.muscle_names, geometry.leg_segments, strict=True) if s != "none"]
    pelvis = fe.muscle_lines(res, stance, bone="pelvis", elements=hip)
    assert pelvis.forces_n.sum(axis=1) == pytest.approx(
        -np.einsum(
            "kij,kmj->kmi",
            np.array([ld.femur_rotation for ld in stance.loads]),
            fe.muscle_lines(res, stance, bone="femur", elements=hip).forces_n,
        ).sum(axis=1)
    )
    fe.write_stance_geometry(geometry, tmp_path)
    back = fe.read_stance_geometry(tmp_path)
    assert back.names == geometry.names and back.leg_segments == geometry.leg_segments
    assert back.groups == res.muscle_groups
    for key in ("time_s", "pelvis_points_m", "leg_points_m", "femur_rotation"):
        assert np.array_equal(getattr(back, key), getattr(geometry, key)), key
    flat = geometry.leg_points_m.copy()
    flat[:, 0] = geometry.pelvis_points_m[:, 0]  # as a muscle below the hip has
    with pytest.raises(ValueError, match=r"have no hip-crossing segment"):
        fe.muscle_lines(res, replace(geometry, leg_points_m=flat), elements=hip)
    with pytest.raises(ValueError, match=r"unknown bone 'tibia'"):
        fe.muscle_lines(res, stance, bone="tibia")
    with pytest.raises(ValueError, match=r"no muscle or element called \['plantaris'\]"):
        fe.muscle_lines(res, stance, elements=["plantaris"])
    sq = _square()
    for name in ("square.vtk", "square.stl"):
        path = tmp_path / name
        meshio.write(path, meshio.Mesh(sq.points_m * 1e3, [("triangle", sq.faces)]))
        back = fe.read_bone_surface(path, unit="mm")
        assert back.areas_m2.sum() == pytest.approx(sq.areas_m2.sum()) and back.unit == "mm"
    assert back.points_m[back.faces] == pytest.approx(sq.points_m[sq.faces], abs=1e-9)
    with pytest.raises(ValueError, match=r"unknown length unit 'cm'"):
        fe.read_bone_surface(path, unit="cm")


def _patch_soup(points_m, radius=0.006, sides=8):
    """A surface of small hexagonal fans, one around each point (normal radial from the head
    centre), in mm."""
    pts, faces = [], []
    for p in np.unique(np.round(points_m, 12), axis=0):
        n = p / np.linalg.norm(p)
        u = np.cross(n, [0.0, 0.0, 1.0] if abs(n[2]) < 0.9 else [1.0, 0.0, 0.0])
        u /= np.linalg.norm(u)
        v = np.cross(n, u)
        base = len(pts)
        pts.append(p)
        for i in range(sides):
            t = 2 * np.pi * i / sides
            pts.append(p + radius * (np.cos(t) * u + np.sin(t) * v))
            faces.append([base, base + 1 + i, base + 1 + (i + 1) % sides])
    return np.array(pts) * 1e3, np.array(faces)


def test_export_script_from_a_results_folder(rigid_default, tmp_path):
    from hipocp.io import write_results
    from problems.export_fe_loads import main

    problem, stance, res = rigid_default
    folder = tmp_path / "results"
    write_results(res, folder, prefix="rigid_")
    model = problem.model
    femur_pts = np.array(
        [
            m.path[m.crossing_index].xyz_m
            for m in model.muscles
            if m.path[m.crossing_index].segment == "femur"
        ]
    )
    pts, faces = _patch_soup(femur_pts)
    mesh = tmp_path / "femur.vtk"
    meshio.write(mesh, meshio.Mesh(pts, [("triangle", faces)]))
    out = tmp_path / "fe"
    for loads in ("distributed", "point"):
        summary = main(
            [
                "--results",
                str(folder),
                "--prefix",
                "rigid_",
                "--out",
                str(out),
                "--frame",
                "femur",
                "--mesh",
                str(mesh),
                "--loads",
                loads,
                "--patch-radius-mm",
                "8",
            ]
        )
        assert summary["max_resultant_error_rel"] < 1e-9
        assert summary["elements"] == [
            m.name for m in model.muscles if m.path[m.crossing_index].segment == "femur"
        ]
    # the results tables hold 9 significant digits; the exports reproduce the tables exactly
    from hipocp.io import read_table

    header, table = read_table(folder / "rigid_hcf.csv")
    curves = fe.read_febio_load_curves(out / "hip_loads.feb")
    assert np.array_equal(curves["hcf_x_n"][:, 1], table[:, header.index("hcf_femur_x_n")])
    assert curves["hcf_x_n"][:, 1] == pytest.approx(res.hcf_femur_n[:, 0], rel=1e-8)
    back = fe.read_abaqus_amplitudes(out / "abaqus" / "hip_loads_amplitudes.inp")
    assert np.array_equal(back["hip_rotation_rad"][:, 1], res.hip_angles_rad[:, 2])
    assert (out / "vtk" / "muscle_loads.pvd").exists()
    with pytest.raises(ValueError, match=r"unknown export frame 'tibia'"):
        main(
            ["--results", str(folder), "--prefix", "rigid_", "--out", str(out), "--frame", "tibia"]
        )


def test_export_refuses_failed_instants_and_never_writes_nan(rigid_default, tmp_path, capsys):
    from hipocp import cli
    from hipocp.io import write_results
    from problems.export_fe_loads import main

    _, _, res = rigid_default
    folder = tmp_path / "results"
    write_results(res, folder, prefix="rigid_")
    solver = folder / "rigid_solver.csv"
    rows = solver.read_text().splitlines()
    cells = rows[3].split(",")
    cells[2], cells[3] = "0", "Ipopt: Maximum_Iterations_Exceeded"
    rows[3] = ",".join(cells)
    solver.write_text("\n".join(rows) + "\n")
    out = tmp_path / "fe"
    argv = ["--results", str(folder), "--prefix", "rigid_", "--out", str(out)]
    assert cli.run(main, argv) == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "rigid_solver.csv: 1 of 9 instants were not solved (25 %" in err[0]
    assert "--include-failed" in err[0] and not out.exists()
    summary = main(argv + ["--include-failed"])
    assert summary["n_instants"] == 9 and (out / "hip_loads.feb").is_file()
    forces = folder / "rigid_muscle_forces.csv"
    rows = forces.read_text().splitlines()
    rows[2] = ",".join(rows[2].split(",")[:-1] + ["nan"])
    forces.write_text("\n".join(rows) + "\n")
    before = sorted(p.read_bytes() for p in out.rglob("*") if p.is_file())
    assert cli.run(main, argv + ["--include-failed"]) == 3
    assert "rigid_muscle_forces.csv: non-finite value at 12 % of stance" in capsys.readouterr().err
    assert sorted(p.read_bytes() for p in out.rglob("*") if p.is_file()) == before
    with pytest.raises(ValueError, match="non-finite value"):
        fe._num(float("nan"))
