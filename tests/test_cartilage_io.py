"""Cartilage surfaces from files: reading, validation, sphere fit, articular face, registration.

Synthetic layers are two concentric spherical sheets about a known centre (the inner, articular
one and the outer, bone-side one) joined by rim bands, written as ASCII STL with meshio like the
segmentation exports; the real ones are the m1 right-hip surfaces of the shared data.
"""

from __future__ import annotations

import logging

import meshio
import numpy as np
import pytest

from hipocp.contact.foundation import SurfaceMesh, contact_state, validate_against_head
from hipocp.contact.surfaces import (
    LPS_TO_PELVIS,
    articular_surface,
    cartilage_from_file,
    check_surface,
    fit_sphere,
    frame_rotation,
    load_cartilage,
    opening_axis,
    read_surface,
    split_layer,
    validate_surface,
)

CENTRE_MM = np.array([-86.0, 24.0, -583.0])
R_IN_MM, R_OUT_MM = 28.0, 29.5
# cup pole (dome) posterior-superior-medial in the pelvis frame: opening inferolateral
POLE = np.array([-0.25, 0.85, -0.45]) / np.linalg.norm([-0.25, 0.85, -0.45])
N_THETA, N_PHI = 12, 48


def _basis(pole):
    pole = np.asarray(pole, dtype=float) / np.linalg.norm(pole)
    helper = np.array([1.0, 0.0, 0.0]) if abs(pole[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e0 = np.cross(pole, helper)
    e0 /= np.linalg.norm(e0)
    return pole, e0, np.cross(pole, e0)


def layer(
    *,
    r_in=R_IN_MM,
    r_out=R_OUT_MM,
    centre=CENTRE_MM,
    pole=POLE,
    theta_deg=(0.0, 80.0),
    n_theta=N_THETA,
    n_phi=N_PHI,
):
    """Closed layer: inner and outer sheets over polar angles ``theta_deg`` (a cap from the pole
    when the first is 0, an annulus otherwise) joined by rim bands; faces oriented outwards.

    Returns points (mm), faces and the face index ranges of the sheets and rims.
    """
    pole, e0, e1 = _basis(pole)
    t0, t1 = np.radians(theta_deg)
    cap = t0 == 0.0
    thetas = np.linspace(t0, t1, n_theta + 1)[1:] if cap else np.linspace(t0, t1, n_theta + 1)
    phis = np.linspace(0.0, 2 * np.pi, n_phi, endpoint=False)
    tt, pp = np.meshgrid(thetas, phis, indexing="ij")
    dirs = (
        np.cos(tt)[..., None] * pole
        + (np.sin(tt) * np.cos(pp))[..., None] * e0
        + (np.sin(tt) * np.sin(pp))[..., None] * e1
    ).reshape(-1, 3)
    n_ring = len(thetas)

    def grid(k, offset):  # vertex index of ring k, column j (mod n_phi), on a sheet
        return lambda j: offset + k * n_phi + j % n_phi

    points, faces, groups = [], [], {}
    offsets = {}
    for name, radius in (("inner", r_in), ("outer", r_out)):
        offsets[name] = sum(len(p) for p in points)
        pts = [centre + radius * dirs]
        if cap:
            pts.append((centre + radius * pole)[None])
        points.extend(pts)
    for name in ("inner", "outer"):
        start = len(faces)
        off = offsets[name]
        for k in range(n_ring - 1):
            a, b = grid(k, off), grid(k + 1, off)
            for j in range(n_phi):
                faces += [[a(j), b(j), b(j + 1)], [a(j), b(j + 1), a(j + 1)]]
        if cap:
            apex = off + n_ring * n_phi
            ring = grid(0, off)
            faces += [[apex, ring(j), ring(j + 1)] for j in range(n_phi)]
        groups[name] = (start, len(faces))
    rims = [n_ring - 1] + ([] if cap else [0])
    for rim_index, k in enumerate(rims):
        start = len(faces)
        a, b = grid(k, offsets["inner"]), grid(k, offsets["outer"])
        for j in range(n_phi):
            faces += [[a(j), b(j), b(j + 1)], [a(j), b(j + 1), a(j + 1)]]
        groups[f"rim{rim_index}"] = (start, len(faces))
    points = np.concatenate(points)
    faces = np.asarray(faces)
    # orient outwards: inner sheet towards the centre, outer away, rims along +-e_theta
    p = points[faces]
    normal = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    rel = p.mean(axis=1) - centre
    radial = rel / np.linalg.norm(rel, axis=1, keepdims=True)
    want = np.zeros_like(radial)
    for name, (s, e) in groups.items():
        if name == "inner":
            want[s:e] = -radial[s:e]
        elif name == "outer":
            want[s:e] = radial[s:e]
        else:
            axial = radial[s:e] @ pole
            e_theta = axial[:, None] * radial[s:e] - pole
            e_theta /= np.linalg.norm(e_theta, axis=1, keepdims=True)
            sign = 1.0 if (name == "rim0") else -1.0  # rim0 at the largest theta
            want[s:e] = sign * e_theta
    flip = np.einsum("ij,ij->i", normal, want) < 0
    faces[flip] = faces[flip][:, ::-1]
    return points, faces, groups


def write_stl(path, points, faces):
    """ASCII STL with zero facet normals, as the m1 files."""
    mesh = meshio.Mesh(points, [("triangle", faces)], cell_data={"facet_normals": [0 * faces]})
    meshio.write(path, mesh, file_format="stl", binary=False)
    return path


@pytest.fixture
def cup_layer():
    return layer()


@pytest.fixture
def cup_file(tmp_path, cup_layer):
    points, faces, _ = cup_layer
    return write_stl(tmp_path / "cup_layer.stl", points, faces)


# --------------------------------------------------------------------------- sphere fit


def test_fit_sphere_exact_noisy_and_bad_input():
    rng = np.random.default_rng(0)
    u = rng.normal(size=(400, 3))
    u = u[u @ POLE > 0.3]  # a cap, not the whole sphere
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    centre, radius = np.array([0.1, -0.2, 0.3]), 0.028
    c, r, rms = fit_sphere(centre + radius * u)
    np.testing.assert_allclose(c, centre, atol=1e-12)
    assert r == pytest.approx(radius, abs=1e-12)
    assert rms < 1e-12
    noise = 1e-4
    c, r, rms = fit_sphere(centre + (radius + noise * rng.normal(size=len(u)))[:, None] * u)
    assert np.linalg.norm(c - centre) < 5e-4
    assert r == pytest.approx(radius, abs=5e-4)
    assert rms == pytest.approx(noise, rel=0.2)
    with pytest.raises(ValueError, match="coplanar"):
        fit_sphere(np.column_stack([rng.normal(size=(20, 2)), np.zeros(20)]))
    with pytest.raises(ValueError, match="at least 4"):
        fit_sphere(np.eye(3))


# --------------------------------------------------------------------------- synthetic layer


def test_synthetic_layer_round_trip_and_articular_face(cup_file, cup_layer):
    points, faces, groups = cup_layer
    mesh = read_surface(cup_file)
    # STL stores three vertices per facet; they are merged back to the shared vertices
    assert len(mesh.points_m) == len(points)
    assert len(mesh.faces) == len(faces)
    np.testing.assert_allclose(np.sort(mesh.points_m, axis=0), np.sort(points, axis=0) * 1e-3)
    chk = validate_surface(mesh, closed=True, source=str(cup_file))
    assert chk.closed and chk.n_boundary_loops == 0

    split = split_layer(mesh, source=str(cup_file))
    s, e = groups["inner"]
    assert len(split.articular_faces) == e - s
    assert len(split.rim_faces) == np.subtract(*groups["rim0"][::-1])
    assert len(split.opposite_faces) == np.subtract(*groups["outer"][::-1])
    assert len(split.stray_faces) == 0 and not split.flipped and split.holes == 0
    assert len(split.boundary_loop_lengths_m) == 1
    surface = split.surface
    centre, radius, rms = fit_sphere(surface.points_m)
    np.testing.assert_allclose(centre, CENTRE_MM * 1e-3, atol=1e-9)  # 1e-6 mm
    assert radius == pytest.approx(R_IN_MM * 1e-3, abs=1e-9)
    assert rms < 1e-9
    validate_against_head(surface, centre)
    towards = np.einsum("ij,ij->i", surface.normals, centre - surface.centroids_m)
    assert np.all(towards > 0)
    # the all-vertex fit lies between the two sheets
    assert R_IN_MM * 1e-3 < split.radius_m < R_OUT_MM * 1e-3
    np.testing.assert_allclose(articular_surface(mesh).points_m, surface.points_m)


def test_units_and_other_formats(tmp_path, cup_layer, caplog):
    points, faces, _ = cup_layer
    path = write_stl(tmp_path / "layer.stl", points, faces)
    mm = read_surface(path)
    m = read_surface(path, units="m")
    np.testing.assert_allclose(m.points_m, mm.points_m * 1e3)
    with pytest.raises(ValueError, match="unknown units"):
        read_surface(path, units="inch")
    with pytest.raises(FileNotFoundError, match="missing.stl"):
        read_surface(tmp_path / "missing.stl")

    # quads are split into two triangles of the same orientation; lines are ignored (logged)
    f0, f1 = faces[0], faces[1]
    x = next(v for v in f0 if v not in f1)
    f0 = np.roll(f0, -list(f0).index(x))  # (x, s1, s2): f1 runs s2 -> s1 -> y
    y = next(v for v in f1 if v not in f0)
    quad = np.array([[f0[1], y, f0[2], f0[0]]])
    vtu = tmp_path / "layer.vtu"
    cells = [("triangle", faces[2:]), ("quad", quad), ("line", np.array([[0, 1], [1, 2]]))]
    meshio.write(vtu, meshio.Mesh(points, cells))
    with caplog.at_level(logging.WARNING, logger="hipocp"):
        mixed = read_surface(vtu)
    assert "2 line" in caplog.text
    assert len(mixed.faces) == len(faces)

    def canonical(face):
        return tuple(np.roll(face, -int(np.argmin(face))))

    assert {canonical(f) for f in mixed.faces[-2:]} == {canonical(faces[0]), canonical(faces[1])}
    validate_surface(mixed, closed=True)
    only_lines = tmp_path / "lines.vtu"
    meshio.write(only_lines, meshio.Mesh(points, [("line", np.array([[0, 1]]))]))
    with pytest.raises(ValueError, match="lines.vtu.*no triangle"):
        read_surface(only_lines)

    ply = tmp_path / "layer.ply"
    meshio.write(ply, meshio.Mesh(points, [("triangle", faces)]))
    np.testing.assert_allclose(read_surface(ply).points_m, points * 1e-3)


def test_near_duplicate_vertices_are_merged(tmp_path, cup_layer):
    points, faces, _ = cup_layer
    # every facet with its own vertices, perturbed well below the merge tolerance
    rng = np.random.default_rng(1)
    own = points[faces].reshape(-1, 3) + rng.uniform(-1e-9, 1e-9, size=(3 * len(faces), 3))
    path = tmp_path / "soup.vtu"
    meshio.write(path, meshio.Mesh(own, [("triangle", np.arange(len(own)).reshape(-1, 3))]))
    mesh = read_surface(path)
    assert len(mesh.points_m) == len(points)
    validate_surface(mesh, closed=True, source=str(path))


def test_flipped_faces_are_an_error_naming_the_file(tmp_path, cup_layer):
    points, faces, groups = cup_layer
    bad = faces.copy()
    s, _ = groups["inner"]
    bad[s + 5 : s + 8] = bad[s + 5 : s + 8, ::-1]
    path = write_stl(tmp_path / "flipped_faces.stl", points, bad)
    with pytest.raises(ValueError, match=r"flipped_faces\.stl.*inconsistent orientation"):
        cartilage_from_file(path, frame="pelvis")
    with pytest.raises(ValueError, match="inconsistent orientation"):
        split_layer(read_surface(path))


def test_reversed_layer_is_turned_round(tmp_path, cup_layer):
    points, faces, groups = cup_layer
    path = write_stl(tmp_path / "inward.stl", points, faces[:, ::-1])
    split = split_layer(read_surface(path))
    assert split.flipped
    assert len(split.articular_faces) == np.subtract(*groups["inner"][::-1])
    validate_against_head(split.surface, CENTRE_MM * 1e-3)
    cart = cartilage_from_file(path, frame="pelvis")
    assert cart.n_faces == len(split.articular_faces)


def test_degenerate_face_is_an_error_naming_the_file(tmp_path, cup_layer):
    points, faces, groups = cup_layer
    pts = points.copy()
    a, b, c = faces[groups["outer"][0] + 10]
    pts[a] = 0.5 * (pts[b] + pts[c])  # face (a, b, c) collapses onto its edge bc
    path = write_stl(tmp_path / "degenerate.stl", pts, faces)
    with pytest.raises(ValueError, match=r"degenerate\.stl.*1 degenerate \(zero-area\) face"):
        cartilage_from_file(path, frame="pelvis")


def test_non_manifold_edge_is_an_error(tmp_path, cup_layer):
    points, faces, groups = cup_layer
    extra = faces[groups["inner"][0]][[0, 1]].tolist() + [len(points)]
    pts = np.vstack([points, CENTRE_MM])
    path = write_stl(tmp_path / "fin.stl", pts, np.vstack([faces, extra]))
    with pytest.raises(ValueError, match=r"fin\.stl.*1 non-manifold edge"):
        validate_surface(read_surface(path), source=str(path))


def test_hole_in_the_articular_face_is_an_error(tmp_path, cup_layer):
    points, faces, groups = cup_layer
    s, e = groups["inner"]
    # punch out two neighbouring quads half-way between pole and rim
    k, j = N_THETA // 2, 7
    first = s + 2 * (k * N_PHI + j)
    keep = np.ones(len(faces), dtype=bool)
    keep[first : first + 4] = False
    path = write_stl(tmp_path / "punched.stl", points, faces[keep])
    with pytest.raises(ValueError, match=r"punched\.stl.*closed but has 1 hole"):
        cartilage_from_file(path, frame="pelvis")
    # as an open surface, the articular face itself is found to have the hole
    with pytest.raises(ValueError, match=r"punched\.stl.*articular \(inner\) face has 1 hole"):
        cartilage_from_file(path, frame="pelvis", closed=False)
    mesh = read_surface(path)
    chk = check_surface(mesh)
    assert chk.n_boundary_loops == 1 and len(chk.boundary_edges) == 6
    with pytest.raises(ValueError, match="1 hole"):
        articular_surface(mesh, source="punched")
    assert split_layer(mesh, allow_holes=True).holes == 1


def test_fossa_sized_inner_loop_is_not_a_hole(tmp_path):
    # an annulus (polar angles 30-80 degrees): the inner contour, like a fossa contour, is half
    # as long as the rim, far above the hole fraction
    points, faces, groups = layer(theta_deg=(30.0, 80.0))
    path = write_stl(tmp_path / "annulus.stl", points, faces)
    mesh = read_surface(path)
    validate_surface(mesh, closed=True)
    split = split_layer(mesh)
    assert split.holes == 0
    assert len(split.boundary_loop_lengths_m) == 2
    ratio = split.boundary_loop_lengths_m[1] / split.boundary_loop_lengths_m[0]
    assert ratio == pytest.approx(np.sin(np.radians(30)) / np.sin(np.radians(80)), rel=1e-9)
    assert len(split.rim_faces) == 4 * N_PHI
    with pytest.raises(ValueError, match="1 hole"):
        split_layer(mesh, hole_fraction=0.6)


# --------------------------------------------------------------------------- registration


def test_frames():
    np.testing.assert_allclose(frame_rotation("pelvis"), np.eye(3))
    rot = frame_rotation("LPS")
    assert np.linalg.det(rot) == pytest.approx(1.0)
    # LPS: x left, y posterior, z superior -> X anterior, Y superior, Z right
    np.testing.assert_allclose(rot @ [0, -1, 0], [1, 0, 0])
    np.testing.assert_allclose(rot @ [0, 0, 1], [0, 1, 0])
    np.testing.assert_allclose(rot @ [-1, 0, 0], [0, 0, 1])
    np.testing.assert_allclose(frame_rotation("RAS") @ [1, 0, 0], [0, 0, 1])
    with pytest.raises(ValueError, match="unknown frame"):
        frame_rotation("XYZ")
    with pytest.raises(ValueError, match="orthogonal"):
        frame_rotation(2 * np.eye(3))


def test_cartilage_from_synthetic_layers(tmp_path, cup_layer):
    points, faces, groups = cup_layer
    hjc = np.array([0.01, -0.02, 0.03])
    path = write_stl(tmp_path / "ac.stl", points, faces)
    imp = load_cartilage(path, frame="pelvis", hip_joint_centre_m=hjc)
    cart = imp.cartilage
    assert imp.thickness_source == "default" and cart.thickness_m == 0.004
    assert cart.clearance_m == 0.0 and cart.poisson == 0.49 and cart.law == "linear"
    assert cart.modulus_pa == 12e6
    assert cart.name == "ac.stl"
    np.testing.assert_allclose(cart.head_centre_m, hjc)
    radius = np.linalg.norm(cart.mesh.points_m - hjc, axis=1)
    np.testing.assert_allclose(radius, R_IN_MM * 1e-3, rtol=1e-9)
    assert cart.head_radius_m == pytest.approx(R_IN_MM * 1e-3, rel=1e-9)
    assert imp.n_faces_total == len(faces)
    assert imp.n_faces_articular == np.subtract(*groups["inner"][::-1])
    np.testing.assert_allclose(imp.opening_axis_pelvis, -POLE, atol=1e-9)

    # the same layer in LPS scanner coordinates lands on the same surface
    lps = (points - CENTRE_MM) @ LPS_TO_PELVIS + CENTRE_MM[[2, 0, 1]]
    lps_path = write_stl(tmp_path / "ac_lps.stl", lps, faces)
    from_lps = cartilage_from_file(lps_path, hip_joint_centre_m=hjc)
    np.testing.assert_allclose(from_lps.mesh.points_m, cart.mesh.points_m, atol=1e-12)
    np.testing.assert_array_equal(from_lps.mesh.faces, cart.mesh.faces)
    with pytest.raises(ValueError, match=r"ac_lps\.stl.*opening axis.*frame='RAS'"):
        cartilage_from_file(lps_path, frame="RAS")

    # a mirrored (left-hip) scan with a mirroring frame: faces reversed, normals still inward
    mirror = np.diag([1.0, 1.0, -1.0])
    left = write_stl(tmp_path / "left.stl", points @ mirror, faces)
    mirrored = cartilage_from_file(left, frame=mirror, hip_joint_centre_m=hjc)
    np.testing.assert_allclose(mirrored.mesh.points_m, cart.mesh.points_m, atol=1e-12)

    # material parameters pass through; unknown ones are refused
    stiff = cartilage_from_file(path, frame="pelvis", modulus_pa=20e6, law="log", thickness_m=3e-3)
    assert (stiff.modulus_pa, stiff.law, stiff.thickness_m) == (20e6, "log", 3e-3)
    with pytest.raises(TypeError, match="stiffness"):
        cartilage_from_file(path, frame="pelvis", stiffness=1.0)
    with pytest.raises(ValueError, match="outside 10-60 mm; are the units right"):
        cartilage_from_file(path, frame="pelvis", units="m", check_opening=False)


@pytest.mark.slow
def test_thickness_measured_with_the_femoral_layer(tmp_path, cup_layer):
    points, faces, _ = cup_layer
    ac = write_stl(tmp_path / "ac.stl", points, faces)
    # femoral head cartilage: bone side 26.2 mm, articular (outer) face 27.8 mm, over the
    # whole upper head; 0.2 mm gap to the acetabular articular face
    head_pts, head_faces, _ = layer(
        r_in=26.2, r_out=27.8, theta_deg=(0.0, 120.0), n_theta=30, n_phi=96
    )
    fc = write_stl(tmp_path / "fc.stl", head_pts, head_faces)
    imp = load_cartilage(ac, head_path=fc, frame="pelvis")
    assert imp.thickness_source == "measured"
    assert imp.head_fit[1] == pytest.approx(27.8e-3, rel=1e-9)
    np.testing.assert_allclose(imp.head_fit[0], CENTRE_MM * 1e-3, atol=1e-9)
    t = imp.layer_thickness_m
    # rays hit the flat faces slightly inside the vertex spheres: the chord sag of the coarse
    # cup (about 0.05 mm) against the finer head grid is of the order of the gap
    assert t["acetabular"] == pytest.approx(1.5e-3, rel=0.02)
    assert t["femoral"] == pytest.approx(1.6e-3, rel=0.02)
    assert t["gap"] == pytest.approx(0.2e-3, abs=0.08e-3)
    assert t["fc_articular_to_ac_bone"] == pytest.approx(t["acetabular"] + t["gap"])
    # the contact's local thicknesses are measured along each face's normal, not radially
    assert imp.thickness_m == pytest.approx(t["acetabular"] + t["femoral"], rel=1e-3)
    assert imp.cartilage.thickness_m == imp.thickness_m
    np.testing.assert_allclose(imp.cartilage.face_h_m, 3.1e-3, rtol=0.03)
    assert t["combined_coverage"] == 1.0
    # the two-surface contact keeps the measured gap per face (no clearance added)
    cart = imp.cartilage
    assert cart.clearance_m == 0.0 and imp.pair_summary["clearance_added_mm"] == 0.0
    np.testing.assert_allclose(cart.face_gap_m, 0.2e-3, atol=0.08e-3)
    assert imp.pair_summary["n_faces"] == cart.n_faces == len(imp.split.articular_faces)
    assert imp.pair_summary["n_faces_no_femoral_partner"] == 0
    # a head file of another hip is refused
    far = write_stl(tmp_path / "far.stl", head_pts + [30.0, 0, 0], head_faces)
    with pytest.raises(ValueError, match=r"far\.stl.*same hip"):
        load_cartilage(ac, head_path=far, frame="pelvis")
    # a head file in metres read as millimetres: the units disagree
    in_m = write_stl(tmp_path / "fc_m.stl", head_pts * 1e-3, head_faces)
    with pytest.raises(ValueError, match=r"fc_m\.stl: the mesh units disagree"):
        load_cartilage(ac, head_path=in_m, frame="pelvis")
    assert load_cartilage(ac, head_path=in_m, head_units="m", frame="pelvis").cartilage.n_faces


# --------------------------------------------------------------------------- real m1 surfaces

M1 = "hip-cartilage-m1"
AC, FC = "m1_cg_jnt_rhip_ac_wo_gap.stl", "m1_cg_jnt_rhip_fc_wo_gap.stl"


@pytest.fixture(scope="module")
def m1_paths(shared_data):
    folder = shared_data / M1
    paths = folder / AC, folder / FC
    for p in paths:
        if not p.is_file():
            pytest.skip(f"{p} not found")
    return paths


@pytest.fixture(scope="module")
def m1(m1_paths):
    return load_cartilage(m1_paths[0], head_path=m1_paths[1])


def test_m1_read_validate_and_fit(m1_paths):
    ac, fc = (read_surface(p) for p in m1_paths)
    for mesh, path in ((ac, m1_paths[0]), (fc, m1_paths[1])):
        chk = validate_surface(mesh, closed=True, source=str(path))
        assert chk.closed
        # facet normals in the files are 0 0 0; the vertex order gives an outward layer
        a, b, c = (mesh.points_m[mesh.faces[:, k]] for k in range(3))
        assert np.einsum("ij,ij->i", a, np.cross(b - a, c - a)).sum() > 0
    assert len(ac.faces) > 1000 and len(fc.faces) > 1000
    c_ac, r_ac, _ = fit_sphere(ac.points_m)
    c_fc, r_fc, _ = fit_sphere(fc.points_m)
    assert r_ac == pytest.approx(28.5e-3, abs=0.5e-3)
    assert r_fc == pytest.approx(27.7e-3, abs=0.5e-3)
    assert np.linalg.norm(c_ac - c_fc) < 1e-3
    # right hip at negative x: the patient's right in DICOM LPS
    assert c_ac[0] < 0


def test_m1_articular_face(m1_paths, m1):
    layer_mesh = read_surface(m1_paths[0])
    split = m1.split
    assert m1.n_faces_total == len(layer_mesh.faces)
    n_art = len(split.articular_faces)
    # articular and bone-side sheets of similar size; every face accounted for
    assert 0.35 < n_art / m1.n_faces_total < 0.65
    dropped = len(split.opposite_faces) + len(split.rim_faces) + len(split.stray_faces)
    assert n_art + dropped == m1.n_faces_total
    # the contact keeps the articular faces that find the femoral surface opposite them
    ps = m1.pair_summary
    assert (
        m1.n_faces_articular
        == ps["n_faces"]
        == n_art - ps["n_faces_no_femoral_partner"] - ps["n_faces_tilted"]
    )
    assert ps["n_faces"] > 0.95 * n_art
    assert split.holes == 0 and len(split.boundary_loop_lengths_m) in (1, 2)
    assert not split.flipped
    surface = split.surface
    centre = m1.articular_fit[0]
    validate_against_head(surface, centre, source=AC)
    # the articular face is the inner sheet
    r_art = np.linalg.norm(surface.centroids_m - centre, axis=1)
    bone = SurfaceMesh(points_m=layer_mesh.points_m, faces=layer_mesh.faces[split.opposite_faces])
    r_bone = np.linalg.norm(bone.centroids_m - centre, axis=1)
    assert np.median(r_art) < np.median(r_bone)
    assert 1500 < surface.areas_m2.sum() * 1e6 < 3500  # mm², adult lunate 2000-3000
    # femoral head: convex articular face, the fovea allowed as an interior loop
    fsplit = m1.femoral_split
    assert fsplit.sheet == "outer"
    assert m1.head_fit[1] == pytest.approx(28.0e-3, abs=1.0e-3)
    assert np.linalg.norm(m1.head_fit[0] - centre) < 1e-3


@pytest.mark.slow
def test_m1_registered_to_the_hip_joint_centre(m1_paths, m1):
    cart = m1.cartilage
    np.testing.assert_allclose(cart.head_centre_m, 0.0)
    validate_against_head(cart.mesh, cart.head_centre_m)
    radius = np.linalg.norm(cart.mesh.centroids_m, axis=1)
    assert 0.026 < np.median(radius) < 0.031
    # the cup opens inferiorly, laterally and (anteversion) anteriorly for a right hip
    axis = m1.opening_axis_pelvis
    # measured on the whole articular face (the contact leaves out faces without a partner)
    face = m1.split.surface
    whole = SurfaceMesh(points_m=(face.points_m - m1.head_fit[0]) @ m1.rotation.T, faces=face.faces)
    np.testing.assert_allclose(axis, opening_axis(whole, (0, 0, 0)), atol=1e-12)
    assert axis[1] < -0.5 and axis[2] > 0.1 and axis[0] > 0
    np.testing.assert_allclose(m1.rotation, LPS_TO_PELVIS)
    # measured thickness: two layers of about 1-1.5 mm each
    t = m1.layer_thickness_m
    assert m1.thickness_source == "measured"
    assert 1.5e-3 < cart.thickness_m < 4e-3
    assert 0.5e-3 < t["acetabular"] < 2.5e-3 and 0.5e-3 < t["femoral"] < 2.5e-3
    hjc = (0.01, -0.02, 0.005)
    moved = cartilage_from_file(m1_paths[0], head_path=m1_paths[1], hip_joint_centre_m=hjc)
    np.testing.assert_allclose(moved.mesh.points_m, cart.mesh.points_m + hjc, atol=1e-12)
    with pytest.raises(ValueError, match="opening axis"):
        cartilage_from_file(m1_paths[0], frame="RAS")
    # without the femoral layer: acetabular fit and the generic thickness
    alone = load_cartilage(m1_paths[0])
    assert alone.thickness_source == "default" and alone.cartilage.thickness_m == 0.004
    assert alone.head_fit[1] == pytest.approx(m1.articular_fit[1])


def test_m1_two_surface_contact_keeps_its_incongruity(m1):
    cart, ps = m1.cartilage, m1.pair_summary
    # no uniform clearance: the measured gaps as they are
    assert cart.clearance_m == 0.0 and ps["clearance_added_mm"] == 0.0
    gap_mm = ps["gap_mm"]
    assert gap_mm["p95"] - gap_mm["p5"] > 0.3  # not one clearance: incongruent towards the rim
    assert np.percentile(cart.face_gap_m, 50) * 1e3 == pytest.approx(gap_mm["median"], abs=0.05)
    # local thicknesses measured per face, two layers of 1-1.5 mm each on average
    assert np.ptp(cart.face_h_m) > 1e-3
    assert cart.thickness_m == pytest.approx(np.average(cart.face_h_m, weights=cart.mesh.areas_m2))
    # a non-spherical head: the contact does not push through the centre
    assert not cart.spherical
    _, force, moment = contact_state(cart, 0.06e-3 * cart.dome_direction, smooth=False)
    assert np.linalg.norm(force) > 500.0
    lever = np.linalg.norm(moment) / np.linalg.norm(force)
    assert 1e-5 < lever < 5e-3  # m: a moment arm, not a rounding error, nor a wrong centre


def test_m1_solves_the_default_trial(m1):
    from hipocp.problem import default_problem
    from hipocp.solve import solve

    problem = default_problem(n_instants=14).with_cartilage(m1.cartilage)
    res = solve(problem, progress=False)
    summary = res.summary()
    assert summary["instants_solved"] == 14 and summary["instants_failed"] == 0
    peak_mpa = res.peak_pressure_pa.max() / 1e6
    assert 1.0 < peak_mpa < 20.0
    area_mm2 = res.contact_area_m2 * 1e6
    articular_mm2 = m1.cartilage.mesh.areas_m2.sum() * 1e6
    assert 100 < area_mm2.max() < 0.8 * articular_mm2
    assert 2.0 < summary["peak_hcf_bw"] < 6.0
    # the exact contact force carries the hip contact force
    hcf = np.linalg.norm(res.hcf_pelvis_n, axis=1)
    np.testing.assert_allclose(np.linalg.norm(res.exact_contact_force_n, axis=1), hcf, rtol=1e-2)
    # the contact moment entered the equilibrium: solved instants have it balanced (the
    # residuals are recomputed with it), and it is not negligible at the loaded instants
    k = int(np.argmax(hcf))
    _, _, moment = contact_state(m1.cartilage, res.translation_m[k], smooth=False)
    assert np.linalg.norm(moment) > 0.2  # N·m
    assert summary["max_moment_residual_bwm"] < 1e-6
