"""The embedded *representative* right-leg walking stance: how it is made, and its loader.

The trial is representative, not measured: every curve is a smooth analytic shape (sums of
Gaussians and raised-cosine windows with hand-chosen coefficients) whose landmarks -- values and
timings of peaks, valleys and zero crossings -- follow the published normative descriptions of
adult level walking at a natural speed:

* D. A. Winter, *Biomechanics and Motor Control of Human Movement*, 4th ed., Wiley (2009),
  normative gait tables and figures (joint angles, ground reaction forces);
* M. P. Kadaba, H. K. Ramakrishnan, M. E. Wootten, "Measurement of lower extremity kinematics
  during level walking", *J. Orthop. Res.* 8(3):383-392 (1990);
* J. Perry, J. M. Burnfield, *Gait Analysis: Normal and Pathological Function*, 2nd ed.,
  SLACK (2010).

No number was read from any measured data set: the coefficients below were chosen by hand,
helped by numerical checks of the landmarks and of the resulting pelvis motion. The subject is a
78 kg, 1.72 m adult; the stance of the right leg lasts 0.65 s from heel strike to toe-off and is
sampled at 201 instants.

The ankle angle is not authored on its own: a foot-to-ground pitch is (heel rocker to foot flat
at 12.5 % stance, flat foot, heel rise from 44 % accelerating to toe-off) and the ankle follows
from the sagittal chain ``pitch = tilt + hip flexion - knee flexion + dorsiflexion``, so that the
flat foot really is flat on the ground. Its shape (plantarflexion to about -6.7 deg at 10 %,
dorsiflexion to 10 deg at about 70 %, -16 deg at toe-off) is a result that matches the normative
landmarks.

Pelvis path and centre of pressure: the CoP is a path in the foot frame of
``generic_model(height_m=1.72, body_mass_kg=78)``, along the sole from the ``heel`` point to the
``first_metatarsal_head`` (reached at 65 % stance) and on towards the hallux (70 % of the way to
the ``toe`` point at toe-off). A pelvis position that keeps this foot point exactly on a CoP
rolling over the ground without slip exists (:func:`pelvis_position_m`), but with hand-authored
angles it moves the hip centre unevenly (0.9 to 2.6 m/s within stance) and its accelerations
would dominate the leg's inertia. So the pelvis moves forward at the steady speed of the
least-squares line through those positions (1.28 m/s) and up and down along their
least-squares cubic (0.86-0.90 m above the ground) (:func:`smooth_pelvis_path`); its lateral
position is authored, 0.015 m lateral of the CoP line (:data:`HIP_LATERAL_OF_COP_M`, which
sets the size of the hip abduction moment). The CoP on the ground is the foot's CoP point
through these kinematics, projected on the ground (``y = 0``) at ``z = 0.09`` m. The planted
foot therefore slides on the ground, by up to 6.7 cm from where a rolling foot would be, and
the CoP moves back by up to 6 cm in pre-swing: the price of smooth inertia with hand-authored
angles, reported by :func:`foot_slip_m`. The joint moments stay consistent with the foot's
geometry, since the CoP is a point of the foot.

Sign conventions (ground frame X forward, Y up, Z right; OpenSim pelvis Z-X-Y sequence):

* ``pelvis_tilt`` is a rotation about +Z: positive lifts the front of the pelvis (posterior
  tilt), so the slightly negative values here are a small anterior tilt;
* ``pelvis_list`` is a rotation about +X: positive lowers the right side;
* ``pelvis_rotation`` is a rotation about +Y: positive turns the pelvis to the left, i.e. brings
  the right hip forward;
* the free moment is about +Y only: positive turns the toes of the right foot medially.

:func:`representative_stance` reads ``hipocp/data/walking_stance_representative.csv``;
:func:`make_trial` makes it again (``python problems/make_representative_stance.py`` writes it).
"""

from __future__ import annotations

from importlib.resources import as_file, files

import numpy as np

from hipocp.model import Model, leg_pose
from hipocp.trial import Trial, read_trial_csv
from hipocp.vocab import GRAVITY_M_S2, rot_zxy

