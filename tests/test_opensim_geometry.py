"""OpenSim geometry over frames: cylinder wrapping, couplers, missing coordinates, bad input,
and the agreement with OpenSim's own geometry of a Rajagopal-family model."""

from __future__ import annotations

import csv
import logging
import math

import numpy as np
import pytest

from hipocp.opensim.geometry import path_geometry, resolve_coordinates
from hipocp.opensim.kinematics import read_osim
from hipocp.opensim.tables import compare_geometry, read_poses, write_geometry

R = 0.05  # cylinder radius (m)


def _coordinate(name):
    return (
        f'<Coordinate name="{name}"><default_value>0</default_value>'
        "<range>-3 3</range></Coordinate>"
    )


def _frame(name, parent, translation="0 0 0"):
    return (
        f'<PhysicalOffsetFrame name="{name}"><socket_parent>{parent}</socket_parent>'
        f"<translation>{translation}</translation><orientation>0 0 0</orientation>"
        "</PhysicalOffsetFrame>"
    )


def _pin(name, coord, parent, child, at_parent, at_child):
    return (
        f'<PinJoint name="{name}"><socket_parent_frame>p_{name}</socket_parent_frame>'
        f"<socket_child_frame>c_{name}</socket_child_frame>"
        f"<coordinates>{_coordinate(coord)}</coordinates><frames>"
        + _frame(f"p_{name}", parent, at_parent)
        + _frame(f"c_{name}", child, at_child)
        + "</frames></PinJoint>"
    )


def _body(name, wraps=""):
    return (
        f'<Body name="{name}"><mass>1</mass><mass_center>0 0 0</mass_center>'
        f"<inertia>1 1 1 0 0 0</inertia><WrapObjectSet><objects>{wraps}</objects>"
        "</WrapObjectSet></Body>"
    )


def _cylinder(
    name="cyl", quadrant="all", translation="0 1 0", kind="WrapCylinder", axes="0.05 0.05 0.05"
):
    dims = "<radius>0.05</radius><length>1</length>"
    if kind == "WrapEllipsoid":
        dims = f"<dimensions>{axes}</dimensions>"
    elif kind == "WrapSphere":
        dims = "<radius>0.05</radius>"
    return (
        f'<{kind} name="{name}"><xyz_body_rotation>0 0 0</xyz_body_rotation>'
        f"<translation>{translation}</translation><active>true</active>"
        f"<quadrant>{quadrant}</quadrant>{dims}</{kind}>"
    )


def _point(name, frame, location):
    return (
        f'<PathPoint name="{name}"><socket_parent_frame>{frame}</socket_parent_frame>'
        f"<location>{location}</location></PathPoint>"
    )


def _muscle(points, wraps=""):
    return (
        '<Millard2012EquilibriumMuscle name="m"><GeometryPath><PathPointSet><objects>'
        f"{points}</objects></PathPointSet><PathWrapSet><objects>{wraps}</objects>"
        "</PathWrapSet></GeometryPath><max_isometric_force>1000</max_isometric_force>"
        "<optimal_fiber_length>0.1</optimal_fiber_length>"
        "<tendon_slack_length>0.2</tendon_slack_length></Millard2012EquilibriumMuscle>"
    )


def _pathwrap(obj="cyl", rng="-1 -1", method="hybrid"):
    return (
        f'<PathWrap name="pw"><wrap_object>{obj}</wrap_object><method>{method}</method>'
        f"<range>{rng}</range></PathWrap>"
    )


def _document(bodies, joints, forces, ground_wraps="", constraints=""):
    return (
        '<?xml version="1.0" encoding="UTF-8" ?>\n<OpenSimDocument Version="40000">'
        f'<Model name="toy"><Ground name="ground"><WrapObjectSet><objects>{ground_wraps}'
        "</objects></WrapObjectSet></Ground>"
        f"<BodySet><objects>{bodies}</objects></BodySet>"
        f"<JointSet><objects>{joints}</objects></JointSet>"
        f"<ForceSet><objects>{forces}</objects></ForceSet>"
        f"<ConstraintSet><objects>{constraints}</objects></ConstraintSet>"
        "</Model></OpenSimDocument>\n"
    )


