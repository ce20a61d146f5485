import numpy as np
import pytest

from hipocp.contact.foundation import Cartilage, SurfaceMesh, validate_against_head
from hipocp.generic.cartilage import (
    DEFAULT_ANGLES,
    acetabular_frame,
    articular_area_mm2,
    generic_cartilage,
    in_lunate,
    lunate_solid_angle,
    lunate_surface,
    mesh_area_mm2,
    opening_axis,
    surface_fraction,
)

R_HEAD, H = 0.025, 0.004
R = R_HEAD + H


@pytest.fixture(scope="module")
def default_mesh():
    return lunate_surface()


def _unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _polar_azimuth(mesh, **orientation):
    pole, e0, e1 = acetabular_frame(**orientation)
    u = _unit(mesh.centroids_m)
    theta = np.degrees(np.arccos(np.clip(u @ pole, -1, 1)))
    phi = np.degrees(np.arctan2(u @ e1, u @ e0))
    return u, theta, phi


def test_default_mesh_size_orientation_and_radius(default_mesh):
    assert len(default_mesh.faces) >= 2000
    validate_against_head(default_mesh, (0.0, 0.0, 0.0))
    inward = np.einsum("ij,ij->i", default_mesh.normals, -default_mesh.centroids_m)
    assert np.all(inward > 0)
    radius = np.linalg.norm(default_mesh.points_m, axis=1)
    np.testing.assert_allclose(radius, R, rtol=1e-12)
    # every vertex is used by a face
    assert np.array_equal(np.unique(default_mesh.faces), np.arange(len(default_mesh.points_m)))


def test_frame_is_orthonormal_and_axis_matches_definition():
    i, a = np.radians(45.0), np.radians(20.0)
    axis = opening_axis(45.0, 20.0)
    np.testing.assert_allclose(
        axis, [np.sin(a), -np.cos(a) * np.cos(i), np.cos(a) * np.sin(i)], atol=1e-15
    )
    pole, e0, e1 = acetabular_frame(45.0, 20.0)
    frame = np.vstack([pole, e0, e1])
    np.testing.assert_allclose(frame @ frame.T, np.eye(3), atol=1e-14)
    np.testing.assert_allclose(pole, -axis)
    assert e0[1] < 0  # azimuth 0 points inferiorly
    with pytest.raises(ValueError, match="vertical"):
        acetabular_frame(0.0, 0.0)


@pytest.mark.parametrize("coverage", [60.0, 90.0, 100.0])
def test_full_cap_area_matches_analytic_and_converges(coverage):
    analytic = 2 * np.pi * (R * 1e3) ** 2 * (1 - np.cos(np.radians(coverage)))
    assert articular_area_mm2(radius_m=R, coverage_deg=coverage, fossa=False) == pytest.approx(
        analytic, rel=1e-12
    )
    errors = []
    for n in (500, 2000, 8000):
        mesh = lunate_surface(coverage_deg=coverage, fossa=False, n_faces=n)
        validate_against_head(mesh, (0.0, 0.0, 0.0))
        errors.append(abs(mesh_area_mm2(mesh) / analytic - 1))
    assert max(errors) < 0.02
    assert errors[-1] < 0.003
    assert errors[-1] < errors[0]


def test_lunate_area_matches_quadrature_and_converges(default_mesh):
    analytic = articular_area_mm2(radius_m=R)
    assert mesh_area_mm2(default_mesh) == pytest.approx(analytic, rel=0.02)
    errors = [
        abs(mesh_area_mm2(lunate_surface(n_faces=n)) / analytic - 1) for n in (500, 2000, 8000)
    ]
    assert max(errors) < 0.03
    assert errors[-1] < 0.003
    assert errors[-1] < errors[0]