BODY_MASS_KG = 78.0
HEIGHT_M = 1.72
STANCE_S = 0.65
N_SAMPLES = 201
NAME = "walking_stance_representative"
SOURCE = "representative"
REPRESENTATIVE_STANCE_CSV = "walking_stance_representative.csv"

# ground position of the CoP at heel strike (m) and its constant lateral coordinate
COP_START_X_M = 0.30
COP_Z_M = 0.09
# share of the CoP's progress from the heel to the first metatarsal head, the stance fraction
# at which it reaches it, and how far towards the toe tip it ends (hallux)
COP_PATH_SPLIT = 0.80
COP_MTH_AT = 0.65
COP_HALLUX_FRACTION = 0.7
# the pelvis path is the least-squares polynomial in time, of these degrees forwards and upwards,
# through the positions that would keep the CoP point of the foot on its ground point
PELVIS_POLYNOMIAL_DEGREE = (1, 3)
# the right hip centre's lateral distance from the CoP line (m): the pelvis path across is
# authored, not fitted (see make_trial)
HIP_LATERAL_OF_COP_M = 0.015

COMMENTS = (
    "REPRESENTATIVE right-leg walking stance, NOT MEASURED DATA.",
    "Smooth analytic curves (sums of Gaussians, raised cosines) authored by hand so that their "
    "landmarks follow normative descriptions of adult level walking:",
    "  Winter DA (2009) Biomechanics and Motor Control of Human Movement, 4th ed., Wiley - "
    "normative gait tables;",
    "  Kadaba MP, Ramakrishnan HK, Wootten ME (1990) Measurement of lower extremity kinematics "
    "during level walking. J Orthop Res 8(3):383-392;",
    "  Perry J, Burnfield JM (2010) Gait Analysis: Normal and Pathological Function, 2nd ed., "
    "SLACK.",
    "Subject 78 kg, 1.72 m; right leg; heel strike to toe-off in 0.65 s, 201 samples.",
    "Ground frame X forward, Y up, Z right. Pelvis tilt/list/rotation: OpenSim Z-X-Y; tilt > 0 "
    "is posterior (front up), list > 0 lowers the right side, rotation > 0 brings the right hip "
    "forward.",
    "The CoP is a path of the generic model's foot (heel to first metatarsal head) and the "
    "pelvis position (right hip joint centre) is computed so that this foot point lies on the "
    "ground CoP at every sample.",
    "The ankle angle follows from a prescribed pitch of the foot on the ground (heel rocker, flat "
    "foot, heel rise) through the sagittal chain tilt + hip - knee + ankle.",
    "Generated by problems/make_representative_stance.py (hipocp.generic.stance).",
)


def _gauss(s: np.ndarray, centre: float, width: float) -> np.ndarray:
    """Unit Gaussian bump ``exp(-((s - centre) / width)^2 / 2)``."""
    return np.exp(-0.5 * ((s - centre) / width) ** 2)


def _bumps(s: np.ndarray, terms: tuple[tuple[float, float, float], ...]) -> np.ndarray:
    """Sum of ``amplitude * gauss(s, centre, width)`` over ``(amplitude, centre, width)`` terms."""
    return sum(a * _gauss(s, c, w) for a, c, w in terms)


def _rise(s: np.ndarray, start: float, end: float) -> np.ndarray:
    """Raised-cosine step from 0 (``s <= start``) to 1 (``s >= end``)."""
    x = np.clip((s - start) / (end - start), 0.0, 1.0)
    return 0.5 * (1.0 - np.cos(np.pi * x))


def _window(s: np.ndarray, rise: tuple[float, float], fall: tuple[float, float]) -> np.ndarray:
    """Smooth plateau: raised-cosine rise over ``rise`` and fall over ``fall``."""
    return _rise(s, *rise) * (1.0 - _rise(s, *fall))


# ---- joint and pelvis angles (degrees) as functions of the stance fraction s in [0, 1] ----
# Each curve is ``offset + slope * s + sum of amplitude * gauss(s, centre, width)`` with the
# coefficients below: (offset, slope, ((amplitude, centre, width), ...)).
Trend = tuple[float, float, tuple[tuple[float, float, float], ...]]

