"""The ``.osim`` reader and its kinematics: hand-checkable toy models and gait2392 subject01."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from hipocp.opensim.files import external_force_columns, read_external_loads, read_storage
from hipocp.opensim.kinematics import (
    FUNCTION_TYPES,
    JOINT_TYPES,
    ConditionalPathPoint,
    Constant,
    LinearFunction,
    MovingPathPoint,
    MultiplierFunction,
    NaturalCubicSpline,
    PiecewiseLinearFunction,
    PolynomialFunction,
    SimmSpline,
    body_fixed_xyz,
    body_poses,
    check_coordinates,
    coordinates_from_storage,
    model_com,
    moment_arms,
    muscle_path,
    path_length,
    read_osim,
    required_coordinates,
    segment_com,
)
from hipocp.vocab import rot_x, rot_y, rot_z, rot_zxy

HIP = ("hip_flexion_r", "hip_adduction_r", "hip_rotation_r")

# ---------------------------------------------------------------------------------------------
# functions
# ---------------------------------------------------------------------------------------------


def test_simm_spline_reproduces_a_cubic_and_extends_along_the_end_tangent():
    x = (-1.0, -0.3, 0.1, 0.4, 1.2, 2.0)

    def cubic(v):
        return 0.5 * v**3 - v**2 + 0.25 * v + 2.0

    s = SimmSpline(x, tuple(cubic(v) for v in x))
    for v in np.linspace(-1.0, 2.0, 37):
        assert s(v) == pytest.approx(cubic(v), abs=1e-12)
    slope = 1.5 * 2.0**2 - 2 * 2.0 + 0.25  # derivative at the last knot
    assert s(2.5) == pytest.approx(cubic(2.0) + 0.5 * slope, abs=1e-12)
    assert SimmSpline((0.0, 1.0), (1.0, 3.0))(2.0) == pytest.approx(5.0)
    # three points: a parabola
    assert SimmSpline((0.0, 1.0, 2.0), (0.0, 1.0, 4.0))(1.5) == pytest.approx(2.25)


def test_natural_spline_matches_scipy():
    x = np.array([-2.0, -1.1, -0.2, 0.5, 1.7, 2.4])
    y = np.sin(x) + 0.1 * x
    s = NaturalCubicSpline(tuple(x), tuple(y))
    ref = CubicSpline(x, y, bc_type="natural")
    v = np.linspace(-2.0, 2.4, 41)
    assert np.allclose([s(t) for t in v], ref(v), atol=1e-13)
    assert s(3.0) == pytest.approx(y[-1] + 0.6 * ref(2.4, 1))


def test_other_functions():
    assert Constant(2.5)(7.0) == 2.5
    assert LinearFunction(2.0, -1.0)(3.0) == 5.0
    assert PolynomialFunction((1.0, 0.0, -2.0))(3.0) == 7.0  # highest power first
    f = PiecewiseLinearFunction((0.0, 1.0, 3.0), (0.0, 2.0, 3.0))
    assert [f(v) for v in (-1.0, 0.5, 2.0, 4.0)] == [-2.0, 1.0, 2.5, 3.5]
    assert MultiplierFunction(LinearFunction(1.0, 0.0), 1.5)(2.0) == 3.0
    with pytest.raises(ValueError, match="x values must be strictly increasing"):
        SimmSpline((0.0, 0.0, 1.0), (1.0, 2.0, 3.0))


# ---------------------------------------------------------------------------------------------
# toy models written to tmp_path
# ---------------------------------------------------------------------------------------------


def _document(joints: str, forces: str = "", bodies: str | None = None) -> str:
    if bodies is None:
        bodies = (
            '<Body name="link"><mass>2</mass><mass_center>0 -0.5 0</mass_center>'
            "<inertia>1 1 1 0 0 0</inertia></Body>"
        )
    return (
        '<?xml version="1.0" encoding="UTF-8" ?>\n<OpenSimDocument Version="40000">'
        '<Model name="toy"><Ground name="ground" />'
        f"<BodySet><objects>{bodies}</objects></BodySet>"
        f"<JointSet><objects>{joints}</objects></JointSet>"
        f"<ForceSet><objects>{forces}</objects></ForceSet>"
        "</Model></OpenSimDocument>\n"
    )


def _frame(name, parent, translation="0 0 0", orientation="0 0 0"):
    return (
        f'<PhysicalOffsetFrame name="{name}"><socket_parent>{parent}</socket_parent>'
        f"<translation>{translation}</translation><orientation>{orientation}</orientation>"
        "</PhysicalOffsetFrame>"
    )


def _coordinate(name, default="0"):
    return (
        f'<Coordinate name="{name}"><default_value>{default}</default_value>'
        "<range>-3 3</range><locked>false</locked></Coordinate>"
    )


def _pin(orientation="0 0 0", kind="PinJoint"):
    return (
        f'<{kind} name="pin"><socket_parent_frame>ground_offset</socket_parent_frame>'
        "<socket_child_frame>link_offset</socket_child_frame>"
        f"<coordinates>{_coordinate('q')}</coordinates><frames>"
        + _frame("ground_offset", "/ground", "0 1 0", orientation)
        + _frame("link_offset", "/bodyset/link", "0 0.5 0")
        + f"</frames></{kind}>"
    )


def _muscle(points: str, wraps: str = "") -> str:
    return (
        '<Thelen2003Muscle name="m"><appliesForce>true</appliesForce>'
        f"<GeometryPath><PathPointSet><objects>{points}</objects></PathPointSet>"
        f"<PathWrapSet><objects>{wraps}</objects></PathWrapSet></GeometryPath>"
        "<max_isometric_force>1000</max_isometric_force>"
        "<optimal_fiber_length>0.1</optimal_fiber_length>"
        "<tendon_slack_length>0.2</tendon_slack_length>"
        "<pennation_angle_at_optimal>0.1</pennation_angle_at_optimal></Thelen2003Muscle>"
    )


def _point(name, body, location, kind="PathPoint", extra=""):
    return (
        f'<{kind} name="{name}"><socket_parent_frame>{body}</socket_parent_frame>'
        f"<location>{location}</location>{extra}</{kind}>"
    )


def _write(tmp_path, text, name="toy.osim"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_pin_joint_pose_by_hand(tmp_path):
    model = read_osim(_write(tmp_path, _document(_pin())))
    assert model.ground == "ground" and model.body_names == ["link"]
    assert model.coordinates["q"].motion_type == "rotational"
    for q in (0.0, 0.3, -1.2):
        r, p = body_poses(model, {"q": q})["link"]
        # the joint sits at (0, 1, 0) in ground and at (0, 0.5, 0) in the link
        assert np.allclose(r, rot_z(q))
        assert np.allclose(p, [0.5 * math.sin(q), 1.0 - 0.5 * math.cos(q), 0.0])
        com = segment_com(model, "link", body_poses(model, {"q": q}))
        assert np.allclose(com, [math.sin(q), 1.0 - math.cos(q), 0.0])
        assert np.allclose(model_com(model, body_poses(model, {"q": q})), com)


def test_offset_frame_orientation_is_body_fixed_xyz(tmp_path):
    model = read_osim(_write(tmp_path, _document(_pin(orientation="1.5707963267948966 0 0"))))
    r, _ = body_poses(model, {"q": 0.4})["link"]
    assert np.allclose(r, rot_x(math.pi / 2) @ rot_z(0.4))
    a, b, c = 0.2, -0.7, 1.1
    assert np.allclose(body_fixed_xyz((a, b, c)), rot_x(a) @ rot_y(b) @ rot_z(c))


def _custom(functions: dict[str, str] | None = None):
    functions = functions or {}
    linear = '<LinearFunction name="function"><coefficients>1 0</coefficients></LinearFunction>'
    axes = [
        ("rotation1", "a", "0 0 1"),
        ("rotation2", "b", "1 0 0"),
        ("rotation3", "c", "0 1 0"),
        ("translation1", "tx", "1 0 0"),
        ("translation2", "ty", "0 1 0"),
        ("translation3", "tz", "0 0 1"),
    ]
    st = "".join(
        f'<TransformAxis name="{n}"><coordinates>{c}</coordinates><axis>{a}</axis>'
        f"{functions.get(n, linear)}</TransformAxis>"
        for n, c, a in axes
    )
    coords = "".join(_coordinate(c) for _, c, _ in axes)
    return (
        '<CustomJoint name="custom"><socket_parent_frame>/ground</socket_parent_frame>'
        "<socket_child_frame>/bodyset/link</socket_child_frame>"
        f"<coordinates>{coords}</coordinates><SpatialTransform>{st}</SpatialTransform>"
        "</CustomJoint>"
    )


def test_custom_joint_rotations_body_fixed_translations_in_parent(tmp_path):
    model = read_osim(_write(tmp_path, _document(_custom())))
    q = {"a": 0.4, "b": -0.3, "c": 0.9, "tx": 0.1, "ty": 0.2, "tz": -0.3}
    r, p = body_poses(model, q)["link"]
    assert np.allclose(r, rot_zxy(0.4, -0.3, 0.9))  # R1 R2 R3, each about the rotated axis
    assert np.allclose(p, [0.1, 0.2, -0.3])  # the translation is not rotated
    assert {c.motion_type for c in model.coordinates.values()} == {"rotational", "translational"}


def test_coupled_coordinate_through_a_spline(tmp_path):
    spline = (
        '<MultiplierFunction name="function"><function><SimmSpline><x>-1 0 1 2</x>'
        "<y>0 0.1 0.4 0.9</y></SimmSpline></function><scale>2</scale></MultiplierFunction>"
    )
    text = _document(_custom({"translation1": spline}))
    text = text.replace("<coordinates>tx</coordinates>", "<coordinates>a</coordinates>").replace(
        _coordinate("tx"), ""
    )
    model = read_osim(_write(tmp_path, text))
    assert "tx" not in model.coordinates
    _, p = body_poses(model, {"a": 1.0})["link"]
    assert p[0] == pytest.approx(0.8)
    assert model.coordinates["a"].motion_type == "rotational"


def test_muscle_geometry_on_a_pin(tmp_path):
    points = _point("origin", "/ground", "1 1 0") + _point("insertion", "/bodyset/link", "0 -0.5 0")
    model = read_osim(_write(tmp_path, _document(_pin(), _muscle(points))))
    m = model.muscles["m"]
    assert m.kind == "Thelen2003Muscle" and m.max_isometric_force == 1000.0
    assert m.pennation_angle_at_optimal == 0.1 and m.bodies == ("ground", "link")
    assert model.muscles_crossing("pin") == ["m"]
    for q in (0.0, 0.5, -0.8):
        poses = body_poses(model, {"q": q})
        path = muscle_path(model, "m", poses, {"q": q})
        assert [b for b, _ in path] == ["ground", "link"]
        assert np.allclose(path[1][1], [math.sin(q), 1.0 - math.cos(q), 0.0])
        length = math.sqrt(2.0 - 2.0 * math.sin(q))
        assert path_length(model, "m", poses, {"q": q}) == pytest.approx(length)
        r = moment_arms(model, ["m"], {"q": q}, ["q"])
        assert r.shape == (1, 1)
        assert r[0, 0] == pytest.approx(math.cos(q) / length, abs=1e-8)  # -dL/dq


def test_conditional_and_moving_points(tmp_path):
    points = (
        _point("origin", "/ground", "1 1 0")
        + _point(
            "via",
            "/ground",
            "1 0 0",
            "ConditionalPathPoint",
            "<socket_coordinate>/jointset/pin/q</socket_coordinate><range>0.5 1</range>",
        )
        + '<MovingPathPoint name="moving"><socket_parent_frame>/bodyset/link</socket_parent_frame>'
        "<socket_x_coordinate>/jointset/pin/q</socket_x_coordinate>"
        "<socket_y_coordinate>/jointset/pin/q</socket_y_coordinate>"
        "<x_location><LinearFunction><coefficients>0.1 0</coefficients></LinearFunction>"
        "</x_location><y_location><Constant><value>-0.5</value></Constant></y_location>"
        "<location>0 0 0.25</location></MovingPathPoint>"
    )
    model = read_osim(_write(tmp_path, _document(_pin(), _muscle(points))))
    path = model.muscles["m"].path
    assert isinstance(path[1], ConditionalPathPoint) and path[1].coordinate == "q"
    assert isinstance(path[2], MovingPathPoint)
    for q, n_active in ((0.0, 2), (0.5 - 5e-6, 3), (0.75, 3), (1.0 + 5e-6, 3), (1.1, 2)):
        poses = body_poses(model, {"q": q})
        active = muscle_path(model, "m", poses, {"q": q})
        assert len(active) == n_active
        r, p = poses["link"]
        assert np.allclose(active[-1][1], r @ [0.1 * q, -0.5, 0.25] + p)


def test_wrapping_is_recorded_and_reported(tmp_path):
    bodies = (
        '<Body name="link"><mass>2</mass><mass_center>0 -0.5 0</mass_center>'
        "<inertia>1 1 1 0 0 0</inertia><WrapObjectSet><objects>"
        '<WrapCylinder name="cyl"><xyz_body_rotation>0 0 0</xyz_body_rotation>'
        "<translation>0 0.5 0</translation><active>true</active><quadrant>-x</quadrant>"
        "<radius>0.05</radius><length>0.2</length></WrapCylinder>"
        "</objects></WrapObjectSet></Body>"
    )
    points = _point("origin", "/ground", "1 1 0") + _point("insertion", "/bodyset/link", "0 -0.5 0")
    wrap = (
        '<PathWrap name="w"><wrap_object>cyl</wrap_object><method>hybrid</method>'
        "<range>-1 -1</range></PathWrap>"
    )
    model = read_osim(_write(tmp_path, _document(_pin(), _muscle(points, wrap), bodies)))
    cyl = model.wrap_objects["cyl"]
    assert (cyl.kind, cyl.body, cyl.quadrant) == ("WrapCylinder", "link", "-x")
    assert cyl.dimensions == {"radius": (0.05,), "length": (0.2,)}
    assert [w.wrap_object for w in model.muscle("m").wraps] == ["cyl"]


def test_unsupported_joint_type(tmp_path):
    path = _write(tmp_path, _document(_pin(kind="EllipsoidJoint")))
    msg = (
        f"{path}: joint type EllipsoidJoint ('pin') is not supported; "
        f"supported: {', '.join(JOINT_TYPES)}"
    )
    with pytest.raises(ValueError, match=f"^{re.escape(msg)}$"):
        read_osim(path)


def test_unsupported_function_type(tmp_path):
    gcv = '<GCVSpline name="function"><x>0 1</x><y>0 1</y></GCVSpline>'
    path = _write(tmp_path, _document(_custom({"translation2": gcv})))
    msg = (
        f"{path}: function type GCVSpline (CustomJoint 'custom' TransformAxis 'translation2') "
        f"is not supported; supported: {', '.join(FUNCTION_TYPES)}"
    )
    with pytest.raises(ValueError, match=f"^{re.escape(msg)}$"):
        read_osim(path)


def test_unsupported_path_point_and_unknown_frame(tmp_path):
    bad = _point("p", "/ground", "0 0 0", "SpiralPathPoint") + _point("i", "/bodyset/link", "0 0 0")
    path = _write(tmp_path, _document(_pin(), _muscle(bad)))
    with pytest.raises(ValueError, match=r"path point type SpiralPathPoint \('p', muscle 'm'\)"):
        read_osim(path)
    lost = _point("p", "/bodyset/femur", "0 0 0") + _point("i", "/bodyset/link", "0 0 0")
    path = _write(tmp_path, _document(_pin(), _muscle(lost)))
    with pytest.raises(ValueError, match=r"frame '/bodyset/femur' .* is not a body or frame"):
        read_osim(path)


def test_old_document_version_is_refused(tmp_path):
    path = _write(tmp_path, _document(_pin()).replace('Version="40000"', 'Version="20302"'))
    with pytest.raises(ValueError, match="OpenSimDocument Version '20302' is not supported"):
        read_osim(path)


def test_coordinate_checks(tmp_path):
    model = read_osim(_write(tmp_path, _document(_custom())))
    assert required_coordinates(model) == ("a", "b", "c", "tx", "ty", "tz")
    check_coordinates(model, dict.fromkeys(required_coordinates(model), 0.0))
    msg = f"{model.path}: missing values for coordinates ['c', 'tz']; unknown coordinates ['d']"
    with pytest.raises(ValueError, match=re.escape(msg)):
        check_coordinates(model, {"a": 0, "b": 0, "tx": 0, "ty": 0, "d": 1})
    # missing coordinates take their defaults, unknown ones are ignored
    assert np.allclose(body_poses(model, {"d": 3.0})["link"][1], 0.0)


# ---------------------------------------------------------------------------------------------
# gait2392, subject01
# ---------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def gait(shared_data):
    return shared_data / "opensim-gait2392"


@pytest.fixture(scope="module")
def subject01(gait):
    return read_osim(gait / "subject01_simbody_adjusted.osim")


@pytest.fixture(scope="module")
def ik(gait, subject01):
    table = read_storage(gait / "subject01_walk1_ik.mot", require_in_degrees=True)
    return table, coordinates_from_storage(subject01, table)


def _pose_at(q_table, i):
    return {k: v[i] for k, v in q_table.items()}


def test_subject01_contents(subject01):
    m = subject01
    assert len(m.bodies) == 12 and len(m.joints) == 12 and len(m.coordinates) == 23
    assert len(m.muscles) == 92
    assert {mm.kind for mm in m.muscles.values()} == {"Thelen2003Muscle"}
    assert m.mass == pytest.approx(72.6, abs=0.05)
    assert m.joints[0].name == "ground_pelvis" and m.joints[0].parent.body == "ground"
    assert m.coordinates["pelvis_tx"].motion_type == "translational"
    assert m.coordinates["knee_angle_r"].motion_type == "rotational"
    moving = [p for mm in m.muscles.values() for p in mm.path if isinstance(p, MovingPathPoint)]
    conditional = [
        p for mm in m.muscles.values() for p in mm.path if isinstance(p, ConditionalPathPoint)
    ]
    assert moving and {p.body for p in moving} == {"tibia_r", "tibia_l"}  # patellar tendon
    for points in (moving, conditional):
        sides = [p.name.split("-")[0][-1] for p in points]
        assert sides.count("r") == sides.count("l") > 0


def test_hip_crossing_muscles(subject01):
    right = subject01.muscles_crossing("hip_r")
    left = subject01.muscles_crossing("hip_l")
    assert len(right) == len(left) == 27
    assert [n[:-2] for n in right] == [n[:-2] for n in left]
    assert {"glut_med1_r", "iliacus_r", "psoas_r", "rect_fem_r", "bifemlh_r"} <= set(right)
    assert "bifemsh_r" not in right and "vas_lat_r" not in right
    assert not any(m.wraps for m in subject01.muscles.values())  # no PathWrap in this file


def test_default_pose_chains_the_joint_offsets(subject01):
    m = subject01
    poses = body_poses(m)
    q = {c.name: c.default_value for c in m.coordinates.values()}
    pelvis = np.array([q["pelvis_tx"], q["pelvis_ty"], q["pelvis_tz"]])
    assert np.allclose(poses["pelvis"][1], pelvis) and np.allclose(poses["pelvis"][0], np.eye(3))
    hip = m.joint("hip_r")
    assert np.allclose(poses["femur_r"][1], pelvis + hip.parent.translation)
    knee = m.joint("knee_r")
    shift = [ax.value(q) for ax in knee.axes[3:]]
    assert shift[1] < -0.3  # the knee is some 40 cm below the hip
    assert np.allclose(poses["tibia_r"][1], poses["femur_r"][1] + shift)
    # left and right legs mirror each other about the sagittal plane
    for side in ("femur", "tibia", "talus", "calcn", "toes"):
        r, l_ = poses[f"{side}_r"][1], poses[f"{side}_l"][1]
        assert np.allclose(r * [1, 1, -1], l_, atol=1e-9)


def test_hip_and_knee_flexion_move_the_shank_as_expected(subject01):
    flexed = body_poses(subject01, {"hip_flexion_r": math.pi / 2})
    hip, knee = flexed["femur_r"][1], flexed["tibia_r"][1]
    thigh = knee - hip
    assert thigh[0] > 0.35 and abs(thigh[1]) < 0.05  # the thigh points forward
    bent = body_poses(subject01, {"knee_angle_r": -math.pi / 2})  # gait2392: flexion < 0
    shank = bent["talus_r"][1] - bent["tibia_r"][1]
    assert shank[0] < -0.35 and abs(shank[1]) < 0.06  # the shank points backward


def test_right_stance_foot_on_the_floor_under_the_centre_of_pressure(gait, subject01, ik):
    table, q_table = ik
    grf = read_storage(gait / "subject01_walk1_grf.mot")
    right = read_external_loads(gait / "foot_floor_loads.xml")[0]
    force, cop, _ = external_force_columns(right, grf)
    checked = 0
    for i, t in enumerate(table.time_s):
        if not 0.75 <= t <= 1.25:  # flat-foot part of the right stance
            continue
        fy = np.interp(t, grf.time_s, force[:, 1])
        assert fy > 300.0
        p = np.array([np.interp(t, grf.time_s, cop[:, k]) for k in range(3)])
        poses = body_poses(subject01, _pose_at(q_table, i))
        heel, toes = poses["calcn_r"][1], poses["toes_r"][1]
        for origin in (heel, toes):
            assert 0.0 < origin[1] - p[1] < 0.10  # a few cm above the floor
        # horizontal distance of the CoP from the heel-to-toes segment
        a, b, c = heel[[0, 2]], toes[[0, 2]], p[[0, 2]]
        s = np.clip((c - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
        assert np.linalg.norm(c - (a + s * (b - a))) < 0.05
        checked += 1
    assert checked > 20


def _conditional_points(model, name):
    """The conditional path points of a muscle."""
    return [p for p in model.muscles[name].path if isinstance(p, ConditionalPathPoint)]


def _pairs(items):
    return zip(items[:-1], items[1:], strict=True)


def _hip_moment_arms(model, q_table, n_rows):
    """Moment arms (frames, muscles, 3) and, per frame step, whether a conditional point
    of the muscle switched (frames - 1, muscles)."""
    names = model.muscles_crossing("hip_r")
    arms, states = [], []
    for i in range(n_rows):
        q = _pose_at(q_table, i)
        arms.append(moment_arms(model, names, q, HIP))
        paths = [_conditional_points(model, n) for n in names]
        states.append([[p.is_active(q) for p in conditional] for conditional in paths])
    switched = [[a != b for a, b in zip(s0, s1, strict=True)] for s0, s1 in _pairs(states)]
    return names, np.array(arms), np.array(switched)


@pytest.mark.slow
def test_hip_moment_arms_over_the_trial(subject01, ik):
    table, q_table = ik
    names, arms, switched = _hip_moment_arms(subject01, q_table, table.n_rows)
    assert arms.shape == (table.n_rows, 27, 3)
    jumps = np.abs(np.diff(arms, axis=0)).max(axis=2)  # (frames - 1, muscles)
    assert jumps[~switched].max() < 0.006  # < 6 mm between 60 Hz frames

    stance = (table.time_s > 0.65) & (table.time_s < 1.4)
    col = {n: i for i, n in enumerate(names)}
    for n in ("glut_med1_r", "glut_med2_r", "glut_med3_r"):
        assert np.all(arms[stance, col[n], 1] < -0.01)  # abductors
    assert np.all(arms[stance, col["iliacus_r"], 0] > 0.01)  # hip flexor
    assert np.all(arms[stance, col["psoas_r"], 0] > 0.01)
    for n in ("glut_max1_r", "glut_max2_r", "glut_max3_r"):
        assert np.all(arms[stance, col[n], 0] < -0.01)  # extensors
    for n in ("add_long_r", "add_brev_r", "add_mag1_r"):
        assert np.all(arms[stance, col[n], 1] > 0.01)  # adductors


@pytest.mark.slow
def test_hip_moment_arms_at_one_kilohertz(gait, subject01):
    table = read_storage(gait / "subject01_walk1_Kinematics.sto", require_in_degrees=True)
    q_table = coordinates_from_storage(subject01, table)
    _, arms, switched = _hip_moment_arms(subject01, q_table, table.n_rows)
    jumps = np.abs(np.diff(arms, axis=0)).max(axis=2)
    assert jumps[~switched].max() < 0.001  # < 1 mm between 1 ms frames


def test_coordinates_from_a_table_convert_only_rotations(subject01, ik):
    table, q_table = ik
    assert set(q_table) == set(subject01.coordinates)
    assert np.allclose(q_table["hip_flexion_r"], np.deg2rad(table.column("hip_flexion_r")))
    assert np.array_equal(q_table["pelvis_ty"], table.column("pelvis_ty"))


def test_table_without_in_degrees_is_refused(subject01, tmp_path):
    path = tmp_path / "q.mot"
    path.write_text("q\nendheader\ntime\thip_flexion_r\n0\t10\n1\t20\n")
    msg = f"{path}: header has no inDegrees=yes|no line; cannot tell whether angles are in degrees"
    with pytest.raises(ValueError, match=re.escape(msg)):
        coordinates_from_storage(subject01, read_storage(path))


def test_generic_and_opensim3_models(gait, shared_data, subject01):
    generic = read_osim(gait / "gait2392_thelen2003muscle.osim")
    assert len(generic.muscles) == 92 and len(generic.muscles_crossing("hip_r")) == 27

    # the scaled subject is bigger than the generic model in the thigh
    def thigh(m):
        return np.linalg.norm(body_poses(m)["tibia_r"][1] - body_poses(m)["femur_r"][1])

    assert thigh(subject01) > thigh(generic)
    old = read_osim(shared_data / "emg-walking-gait2392" / "ScaledModel.osim")  # OpenSim 3 layout
    assert old.version == 30000 and len(old.muscles) == 92
    assert len(old.muscles_crossing("hip_r")) == 27
    assert old.coordinates["mtp_angle_r"].locked
    assert "mtp_angle_r" not in required_coordinates(old)
    poses = body_poses(old)
    assert poses["femur_r"][1][1] < poses["pelvis"][1][1]
    assert old.mass == pytest.approx(70.6, abs=0.5)