def test_solid_angle_quadrature_against_monte_carlo():
    rng = np.random.default_rng(1)
    u = _unit(rng.standard_normal((400_000, 3)))
    frac = in_lunate(u).mean()
    assert lunate_solid_angle() / (4 * np.pi) == pytest.approx(frac, abs=3e-3)
    # a fossa lying wholly inside the cap and no notch: cap minus fossa cap
    geometry = {"coverage_deg": 90.0, "fossa_radius_deg": 30.0, "fossa_offset_deg": 40.0}
    expected = 2 * np.pi * (1 - 0.0) - 2 * np.pi * (1 - np.cos(np.radians(30.0)))
    assert lunate_solid_angle(**geometry, notch_half_width_deg=0.0) == pytest.approx(
        expected, rel=1e-6
    )


def test_default_articular_area_is_adult_sized():
    # on the articular (head) sphere: 2000-3000 mm^2 for adult acetabula
    area = articular_area_mm2(radius_m=R_HEAD)
    assert 2000 < area < 3000
    assert 0.5 < surface_fraction() < 0.9
    assert surface_fraction(fossa=False) == pytest.approx(1.0)


def test_fossa_and_notch_are_empty_and_dome_is_covered(default_mesh):
    u, theta, phi = _polar_azimuth(default_mesh)
    pole, e0, _ = acetabular_frame()
    off = np.radians(DEFAULT_ANGLES["fossa_offset_deg"])
    fossa_centre = np.cos(off) * pole + np.sin(off) * e0
    to_fossa = np.degrees(np.arccos(np.clip(u @ fossa_centre, -1, 1)))
    assert to_fossa.min() >= DEFAULT_ANGLES["fossa_radius_deg"]
    in_band = (np.abs(phi) < DEFAULT_ANGLES["notch_half_width_deg"]) & (
        theta >= DEFAULT_ANGLES["fossa_offset_deg"]
    )
    assert not in_band.any()
    assert theta.max() <= DEFAULT_ANGLES["coverage_deg"]
    # the region just outside the fossa and the notch edges is meshed (no over-trimming)
    assert to_fossa.min() < DEFAULT_ANGLES["fossa_radius_deg"] + 5
    # superior dome: +Y rotated 15 degrees medially (toward -Z)
    tilt = np.radians(15.0)
    dome = np.array([0.0, np.cos(tilt), -np.sin(tilt)])
    assert in_lunate(dome[None])[0]
    nearest = np.degrees(np.arccos(np.clip(u @ dome, -1, 1))).min()
    assert nearest < 3.0
    # the inferior direction (through the notch) is not covered
    assert not in_lunate(np.array([[0.0, -1.0, 0.0]]))[0]


def test_fossa_false_keeps_the_pole_and_notch():
    mesh = lunate_surface(fossa=False)
    u, theta, phi = _polar_azimuth(mesh)
    assert theta.min() < 3.0
    assert (np.abs(phi[theta > 60]) < 10).any()
    assert theta.max() <= DEFAULT_ANGLES["coverage_deg"]


@pytest.mark.parametrize("fossa", [True, False])
def test_face_count_follows_resolution(fossa):
    for n in (500, 2000, 8000):
        count = len(lunate_surface(n_faces=n, fossa=fossa).faces)
        assert abs(count / n - 1) < 0.10, (n, count)


