"""The finite-element contact reference: meshes, result reading, metrics, the closed-form
check (needs gmsh and CalculiX) and the comparison's bookkeeping."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from hipocp.contact.fe import split_quadratic, surface_integrals
from hipocp.contact.fe_compare import (
    ContactMetrics,
    compare_row,
    fit_modulus_factor,
    reduced_at_force,
    stance_instants,
    summarise,
    with_modulus_factor,
    write_comparison,
)
from hipocp.contact.foundation import Cartilage
from hipocp.generic.cartilage import lunate_surface

gmsh = pytest.importorskip("gmsh", reason="gmsh not installed (pip install -e '.[fe]')")
needs_ccx = pytest.mark.skipif(
    shutil.which("ccx") is None,
    reason="CalculiX (ccx) not on PATH (Debian: apt-get install calculix-ccx)",
)

from hipocp.contact.fe_mesh import (  # noqa: E402  (after the gmsh check)
    flat_layer,
    generic_layers,
    tetrahedralise,
)


def test_tetrahedralised_layers_fill_their_volume():
    h, radius = 1.0e-3, 5.0e-3
    mesh = tetrahedralise(flat_layer(radius_m=radius, thickness_m=h, size_m=0.8e-3))
    assert np.all(mesh.volumes_m3 > 0)
    # the disc is a polygon of rings: its area is within 1 % of the circle's
    assert mesh.volumes_m3.sum() == pytest.approx(np.pi * radius**2 * h, rel=0.01)
    ac, _ = generic_layers(size_m=3e-3, fossa=False, coverage_deg=90.0)
    shell = tetrahedralise(ac)
    r0, r1 = 0.0255, 0.0275
    hemisphere = 2.0 * np.pi / 3.0 * (r1**3 - r0**3)
    assert shell.volumes_m3.sum() == pytest.approx(hemisphere, rel=0.02)


def test_too_thin_layer_is_refused_with_its_name():
    thin = flat_layer(radius_m=5e-3, thickness_m=1e-6, size_m=1e-3)
    with pytest.raises(ValueError, match="thin layer.*too thin"):
        tetrahedralise(thin, source="thin layer")


def test_open_surface_is_refused():
    sheet = lunate_surface(n_faces=200)
    with pytest.raises(ValueError, match="cup sheet: the layer surface is not closed"):
        tetrahedralise(sheet, source="cup sheet")


def test_surface_integrals_of_a_linear_field_are_exact():
    # unit square in z = 0, two triangles, p = 1 + x: load 1.5, centre x = (1/2 + 1/3)/1.5
    pts = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    out = surface_integrals(pts, faces, 1.0 + pts[:, 0])
    assert out["load"] == pytest.approx(1.5)
    assert out["centre"][0] == pytest.approx((0.5 + 1.0 / 3.0) / 1.5)
    assert out["centre"][1] == pytest.approx(0.5)
    assert out["area"] == pytest.approx(1.0)
    assert out["peak"] == 2.0
    # both triangles face +z: the resultant is the load along +z
    assert out["resultant"] == pytest.approx([0.0, 0.0, 1.5])
    # the area may be restricted to the nodes in contact
    closed = np.array([True, True, False, False])
    assert surface_integrals(pts, faces, 1.0 + pts[:, 0], loaded=closed)["area"] == pytest.approx(
        0.5
    )
    # the four sub-triangles of a 6-node triangle tile it
    six = np.array([[0, 1, 2, 3, 4, 5]])
    corners = np.array([[0.0, 0, 0], [2, 0, 0], [0, 2, 0]])
    mids = 0.5 * (corners + corners[[1, 2, 0]])
    sub = split_quadratic(six)
    x = np.concatenate([corners, mids])[sub]
    area = 0.5 * np.linalg.norm(np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0]), axis=1)
    assert area == pytest.approx([0.5] * 4)


def test_stance_instants_pick_the_peaks_and_the_valley():
    t = np.linspace(0, 1, 101)
    curve = np.exp(-(((t - 0.2) / 0.1) ** 2)) + 0.9 * np.exp(-(((t - 0.75) / 0.1) ** 2)) + 0.3
    picks = stance_instants(curve)
    assert picks["heel_strike"] == 0 and picks["toe_off"] == 100
    assert picks["first_peak"] == 20 and picks["second_peak"] == 75
    assert 40 <= picks["mid_stance"] <= 55
    assert len(set(picks.values())) == 8
    with pytest.raises(ValueError, match="at least 8"):
        stance_instants(curve[:5])


@pytest.fixture(scope="module")
def generic_reduced() -> Cartilage:
    return Cartilage(
        mesh=lunate_surface(thickness_m=0.5e-3, n_faces=1200),
        thickness_m=4e-3,
        modulus_pa=12e6,
        poisson=0.49,
        clearance_m=0.5e-3,
    )


def test_reduced_contact_carries_the_force_and_a_fitted_factor_is_recovered(generic_reduced):
    force = np.array([600.0, -2200.0, 350.0])
    m = reduced_at_force(generic_reduced, force)
    assert m.force_on_head_n == pytest.approx(force, rel=1e-8)
    # the reduced peak of a 0.3 times softer cartilage, taken as the "FE" peak: the fit finds 0.3
    soft = reduced_at_force(with_modulus_factor(generic_reduced, 0.3), force).peak_pressure_pa
    assert fit_modulus_factor(generic_reduced, force, soft) == pytest.approx(0.3, rel=1e-4)
    with pytest.raises(ValueError, match="no modulus factor"):
        fit_modulus_factor(generic_reduced, force, 1e3 * m.peak_pressure_pa)


def test_comparison_table_and_summary_leave_the_calibration_instant_out(tmp_path):
    def metrics(peak, area, x):
        return ContactMetrics(
            peak * 1e6,
            peak * 5e5,
            area * 1e-6,
            np.array([x, 0, 0]) * 1e-3,
            np.zeros(3),
            np.array([0, 0, 1000.0]),
        )

    rows = [
        compare_row("first_peak", 17, metrics(5.0, 800, 1.0), metrics(5.0, 1000, 0.0)),
        compare_row("mid_stance", 36, metrics(4.4, 900, 2.0), metrics(4.0, 1000, 0.5)),
    ]
    assert rows[1]["peak_pressure_err_pct"] == pytest.approx(10.0)
    assert rows[1]["contact_area_err_pct"] == pytest.approx(-10.0)
    assert rows[1]["cop_err_mm"] == pytest.approx(1.5)
    summary = summarise(rows, {"modulus_factor": 0.5, "instant": "first_peak"})
    assert summary["validation_instants"] == ["mid_stance"]
    assert summary["contact_area_err_pct_max"] == pytest.approx(10.0)
    write_comparison(rows, summary, tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["contact_vs_fe.csv", "summary.json"]
    assert json.loads((tmp_path / "summary.json").read_text())["cop_err_mm_max"] == 1.5
    lines = (tmp_path / "contact_vs_fe.csv").read_text().splitlines()
    assert len(lines) == 3 and lines[0].startswith("instant,index,reduced_peak_pressure_mpa")


def test_script_refuses_a_femoral_layer_alone(tmp_path):
    from problems.contact_vs_fe import main

    with pytest.raises(SystemExit, match="needs --cartilage"):
        main(["--out", str(tmp_path), "--femoral-cartilage", "fc.stl"])
    assert not any(tmp_path.iterdir())


@needs_ccx
def test_thin_bonded_layer_matches_the_closed_form(tmp_path):
    from hipocp.contact.fe import loaded_area_m2
    from hipocp.contact.fe_verify import thin_layer_case

    result, closed = thin_layer_case(size_m=1.0e-3, workdir=tmp_path)
    # force balance: the load, the fixed side's reaction and the integrated pressure
    assert result.reaction_n == pytest.approx(result.force_on_head_n, rel=1e-4, abs=1e-3)
    assert result.info["contact_load_from_pressure_n"] == pytest.approx(200.0, rel=0.03)
    # thin-layer theory neglects terms of order (h/a)^2 ~ 1.5 % here
    assert -result.translation_m[2] == pytest.approx(closed["approach_m"], rel=0.03)
    assert result.peak_pressure_pa == pytest.approx(closed["peak_pressure_pa"], rel=0.03)
    # where p > 10 % of the peak the foundation gives 0.9 of its contact area; the low tail
    # beyond (shear spreads it over about one thickness) is what the closed form lacks
    a10 = loaded_area_m2(result, 0.1 * closed["peak_pressure_pa"])
    assert a10 == pytest.approx(0.9 * closed["contact_area_m2"], rel=0.05)
    assert np.linalg.norm(result.pressure_centre_m[:2]) < 0.05e-3
    # the finished run is read back, not solved again, with the same pressures and load
    again, _ = thin_layer_case(size_m=1.0e-3, workdir=tmp_path, reuse=True)
    assert np.isnan(again.wall_time_s)
    assert again.node_pressure_pa == pytest.approx(result.node_pressure_pa)
    assert again.load_n == pytest.approx(result.load_n)


def test_midside_nodes_follow_the_spheres_of_a_spherical_layer():
    from hipocp.contact.fe import _quadratic

    ac, _ = generic_layers(size_m=4e-3)
    mesh = tetrahedralise(ac)
    r = np.linalg.norm(mesh.points_m, axis=1)
    for radial in (False, True):
        pts, conn = _quadratic(mesh, np.zeros(3), radial)
        ends = mesh.points_m[conn[:, [0, 1]]]
        mid = pts[conn[:, 4]]
        mean_r = 0.5 * np.linalg.norm(ends, axis=2).sum(axis=1)
        on_sphere = np.abs(np.diff(r[conn[:, [0, 1]]], axis=1)[:, 0]) < 1e-12
        assert np.linalg.norm(mid[on_sphere], axis=1) == pytest.approx(mean_r[on_sphere])
        if radial:  # every edge, not only those on a sphere
            assert np.linalg.norm(mid, axis=1) == pytest.approx(mean_r)


def test_offset_sheet_copies_the_face_and_extends_it_by_one_ring():
    from hipocp.contact.fe_mesh import offset_sheet, prism_shell, sheet_rim

    # a flat 4 x 4 grid of unit squares in z = 0, normals +z, gaps 0 .. 0.3 along x
    xs, ys = np.meshgrid(np.arange(5.0), np.arange(5.0), indexing="ij")
    pts = np.column_stack([xs.ravel(), ys.ravel(), np.zeros(25)])
    idx = np.arange(25).reshape(5, 5)
    quads = [
        (idx[i, j], idx[i + 1, j], idx[i + 1, j + 1], idx[i, j + 1])
        for i in range(4)
        for j in range(4)
    ]
    faces = np.array([f for a, b, c, d in quads for f in ((a, b, c), (a, c, d))])
    normals = np.tile([0.0, 0.0, 1.0], (25, 1))
    gap = 0.1 * pts[:, 0] / 4 * 3
    out, out_faces = offset_sheet(pts, faces, normals, gap)
    # the copy: every vertex moved along its normal by its gap
    assert out[:25] == pytest.approx(pts + gap[:, None] * normals)
    # one ring: two triangles per boundary edge, one new vertex per boundary vertex, one
    # mean edge (here about 1.1) outside the grid, with its boundary vertex's gap
    rim = sheet_rim(faces)
    assert len(out_faces) == len(faces) + 2 * len(rim) and len(out) == 25 + 16
    ring = out[25:]
    outside = np.maximum(np.abs(ring[:, 0] - 2.0), np.abs(ring[:, 1] - 2.0)) - 2.0
    assert np.all(outside > 0.5)
    assert np.all(ring[:, 2] >= 0) and ring[:, 2].max() == pytest.approx(0.3)
    # consistently oriented: every interior edge is used once in each direction
    e = np.concatenate([out_faces[:, [0, 1]], out_faces[:, [1, 2]], out_faces[:, [2, 0]]])
    assert len({tuple(x) for x in e}) == len(e)
    with pytest.raises(ValueError, match="gap must be finite and >= 0"):
        offset_sheet(pts, faces, normals, gap - 0.05)
    # the rigid shell behind it: positive prisms' tets filling area x thickness
    shell = prism_shell(faces, pts - [0, 0, 0.5], pts)
    assert np.all(shell.volumes_m3 > 0)
    assert shell.volumes_m3.sum() == pytest.approx(16 * 0.5)
    # its boundary holds the sheet's triangles
    bnd = {tuple(sorted(t)) for t in shell.boundary_triangles()}
    assert {tuple(sorted(t)) for t in faces} <= bnd


def test_corner_field_is_linear_between_the_corners_and_the_excess_is_measured():
    from hipocp.contact.fe import corner_interpolated, midside_excess

    # one 6-node triangle: corners 0-2, midsides of edges 0-1, 1-2, 2-0
    faces6 = np.array([[0, 1, 2, 3, 4, 5]])
    p = np.array([2.0, 4.0, 6.0, 3.6, 5.5, 4.4])  # midsides 20 %, 10 %, 10 % above linear
    q = corner_interpolated(faces6, p)
    assert q == pytest.approx([2.0, 4.0, 6.0, 3.0, 5.0, 4.0])
    assert p[:3] == pytest.approx([2.0, 4.0, 6.0])  # the input is left as it was
    # edges whose corners' mean exceeds half the peak (6.0 * 0.5 = 3): 1-2 (5.0), 2-0 (4.0)
    assert midside_excess(faces6, p) == pytest.approx(1.1)
    assert midside_excess(faces6, q) == pytest.approx(1.0)


@needs_ccx
def test_corner_field_carries_the_load_of_a_nearly_incompressible_layer(tmp_path):
    """A bonded layer at nu = 0.49 under a rigid sphere: the 10-node tetrahedra's midside
    nodes oscillate (their normal stress well above the mean of their edge's corners), so
    the all-node field integrates to far more than the load; the reported corner field
    carries the load. At nu = 0.3 there is no oscillation and the two fields agree."""
    from hipocp.contact.fe_verify import thin_layer_case

    incompressible, _ = thin_layer_case(poisson=0.49, size_m=1.5e-3, workdir=tmp_path / "a")
    everywhere = incompressible.info["stress_field"]
    assert incompressible.info["stress_midside_excess"] > 1.08
    assert everywhere["resultant_err_pct"] > 8.0
    assert incompressible.info["pressure_resultant_err_pct"] < 2.5
    assert incompressible.peak_pressure_pa < 0.9 * everywhere["peak_pressure_mpa"] * 1e6
    compressible, _ = thin_layer_case(poisson=0.3, size_m=1.5e-3, workdir=tmp_path / "b")
    assert compressible.info["stress_midside_excess"] == pytest.approx(1.0, abs=0.01)
    assert compressible.peak_pressure_pa == pytest.approx(
        compressible.info["stress_field"]["peak_pressure_mpa"] * 1e6, rel=0.01
    )


@needs_ccx
def test_corner_field_of_a_wide_incompressible_layer_is_the_thin_layer_theory(tmp_path):
    """h = 1 mm, R = 250 mm, 200 N, nu = 0.49, on a disc of 14 mm radius (the contact about
    6 mm across in radius): the FE's corner field against the thin bonded layer, derived and
    checked on its own against the exact layer symbol (test_thin_layer.py); the all-node
    field peaks well above both."""
    from shared_inputs import disc_cartilage, disc_mesh

    from hipocp.contact.fe_verify import thin_layer_case
    from hipocp.contact.thin_layer import contact_summary, thin_layer, thin_layer_at_force

    fe, _ = thin_layer_case(
        poisson=0.49, size_m=1.5e-3, disc_radius_m=14e-3, workdir=tmp_path, reuse=False
    )
    cart = disc_cartilage(
        disc_mesh(14e-3, 0.5e-3), head_radius_m=0.25, thickness_m=1e-3, poisson=0.49
    )
    layer = thin_layer(cart, curvature=False)
    state = thin_layer_at_force(layer, np.array([0.0, 0.0, 200.0]))
    thin = contact_summary(layer, state)
    assert fe.peak_pressure_pa == pytest.approx(thin["peak_pressure_pa"], rel=0.04)
    assert -fe.translation_m[2] == pytest.approx(-state.translation_m[2], rel=0.05)
    assert fe.contact_area_m2 == pytest.approx(thin["contact_area_m2"], rel=0.15)
    assert fe.info["pressure_resultant_err_pct"] < 1.5
    assert fe.info["stress_field"]["peak_pressure_mpa"] * 1e6 > 1.12 * fe.peak_pressure_pa


@needs_ccx
def test_touching_pair_carries_the_load_it_is_given(tmp_path):
    """Segmented-like surfaces that touch and interpenetrate at zero translation: with the
    offset master and the layer's normal stress as the pressure, the pressure field's
    resultant is the force carried."""
    from hipocp.contact.fe_verify import touching_pair_case

    result, info = touching_pair_case(workdir=tmp_path)
    gap = info["gap_m"]
    # the femoral triangulation interpenetrates the cup's: clipped to touching there
    assert 0.1 < np.mean(gap == 0) < 0.9 and gap.max() < 0.02e-3
    force = result.force_on_head_n
    assert result.reaction_n == pytest.approx(force, rel=1e-4, abs=1e-3)
    assert np.linalg.norm(force) == pytest.approx(300.0, rel=1e-4)
    resultant = np.array(result.info["pressure_resultant_n"])
    assert np.linalg.norm(resultant - force) < 0.02 * np.linalg.norm(force)
    assert result.info["pressure_resultant_err_pct"] < 2.0
    # the congruent cap under 300 N: about the mean pressure F / projected area, no spikes
    projected = np.pi * (0.025 * np.sin(np.radians(40.0))) ** 2
    assert 1.0 < result.peak_pressure_pa / (300.0 / projected) < 2.0


def test_segmented_pairs_from_other_hips_or_units_are_refused(tmp_path):
    from hipocp.contact.fe_compare import file_pair
    from problems.contact_vs_fe import main
    from tests.test_cartilage_io import layer, write_stl

    points, faces, _ = layer()
    ac = write_stl(tmp_path / "ac.stl", points, faces)
    head_pts, head_faces, _ = layer(
        r_in=26.2, r_out=27.8, theta_deg=(0.0, 120.0), n_theta=20, n_phi=48
    )
    far = write_stl(tmp_path / "far.stl", head_pts + [30.0, 0, 0], head_faces)
    with pytest.raises(ValueError, match=r"far\.stl.*same hip"):
        file_pair(ac, far, frame="pelvis")
    in_m = write_stl(tmp_path / "fc_m.stl", head_pts * 1e-3, head_faces)
    with pytest.raises(ValueError, match=r"fc_m\.stl: the mesh units disagree"):
        file_pair(ac, in_m, frame="pelvis")
    # the script stops before writing anything
    out = tmp_path / "out"
    with pytest.raises(ValueError, match="same hip"):
        main(["--out", str(out), "--cartilage", str(ac), "--femoral-cartilage", str(far)])
    assert not out.exists() or not any(out.iterdir())


def test_normal_stress_is_the_traction_along_the_vertex_normals():
    from hipocp.contact.fe import FEModel, normal_stress
    from hipocp.contact.fe_mesh import TetMesh

    # two triangles of the plane x + y = 0 (normal (1, 1, 0)/sqrt 2), stress given in MPa
    pts = np.array([[0.0, 0, 0], [1, -1, 0], [1, -1, 1], [0, 0, 1]])
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    ids = np.array([11, 12, 13, 14])
    # sigma_xx = -2, sigma_yy = -4, sigma_xy = -1: n.sigma.n = (-2 - 4 - 2) / 2 = -4 MPa
    stress = {k: np.array([-2.0, -4.0, 0.0, -1.0, 0.0, 0.0]) for k in ids[:3]}
    p = normal_stress(pts, faces, ids, stress)
    assert p[:3] == pytest.approx(4.0e6) and p[3] == 0.0  # node 14 has no value
    mesh = TetMesh(points_m=np.eye(4)[:, :3], tets=np.array([[0, 1, 2, 3]]))
    with pytest.raises(ValueError, match="pressure must be one of"):
        FEModel(cup=mesh, head=mesh, pressure="cpress")
