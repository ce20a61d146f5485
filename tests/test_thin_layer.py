"""The thin bonded layer contact: exact layer symbol, analytic limits, the QP's optimality."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize
from shared_inputs import disc_cartilage, disc_mesh

from hipocp.contact.fe_compare import reduced_at_force
from hipocp.contact.foundation import Cartilage, SurfaceMesh, contact_state, penetration
from hipocp.contact.layer_compliance import subdivided
from hipocp.contact.thin_layer import (
    contact_summary,
    lame,
    layer_compliance_symbol,
    solve_pressure,
    symbol_coefficients,
    thin_layer,
    thin_layer_at_force,
    thin_layer_state,
)
from hipocp.generic.cartilage import lunate_surface


def test_exact_layer_symbol_limits_and_expansion():
    # long waves: confined compression h/K; short waves: the half-space 2(1-nu^2)/(E k)
    h, e, nu = 2e-3, 10e6, 0.45
    lam, mu = lame(e, nu)
    k_agg = lam + 2 * mu
    assert layer_compliance_symbol(1e-3 / h, h, e, nu) == pytest.approx(h / k_agg, rel=1e-5)
    k = 40 / h
    half_space = 2 * (1 - nu**2) / (e * k)
    assert layer_compliance_symbol(k, h, e, nu) == pytest.approx(half_space, rel=1e-6)
    # the closed-form second-order coefficient is the exact symbol's
    for nu in (0.4, 0.45, 0.49):
        c2, c4 = symbol_coefficients(nu)
        lam, mu = lame(1.0, nu)
        kh = 0.02
        s = layer_compliance_symbol(kh, 1.0, 1.0, nu) * (lam + 2 * mu) - 1
        assert s == pytest.approx(c2 * kh**2 + c4 * kh**4, rel=1e-6)
        assert c4 < 0


def test_pade_symbol_follows_the_exact_one_where_the_second_order_one_fails():
    nu = 0.49
    c2, c4 = symbol_coefficients(nu)
    beta = -c4 / c2
    alpha = c2 + beta
    lam, mu = lame(1.0, nu)
    for kh in (0.1, 0.3, 0.5, 1.0, 1.5):
        exact = layer_compliance_symbol(kh, 1.0, 1.0, nu) * (lam + 2 * mu)
        pade = (1 + alpha * kh**2) / (1 + beta * kh**2)
        assert pade == pytest.approx(exact, rel=0.01)
    exact = layer_compliance_symbol(0.5, 1.0, 1.0, nu) * (lam + 2 * mu)
    assert 1 + c2 * 0.25 > 1.3 * exact  # the second-order model: 32 % too compliant


def test_foundation_model_is_the_elastic_foundation():
    cart = Cartilage(
        mesh=lunate_surface(head_radius_m=0.025, thickness_m=0.5e-3, n_faces=1200),
        head_radius_m=0.025,
        thickness_m=4e-3,
        clearance_m=0.5e-3,
        name="generic",
    )
    force = np.array([-300.0, -2000.0, 400.0])
    ref = reduced_at_force(cart, force)
    layer = thin_layer(cart, model="foundation")
    state = thin_layer_at_force(layer, force)
    # the same springs, on the vertices: p = K d / h with the vertex-averaged penetration
    d, _ = penetration(cart, state.translation_m)
    springs = cart.aggregate_modulus_pa * np.maximum(layer.average @ d, 0) / cart.thickness_m
    np.testing.assert_allclose(state.pressure_pa, springs, rtol=1e-9, atol=1e-9 * springs.max())
    # and the same contact as the foundation on the faces, to the discretisation
    np.testing.assert_allclose(state.translation_m, ref.translation_m, rtol=0.01)
    p_ref, _, _ = contact_state(cart, ref.translation_m, smooth=False)
    assert state.pressure_pa.max() == pytest.approx(p_ref.max(), rel=0.03)


@pytest.mark.parametrize("model", ["second_order", "pade"])
def test_thin_compressible_layer_tends_to_the_foundation(model):
    # nu = 0.45, h = 0.2 mm: l = 0.3 mm against a contact radius of 10 mm; a pressure
    # spread of order (l/a)^2 = 0.1 % inside, a boundary layer l wide at the contact edge
    mesh = disc_mesh(13e-3, 0.8e-3)
    cart = disc_cartilage(mesh, head_radius_m=0.5, thickness_m=0.2e-3, poisson=0.45)
    layer = thin_layer(cart, model=model)
    d = 0.1e-3 - np.linalg.norm(layer.points_m, axis=1) ** 2 / (2 * 0.5)
    winkler = cart.aggregate_modulus_pa * np.maximum(d, 0) / cart.thickness_m
    assert layer.lateral_length_m == pytest.approx(0.295e-3, rel=0.01)
    area = layer.vertex_areas_m2
    sol = solve_pressure(layer.compliance, area, d)
    assert sol.pressure_pa.max() == pytest.approx(winkler.max(), rel=0.005)
    assert sol.pressure_pa @ area == pytest.approx(winkler @ area, rel=0.01)


def incompressible_paraboloid(spacing_m, model):
    """Disc, R = 1 m, h = 2 mm, nu -> 1/2, d = delta - r^2/(2R): numerical against closed form
    p = 3 mu (a^2 - r^2)^2 / (32 R h^3), a^2 = 4 R delta."""
    radius, h, delta = 1.0, 2e-3, 0.1e-3
    mesh = disc_mesh(24e-3, spacing_m)
    cart = disc_cartilage(mesh, head_radius_m=radius, thickness_m=h, poisson=0.499995)
    layer = thin_layer(cart, model=model)
    r2 = np.sum(layer.points_m**2, axis=1)
    area = layer.vertex_areas_m2
    sol = solve_pressure(layer.compliance, area, delta - r2 / 2)
    mu = lame(cart.modulus_pa, cart.poisson)[1]
    a2 = 4 * radius * delta
    exact = {
        "peak": 3 * mu * a2**2 / (32 * radius * h**3),
        "load": np.pi * mu * a2**3 / (32 * radius * h**3),
        "a": np.sqrt(a2),
    }
    p = sol.pressure_pa
    # contact radius from the pressure-weighted mean of (a^2 - r^2): for the closed form
    # the mean of r^2 weighted by p is a^2 / 4
    a_num = np.sqrt(4 * (p * area) @ r2 / (p @ area))
    return {
        "peak": p.max() / exact["peak"] - 1,
        "load": p @ area / exact["load"] - 1,
        "a": a_num / exact["a"] - 1,
    }


def test_incompressible_paraboloid_converges_to_the_closed_form():
    coarse = incompressible_paraboloid(2e-3, "second_order")
    fine = incompressible_paraboloid(1e-3, "second_order")
    for key in ("peak", "load", "a"):
        assert abs(fine[key]) < 0.01, (key, fine)
        assert abs(fine[key]) < abs(coarse[key]) + 1e-3, (key, coarse, fine)


@pytest.fixture(scope="module")
def generic():
    return Cartilage(
        mesh=lunate_surface(head_radius_m=0.025, thickness_m=0.5e-3, n_faces=900),
        head_radius_m=0.025,
        thickness_m=4e-3,
        clearance_m=0.5e-3,
        name="generic",
    )


@pytest.mark.parametrize("model", ["second_order", "pade"])
def test_qp_optimality_recomputed_outside_the_solver(generic, model):
    layer = thin_layer(generic, model=model)
    force = np.array([-200.0, -2200.0, 300.0])
    state = thin_layer_at_force(layer, force)
    np.testing.assert_allclose(state.force_n, force, rtol=1e-8)
    np.testing.assert_array_equal(state.moment_nm, np.zeros(3))  # spherical head
    d, _ = penetration(generic, state.translation_m)
    d = layer.average @ d
    area = layer.vertex_areas_m2
    p = state.pressure_pa
    c = layer.compliance
    gap = (c @ p - area * d) / area  # deformed gap (m)
    assert p.min() >= 0
    assert gap.min() > -1e-9 * generic.thickness_m
    assert np.abs(p * gap).max() < 1e-9 * p.max() * generic.thickness_m
    assert 0 < state.active.sum() < len(p)
    # an independent bound-constrained minimiser finds the same pressures
    dense = c.toarray()
    b = area * d
    scale = 1 / p.max()
    res = minimize(
        lambda x: (0.5 * x @ dense @ x - b @ x) * scale**-2 * 1e9,
        np.zeros_like(p),
        jac=lambda x: (dense @ x - b) * scale**-2 * 1e9,
        bounds=[(0, None)] * len(p),
        method="L-BFGS-B",
        options={"ftol": 1e-15, "gtol": 1e-12, "maxiter": 20000},
    )
    assert np.abs(res.x - p).max() < 2e-3 * p.max()


def test_force_jacobian_is_exact(generic):
    layer = thin_layer(generic, model="second_order")
    state = thin_layer_at_force(layer, np.array([-200.0, -2200.0, 300.0]))
    u, eps = state.translation_m, 1e-9
    fd = np.column_stack(
        [
            (
                thin_layer_state(layer, u + eps * e).force_n
                - thin_layer_state(layer, u - eps * e).force_n
            )
            / (2 * eps)
            for e in np.eye(3)
        ]
    )
    np.testing.assert_allclose(state.jacobian_n_per_m, fd, rtol=1e-4, atol=1e-4 * abs(fd).max())


def test_axisymmetric_load_keeps_the_centre_of_pressure_on_the_axis():
    mesh = disc_mesh(15e-3, 1.2e-3)
    cart = disc_cartilage(mesh, head_radius_m=0.3, thickness_m=2e-3, poisson=0.49)
    layer = thin_layer(cart)
    state = thin_layer_at_force(layer, np.array([0.0, 0.0, 300.0]))
    m = contact_summary(layer, state)
    cop = m["pressure_centre_m"]
    radius = np.sqrt(m["contact_area_m2"] / np.pi)
    assert m["load_from_pressure_n"] == pytest.approx(300.0, rel=0.01)
    assert np.linalg.norm(cop[:2]) < 2e-3 * radius
    # a sphere on a flat layer is in equilibrium with the pressure centred under its centre
    np.testing.assert_allclose(cop[:2], state.translation_m[:2], atol=1e-3 * radius)


def test_bad_input_is_refused(generic):
    from dataclasses import replace

    with pytest.raises(ValueError, match="linear elastic"):
        thin_layer(replace(generic, law="log"))
    with pytest.raises(ValueError, match="unknown thin-layer model"):
        thin_layer(generic, model="winkler")
    mesh = disc_mesh(5e-3, 1e-3)
    f = mesh.faces[np.argmin(np.linalg.norm(mesh.centroids_m, axis=1))]
    # a third face on an interior edge: the copy of a face with its third vertex lifted
    pts = np.vstack([mesh.points_m, mesh.points_m[f[2]] + [0.0, 0.0, 0.5e-3]])
    faces = np.vstack([mesh.faces, [f[0], f[1], len(mesh.points_m)]])
    bad = disc_cartilage(
        SurfaceMesh(points_m=pts, faces=faces), head_radius_m=0.3, thickness_m=2e-3, poisson=0.49
    )
    with pytest.raises(ValueError, match="shared by 3 faces"):
        thin_layer(bad)


def test_thin_layer_as_the_reduced_model_of_the_fe_comparison(generic):
    from hipocp.contact.fe_compare import (
        ContactMetrics,
        compare_row,
        fit_modulus_factor,
        reduced_metrics,
        summarise,
    )

    force = np.array([-200.0, -2200.0, 300.0])
    m = reduced_metrics(generic, force, reduced="thin_layer")
    np.testing.assert_allclose(m.force_on_head_n, force, rtol=1e-8)
    # on a sphere the pressure integral exceeds the resultant of the normal forces by the
    # spread of the normals over the patch (about 1/cos of its half-angle, 30-40 degrees)
    assert 1.0 < m.load_from_pressure_n / np.linalg.norm(force) < 1.2
    assert m.area_p10_m2 < m.contact_area_m2 < generic.mesh.areas_m2.sum()
    # a factor can still be fitted on the thin layer, and is recovered
    stiff = replace_modulus(generic, 2.0)
    target = reduced_metrics(stiff, force, reduced="thin_layer").peak_pressure_pa
    factor = fit_modulus_factor(generic, force, target, reduced="thin_layer")
    assert factor == pytest.approx(2.0, rel=1e-4)
    with pytest.raises(ValueError, match="unknown reduced model"):
        reduced_metrics(generic, force, reduced="winkler")
    # the row and the summary of the comparison
    fe = ContactMetrics(
        4.4e6, 2e6, 1e-3, np.zeros(3), np.zeros(3), np.array([0, 0, 2000.0]), 9e-4, 2200.0
    )
    row = compare_row("first_peak", 17, m, fe)
    assert row["peak_pressure_err_pct"] == pytest.approx(100 * (m.peak_pressure_pa / 4.4e6 - 1))
    summary = summarise([row], {"instant": None})
    assert summary["peak_pressure_err_pct_max"] == pytest.approx(abs(row["peak_pressure_err_pct"]))


def replace_modulus(cartilage, factor):
    from hipocp.contact.fe_compare import with_modulus_factor

    return with_modulus_factor(cartilage, factor)


def test_script_takes_the_reduced_model():
    from problems.contact_vs_fe import parse_args

    args = parse_args(["--out", "x"])
    assert args.reduced == "thin_layer" and args.calibrate_on is None
    assert parse_args(["--out", "x", "--reduced", "foundation"]).reduced == "foundation"
    with pytest.raises(SystemExit):
        parse_args(["--out", "x", "--reduced", "winkler"])


def test_pade_compliance_of_a_cosine_is_the_exact_layer_symbol():
    # p = cos(k x) on a flat layer h = 1 mm, kh = 0.5, nu = 0.49: the indentation in the
    # interior (away from the free edge, where p = 0) is S(k) cos(k x), S the exact symbol
    h, nu, k = 1e-3, 0.49, 0.5e3
    mesh = disc_mesh(12e-3, 0.5e-3)  # irregular; the error is 1.7 % at 0.8 mm, 0.8 % here
    cart = disc_cartilage(mesh, head_radius_m=1.0, thickness_m=h, poisson=nu)
    layer = thin_layer(cart, curvature=False)  # a flat layer
    x = layer.points_m
    p = np.cos(k * x[:, 0])
    indent = (layer.compliance @ p) / layer.vertex_areas_m2
    exact = layer_compliance_symbol(k, h, cart.modulus_pa, nu)
    inner = np.linalg.norm(x, axis=1) < 4e-3
    np.testing.assert_allclose(indent[inner], exact * p[inner], atol=0.012 * exact)
    # the foundation would give h/K, a third of it
    assert exact > 3 * h / cart.aggregate_modulus_pa


def test_two_layers_add_their_compliances():
    # a flat pair of layers h/2 + h/2 under a cosine: each bonded to its bone, frictionless
    # between them, so the indentation is twice that of one layer h/2, less than one layer h
    h, nu, k = 2e-3, 0.49, 0.25e3
    mesh = disc_mesh(12e-3, 0.6e-3)
    cart = disc_cartilage(mesh, head_radius_m=1.0, thickness_m=h, poisson=nu)
    two = thin_layer(cart, femoral_share=0.5, curvature=False)  # a flat layer
    x = two.points_m
    p = np.cos(k * x[:, 0])
    inner = np.linalg.norm(x, axis=1) < 4e-3
    indent = ((two.compliance @ p) / two.vertex_areas_m2)[inner]
    half = layer_compliance_symbol(k, h / 2, cart.modulus_pa, nu)
    np.testing.assert_allclose(indent, 2 * half * p[inner], atol=0.03 * half)
    assert 2 * half < 0.8 * layer_compliance_symbol(k, h, cart.modulus_pa, nu)
    one_half = thin_layer(
        disc_cartilage(mesh, head_radius_m=1.0, thickness_m=h / 2, poisson=nu), curvature=False
    ).compliance
    probe = np.random.default_rng(1).standard_normal((len(x), 4))
    np.testing.assert_allclose(two.compliance @ probe, 2 * (one_half @ probe), rtol=1e-9)
    with pytest.raises(ValueError, match="femoral_share"):
        thin_layer(cart, femoral_share=1.0)


def test_spherical_layer_symbol_limits_and_its_pade_fit():
    from hipocp.contact.layer_compliance import shell_compliance_symbol, shell_pade_coefficients

    e, nu, h = 12e6, 0.49, 4e-3
    lam, mu = lame(e, nu)
    k_agg = lam + 2 * mu
    # uniform pressure: Lame's thick shell, bonded outside
    a, b = 25.5e-3, 29.5e-3
    lame_shell = (b**3 - a**3) / a**2 / (3 * lam + 2 * mu + 4 * mu * b**3 / a**3)
    assert shell_compliance_symbol(0, a, h, e, nu) == pytest.approx(lame_shell, rel=1e-8)
    # a large radius is the flat layer at k = sqrt(n (n + 1)) / a
    big, n = 10.0, 1250
    flat = layer_compliance_symbol(np.sqrt(n * (n + 1)) / big, h, e, nu)
    assert shell_compliance_symbol(n, big, h, e, nu) == pytest.approx(flat, rel=2e-3)
    assert shell_compliance_symbol(n, big, h, e, nu, concave=False) == pytest.approx(flat, rel=2e-3)
    # the generic cup (h/a = 0.157) is about 10 % stiffer than flat over a contact's modes
    k3 = np.sqrt(12) / a
    ratio = shell_compliance_symbol(3, a, h, e, nu) / layer_compliance_symbol(k3, h, e, nu)
    assert 0.85 < ratio < 0.95
    gamma, alpha, beta = shell_pade_coefficients(a, h, nu)
    for m in (1, 3, 6, 12):
        x = m * (m + 1) * (h / a) ** 2
        fit = gamma * (h / k_agg) * (1 + alpha * x) / (1 + beta * x)
        assert fit == pytest.approx(shell_compliance_symbol(m, a, h, e, nu), rel=0.015)
    # a thin layer on a large sphere: the flat Pade coefficients
    c2, c4 = symbol_coefficients(nu)
    g, al, be = shell_pade_coefficients(1.0, h, nu)
    assert g == pytest.approx(1.0, abs=0.01) and be == pytest.approx(-c4 / c2, rel=0.05)


def test_an_eccentric_head_gives_the_moment_of_its_offset(generic):
    from dataclasses import replace

    offset = np.array([0.4e-3, -0.2e-3, 0.3e-3])  # every face's local sphere centre moved
    centres = np.tile(np.asarray(generic.head_centre_m) + offset, (generic.n_faces, 1))
    eccentric = replace(generic, curvature_centres_m=centres)
    force = np.array([-200.0, -2200.0, 300.0])
    state = thin_layer_at_force(thin_layer(eccentric), force)
    np.testing.assert_allclose(state.force_n, force, rtol=1e-8)
    np.testing.assert_allclose(state.moment_nm, np.cross(offset, force), rtol=1e-8, atol=1e-9)
    assert np.linalg.norm(state.moment_nm) > 0.5  # N m: not the spherical head's zero


def paraboloid_through_the_gaps(spacing_m, refine=0):
    """The incompressible paraboloid of :func:`incompressible_paraboloid` pushed in by the
    head's translation, so that the penetration comes from the cartilage's per-face gaps
    averaged onto the vertices (the route of a segmented surface): errors of peak and load
    against the closed form. ``refine``: the disc subdivided, its gaps carried linearly."""
    radius, h, delta = 1.0, 2e-3, 0.1e-3
    cart = disc_cartilage(
        disc_mesh(24e-3, spacing_m), head_radius_m=radius, thickness_m=h, poisson=0.499995
    )
    layer = thin_layer(subdivided(cart, refine), model="second_order")
    state = thin_layer_state(layer, [0.0, 0.0, -delta])
    mu = lame(cart.modulus_pa, cart.poisson)[1]
    a2 = 4 * radius * delta
    peak = 3 * mu * a2**2 / (32 * radius * h**3)
    load = np.pi * mu * a2**3 / (32 * radius * h**3)
    p = state.pressure_pa
    return layer, {"peak": p.max() / peak - 1, "load": p @ layer.vertex_areas_m2 / load - 1}


def test_thin_layer_through_the_gaps_converges_in_its_mesh():
    errors = [paraboloid_through_the_gaps(s)[1] for s in (3e-3, 1.5e-3, 0.75e-3)]
    for key in ("peak", "load"):
        e = [abs(err[key]) for err in errors]
        assert e[0] > e[1] > e[2], (key, errors)
        assert e[2] < 0.005, (key, errors)


def test_subdivision_with_gaps_carried_linearly_keeps_the_averaging_bias():
    """Splitting the triangles refines the pressure mesh but not the gap field: the vertex
    means of the faces' gaps of the coarse mesh (biased by the curvature of the gap field)
    are carried down, so the refined layer converges to the coarse gap field's answer, not
    the closed form (docs/thin_layer.md, the m1 discretisation study)."""
    coarse, err0 = paraboloid_through_the_gaps(3e-3)
    fine, err1 = paraboloid_through_the_gaps(3e-3, refine=1)
    _, err2 = paraboloid_through_the_gaps(3e-3, refine=2)
    mesh, split = coarse.cartilage.mesh, fine.cartilage.mesh
    assert len(split.faces) == 4 * len(mesh.faces)
    assert split.areas_m2.sum() == pytest.approx(mesh.areas_m2.sum(), rel=1e-12)
    assert fine.cartilage.gap_m.mean() > coarse.cartilage.gap_m.mean()
    for key in ("peak", "load"):
        assert err2[key] < err1[key] < err0[key] < 0, (key, err0, err1, err2)
        assert abs(err2[key] - err1[key]) < 0.03, (key, err1, err2)


def test_subdivision_keeps_a_uniform_clearance_and_refuses_a_bad_level(generic):
    fine = subdivided(generic, 1)
    assert fine.gap_m is None and fine.clearance_m == generic.clearance_m
    assert len(fine.mesh.faces) == 4 * len(generic.mesh.faces)
    with pytest.raises(ValueError, match="levels must be a whole number"):
        subdivided(generic, -1)