@pytest.mark.parametrize(("inclination", "anteversion"), [(45.0, 20.0), (40.0, 0.0), (55.0, 30.0)])
def test_rim_follows_inclination_and_anteversion(inclination, anteversion):
    orientation = {"inclination_deg": inclination, "anteversion_deg": anteversion}
    axis = opening_axis(inclination, anteversion)
    # a cap beyond the hemisphere: the centroid of its rim faces points out along the axis
    cap = lunate_surface(**orientation, coverage_deg=120.0, fossa=False, n_faces=8000)
    _, theta, _ = _polar_azimuth(cap, **orientation)
    rim = theta > 105.0
    rim_centroid = cap.areas_m2[rim] @ cap.centroids_m[rim]
    assert _unit(rim_centroid) @ axis > np.cos(np.radians(3.0))
    # the lunate rim (with the notch gap) still lies in a plane normal to the axis
    mesh = lunate_surface(**orientation, n_faces=4000)
    _, theta, _ = _polar_azimuth(mesh, **orientation)
    rim = mesh.centroids_m[theta > DEFAULT_ANGLES["coverage_deg"] - 3.0]
    normal = np.linalg.svd(rim - rim.mean(axis=0))[2][-1]
    assert abs(normal @ axis) > 0.999
    # the notch opens at the inferior rim
    pole, e0, _ = acetabular_frame(**orientation)
    cov = np.radians(DEFAULT_ANGLES["coverage_deg"] - 1.0)
    notch_rim = np.cos(cov) * pole + np.sin(cov) * e0
    assert notch_rim[1] < 0
    assert not in_lunate(notch_rim[None], **orientation)[0]
    assert in_lunate(np.cos(cov) * pole[None] - np.sin(cov) * e0[None], **orientation)[0]


def test_reversed_faces_are_rejected(default_mesh):
    flipped = SurfaceMesh(points_m=default_mesh.points_m, faces=default_mesh.faces[:, ::-1])
    with pytest.raises(ValueError, match="all face normals point away from the femoral head"):
        Cartilage(mesh=flipped)
    faces = default_mesh.faces.copy()
    faces[::7] = faces[::7, ::-1]
    mixed = SurfaceMesh(points_m=default_mesh.points_m, faces=faces)
    with pytest.raises(ValueError, match="inconsistent face orientation"):
        Cartilage(mesh=mixed)


def test_generic_cartilage():
    cart = generic_cartilage()
    assert isinstance(cart, Cartilage)
    assert cart.n_faces >= 2000
    assert cart.modulus_pa == 12.0e6
    assert cart.poisson == 0.49
    assert cart.clearance_m == 0.0  # congruent unless a clearance is asked for
    assert cart.aggregate_modulus_pa == pytest.approx(205.4e6, rel=1e-3)
    assert cart.law == "linear"
    assert cart.head_centre_m == (0.0, 0.0, 0.0)
    # springs on the articular surface (the head sphere for a congruent pair), not the bone side
    np.testing.assert_allclose(np.linalg.norm(cart.mesh.points_m, axis=1), 0.025, rtol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(cart.face_x_m, axis=1), 0.025, rtol=1e-12)
    thin = generic_cartilage(
        thickness_m=0.003, modulus_pa=8e6, law="log", n_faces=1000, clearance_m=0.5e-3
    )
    assert thin.thickness_m == 0.003 and thin.modulus_pa == 8e6 and thin.law == "log"
    assert abs(thin.n_faces / 1000 - 1) < 0.1
    np.testing.assert_allclose(np.linalg.norm(thin.mesh.points_m, axis=1), 0.0255, rtol=1e-12)
    np.testing.assert_allclose(thin.face_gap_m, 0.5e-3, rtol=1e-12)


def test_contact_under_superior_load_is_on_the_dome():
    from hipocp.contact.foundation import contact_state

    cart = generic_cartilage(clearance_m=0.5e-3)
    # the head pushed superiorly and a little medially into the dome, past the clearance
    u = np.array([0.0, 5e-5, -1e-5]) * (1 + cart.clearance_m / 5e-5)
    p, force, moment = contact_state(cart, u, smooth=False)
    assert (p > 0).any() and np.all(p >= 0)
    assert _unit(-force) @ _unit(u) > np.cos(np.radians(20.0))
    np.testing.assert_allclose(moment, 0.0, atol=1e-9 * np.linalg.norm(force))
    # pressure-weighted contact centre on the superior dome
    centre = (p * cart.mesh.areas_m2) @ cart.mesh.centroids_m
    assert _unit(centre) @ _unit(u) > np.cos(np.radians(20.0))