ORIGIN, INSERTION = (-0.3, 0.2), (0.25, -0.8)  # relative to the joint at (0, 1, 0)


def _wrap_model(tmp_path, *, quadrant="all", ground_wraps=None, pathwrap=None, name="w.osim"):
    """A link hinged at (0, 1, 0) about z; a muscle from the ground over a cylinder on the
    hinge axis to the link."""
    points = _point("o", "/ground", f"{ORIGIN[0]} {1 + ORIGIN[1]} 0") + _point(
        "i", "/bodyset/link", f"{INSERTION[0]} {INSERTION[1] + 0.5} 0"
    )
    text = _document(
        _body("link"),
        _pin("pin", "q", "/ground", "/bodyset/link", "0 1 0", "0 0.5 0"),
        _muscle(points, _pathwrap() if pathwrap is None else pathwrap),
        ground_wraps=_cylinder(quadrant=quadrant) if ground_wraps is None else ground_wraps,
    )
    path = tmp_path / name
    path.write_text(text)
    return read_osim(path)


def _closed_form(q: float) -> tuple[float, bool]:
    """Planar path around a circle of radius R centred on the hinge: straight when the chord
    clears the circle, else tangents plus the arc the short way round."""
    o = np.array(ORIGIN)
    c, s = math.cos(q), math.sin(q)
    i = np.array([c * INSERTION[0] - s * INSERTION[1], s * INSERTION[0] + c * INSERTION[1]])
    d = i - o
    t = np.clip(-(o @ d) / (d @ d), 0, 1)
    if np.linalg.norm(o + t * d) >= R:
        return float(np.linalg.norm(d)), False
    do, di = np.linalg.norm(o), np.linalg.norm(i)
    gamma = math.acos(o @ i / (do * di))
    arc = gamma - math.acos(R / do) - math.acos(R / di)
    return math.sqrt(do**2 - R**2) + math.sqrt(di**2 - R**2) + R * arc, True


def test_cylinder_on_the_hinge_axis_by_hand(tmp_path):
    """Wrapped, the path's length is the closed form and its moment arm the radius exactly;
    straight, the chord. Both states occur over the range of q."""
    model = _wrap_model(tmp_path)
    q = np.linspace(-0.6, 0.6, 121)
    geo = path_geometry(model, {"q": q}, ["m"], ["q"])
    expected = [_closed_form(v) for v in q]
    wrapped = np.array([w for _, w in expected])
    assert wrapped.any() and (~wrapped).any()
    np.testing.assert_allclose(geo.lengths_m[:, 0], [e for e, _ in expected], atol=1e-12)
    np.testing.assert_allclose(np.abs(geo.moment_arms_m[wrapped, 0, 0]), R, rtol=1e-9)
    nodes = geo.nodes["m"]
    assert (nodes.n[wrapped] == 4).all() and (nodes.n[~wrapped] == 2).all()


def test_sphere_on_the_hinge_by_hand(tmp_path):
    """A sphere centred on the hinge: in the plane of the path the same circle as the
    cylinder's cross-section; the segment wraps only where it passes through the sphere."""
    model = _wrap_model(tmp_path, ground_wraps=_cylinder(kind="WrapSphere"))
    q = np.linspace(-0.6, 0.6, 121)
    geo = path_geometry(model, {"q": q}, ["m"], ["q"])
    expected = [_closed_form(v) for v in q]
    wrapped = np.array([w for _, w in expected])
    np.testing.assert_allclose(geo.lengths_m[:, 0], [e for e, _ in expected], atol=1e-12)
    np.testing.assert_allclose(np.abs(geo.moment_arms_m[wrapped, 0, 0]), R, rtol=1e-9)


