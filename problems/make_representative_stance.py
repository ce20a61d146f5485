"""Generate the embedded *representative* right-leg walking stance of ``hipocp``.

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

Self-consistency with the model: the centre of pressure (CoP) is a path in the foot frame of
``generic_model(height_m=1.72, body_mass_kg=78)``, from the ``heel`` point to the
``first_metatarsal_head`` along the sole. Its ground position rolls forward without slip (the
ground progression equals the distance travelled over the sole) at ``y = 0`` and a constant
``z``. The pelvis position (the right hip joint centre in the ground frame) is then computed so
that, through the pelvis rotation and the forward kinematics of :func:`hipocp.model.leg_pose`,
the foot-frame CoP lands exactly on its ground position. The hip joint centre then moves
forward at 1.31 m/s on average (between about 0.9 and 1.9 m/s within the stance; the dip follows
the knee's extension after the loading response) at a height of 0.85 to 0.91 m.

Sign conventions (ground frame X forward, Y up, Z right; OpenSim pelvis Z-X-Y sequence):

* ``pelvis_tilt`` is a rotation about +Z: positive lifts the front of the pelvis (posterior
  tilt), so the slightly negative values here are a small anterior tilt;
* ``pelvis_list`` is a rotation about +X: positive lowers the right side;
* ``pelvis_rotation`` is a rotation about +Y: positive turns the pelvis to the left, i.e. brings
  the right hip forward;
* the free moment is about +Y only: positive turns the toes of the right foot medially.

Run ``python problems/make_representative_stance.py`` to (re)write
``hipocp/data/walking_stance_representative.csv``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hipocp.generic.model import generic_model
from hipocp.model import Model, leg_pose
from hipocp.trial import Trial, write_trial_csv
from hipocp.vocab import GRAVITY_M_S2, rot_zxy

BODY_MASS_KG = 78.0
HEIGHT_M = 1.72
STANCE_S = 0.65
N_SAMPLES = 201
NAME = "walking_stance_representative"
SOURCE = "representative"
OUTPUT = (
    Path(__file__).resolve().parents[1] / "hipocp" / "data" / "walking_stance_representative.csv"
)

# ground position of the CoP at heel strike (m) and its constant lateral coordinate
COP_START_X_M = 0.30
COP_Z_M = 0.09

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
    "Generated by problems/make_representative_stance.py.",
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

HIP_FLEXION = (33.0, -52.0, ((3.0, 0.12, 0.1), (26.0, 1.18, 0.17)))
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
    """Flexed (27 deg) at heel strike, extending nearly linearly to -11 deg at 86 % stance."""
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
        (N, 3): anterior-posterior (braking then propulsion, crossing zero at 51.5 %),
        vertical (1.18 BW at 22 %, 0.76 BW at 51 %, 1.11 BW at 77 %; 0.05 BW at heel strike and
        0.02 BW at toe-off) and medio-lateral (medial, i.e. negative, after a small lateral
        blip at heel strike).
    """
    ends = 0.05 * (1.0 - s) + 0.02 * s
    vertical = ends + _window(s, (0.0, 0.13), (0.80, 1.0)) * (
        0.72 + _bumps(s, ((0.42, 0.22, 0.075), (0.36, 0.77, 0.075)))
    )
    envelope = _window(s, (0.0, 0.05), (0.90, 1.0))
    forward = envelope * _bumps(s, ((-0.16, 0.13, 0.08), (0.20, 0.82, 0.08)))
    lateral = envelope * (-0.06 + _bumps(s, ((0.03, 0.85, 0.12),))) + _bumps(
        s, ((0.035, 0.025, 0.015),)
    )
    return np.column_stack([forward, vertical, lateral])


def free_moment_y_nm(s: np.ndarray) -> np.ndarray:
    """Free moment about the vertical axis (N m); positive turns the toes medially."""
    return _window(s, (0.0, 0.1), (0.9, 1.0)) * _bumps(s, ((-1.5, 0.15, 0.08), (4.0, 0.65, 0.15)))


# ---- centre of pressure and the pelvis position that makes it sit on the ground ----


def cop_progress(s: np.ndarray) -> np.ndarray:
    """Fraction of the heel-to-first-metatarsal-head path covered, monotone from 0 to 1.

    A third of the way to the midfoot during loading response (heel rocker), slowly under the
    midfoot in mid-stance, then quickly to the metatarsal heads, reached at 85 % stance
    (forefoot rocker), as in the CoP paths of Perry & Burnfield 2010 (ch. 4).
    """
    return 0.35 * _rise(s, 0.0, 0.25) + 0.65 * _rise(s, 0.3, 0.85)


def cop_in_foot_m(model: Model, s: np.ndarray) -> np.ndarray:
    """CoP in the foot frame: straight along the sole, heel to first metatarsal head.

    Parameters
    ----------
    model : the model whose ``heel`` and ``first_metatarsal_head`` foot points are used.
    s : (N,) stance fraction.

    Returns
    -------
    numpy.ndarray
        (N, 3) foot-frame coordinates, metres.
    """
    heel = np.asarray(model.foot_points_m["heel"], dtype=float)
    mth = np.asarray(model.foot_points_m["first_metatarsal_head"], dtype=float)
    return heel + cop_progress(s)[:, None] * (mth - heel)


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
    heel = np.asarray(model.foot_points_m["heel"], dtype=float)
    mth = np.asarray(model.foot_points_m["first_metatarsal_head"], dtype=float)
    travel = cop_progress(s) * np.linalg.norm(mth - heel)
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


def make_trial() -> Trial:
    """The representative stance as a :class:`~hipocp.trial.Trial`."""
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
    cop_ground = cop_on_ground_m(model, s)
    weight = BODY_MASS_KG * GRAVITY_M_S2
    free_moment = np.zeros((N_SAMPLES, 3))
    free_moment[:, 1] = free_moment_y_nm(s)
    return Trial(
        name=NAME,
        body_mass_kg=BODY_MASS_KG,
        height_m=HEIGHT_M,
        time_s=time,
        pelvis_position_m=pelvis_position_m(model, pelvis, hip, knee, ankle, cop_foot, cop_ground),
        pelvis_rotation_rad=pelvis,
        hip_rad=hip,
        knee_flexion_rad=knee,
        ankle_dorsiflexion_rad=ankle,
        grf_n=weight * grf_bw(s) + 0.0,  # + 0.0: no "-0" in the table
        cop_m=cop_ground,
        free_moment_nm=free_moment + 0.0,
        source=SOURCE,
    )


def main(path: Path | str = OUTPUT) -> Trial:
    """Generate the representative stance and write it to ``path``.

    Parameters
    ----------
    path : destination CSV, by default ``hipocp/data/walking_stance_representative.csv``.

    Returns
    -------
    Trial
        The trial as written.
    """
    trial = make_trial()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_trial_csv(trial, path, comments=COMMENTS)
    return trial


if __name__ == "__main__":
    main()