HIP_FLEXION = (33.0, -52.0, ((3.0, 0.12, 0.1), (26.0, 1.22, 0.2)))
HIP_ADDUCTION = (0.0, -3.0, ((5.5, 0.18, 0.12), (-2.0, 1.0, 0.2)))
KNEE_FLEXION = (1.6, 0.0, ((14.5, 0.19, 0.11), (8.5, 0.42, 0.115), (52.5, 1.2, 0.22)))
PELVIS_TILT = (-10.0, 0.0, ((0.8, 0.15, 0.12), (-0.8, 0.65, 0.15)))
PELVIS_LIST = (0.0, 0.0, ((-4.0, 0.18, 0.14), (2.0, 0.95, 0.16)))

# foot pitch on the ground: at heel strike (deg), stance fraction of foot flat, start of the
# heel rise, pitch at toe-off (deg) and the power of the heel-rise curve
FOOT_PITCH_HS_DEG = 18.0
FOOT_FLAT_AT = 0.125
HEEL_RISE_START = 0.44
FOOT_PITCH_TO_DEG = -63.5
HEEL_RISE_POWER = 2.8


def _trend(s: np.ndarray, spec: Trend) -> np.ndarray:
    """``offset + slope * s`` plus Gaussian bumps, from ``(offset, slope, bumps)``."""
    offset, slope, bumps = spec
    return offset + slope * s + _bumps(s, bumps)


def hip_flexion_deg(s: np.ndarray) -> np.ndarray:
    """Flexed (34 deg) at heel strike, extending nearly linearly to -6.6 deg at 88 % stance."""
    return _trend(s, HIP_FLEXION)


def hip_adduction_deg(s: np.ndarray) -> np.ndarray:
    """About 2 deg at heel strike, 6.5 deg peak at 17 % stance, -5 deg at toe-off."""
    return _trend(s, HIP_ADDUCTION)


def hip_rotation_deg(s: np.ndarray) -> np.ndarray:
    """Small; cancels the pelvis rotation so the planted foot hardly turns on the ground."""
    return 1.0 - pelvis_rotation_deg(s) + _bumps(s, ((-2.0, 0.18, 0.12),))


def knee_flexion_deg(s: np.ndarray) -> np.ndarray:
    """Loading-response wave (17.5 deg at 20 %), 5 deg at 64 %, 36 deg at toe-off."""
    return _trend(s, KNEE_FLEXION)


def foot_pitch_deg(s: np.ndarray) -> np.ndarray:
    """Sagittal angle of the sole to the ground (toe up positive).

    Heel rocker down to foot flat, flat foot, then a heel rise accelerating to toe-off.
    """
    heel_rise = np.clip((s - HEEL_RISE_START) / (1.0 - HEEL_RISE_START), 0.0, 1.0)
    return (
        FOOT_PITCH_HS_DEG * (1.0 - _rise(s, 0.0, FOOT_FLAT_AT))
        + FOOT_PITCH_TO_DEG * heel_rise**HEEL_RISE_POWER
    )


def ankle_dorsiflexion_deg(s: np.ndarray) -> np.ndarray:
    """Dorsiflexion that gives the foot its pitch on the ground, in the sagittal plane.

    ``foot pitch = pelvis tilt + hip flexion - knee flexion + ankle dorsiflexion``: plantarflexion
    after heel strike, dorsiflexion as the shank rolls over the flat foot, push-off
    plantarflexion.
    """
    return foot_pitch_deg(s) - pelvis_tilt_deg(s) - hip_flexion_deg(s) + knee_flexion_deg(s)


def pelvis_tilt_deg(s: np.ndarray) -> np.ndarray:
    """A small, nearly constant anterior tilt (negative: see the module sign conventions)."""
    return _trend(s, PELVIS_TILT)


def pelvis_list_deg(s: np.ndarray) -> np.ndarray:
    """Right side up during loading response (contralateral drop), slightly down at toe-off."""
    return _trend(s, PELVIS_LIST)