@pytest.mark.parametrize(
    "kwargs",
    [
        {"head_radius_m": 0.0},
        {"thickness_m": -1e-3},
        {"coverage_deg": 0.0},
        {"fossa_radius_deg": 0.0},
        {"notch_half_width_deg": -1.0},
        {"n_faces": 5},
        {"n_faces": 100.5},
    ],
)
def test_invalid_arguments(kwargs):
    with pytest.raises(ValueError):
        lunate_surface(**kwargs)


def _whole_lattice(monkeypatch, **kwargs):
    """The lunate as triangulated before: the convex hull of the whole Fibonacci lattice."""
    from hipocp.generic import cartilage

    with monkeypatch.context() as m:
        m.setattr(cartilage, "_local_hull", lambda *args: None)
        return lunate_surface(**kwargs)


def _by_face(mesh):
    key = np.sort(mesh.faces, axis=1)
    return np.lexsort(key.T[::-1]), key


def _lunate_cases():
    from hipocp.studies.distributions import ContactDistributions

    draws = ContactDistributions()
    cases = [{}, {"fossa": False}, {"coverage_deg": 120.0}, {"coverage_deg": 60.0}]
    cases += [{"inclination_deg": 35.0, "anteversion_deg": 35.0, "n_faces": 600}]
    for i in range(12):  # the Monte Carlo study's first draws
        s = draws.sample(0, i)
        cases.append(
            {k: s[k] for k in ("head_radius_m", "inclination_deg", "anteversion_deg")}
            | {"coverage_deg": s["coverage_deg"], "radius_m": s["head_radius_m"]}
        )
    return cases


@pytest.mark.parametrize("kwargs", _lunate_cases())
def test_local_triangulation_gives_the_whole_lattices_faces(monkeypatch, kwargs):
    from hipocp.generic import cartilage

    calls = []
    local = cartilage._local_hull

    def spy(*args):
        calls.append(local(*args))
        return calls[-1]

    monkeypatch.setattr(cartilage, "_local_hull", spy)
    new = lunate_surface(**kwargs)
    assert calls and all(faces is not None for faces in calls)  # the local hull was used
    old = _whole_lattice(monkeypatch, **kwargs)
    np.testing.assert_array_equal(new.points_m, old.points_m)
    (i_new, f_new), (i_old, f_old) = _by_face(new), _by_face(old)
    np.testing.assert_array_equal(f_new[i_new], f_old[i_old])
    scale = old.areas_m2.max()
    np.testing.assert_allclose(new.areas_m2[i_new], old.areas_m2[i_old], rtol=0, atol=1e-14 * scale)
    np.testing.assert_allclose(new.normals[i_new], old.normals[i_old], rtol=0, atol=1e-13)
    np.testing.assert_allclose(new.centroids_m[i_new], old.centroids_m[i_old], rtol=0, atol=1e-16)
    cart_new = generic_cartilage(**{k: v for k, v in kwargs.items() if k != "radius_m"})
    with monkeypatch.context() as m:
        m.setattr(cartilage, "_local_hull", lambda *args: None)
        cart_old = generic_cartilage(**{k: v for k, v in kwargs.items() if k != "radius_m"})
    (i_new, _), (i_old, _) = _by_face(cart_new.mesh), _by_face(cart_old.mesh)
    np.testing.assert_allclose(cart_new.face_gap_m[i_new], cart_old.face_gap_m[i_old], atol=1e-18)
    np.testing.assert_allclose(
        cart_new.face_x_m[i_new], cart_old.face_x_m[i_old], rtol=0, atol=1e-17
    )


def test_local_triangulation_falls_back_where_its_subset_is_most_of_the_sphere(monkeypatch):
    from hipocp.generic import cartilage

    calls = []
    local = cartilage._local_hull
    monkeypatch.setattr(cartilage, "_local_hull", lambda *a: calls.append(local(*a)) or calls[-1])
    mesh = lunate_surface(coverage_deg=170.0, fossa=False, n_faces=400)
    assert calls and calls[0] is None  # nearly the whole sphere: the whole lattice's hull
    assert len(mesh.faces) == pytest.approx(400, rel=0.02)
