r"""An OpenSim model and trial, expressed instant by instant for the per-instant NLP.

Reads the ``.osim`` model, the kinematics (``.mot``/``.sto``, ``inDegrees`` honoured) and an
ExternalLoads ``.xml`` with its GRF ``.mot``, without importing opensim. Then:

1. picks the side's ground reaction (the external force applied to a body of that leg);
2. detects stance from the vertical GRF (``threshold_n``): the longest interval above it that
   the kinematics cover;
3. low-pass filters kinematics and GRF with a zero-phase Butterworth filter (4th order,
   ``scipy.signal.filtfilt``) and resamples them to ``n_instants`` over stance;
4. at every instant, with the model's own kinematics: the hip-crossing segment of every
   muscle (last point proximal to the hip, first point on the leg), the GRF, CoP and free
   moment, the leg's weight and centre of mass, all in the pelvis frame with its origin at the
   hip joint centre; the femur's orientation for the femur-frame HCF;
   A left stance (``side="l"``) is mirrored explicitly into these right-limb frames (Z is
   then lateral for the left leg too, and femur-frame results are in the mirrored femur frame).
5. optionally (``equilibrium="leg"``) the moment equilibrium about each unlocked coordinate
   distal to the hip (knee, ankle, subtalar, mtp): moment arms :math:`r_{jk} = -\partial
   L_j / \partial q_k` of every muscle of the leg and the generalised external load
   :math:`Q_k = F \cdot \partial p / \partial q_k + T \cdot \omega_k + \sum_b m_b g \cdot
   \partial c_b / \partial q_k` (by central differences), so that
   :math:`\sum_j r_{jk} f_j + Q_k + \text{reserve}_k = 0`, as in OpenSim's static
   optimisation (quasi-static unless ``inertia=True``, which adds the d'Alembert loads of
   the leg's bodies from the kinematics: :math:`-m_b a_b` and
   :math:`-(I_b \alpha_b + \omega_b \times I_b \omega_b)`, by central differences of the
   filtered, spline-interpolated coordinates).

With ``muscle_physiology=True`` (default) the maximum force of each muscle at each instant is
what OpenSim's static optimisation uses, :math:`A = F_0 f_L f_V \cos\alpha` with a rigid
tendon, each muscle's own curves (Millard2012, DeGrooteFregly2016 or Thelen2003) and the fibre
velocity from the rate of the path length along the filtered kinematics; the activation
:math:`f/A` is bounded by the muscle's ``min_control`` (0.01 for Thelen and Millard muscles)
and 1 (:mod:`hipocp.opensim.capacity`). ``passive_force=True`` adds the passive fibre force
:math:`P` as a known part of the force (:math:`P + a A`, activation :math:`(f - P)/A`), which
OpenSim's static optimisation leaves out. ``muscle_physiology=False``: :math:`f \le F_0`.

The stance (step 2) is searched for between ``start_s`` and ``end_s`` when given (to pick one
stance of a trial with several); every stance found is logged and kept in :class:`StanceInfo`.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hipocp import plausibility as pl
from hipocp.equilibrium import cross3
from hipocp.model import MuscleSet
from hipocp.opensim.capacity import (
    CAPACITY_FLOOR,
    read_muscle_curves,
    rigid_tendon_capacity,
)
from hipocp.opensim.files import external_force_columns, read_external_loads, read_storage
from hipocp.opensim.geometry import (
    body_transforms,
    coordinate_motion,
    path_geometry,
    resolve_coordinates,
)
from hipocp.opensim.kinematics import (
    OsimModel,
    body_poses,
    coordinates_from_storage,
    read_osim,
)
from hipocp.opensim.parse import osim_root
from hipocp.opensim.resample import NotAKnotSpline
from hipocp.trial import InstantLoads, StanceLoads
from hipocp.vocab import GRAVITY_M_S2

log = logging.getLogger("hipocp")

SPECIFIC_TENSION_PA = 0.61e6  # converts OpenSim's max isometric force to a PCSA (Delp 1990)


@dataclass(frozen=True)
class StanceInfo:
    """How the stance was found and processed (reported in results and notes)."""

    model_path: Path
    kinematics_path: Path
    grf_path: Path
    side: str
    force_name: str
    start_s: float
    end_s: float
    threshold_n: float
    kinematics_cutoff_hz: float | None
    grf_cutoff_hz: float | None
    hip_muscles: tuple[str, ...]
    extra_coordinates: tuple[str, ...]
    stances_found_s: tuple[tuple[float, float], ...] = ()
    search_window_s: tuple[float, float] | None = None
    muscle_physiology: bool = True
    passive_force: bool = False


def lowpass(values: np.ndarray, rate_hz: float, cutoff_hz: float | None, *, order: int = 4):
    """Zero-phase Butterworth low-pass along axis 0; ``None`` returns the values unchanged."""
    if cutoff_hz is None:
        return values
    nyquist = 0.5 * rate_hz
    if not 0 < cutoff_hz < nyquist:
        raise ValueError(
            f"filter cut-off {cutoff_hz} Hz must be between 0 and the Nyquist frequency "
            f"{nyquist:g} Hz"
        )
    from scipy.signal import butter, filtfilt  # only when filtering (a slow import)

    b, a = butter(order, cutoff_hz / nyquist)
    return filtfilt(b, a, values, axis=0)


def _sampling_rate(time_s: np.ndarray, source) -> float:
    dt = np.diff(time_s)
    step = np.median(dt)
    if np.abs(dt - step).max() > 0.01 * step:
        raise ValueError(
            f"{source}: samples are not equally spaced (steps {dt.min():.6g} to "
            f"{dt.max():.6g} s); cannot filter: resample it or set the cut-off to None"
        )
    return 1.0 / step


def stance_intervals(
    time_s, vertical_n, *, threshold_n: float = 10.0, within=None, source="GRF"
) -> list[tuple[float, float]]:
    """Start and end (s) of every interval with vertical GRF above ``threshold_n``, in time order.

    ``within`` = (t0, t1) keeps only the samples inside that range (an interval cut by it is
    cut there).
    """
    time_s = np.asarray(time_s, dtype=float)
    above = np.asarray(vertical_n) > threshold_n
    if within is not None:
        above &= (time_s >= within[0]) & (time_s <= within[1])
    if not above.any():
        raise ValueError(
            f"{source}: the vertical force never exceeds the stance threshold {threshold_n} N"
            + (f" between {within[0]:g} s and {within[1]:g} s" if within is not None else "")
        )
    edges = np.diff(np.concatenate([[0], above.astype(int), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    return [(float(time_s[a]), float(time_s[b])) for a, b in zip(starts, ends, strict=True)]


def detect_stance(time_s, vertical_n, *, threshold_n: float = 10.0, within=None, source="GRF"):
    """Start and end (s) of the longest interval with vertical GRF above ``threshold_n``.

    ``within`` = (t0, t1) keeps only intervals inside that range (the kinematics).
    """
    found = stance_intervals(
        time_s, vertical_n, threshold_n=threshold_n, within=within, source=source
    )
    t0, t1 = max(found, key=lambda iv: iv[1] - iv[0])
    if t1 == t0:
        raise ValueError(f"{source}: the stance above {threshold_n} N is a single sample")
    return t0, t1


def _leg_bodies(osim: OsimModel, side: str) -> tuple[str, set[str]]:
    hip = f"hip_{side}"
    femur = osim.joint(hip).child.body
    return femur, osim.descendants(femur)


def _external_force(osim: OsimModel, forces, leg: set[str], side: str, source):
    chosen = [f for f in forces if f.applied_to_body in leg]
    if not chosen:
        bodies = sorted({f.applied_to_body for f in forces})
        raise ValueError(
            f"{source}: no external force is applied to the {side} leg (bodies {sorted(leg)}); "
            f"forces are applied to {bodies}"
        )
    force = chosen[0]
    for key in ("force_expressed_in_body", "point_expressed_in_body"):
        if getattr(force, key) != "ground":
            raise ValueError(
                f"{source}: {force.name}: {key} is {getattr(force, key)!r}; only 'ground' is "
                "supported"
            )
    torque_id = force.torque_identifier or ""
    other = {"r": "left", "l": "right"}[side]
    if other in torque_id:
        log.warning(
            "%s: %s takes its torque from %r (the other foot's columns); applied as written, "
            "as OpenSim would",
            source,
            force.name,
            torque_id,
        )
    return force


def _plausible(osim, kin, q_all, grf_store, grf, window, force, bodies, *, allow, fill):
    """Gaps refused or filled, then the ranges and units of the coordinates of ``bodies``
    (the pelvis and the modelled leg) and the GRF peak checked."""
    names = list(q_all)
    q = pl.gaps_in_window(
        kin.time_s, np.column_stack([q_all[c] for c in names]), names, window,
        source=kin.path, fill=fill,
    )  # fmt: skip
    q_all = {c: q[:, j] for j, c in enumerate(names)}
    ids = [force.force_identifier, force.point_identifier, force.torque_identifier or "torque"]
    labels = [f"{i}{a}" for i in ids for a in "xyz"]
    values = pl.gaps_in_window(
        grf_store.time_s, np.hstack(grf), labels, window, source=grf_store.path, fill=fill
    )
    inside = (kin.time_s >= window[0]) & (kin.time_s <= window[1])
    used = {c for j in osim.joints if j.child.body in bodies for c in j.coordinates}
    rotational = {
        c: v[inside]
        for c, v in q_all.items()
        if c in used and osim.coordinates[c].motion_type == "rotational" and inside.any()
    }
    ranges = {c: tuple(osim.coordinates[c].range) for c in rotational}
    findings = pl.range_findings(kin.time_s[inside], rotational, ranges, source=kin.path)
    if kin.in_degrees:
        findings += pl.radian_like_findings(rotational, source=kin.path)
    in_grf = (grf_store.time_s >= window[0]) & (grf_store.time_s <= window[1])
    findings += pl.grf_findings(
        values[in_grf, :3], osim.mass * GRAVITY_M_S2, grf_store.time_s[in_grf],
        source=grf_store.path,
    )  # fmt: skip
    pl.enforce(findings, allow=allow)
    return q_all, (values[:, :3], values[:, 3:6], values[:, 6:])


def opensim_stance(
    model_path,
    kinematics_path,
    external_loads_path,
    *,
    grf_path=None,
    side: str = "r",
    n_instants: int = 101,
    threshold_n: float = 10.0,
    kinematics_cutoff_hz: float | None = 6.0,
    grf_cutoff_hz: float | None = None,
    equilibrium: str = "hip",
    muscle_physiology: bool = True,
    passive_force: bool = False,
    inertia: bool = False,
    inertia_step_s: float = 0.005,
    velocity_step_s: float = 1e-3,
    time_range=None,
    start_s: float | None = None,
    end_s: float | None = None,
    allow_implausible: bool = False,
    fill_gaps: bool = False,
    ligaments=None,
    ligament_slack: str = "gait_range",
) -> tuple[MuscleSet, StanceLoads, StanceInfo]:
    """Prepare an OpenSim trial for :class:`hipocp.problem.Problem`.

    ``ligaments``: a ligament file (:func:`hipocp.muscles.ligaments.read_ligament_csv`) whose
    pelvis points are in hipocp's pelvis frame (the hip joint's parent frame, origin at the
    joint centre) and femur points in the OpenSim femur body's frame; the springs of
    :data:`~hipocp.muscles.ligaments.ZOU_SPRINGS` are used for the ligaments it names and their
    slack lengths follow ``ligament_slack`` (:data:`~hipocp.muscles.ligaments.SLACK_ASSUMPTIONS`)
    from the pose with every coordinate at zero, the femur turned about the hip centre in
    hipocp's pelvis frame, as for every model.

    Returns the muscle set of the leg (hip-crossing muscles, or every muscle of the leg with
    ``equilibrium="leg"``), the stance instant by instant and how it was processed.
    ``time_range`` = (t0, t1) takes that interval as the stance; otherwise the longest stance
    between ``start_s`` and ``end_s`` (default: the whole kinematics) is taken.
    ``velocity_step_s`` is the half-step of the central difference of the path lengths that
    gives their rates (fibre velocities).

    Before anything is prepared, the stance is checked (:mod:`hipocp.plausibility`): NaN or
    gaps inside the stance window are refused (interpolated with ``fill_gaps``); rotational
    coordinates far outside the model's ranges, radians labelled as degrees and a GRF peak
    outside 0.3-5 body weights are refused unless ``allow_implausible``.
    """
    if side not in ("r", "l"):
        raise ValueError(f"side must be 'r' or 'l', got {side!r}")
    # a left stance is mirrored explicitly into hipocp's right-limb frames (Z lateral):
    # positions and forces by D = diag(1, 1, -1), moments (axial vectors) by det(D) D
    mirror = np.diag([1.0, 1.0, -1.0]) if side == "l" else np.eye(3)
    axial = float(np.linalg.det(mirror))
    if equilibrium not in ("hip", "leg"):
        raise ValueError(f"equilibrium must be 'hip' or 'leg', got {equilibrium!r}")
    model_path, kinematics_path = Path(model_path), Path(kinematics_path)
    xml_root = osim_root(model_path)  # parsed once for the model and the muscles' curves
    osim = read_osim(model_path, root=xml_root)
    femur, leg = _leg_bodies(osim, side)
    hip_joint = osim.joint(f"hip_{side}")
    pelvis_body = hip_joint.parent.body

    kin = read_storage(kinematics_path, require_in_degrees=True)
    q_all = coordinates_from_storage(osim, kin)
    if not q_all:
        raise ValueError(
            f"{kinematics_path}: no column is a coordinate of {model_path.name} "
            f"(coordinates: {osim.coordinate_names})"
        )

    forces = read_external_loads(external_loads_path)
    force = _external_force(osim, forces, leg, side, external_loads_path)
    grf_path = Path(grf_path) if grf_path is not None else Path(force.datafile)
    grf_store = read_storage(grf_path)
    f_grf, p_grf, t_grf = external_force_columns(force, grf_store)
    if p_grf is None:
        raise ValueError(f"{external_loads_path}: {force.name} has no point identifier")
    t_grf = np.zeros_like(f_grf) if t_grf is None else t_grf

    vertical = np.where(np.isnan(f_grf[:, 1]), np.inf, f_grf[:, 1])  # NaN ends no stance
    window = _search_window(kin.time_s, start_s, end_s, kinematics_path)
    found = stance_intervals(
        grf_store.time_s, vertical, threshold_n=threshold_n, within=window, source=grf_path
    )
    if time_range is not None:
        t0, t1 = (float(t) for t in time_range)
    else:
        t0, t1 = detect_stance(
            grf_store.time_s, vertical, threshold_n=threshold_n, within=window, source=grf_path
        )
    if len(found) > 1:
        log.info(
            "%s: %d stances above %g N between %g and %g s (%s); taking %g-%g s (choose another "
            "with start/end)",
            grf_path,
            len(found),
            threshold_n,
            *window,
            ", ".join(f"{a:g}-{b:g} s" for a, b in found),
            t0,
            t1,
        )
    q_all, (f_grf, p_grf, t_grf) = _plausible(
        osim, kin, q_all, grf_store, (f_grf, p_grf, t_grf), (t0, t1), force,
        leg | {pelvis_body}, allow=allow_implausible, fill=fill_gaps,
    )  # fmt: skip
    names = list(q_all)
    q_filtered = q_all_matrix = np.column_stack([q_all[c] for c in names])
    if kinematics_cutoff_hz is not None:
        rate = _sampling_rate(kin.time_s, kinematics_path)
        q_filtered = lowpass(q_all_matrix, rate, kinematics_cutoff_hz)
    grf_filtered = np.hstack([f_grf, p_grf, t_grf])
    if grf_cutoff_hz is not None:
        rate = _sampling_rate(grf_store.time_s, grf_path)
        grf_filtered = lowpass(grf_filtered, rate, grf_cutoff_hz)
    times = np.linspace(t0, t1, n_instants)
    try:
        spline = NotAKnotSpline(kin.time_s, q_filtered)
    except ValueError as err:
        raise ValueError(f"{kinematics_path}: {err}") from None

    hip_muscles = [m for m in osim.muscles_crossing(f"hip_{side}") if osim.muscle(m).applies_force]
    if not hip_muscles:
        raise ValueError(f"{model_path}: no muscle crosses hip_{side}")
    if equilibrium == "leg":
        leg_muscles = [
            m.name
            for m in osim.muscles.values()
            if m.applies_force and set(m.bodies) & leg and m.name not in hip_muscles
        ]
        extra = tuple(
            c.name
            for j in osim.joints
            if j.child.body in leg and j.name != hip_joint.name
            for c in (osim.coordinates[n] for n in j.coordinates)
            if not c.locked and c.motion_type == "rotational" and osim.muscles_crossing(j.name)
        )
    else:
        leg_muscles, extra = [], ()
    muscles = hip_muscles + leg_muscles
    # the geometry of every frame at once: coordinates as OpenSim resolves them, wrapped
    # paths, lengths and moment arms about the extra coordinates
    q_frames = resolve_coordinates(
        osim,
        dict(zip(names, spline(times).T, strict=True)),
        source=kinematics_path,
    )
    frame_poses = body_transforms(osim, q_frames)
    body_list = [osim.ground, *osim.bodies]
    motions = [coordinate_motion(osim, q_frames, frame_poses, c, body_list) for c in extra]
    geometry = path_geometry(
        osim, q_frames, muscles, extra, source=kinematics_path, warn_coordinates=False,
        poses=frame_poses, motions=motions,
    )  # fmt: skip
    dynamics = None
    if inertia:

        def q_near(t):  # every coordinate over times t: the kinematics, or held as in q_frames
            values = {c: np.full(len(t), v[0]) for c, v in q_frames.items()}
            values |= {c: v for c, v in zip(names, spline(t).T, strict=True) if c in values}
            return resolve_coordinates(osim, values, warn=False)

        dynamics = _body_dynamics(osim, q_near, times, inertia_step_s, leg)
    crossing = {name: _crossing_nodes(geometry, name, leg) for name in hip_muscles}
    crosses_hip = np.array([m in hip_muscles for m in muscles])
    f0 = np.array([osim.muscle(m).max_isometric_force for m in muscles])
    capacity = None
    if muscle_physiology:
        curves = read_muscle_curves(model_path, muscles, root=xml_root)

        def q_at(t):  # coordinates absent from the kinematics stay where q_frames has them
            values = {c: np.full(len(t), v[0]) for c, v in q_frames.items()}
            values |= {c: v for c, v in zip(names, spline(t).T, strict=True) if c in values}
            return resolve_coordinates(osim, values, source=kinematics_path, warn=False)

        capacity = _capacity(
            osim,
            [osim.muscle(m) for m in muscles],
            curves,
            q_at,
            times,
            geometry,
            velocity_step_s,
            kinematics_path,
        )
        _warn_weak_muscles(capacity, [osim.muscle(m) for m in muscles], model_path)
        for name, c in curves.items():
            if c.max_activation != 1.0:
                log.warning(
                    "%s: muscle %s has max_control %g; hipocp bounds its activation by 1",
                    model_path,
                    name,
                    c.max_activation,
                )
    leg_mass = sum(osim.bodies[b].mass for b in leg)

    lig_set = None
    if ligaments is not None:
        lig_set = _osim_ligaments(
            osim, ligaments, femur, pelvis_body, hip_joint, mirror, ligament_slack
        )
    n_hip = len(hip_muscles)  # the first elements of ``muscles``
    n_f = len(times)
    # every frame at once, as the pelvis frame sees it: T = D R_p^T (D the mirror)
    r_pelvis, o_pelvis = frame_poses[pelvis_body]
    r_p = r_pelvis @ hip_joint.parent.rotation
    hjc = r_pelvis @ hip_joint.parent.translation + o_pelvis  # (F, 3), ground

    def to_pelvis(x):  # (F, ..., 3) in ground, each frame's in its pelvis frame
        return _apply(to_pelvis_frame, np.asarray(x) - (hjc if np.ndim(x) == 2 else hjc[:, None]))

    to_pelvis_frame = mirror @ np.swapaxes(r_p, -1, -2)
    grf_frames = np.column_stack([np.interp(times, grf_store.time_s, v) for v in grf_filtered.T])
    f_g, p_g, m_g = grf_frames[:, :3], grf_frames[:, 3:6], grf_frames[:, 6:9]
    segment_coms = {
        b: _apply(frame_poses[b][0], osim.bodies[b].mass_center) + frame_poses[b][1] for b in leg
    }
    com = sum(osim.bodies[b].mass * segment_coms[b] for b in leg) / leg_mass
    gravity = np.array([0.0, -GRAVITY_M_S2 * leg_mass, 0.0])
    pelvis_pts, leg_pts = np.zeros((n_f, 3, len(muscles))), np.zeros((n_f, 3, len(muscles)))
    for side_of_hip, points in ((0, pelvis_pts), (1, leg_pts)):  # the hip-crossing segments
        at = np.stack([crossing[m][side_of_hip] for m in hip_muscles], axis=1)  # (F, H, 3)
        points[:, :, :n_hip] = np.swapaxes(to_pelvis(at), -1, -2)
    applied = [(force.applied_to_body, p_g, f_g, m_g)]  # (body, point, force, moment), ground
    for b in leg:
        weight = osim.bodies[b].mass * np.array([0, -GRAVITY_M_S2, 0])
        applied.append((b, segment_coms[b], np.broadcast_to(weight, (n_f, 3)), np.zeros((n_f, 3))))
    f_in = m_couple = None
    if inertia:
        f_ground, m_ground, per_body = _inertial_loads(osim, dynamics, frame_poses, hjc)
        f_in = _apply(to_pelvis_frame, f_ground)
        m_couple = axial * _apply(to_pelvis_frame, m_ground - _cross(com - hjc, f_ground))
        applied += [(b, segment_coms[b], fb, mb) for b, (fb, mb) in per_body.items()]
    generalised = _generalised_loads(motions, applied) if extra else None
    hip = np.column_stack(
        [
            q_frames.get(f"hip_{a}_{side}", np.full(n_f, np.nan))
            for a in ("flexion", "adduction", "rotation")
        ]
    )
    grf_n, cop_m = _apply(to_pelvis_frame, f_g), to_pelvis(p_g)
    free_moment = axial * _apply(to_pelvis_frame, m_g)
    leg_weight, leg_com = _apply(to_pelvis_frame, gravity), to_pelvis(com)
    femur_rotation = to_pelvis_frame @ frame_poses[femur][0] @ mirror
    lig_femur = None
    if lig_set is not None:  # (F, 3, L): the femur attachments in the pelvis frame
        r_f, o_f = frame_poses[femur]
        at = np.einsum("fij,jl->fli", r_f, lig_set.femur_points_m) + o_f[:, None]
        lig_femur = np.swapaxes(to_pelvis(at), -1, -2)
    loads = []
    for i_t, t in enumerate(times):
        f_max, f_min, f_passive = f0.copy(), None, None
        if capacity is not None:
            passive = capacity.passive_n[i_t] if passive_force else np.zeros(len(muscles))
            f_max = passive + capacity.active_max_n[i_t]
            f_min = passive + capacity.min_activation * capacity.active_max_n[i_t]
            f_passive = passive if passive_force else None
        loads.append(
            InstantLoads(
                time_s=float(t),
                pelvis_points_m=pelvis_pts[i_t],
                leg_points_m=leg_pts[i_t],
                grf_n=grf_n[i_t],
                cop_m=cop_m[i_t],
                free_moment_nm=free_moment[i_t],
                leg_weight_n=leg_weight[i_t],
                leg_com_m=leg_com[i_t],
                femur_rotation=femur_rotation[i_t],
                hip_rad=hip[i_t],
                f_max_n=f_max,
                f_min_n=f_min,
                f_passive_n=f_passive,
                extra_arms_m=geometry.moment_arms_m[i_t].T if extra else None,
                extra_loads_nm=generalised[i_t] if extra else None,
                inertial_force_n=None if f_in is None else f_in[i_t],
                inertial_couple_nm=None if m_couple is None else m_couple[i_t],
                ligament_pelvis_points_m=None if lig_set is None else lig_set.pelvis_points_m,
                ligament_femur_points_m=None if lig_femur is None else lig_femur[i_t],
            )
        )
    muscle_set = MuscleSet(
        name=model_path.stem,
        muscle_names=tuple(muscles),
        muscle_groups=tuple(muscles),
        pcsa_m2=f0 / SPECIFIC_TENSION_PA,
        f_max_n=f0,
        crosses_hip=crosses_hip,
        body_mass_kg=osim.mass,
        extra_coordinates=extra,
        ligaments=lig_set,
    )
    stance = StanceLoads(
        name=kinematics_path.stem,
        source=f"OpenSim trial {kinematics_path.name}",
        body_mass_kg=osim.mass,
        time_s=times,
        loads=tuple(loads),
    )
    info = StanceInfo(
        model_path=model_path,
        kinematics_path=kinematics_path,
        grf_path=grf_path,
        side=side,
        force_name=force.name,
        start_s=t0,
        end_s=t1,
        threshold_n=threshold_n,
        kinematics_cutoff_hz=kinematics_cutoff_hz,
        grf_cutoff_hz=grf_cutoff_hz,
        hip_muscles=tuple(hip_muscles),
        extra_coordinates=extra,
        stances_found_s=tuple(found),
        search_window_s=window,
        muscle_physiology=muscle_physiology,
        passive_force=passive_force and muscle_physiology,
    )
    return muscle_set, stance, info


def _crossing_nodes(geometry, name: str, leg: set[str]) -> tuple[np.ndarray, np.ndarray]:
    """The hip-crossing segment of a muscle's (wrapped) path in every frame: the node proximal
    to the leg and the node on the leg of the first segment that crosses onto (or off) the leg,
    ``(F, 3)`` each in ground, whichever way the path runs. A tangent point belongs to its wrap
    object's body (the leg receives the tension along this segment)."""
    nodes = geometry.nodes[name]
    n_max = nodes.body.shape[1]
    on_leg = np.isin(nodes.body, [geometry.bodies.index(b) for b in leg])
    valid = np.arange(n_max - 1)[None, :] + 1 < nodes.n[:, None]
    crossing = valid & (on_leg[:, :-1] != on_leg[:, 1:])
    if not crossing.any(axis=1).all():
        raise ValueError(f"muscle {name}: its path does not cross from the pelvis onto the leg")
    j = np.argmax(crossing, axis=1)
    rows = np.arange(j.size)
    leg_first = on_leg[rows, j]  # the path runs from the leg to the pelvis
    proximal = np.where(leg_first[:, None], nodes.x[rows, j + 1], nodes.x[rows, j])
    distal = np.where(leg_first[:, None], nodes.x[rows, j], nodes.x[rows, j + 1])
    return proximal, distal