def test_sphere_great_circle_out_of_plane(tmp_path):
    """Ends off the hinge plane: the path over the sphere is the great circle through the
    plane of the ends and the centre; its length equals the planar formula in that plane."""
    # the insertion at (0.3, -0.25, -0.12) from the hinge at q = 0
    points = _point("o", "/ground", "-0.3 1.2 0.1") + _point("i", "/bodyset/link", "0.3 0.25 -0.12")
    text = _document(
        _body("link"),
        _pin("pin", "q", "/ground", "/bodyset/link", "0 1 0", "0 0.5 0"),
        _muscle(points, _pathwrap()),
        ground_wraps=_cylinder(kind="WrapSphere"),
    )
    path = tmp_path / "sphere.osim"
    path.write_text(text)
    model = read_osim(path)
    q = np.linspace(-0.4, 0.4, 41)
    geo = path_geometry(model, {"q": q}, ["m"], ["q"])
    o = np.array([-0.3, 0.2, 0.1])
    for k, v in enumerate(q):
        c, s = math.cos(v), math.sin(v)
        i = np.array([c * 0.3 + s * 0.25, s * 0.3 - c * 0.25, -0.12])
        d = i - o
        t = np.clip(-(o @ d) / (d @ d), 0, 1)
        if np.linalg.norm(o + t * d) >= R:
            expected = np.linalg.norm(d)
        else:
            do, di = np.linalg.norm(o), np.linalg.norm(i)
            arc = math.acos(o @ i / (do * di)) - math.acos(R / do) - math.acos(R / di)
            expected = math.sqrt(do**2 - R**2) + math.sqrt(di**2 - R**2) + R * arc
        assert geo.lengths_m[k, 0] == pytest.approx(expected, abs=1e-12)
    n = geo.nodes["m"].n
    assert (n == 4).any() and (n == 2).any()  # wrapped and straight both occur
    h = 1e-6
    lp = path_geometry(model, {"q": q + h}, ["m"]).lengths_m[:, 0]
    lm = path_geometry(model, {"q": q - h}, ["m"]).lengths_m[:, 0]
    np.testing.assert_allclose(geo.moment_arms_m[:, 0, 0], -(lp - lm) / (2 * h), atol=1e-7)


def test_moment_arm_is_the_length_derivative_and_smooth_at_engagement(tmp_path):
    model = _wrap_model(tmp_path)
    q = np.linspace(-0.6, 0.6, 241)
    h = 1e-6
    geo = path_geometry(model, {"q": q}, ["m"], ["q"])
    plus = path_geometry(model, {"q": q + h}, ["m"]).lengths_m[:, 0]
    minus = path_geometry(model, {"q": q - h}, ["m"]).lengths_m[:, 0]
    np.testing.assert_allclose(geo.moment_arms_m[:, 0, 0], -(plus - minus) / (2 * h), atol=1e-7)
    # no jump where the wrap engages: neighbouring moment arms differ by a small step
    assert np.abs(np.diff(geo.moment_arms_m[:, 0, 0])).max() < 2e-3


def test_quadrant_forces_the_side(tmp_path):
    """With the quadrant on the side the chord misses, the path goes round that side: it wraps
    at every pose and is longer than the chord."""
    free = path_geometry(_wrap_model(tmp_path), {"q": np.zeros(1)}, ["m"]).lengths_m[0, 0]
    chord, wrapped = _closed_form(0.0)
    assert not wrapped and free == pytest.approx(chord, abs=1e-12)
    sided = _wrap_model(tmp_path, quadrant="+x", name="sided.osim")  # the chord is on -x
    geo = path_geometry(sided, {"q": np.zeros(1)}, ["m"])
    assert geo.nodes["m"].n[0] == 4 and geo.lengths_m[0, 0] > chord + 1e-3


def test_finite_cylinder_length(tmp_path):
    """A cylinder shifted along its axis beyond the path's reach does not wrap."""
    model = _wrap_model(tmp_path, ground_wraps=_cylinder(translation="0 1 0.8"))
    q = np.linspace(-0.6, 0.6, 61)
    geo = path_geometry(model, {"q": q}, ["m"])
    np.testing.assert_allclose(
        geo.lengths_m[:, 0],
        [np.hypot(*np.subtract(_insertion(v), ORIGIN)) for v in q],
        atol=1e-12,
    )