def pelvis_rotation_deg(s: np.ndarray) -> np.ndarray:
    """Right hip forward at heel strike, behind at toe-off."""
    return 3.5 * np.cos(np.pi * s)


# ---- ground reaction (in body weights) and free moment ----


def grf_bw(s: np.ndarray) -> np.ndarray:
    """Force of the ground on the right foot in body weights.

    Parameters
    ----------
    s : (N,) stance fraction, 0 at heel strike and 1 at toe-off.

    Returns
    -------
    numpy.ndarray
        (N, 3): anterior-posterior (braking to -0.16 BW, then propulsion to 0.24 BW, crossing
        zero at 47.5 %),
        vertical (1.18 BW at 22 %, 0.76 BW at 51 %, 1.11 BW at 77 %; 0.05 BW at heel strike and
        0.02 BW at toe-off) and medio-lateral (medial, i.e. negative, after a small lateral
        blip at heel strike).
    """
    ends = 0.05 * (1.0 - s) + 0.02 * s
    vertical = ends + _window(s, (0.0, 0.13), (0.80, 1.0)) * (
        0.72 + _bumps(s, ((0.42, 0.22, 0.075), (0.36, 0.77, 0.075)))
    )
    envelope = _window(s, (0.0, 0.05), (0.90, 1.0))
    forward = envelope * _bumps(s, ((-0.16, 0.13, 0.08), (0.24, 0.82, 0.08)))
    lateral = envelope * (-0.06 + _bumps(s, ((0.03, 0.85, 0.12),))) + _bumps(
        s, ((0.035, 0.025, 0.015),)
    )
    return np.column_stack([forward, vertical, lateral])


def free_moment_y_nm(s: np.ndarray) -> np.ndarray:
    """Free moment about the vertical axis (N m); positive turns the toes medially."""
    return _window(s, (0.0, 0.1), (0.9, 1.0)) * _bumps(s, ((-1.5, 0.15, 0.08), (4.0, 0.65, 0.15)))


# ---- centre of pressure and the pelvis position that makes it sit on the ground ----


def cop_progress(s: np.ndarray) -> np.ndarray:
    """Fraction of the CoP path (heel, first metatarsal head, hallux) covered, 0 to 1.

    Under the heel and towards the midfoot during loading response (heel rocker), steadily
    forward under the midfoot in mid-stance, at the metatarsal heads by 65 % stance (forefoot
    rocker) and towards the hallux in pre-swing, as in the CoP paths of Perry & Burnfield 2010
    (ch. 4) and Winter 2009.
    """
    first = np.sin(0.5 * np.pi * np.clip(s / COP_MTH_AT, 0.0, 1.0))
    return COP_PATH_SPLIT * first + (1 - COP_PATH_SPLIT) * _rise(s, COP_MTH_AT, 1.0)