def _warn_weak_muscles(capacity, muscles, source) -> None:
    """One warning listing the muscles whose active capacity falls to the floor at some
    instant (fibres far off the force-length curve, or shortening at the maximum velocity)."""
    weak = np.flatnonzero((capacity.active_max_n <= CAPACITY_FLOOR * _f0(muscles) * 1.0001).any(0))
    if weak.size:
        parts = []
        for j in weak:
            ln = capacity.fibre_length_norm[:, j]
            vn = capacity.fibre_velocity_norm[:, j]
            parts.append(
                f"{muscles[j].name} (fibre {ln.min():.2f}-{ln.max():.2f} l_o, velocity "
                f"{vn.min():.2f}-{vn.max():.2f} v_max)"
            )
        log.warning(
            "%s: muscles with almost no active capacity at some instants (held at %g F0 "
            "there; reserves take their share): %s",
            source,
            CAPACITY_FLOOR,
            ", ".join(parts),
        )


def _f0(muscles) -> np.ndarray:
    return np.array([m.max_isometric_force for m in muscles])


def _search_window(time_s, start_s, end_s, source) -> tuple[float, float]:
    """The interval searched for a stance: ``start_s``-``end_s`` within the kinematics."""
    lo, hi = float(time_s[0]), float(time_s[-1])
    a = lo if start_s is None else float(start_s)
    b = hi if end_s is None else float(end_s)
    if not b > a:
        raise ValueError(f"stance search window: start {a:g} s must be before end {b:g} s")
    if b < lo or a > hi:
        raise ValueError(
            f"{source}: the kinematics cover {lo:g}-{hi:g} s, outside the requested stance "
            f"window {a:g}-{b:g} s"
        )
    return max(a, lo), min(b, hi)