def _insertion(q):
    c, s = math.cos(q), math.sin(q)
    return c * INSERTION[0] - s * INSERTION[1], s * INSERTION[0] + c * INSERTION[1]


def _coupled_model(tmp_path, constraint_body=None):
    """Two hinged links; q2 = 0.5 q1 + 0.1 by a CoordinateCouplerConstraint."""
    function = (
        "<coupled_coordinates_function><LinearFunction><coefficients>0.5 0.1</coefficients>"
        "</LinearFunction></coupled_coordinates_function>"
        if constraint_body is None
        else constraint_body
    )
    constraint = (
        '<CoordinateCouplerConstraint name="couple"><isEnforced>true</isEnforced>'
        f"{function}<independent_coordinate_names>q1</independent_coordinate_names>"
        "<dependent_coordinate_name>q2</dependent_coordinate_name>"
        "<scale_factor>1</scale_factor></CoordinateCouplerConstraint>"
    )
    joints = _pin("j1", "q1", "/ground", "/bodyset/a", "0 1 0", "0 0.3 0") + _pin(
        "j2", "q2", "/bodyset/a", "/bodyset/b", "0 -0.3 0", "0 0.3 0"
    )
    points = _point("o", "/ground", "0.1 1.2 0") + _point("i", "/bodyset/b", "0.05 -0.2 0")
    path = tmp_path / "coupled.osim"
    path.write_text(
        _document(_body("a") + _body("b"), joints, _muscle(points, ""), constraints=constraint)
    )
    return read_osim(path)


def test_coupler_sets_the_dependent_and_its_chain_rule(tmp_path):
    model = _coupled_model(tmp_path)
    q1 = np.linspace(-0.5, 0.8, 14)
    q = resolve_coordinates(model, {"q1": q1})
    np.testing.assert_allclose(q["q2"], 0.5 * q1 + 0.1)
    geo = path_geometry(model, {"q1": q1}, ["m"], ["q1", "q2"])
    h = 1e-6
    lp = path_geometry(model, {"q1": q1 + h}, ["m"]).lengths_m[:, 0]
    lm = path_geometry(model, {"q1": q1 - h}, ["m"]).lengths_m[:, 0]
    total = -(lp - lm) / (2 * h)  # the dependent follows
    np.testing.assert_allclose(geo.moment_arms_m[:, 0, 0], total, atol=1e-8)
    # per unit rate of the dependent: the same motion, divided by dq2/dq1 = 0.5
    np.testing.assert_allclose(geo.moment_arms_m[:, 0, 1], total / 0.5, atol=1e-8)


def test_missing_coordinates_take_defaults_with_one_warning(tmp_path, caplog):
    model = _coupled_model(tmp_path)
    with caplog.at_level(logging.WARNING, logger="hipocp"):
        q = resolve_coordinates(model, {"unrelated": np.zeros(3)}, source="k.mot", n_frames=3)
    notes = [r.getMessage() for r in caplog.records]
    assert len(notes) == 1 and notes[0].endswith("default values: q1")  # q2 follows q1
    np.testing.assert_allclose(q["q2"], 0.1)


# ---------------------------------------------------------------------------------------------
# Bad input
# ---------------------------------------------------------------------------------------------


def test_unknown_quadrant(tmp_path):
    with pytest.raises(ValueError, match=r"WrapCylinder 'cyl' on 'ground': unknown quadrant '\+w'"):
        _wrap_model(tmp_path, quadrant="+w")


def test_wrap_range_outside_the_path(tmp_path):
    with pytest.raises(
        ValueError, match=r"'m' PathWrap 'pw' \(wrap object 'cyl'\): range 1 5 is outside the path"
    ):
        _wrap_model(tmp_path, pathwrap=_pathwrap(rng="1 5"))


def test_wrap_object_on_no_body(tmp_path):
    with pytest.raises(ValueError, match=r"muscle 'm': PathWrap names wrap object 'nowhere'"):
        _wrap_model(tmp_path, pathwrap=_pathwrap(obj="nowhere"))