def _cop_path(model: Model) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Heel, first metatarsal head and the hallux point of the CoP path (foot frame)."""
    heel = np.asarray(model.foot_points_m["heel"], dtype=float)
    mth = np.asarray(model.foot_points_m["first_metatarsal_head"], dtype=float)
    toe = np.asarray(model.foot_points_m["toe"], dtype=float)
    hallux = mth + COP_HALLUX_FRACTION * (toe - mth)
    return heel, mth, hallux


def _path_distance(model: Model, s: np.ndarray) -> np.ndarray:
    """Distance (m) covered along the CoP path: the share :data:`COP_PATH_SPLIT` of the
    progress takes it from the heel to the first metatarsal head, the rest to the hallux."""
    heel, mth, hallux = _cop_path(model)
    a, b = np.linalg.norm(mth - heel), np.linalg.norm(hallux - mth)
    p = cop_progress(s)
    return a * np.minimum(p / COP_PATH_SPLIT, 1.0) + b * np.maximum(
        (p - COP_PATH_SPLIT) / (1.0 - COP_PATH_SPLIT), 0.0
    )


def cop_in_foot_m(model: Model, s: np.ndarray) -> np.ndarray:
    """CoP in the foot frame: along the sole, heel to first metatarsal head to hallux.

    Parameters
    ----------
    model : the model whose ``heel``, ``first_metatarsal_head`` and ``toe`` points are used.
    s : (N,) stance fraction.

    Returns
    -------
    numpy.ndarray
        (N, 3) foot-frame coordinates, metres.
    """
    heel, mth, hallux = _cop_path(model)
    a, b = np.linalg.norm(mth - heel), np.linalg.norm(hallux - mth)
    d = _path_distance(model, s)[:, None]
    return np.where(d <= a, heel + d / a * (mth - heel), mth + (d - a) / b * (hallux - mth))


def cop_on_ground_m(model: Model, s: np.ndarray) -> np.ndarray:
    """CoP on the ground: rolls forward by the distance it travels over the sole.

    Parameters
    ----------
    model : the model whose foot points set the length of the path.
    s : (N,) stance fraction.

    Returns
    -------
    numpy.ndarray
        (N, 3) ground coordinates (``y = 0``, constant ``z``), metres.
    """
    travel = _path_distance(model, s)
    return np.column_stack([COP_START_X_M + travel, np.zeros_like(s), np.full_like(s, COP_Z_M)])


def pelvis_position_m(
    model: Model,
    pelvis_rad: np.ndarray,
    hip_rad: np.ndarray,
    knee_rad: np.ndarray,
    ankle_rad: np.ndarray,
    cop_foot: np.ndarray,
    cop_ground: np.ndarray,
) -> np.ndarray:
    """Hip joint centre in the ground frame placing the foot-frame CoP on its ground point.

    ``position = cop_ground - R_pelvis @ pose.to_pelvis("foot", cop_foot)`` at every sample,
    with ``R_pelvis = rot_zxy(tilt, list, rotation)`` (pelvis to ground).

    Parameters
    ----------
    model : the model of the leg (segment lengths).
    pelvis_rad, hip_rad : (N, 3) pelvis and hip angles, radians.
    knee_rad, ankle_rad : (N,) knee flexion and ankle dorsiflexion, radians.
    cop_foot, cop_ground : (N, 3) the CoP in the foot frame and on the ground, metres.

    Returns
    -------
    numpy.ndarray
        (N, 3) pelvis positions, metres.
    """
    out = np.empty_like(cop_ground)
    for k in range(len(cop_ground)):
        pose = leg_pose(model, hip_rad[k], knee_rad[k], ankle_rad[k])
        out[k] = cop_ground[k] - rot_zxy(*pelvis_rad[k]) @ pose.to_pelvis("foot", cop_foot[k])
    return out


def smooth_pelvis_path(time_s: np.ndarray, positions_m: np.ndarray) -> np.ndarray:
    """Least-squares polynomials of the forward and vertical coordinates (degrees
    :data:`PELVIS_POLYNOMIAL_DEGREE`: a steady forward speed); the lateral one is kept."""
    t = (time_s - time_s[0]) / (time_s[-1] - time_s[0])
    out = positions_m.copy()
    for axis, degree in enumerate(PELVIS_POLYNOMIAL_DEGREE):
        out[:, axis] = np.polyval(np.polyfit(t, positions_m[:, axis], degree), t)
    return out


def foot_point_on_ground_m(model: Model, trial_arrays: dict, cop_foot: np.ndarray) -> np.ndarray:
    """Ground position of the foot-frame CoP through the kinematics, projected on ``y = 0``."""
    out = np.empty_like(cop_foot)
    for k in range(len(cop_foot)):
        pose = leg_pose(
            model, trial_arrays["hip"][k], trial_arrays["knee"][k], trial_arrays["ankle"][k]
        )
        r = rot_zxy(*trial_arrays["pelvis"][k])
        out[k] = r @ pose.to_pelvis("foot", cop_foot[k]) + trial_arrays["position"][k]
    out[:, 1] = 0.0
    return out


def make_trial() -> Trial:
    """The representative stance as a :class:`~hipocp.trial.Trial`.

    The pelvis position that keeps the foot's CoP point exactly on its rolling ground point
    (:func:`pelvis_position_m`) moves the hip centre unevenly (0.9 to 2.6 m/s within stance)
    because hand-authored joint angles are not exactly those of a planted foot; its
    accelerations would dominate the leg's inertia. The pelvis path is therefore the smooth
    least-squares fit :func:`smooth_pelvis_path` of those positions (steady forward speed), and
    the CoP on the ground is the foot's CoP point through the kinematics
    (:func:`foot_point_on_ground_m`): the foot then slides on the ground by up to 6.7 cm over
    stance (:func:`foot_slip_m`), the price of smooth inertia.
    """
    from hipocp.generic.model import generic_model

    model = generic_model(height_m=HEIGHT_M, body_mass_kg=BODY_MASS_KG)
    time = np.linspace(0.0, STANCE_S, N_SAMPLES)
    s = time / STANCE_S
    pelvis = np.deg2rad(
        np.column_stack([pelvis_tilt_deg(s), pelvis_list_deg(s), pelvis_rotation_deg(s)])
    )
    hip = np.deg2rad(
        np.column_stack([hip_flexion_deg(s), hip_adduction_deg(s), hip_rotation_deg(s)])
    )
    knee = np.deg2rad(knee_flexion_deg(s))
    ankle = np.deg2rad(ankle_dorsiflexion_deg(s))
    cop_foot = cop_in_foot_m(model, s)
    planted = pelvis_position_m(
        model, pelvis, hip, knee, ankle, cop_foot, cop_on_ground_m(model, s)
    )
    position = smooth_pelvis_path(time, planted)
    position[:, 2] = COP_Z_M + HIP_LATERAL_OF_COP_M
    arrays = {"pelvis": pelvis, "hip": hip, "knee": knee, "ankle": ankle, "position": position}
    cop_ground = foot_point_on_ground_m(model, arrays, cop_foot)
    cop_ground[:, 2] = COP_Z_M
    weight = BODY_MASS_KG * GRAVITY_M_S2
    free_moment = np.zeros((N_SAMPLES, 3))
    free_moment[:, 1] = free_moment_y_nm(s)
    return Trial(
        name=NAME,
        body_mass_kg=BODY_MASS_KG,
        height_m=HEIGHT_M,
        time_s=time,
        pelvis_position_m=position,
        pelvis_rotation_rad=pelvis,
        hip_rad=hip,
        knee_flexion_rad=knee,
        ankle_dorsiflexion_rad=ankle,
        grf_n=weight * grf_bw(s) + 0.0,  # + 0.0: no "-0" in the table
        cop_m=cop_ground + 0.0,
        free_moment_nm=free_moment + 0.0,
        source=SOURCE,
    )


def foot_slip_m(trial: Trial | None = None) -> float:
    """Largest forward distance (m) between the foot's CoP point carried to the ground by the
    kinematics and the CoP rolling over the ground without slip (:func:`cop_on_ground_m`): how
    far the smooth pelvis path lets the planted foot slide."""
    from hipocp.generic.model import generic_model

    trial = trial or make_trial()
    model = generic_model(height_m=trial.height_m, body_mass_kg=trial.body_mass_kg)
    s = (trial.time_s - trial.time_s[0]) / (trial.time_s[-1] - trial.time_s[0])
    return float(np.abs(trial.cop_m[:, 0] - cop_on_ground_m(model, s)[:, 0]).max())


def representative_stance(n_instants: int | None = None) -> Trial:
    """The embedded representative walking stance, optionally resampled.

    Parameters
    ----------
    n_instants : number of equally spaced instants from heel strike to toe-off (linear
        interpolation with :meth:`Trial.resampled`); the 201 stored samples when ``None``.

    Returns
    -------
    Trial
        The stance, with ``source == "representative"``.
    """
    resource = files("hipocp") / "data" / REPRESENTATIVE_STANCE_CSV
    with as_file(resource) as path:
        trial = read_trial_csv(path)
    return trial if n_instants is None else trial.resampled(n_instants)