def _capacity(osim, muscles, curves, q_at, times, geometry, h: float, source):
    """Rigid-tendon capacity at every instant: the path lengths of ``geometry`` and their
    rates by central differences (half-step ``h``) along the kinematics spline ``q_at``."""
    names = [m.name for m in muscles]
    quiet = {"source": source, "warn_inside": False, "warn_coordinates": False}
    # both shifted sets of frames in one call (each frame's row is computed as alone)
    shifted = path_geometry(osim, q_at(np.concatenate([times + h, times - h])), names, **quiet)
    plus, minus = np.split(shifted.lengths_m, 2)
    rates = (plus - minus) / (2 * h)
    return rigid_tendon_capacity(muscles, curves, geometry.lengths_m, rates)


def _osim_ligaments(osim, path, femur: str, pelvis_body: str, hip_joint, mirror, slack: str):
    """Ligament springs of a user file for an OpenSim model, slack lengths after ``slack``
    from the pose with every coordinate at zero."""
    from hipocp.muscles.ligaments import (
        ZOU_SPRINGS,
        Ligament,
        LigamentSet,
        read_ligament_csv,
        slack_description,
        slack_lengths_m,
    )

    bundles = read_ligament_csv(path)
    unknown = sorted(set(bundles) - set(ZOU_SPRINGS))
    if unknown:
        raise ValueError(
            f"{path}: no stiffness for ligament(s) {unknown}; known: {sorted(ZOU_SPRINGS)}"
        )
    pose = "the OpenSim model (every coordinate zero)"
    slack_description(slack, pose)
    poses = body_poses(osim, {c: 0.0 for c in osim.coordinates})
    r_b, o_b = poses[pelvis_body]
    r_p = r_b @ hip_joint.parent.rotation
    hjc = r_b @ hip_joint.parent.translation + o_b
    r_f, o_f = poses[femur]
    springs = []
    for name, (pelvis, femur_pts) in bundles.items():
        _, k = ZOU_SPRINGS[name]
        neutral = np.array([mirror @ r_p.T @ (r_f @ x + o_f - hjc) for x in femur_pts])
        lengths = slack_lengths_m(np.asarray(pelvis, dtype=float), neutral, slack)
        for i, (p, x) in enumerate(zip(pelvis, femur_pts, strict=True)):
            springs.append(
                Ligament(f"{name}_{i + 1}", name, tuple(p), tuple(x), k, float(lengths[i]))
            )
    return LigamentSet(tuple(springs), slack_pose=slack_description(slack, pose))