def test_coupler_without_its_function(tmp_path):
    with pytest.raises(
        ValueError, match=r"CoordinateCouplerConstraint 'couple': missing <coupled_coordinates"
    ):
        _coupled_model(tmp_path, constraint_body="")


# ---------------------------------------------------------------------------------------------
# WrapEllipsoid
# ---------------------------------------------------------------------------------------------

AXES = (0.07, 0.04, 0.06)  # semi-axes of the test ellipsoid (m)


def _ellipsoid_model(tmp_path, *, axes=AXES, quadrant="all", method="hybrid", ends=None):
    """The hinge model with an ellipsoid at the hinge; ``ends``: origin (ground) and insertion
    (link) relative to the hinge, default the planar ones of :func:`_wrap_model`."""
    origin, insertion = ends or ((*ORIGIN, 0.0), (*INSERTION, 0.0))
    points = _point("o", "/ground", f"{origin[0]} {1 + origin[1]} {origin[2]}") + _point(
        "i", "/bodyset/link", f"{insertion[0]} {insertion[1] + 0.5} {insertion[2]}"
    )
    text = _document(
        _body("link"),
        _pin("pin", "q", "/ground", "/bodyset/link", "0 1 0", "0 0.5 0"),
        _muscle(points, _pathwrap(method=method)),
        ground_wraps=_cylinder(
            kind="WrapEllipsoid", quadrant=quadrant, axes=" ".join(map(str, axes))
        ),
    )
    path = tmp_path / f"ellipsoid_{quadrant}_{method}.osim"
    path.write_text(text)
    return read_osim(path)


def _planar_ellipse_path(q: float) -> float:
    """Shortest planar path from the origin round the ellipse x^2/A^2 + y^2/B^2 = 1 (the
    ellipsoid's section by the hinge plane) to the rotated insertion, found independently:
    every pair of tangent points (B px cos t + A py sin t = A B) joined either way round, the
    arc by adaptive quadrature, the shortest of the eight feasible paths (or the chord when
    it clears the ellipse)."""
    from scipy.integrate import quad

    big_a, big_b = AXES[0], AXES[1]
    o = np.array(ORIGIN)
    c, s = math.cos(q), math.sin(q)
    i = np.array([c * INSERTION[0] - s * INSERTION[1], s * INSERTION[0] + c * INSERTION[1]])
    line = np.linspace(0, 1, 20001)[:, None] * (i - o) + o
    if (np.sum((line / [big_a, big_b]) ** 2, axis=1) >= 1).all():
        return float(np.linalg.norm(i - o))

    def tangents(p):
        amp = math.hypot(big_b * p[0], big_a * p[1])
        phase = math.atan2(big_a * p[1], big_b * p[0])
        off = math.acos(big_a * big_b / amp)
        return phase + off, phase - off

    def point(t):
        return np.array([big_a * math.cos(t), big_b * math.sin(t)])

    def arc(t1, t2):
        return quad(lambda t: math.hypot(big_a * math.sin(t), big_b * math.cos(t)), t1, t2)[0]

    best = math.inf
    for t_o in tangents(o):
        for t_i in tangents(i):
            forward = (t_i - t_o) % (2 * math.pi)
            for sweep in (forward, forward - 2 * math.pi):
                lo, hi = sorted((t_o, t_o + sweep))
                total = (
                    np.linalg.norm(point(t_o) - o) + arc(lo, hi) + np.linalg.norm(i - point(t_i))
                )
                best = min(best, float(total))
    return best


def test_ellipsoid_shaped_as_a_sphere_is_the_sphere(tmp_path):
    """Equal semi-axes: the wrapping plane contains the centre, the path is WrapSphere's great
    circle, in and out of the hinge plane."""
    ends = ((-0.3, 0.2, 0.1), (0.3, -0.25, -0.12))
    q = np.linspace(-0.6, 0.6, 121)
    for kwargs in ({}, {"ends": ends}):
        ell = _ellipsoid_model(tmp_path, axes=(R, R, R), **kwargs)
        sphere = path_geometry(_sphere_like(tmp_path, ell), {"q": q}, ["m"], ["q"])
        geo = path_geometry(ell, {"q": q}, ["m"], ["q"])
        assert (geo.nodes["m"].n == 4).any() and (geo.nodes["m"].n == 2).any()
        np.testing.assert_allclose(geo.lengths_m, sphere.lengths_m, atol=1e-12)
        np.testing.assert_allclose(geo.moment_arms_m, sphere.moment_arms_m, atol=1e-12)


def _sphere_like(tmp_path, model):
    """The same model with the ellipsoid replaced by a WrapSphere of radius R."""
    text = model.path.read_text()
    start, end = text.index("<WrapEllipsoid"), text.index("</WrapEllipsoid>")
    sphere = _cylinder(kind="WrapSphere")
    path = tmp_path / f"sphere_of_{model.path.name}"
    path.write_text(text[:start] + sphere + text[end + len("</WrapEllipsoid>") :])
    return read_osim(path)


def test_ellipsoid_in_its_plane_by_hand(tmp_path):
    """Ends in the hinge plane, a principal plane of the ellipsoid: the path is the shortest
    one round the elliptical section, computed independently; the moment arm is then the
    derivative of that length."""
    model = _ellipsoid_model(tmp_path)
    q = np.linspace(-0.6, 1.2, 91)
    geo = path_geometry(model, {"q": q}, ["m"], ["q"])
    wrapped = geo.nodes["m"].n == 4
    assert wrapped.sum() >= 20 and (~wrapped).sum() >= 20
    expected = [_planar_ellipse_path(v) for v in q]
    np.testing.assert_allclose(geo.lengths_m[:, 0], expected, atol=1e-9)
    h = 1e-6
    plus = path_geometry(model, {"q": q + h}, ["m"]).lengths_m[:, 0]
    minus = path_geometry(model, {"q": q - h}, ["m"]).lengths_m[:, 0]
    np.testing.assert_allclose(geo.moment_arms_m[:, 0, 0], -(plus - minus) / (2 * h), atol=1e-7)


def test_ellipsoid_smooth_across_engagement(tmp_path):
    """Where the segment starts to cut the ellipsoid the wrapped length meets the chord with
    the same slope: the moment arm has no jump there."""
    model = _ellipsoid_model(tmp_path)
    q = np.linspace(-0.6, 0.6, 2401)
    geo = path_geometry(model, {"q": q}, ["m"], ["q"])
    wrapped = geo.nodes["m"].n == 4
    switches = np.flatnonzero(np.diff(wrapped.astype(int)) != 0)
    assert switches.size >= 1
    arm = geo.moment_arms_m[:, 0, 0]
    step = np.abs(np.diff(arm))
    typical = np.median(step)
    for k in switches:
        assert step[k] < 5 * typical + 1e-6, (q[k], step[k], typical)


def test_ellipsoid_quadrant_moves_only_paths_on_the_inactive_side(tmp_path):
    """Off the hinge plane: where the unconstrained path passes on the active side the
    quadrant changes nothing; where it passes on the other side the path is moved (OpenSim
    mirrors its plane-defining surface point to the active side)."""
    ends = ((-0.3, 0.2, 0.1), (0.3, -0.25, -0.12))
    q = {"q": np.linspace(-0.6, 0.6, 61)}
    free = path_geometry(_ellipsoid_model(tmp_path, ends=ends), q, ["m"], ["q"])
    side = free.nodes["m"].x[:, 1:3, 0].mean(axis=1)  # the hinge (wrap centre) is at x = 0
    wrapped = free.nodes["m"].n == 4
    for quadrant, active in (("+x", side > 0), ("-x", side < 0)):
        geo = path_geometry(_ellipsoid_model(tmp_path, quadrant=quadrant, ends=ends), q, ["m"])
        same = ~wrapped | active
        assert same.any() and (~same).any()
        np.testing.assert_allclose(geo.lengths_m[same], free.lengths_m[same], atol=1e-12)
        assert np.abs(geo.lengths_m[~same] - free.lengths_m[~same]).max() > 1e-3