def _inertia_tensor(body) -> np.ndarray:
    """OpenSim's (Ixx, Iyy, Izz, Ixy, Ixz, Iyz) about the centre of mass, body frame."""
    xx, yy, zz, xy, xz, yz = body.inertia
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


def _body_dynamics(osim, q_at, times: np.ndarray, dt: float, bodies) -> dict:
    """Centre-of-mass acceleration, angular velocity and acceleration (ground) of ``bodies``
    at every time (arrays (F, 3)), by central differences of the kinematics ``q_at`` (step
    ``dt``), every body's pose at the five shifted times computed at once."""
    f = len(times)
    shifted = np.concatenate([times + i * dt for i in (-2, -1, 0, 1, 2)])
    poses = body_transforms(osim, q_at(shifted), bodies)
    out = {}
    for b in bodies:
        r_all, p_all = poses[b]
        r = r_all.reshape(5, f, 3, 3)
        com = np.einsum("bij,j->bi", r_all, np.asarray(osim.bodies[b].mass_center)) + p_all
        c = com.reshape(5, f, 3)

        def omega(i, r=r):  # angular velocity at shifted pose i (1..3), ground frame
            d = (r[i + 1] - r[i - 1]) / (2 * dt) @ np.swapaxes(r[i], -1, -2)
            return 0.5 * np.stack(
                [d[:, 2, 1] - d[:, 1, 2], d[:, 0, 2] - d[:, 2, 0], d[:, 1, 0] - d[:, 0, 1]], -1
            )

        out[b] = (
            (c[3] - 2 * c[2] + c[1]) / dt**2,
            omega(2),
            (omega(3) - omega(1)) / (2 * dt),
        )
    return out