def test_ellipsoid_with_a_zero_or_negative_semi_axis(tmp_path):
    model = _ellipsoid_model(tmp_path, axes=(0.07, 0.0, 0.06))
    with pytest.raises(
        ValueError, match=r"muscle 'm' wraps over WrapEllipsoid 'cyl' .*not all positive"
    ):
        path_geometry(model, {"q": np.zeros(2)}, ["m"])
    with pytest.raises(
        ValueError, match=r"WrapEllipsoid 'cyl' on 'ground': <dimensions> must hold 3 non-neg"
    ):
        _ellipsoid_model(tmp_path, axes=(0.07, -0.04, 0.06))


def test_ellipsoid_unknown_quadrant(tmp_path):
    with pytest.raises(ValueError, match=r"WrapEllipsoid 'cyl' on 'ground': unknown quadrant 'up'"):
        _ellipsoid_model(tmp_path, quadrant="up")


def test_ellipsoid_axial_method_is_refused(tmp_path):
    model = _ellipsoid_model(tmp_path, method="axial")
    with pytest.raises(ValueError, match=r"muscle 'm' wraps over WrapEllipsoid 'cyl'.*axial"):
        path_geometry(model, {"q": np.zeros(2)}, ["m"])


def test_point_inside_the_cylinder_warns_and_stays_straight(tmp_path, caplog):
    """OpenSim's insideRadius: a segment with an end inside the cylinder does not wrap."""
    model = _wrap_model(tmp_path, ground_wraps=_cylinder(translation="-0.29 1.2 0"))
    with caplog.at_level(logging.WARNING, logger="hipocp"):
        geo = path_geometry(model, {"q": np.zeros(2)}, ["m"])
    assert any(
        "muscle m: path point o lies inside WrapCylinder cyl in 2 of 2 frames" in r.getMessage()
        for r in caplog.records
    )
    assert geo.lengths_m[0, 0] == pytest.approx(_closed_form(0.0)[0], abs=1e-12)


# ---------------------------------------------------------------------------------------------
# Against OpenSim's own geometry
# ---------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def rajagopal(shared_data):
    d = shared_data / "opensim-rajagopal-lai-uhlrich2023"
    if not d.is_dir():
        pytest.skip(f"{d} not found")
    return d


def test_agreement_with_opensim_on_a_subset_of_poses(rajagopal, tmp_path):
    """Every 10th of the oracle's poses, its 40 right-side muscles (wrapped ones included):
    lengths within 0.5 mm and moment arms within 2 mm of OpenSim's for >= 99 %."""
    poses, q = read_poses(rajagopal / "oracle" / "poses.csv")
    keep = slice(0, None, 10)
    with (rajagopal / "oracle" / "lengths.csv").open() as fh:
        muscles = next(csv.reader(fh))[1:]
    coords = ["hip_flexion_r", "hip_adduction_r", "hip_rotation_r", "knee_angle_r"]
    coords.append("ankle_angle_r")
    model = read_osim(rajagopal / "RajagopalLaiUhlrich2023.osim")
    geo = path_geometry(model, {c: v[keep] for c, v in q.items()}, muscles, coords)
    write_geometry(geo, poses[keep], tmp_path)
    agreement = compare_geometry(tmp_path, rajagopal / "oracle")
    assert len(agreement.length_errors) == 40 * len(poses[keep])
    assert agreement.length_fraction >= 0.99
    assert agreement.arm_fraction >= 0.99
    wrapped = {"psoas_r", "iliacus_r", "gasmed_r", "gaslat_r", "glmax1_r", "addlong_r"}
    worst = {m: le for m, le, _, _, _ in agreement.per_muscle()}
    assert max(worst[m] for m in wrapped) < 0.5e-3


def test_muscles_solved_together_as_each_alone(rajagopal):
    """Muscles of one path layout are solved as one stack of rows (radii, lengths and bodies
    per row; both kinds of length of the two-wrap gastrocnemii in one solve): every muscle's
    lengths and moment arms as when it is the only one asked for."""
    _, q = read_poses(rajagopal / "oracle" / "poses.csv")
    q = {c: v[::8] for c, v in q.items()}
    model = read_osim(rajagopal / "RajagopalLaiUhlrich2023.osim")
    muscles = ["vasint_r", "vasmed_r", "recfem_r", "addlong_r", "addbrev_r", "semimem_r"]
    muscles += ["gasmed_r", "gaslat_r", "gasmed_l", "soleus_r", "tibant_r", "psoas_r"]
    coords = ["hip_flexion_r", "knee_angle_r", "ankle_angle_r"]
    together = path_geometry(model, q, muscles, coords, warn_inside=False)
    for i, name in enumerate(muscles):
        alone = path_geometry(model, q, [name], coords, warn_inside=False, warn_coordinates=False)
        np.testing.assert_allclose(together.lengths_m[:, i], alone.lengths_m[:, 0], 0, 1e-12)
        np.testing.assert_allclose(
            together.moment_arms_m[:, i], alone.moment_arms_m[:, 0], 0, 1e-12
        )
        np.testing.assert_array_equal(together.nodes[name].n, alone.nodes[name].n)


def test_geometry_script_writes_the_oracle_format(rajagopal, tmp_path):
    from problems.muscle_geometry import main

    poses = tmp_path / "poses.csv"
    lines = (rajagopal / "oracle" / "poses.csv").read_text().splitlines()
    poses.write_text("\n".join(lines[:4]) + "\n")
    summary = main(
        [
            "--model",
            str(rajagopal / "RajagopalLaiUhlrich2023.osim"),
            "--poses",
            str(poses),
            "--out",
            str(tmp_path / "out"),
            "--compare",
            str(rajagopal / "oracle"),
        ]
    )
    for name in ("lengths.csv", "moment_arms.csv"):
        ours = (tmp_path / "out" / name).read_text().splitlines()[0]
        assert ours == (rajagopal / "oracle" / name).read_text().splitlines()[0]
    assert summary["poses"] == 3 and summary["length_fraction"] >= 0.99


def test_values_outside_the_range_are_used_with_one_warning(tmp_path, caplog):
    model = _coupled_model(tmp_path)  # ranges -3 to 3 rad
    with caplog.at_level(logging.WARNING, logger="hipocp"):
        q = resolve_coordinates(model, {"q1": np.array([0.0, 3.5])}, source="k.mot")
    notes = [r.getMessage() for r in caplog.records]
    assert notes == [
        "k.mot: coordinates outside the ranges of coupled.osim, used as given (kinematics from "
        "another model or convention?): q1 0 to 200.5 deg (range -171.9 to 171.9)"
    ]
    np.testing.assert_allclose(q["q1"], [0.0, 3.5])


def test_hip_crossing_segment_either_way_along_the_path():
    """The crossing segment is (node off the leg, node on the leg), whichever way the muscle's
    path runs, tangent points counting on their wrap object's body."""
    from hipocp.opensim.geometry import PathGeometry
    from hipocp.opensim.paths import Nodes
    from hipocp.opensim.stance import _crossing_nodes

    x = np.arange(12.0).reshape(1, 4, 3)
    bodies = ("ground", "pelvis", "femur")
    forward = Nodes(x, x, np.array([[1, 1, 2, 2]]), -np.ones((1, 4), int), -np.ones((1, 4), int),
                    np.zeros((1, 4)), np.array([4]))  # fmt: skip
    backward = Nodes(x, x, np.array([[2, 2, 1, 1]]), -np.ones((1, 4), int), -np.ones((1, 4), int),
                     np.zeros((1, 4)), np.array([4]))  # fmt: skip
    geo = PathGeometry(("f", "b"), (), np.zeros((1, 2)), np.zeros((1, 2, 0)),
                       {"f": forward, "b": backward}, bodies)  # fmt: skip
    p, d = _crossing_nodes(geo, "f", {"femur"})
    np.testing.assert_array_equal(p[0], x[0, 1])
    np.testing.assert_array_equal(d[0], x[0, 2])
    p, d = _crossing_nodes(geo, "b", {"femur"})
    np.testing.assert_array_equal(p[0], x[0, 2])
    np.testing.assert_array_equal(d[0], x[0, 1])