def _apply(matrices: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """``matrices @ v`` frame by frame: (F, 3, 3) against (F, 3), (F, N, 3) or one (3,)."""
    v = np.asarray(vectors, dtype=float)
    if v.ndim == 1:
        return matrices @ v
    if v.ndim == 2:
        return (matrices @ v[..., None])[..., 0]
    return v @ np.swapaxes(matrices, -1, -2)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross products of (F, 3) rows."""
    return cross3(a.T, b.T).T


def _inertial_loads(osim, dynamics, poses, point) -> tuple[np.ndarray, np.ndarray, dict]:
    """d'Alembert force and moment about ``point`` (ground, (F, 3) each, every frame at once),
    and per-body (force, moment), as :func:`hipocp.equilibrium.dalembert_loads` sums them."""
    force, moment, per_body = 0.0, 0.0, {}
    for b, (acc, w, alpha) in dynamics.items():
        body = osim.bodies[b]
        r = poses[b][0]
        com = _apply(r, body.mass_center) + poses[b][1]
        inertia = r @ _inertia_tensor(body) @ np.swapaxes(r, -1, -2)
        f_b = -body.mass * acc
        m_b = -(_apply(inertia, alpha) + _cross(w, _apply(inertia, w)))
        force = force + f_b
        moment = moment + _cross(com - point, f_b) + m_b
        per_body[b] = (f_b, m_b)
    return force, moment, per_body


def _generalised_loads(motions, applied) -> np.ndarray:
    r"""Generalised force (F, K) on each extra coordinate of loads applied to bodies, at every
    frame.

    ``motions``: :class:`~hipocp.opensim.geometry.CoordinateMotion` of each coordinate (over
    the frames); ``applied``: ``(body, point in ground, force, moment)`` (ground frame, (F, 3)
    arrays over the frames);
    :math:`Q_k = \sum F \cdot \partial p / \partial q_k + M \cdot \omega_k`, the points
    moving with their bodies (analytic, couplers' dependents following), all frames at once.
    """
    n = len(applied[0][1])
    out = np.zeros((n, len(motions)))
    for body, point, force, moment in applied:
        for k, motion in enumerate(motions):
            omega, v = motion.velocity(body, point, slice(None))
            out[:, k] += np.einsum("fi,fi->f", force, v) + np.einsum("fi,fi->f", moment, omega)
    return out
