r"""Leg equilibrium outside the NLP (numpy only): loads about the knee and ankle coordinates,
d'Alembert loads of the leg's segments, and the equilibrium residuals recomputed in float64.

Whole-leg equilibrium adds, for every coordinate :math:`q_k` distal to the hip, the moment
equilibrium of the segments distal to that joint about its axis,

.. math::

    \sum_j r_{jk} f_j + Q_k + \text{reserve}_k = 0, \qquad r_{jk} = -\partial L_j/\partial q_k,

    Q_k = \sum_{b \text{ distal}} \omega_k \cdot \big((p_b - c_k) \times F_b + M_b\big),

with :math:`L_j` the path length of element :math:`j`, :math:`\omega_k` the unit joint axis
(the angular velocity of the distal segment per unit :math:`\dot q_k`), :math:`c_k` the joint
centre and :math:`(p_b, F_b, M_b)` the loads applied to the distal segments (ground reaction,
gravity and, with inertia, the d'Alembert loads :math:`-m_b a_b` at the centre of mass and
:math:`-(I_b \alpha_b + \omega_b \times I_b \omega_b)`). The same equations are what
OpenSim's static optimisation imposes (there by generalised forces of its coordinates).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from hipocp.model import LegPose, Model
    from hipocp.trial import InstantLoads


def cross3(a, b) -> np.ndarray:
    """Cross product of 3-vectors along the first axis ((3,) or (3, N) arrays): the formula
    numpy's ``cross`` evaluates, without its axis handling (a tenth of its cost on vectors)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def _column_norms(a: np.ndarray) -> np.ndarray:
    """The Euclidean norms of the columns of ``a`` (3, N): what ``np.linalg.norm(a, axis=0)``
    computes, without its argument handling."""
    return np.sqrt(np.add.reduce(a * a, axis=0))


def vee(skew: np.ndarray) -> np.ndarray:
    """The vector of a (nearly) skew-symmetric 3x3 matrix."""
    return 0.5 * np.array(
        [skew[2, 1] - skew[1, 2], skew[0, 2] - skew[2, 0], skew[1, 0] - skew[0, 1]]
    )


def segment_dynamics(
    frames_at: Callable[[float], dict[str, tuple[np.ndarray, np.ndarray]]], t: float, dt: float
) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Centre-of-mass acceleration, angular velocity and angular acceleration of segments.

    Parameters
    ----------
    frames_at : ``t -> {segment: (rotation to ground, centre of mass in ground)}``.
    t, dt : the time and the step of the central differences (s).

    Returns
    -------
    dict
        ``segment -> (a, omega, alpha)``, ground frame (m/s^2, rad/s, rad/s^2).
    """
    frames = [frames_at(t + i * dt) for i in (-2, -1, 0, 1, 2)]
    out = {}
    for b in frames[2]:
        c = [f[b][1] for f in frames[1:4]]
        r = [f[b][0] for f in frames]

        def omega(i, r=r):  # angular velocity at sample i (1..3), ground frame
            return vee((r[i + 1] - r[i - 1]) / (2 * dt) @ r[i].T)

        out[b] = ((c[2] - 2 * c[1] + c[0]) / dt**2, omega(2), (omega(3) - omega(1)) / (2 * dt))
    return out


def dalembert_loads(
    bodies: dict[str, tuple[float, np.ndarray, np.ndarray, np.ndarray]],
    dynamics: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]],
    point: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, dict[str, tuple[np.ndarray, np.ndarray]]]:
    r"""d'Alembert loads of segments: their sum, its moment about ``point``, and per segment.

    Parameters
    ----------
    bodies : ``segment -> (mass, inertia about the centre of mass in the segment frame,
        rotation segment to ground, centre of mass in ground)``.
    dynamics : from :func:`segment_dynamics`.
    point : where the total moment is taken (ground frame).

    Returns
    -------
    force, moment, per_body
        :math:`\sum -m_b a_b`, its moment about ``point`` plus
        :math:`\sum -(I_b lpha_b + \omega_b 	imes I_b \omega_b)`, and ``segment -> (force,
        couple)``; ground frame.
    """
    force, moment, per_body = np.zeros(3), np.zeros(3), {}
    for b, (acc, w, alpha) in dynamics.items():
        mass, inertia_local, r, com = bodies[b]
        inertia = r @ inertia_local @ r.T
        f_b = -mass * acc
        m_b = -(inertia @ alpha + cross3(w, inertia @ w))
        force += f_b
        moment += cross3(com - point, f_b) + m_b
        per_body[b] = (f_b, m_b)
    return force, moment, per_body


def joint_axes(pose: LegPose) -> dict[str, tuple[np.ndarray, np.ndarray, tuple[str, ...]]]:
    """Axis (unit, pelvis frame), centre and distal segments of the knee and ankle coordinates.

    Knee flexion turns the shank about the femur's -Z axis; ankle dorsiflexion turns the foot
    about the shank's +Z axis (:func:`hipocp.model.leg_pose`).
    """
    return {
        "knee_flexion": (-pose.rotation["femur"][:, 2], pose.origin_m["tibia"], ("tibia", "foot")),
        "ankle_dorsiflexion": (pose.rotation["tibia"][:, 2], pose.origin_m["foot"], ("foot",)),
    }


_LAYOUTS: dict[tuple[int, ...], tuple] = {}


def _path_layout(elements) -> tuple:
    """Every element's path points stacked once: coordinates, segment of each, the consecutive
    pairs within one element and the element of each pair (cached per tuple of elements)."""
    key = tuple(id(m) for m in elements)
    hit = _LAYOUTS.get(key)
    if hit is not None:
        return hit[1]
    xyz, segment, owner = [], [], []
    for j, m in enumerate(elements):
        for p in m.path:
            xyz.append(p.xyz_m)
            segment.append(p.segment)
            owner.append(j)
    xyz, segment, owner = np.asarray(xyz, dtype=float), np.asarray(segment), np.asarray(owner)
    pairs = np.flatnonzero(owner[1:] == owner[:-1])
    groups = tuple((s, np.flatnonzero(segment == s)) for s in np.unique(segment))
    layout = (xyz, groups, pairs, owner[pairs], len(elements))
    if len(_LAYOUTS) > 32:
        _LAYOUTS.clear()
    _LAYOUTS[key] = (tuple(elements), layout)  # the elements kept alive: their ids stay theirs
    return layout


def path_lengths(elements, pose: LegPose) -> np.ndarray:
    """Polyline length (m) of every element's path at a pose (no wrapping)."""
    xyz, groups, pairs, owner, n = _path_layout(elements)
    pts = np.empty_like(xyz)
    for s, idx in groups:
        pts[idx] = xyz[idx] @ pose.rotation[s].T + pose.origin_m[s]
    seg = np.linalg.norm(pts[pairs + 1] - pts[pairs], axis=1)
    return np.bincount(owner, weights=seg, minlength=n)


def leg_moment_arms(
    model: Model, hip_rad, knee_rad: float, ankle_rad: float, *, h: float = 1e-6
) -> np.ndarray:
    r"""Moment arms :math:`-\partial L_j / \partial q_k` (m) of every element the NLP sees
    about each of ``model.extra_coordinates`` (rows), by central differences.

    Wrapping surfaces of the hip-crossing segments move with the pelvis or the femur, so they
    do not change these derivatives and are left out.
    """
    from hipocp.model import leg_pose

    elements = model.all_muscles
    q = {"knee_flexion": knee_rad, "ankle_dorsiflexion": ankle_rad}
    rows = []
    for c in model.extra_coordinates:
        lengths = []
        for sign in (1.0, -1.0):
            qq = q | {c: q[c] + sign * h}
            pose = leg_pose(model, hip_rad, qq["knee_flexion"], qq["ankle_dorsiflexion"])
            lengths.append(path_lengths(elements, pose))
        rows.append(-(lengths[0] - lengths[1]) / (2 * h))
    return np.array(rows).reshape(len(model.extra_coordinates), len(elements))


def coordinate_loads(
    pose: LegPose,
    coordinates: tuple[str, ...],
    applied: list[tuple[str, np.ndarray, np.ndarray, np.ndarray]],
) -> np.ndarray:
    r"""Generalised load :math:`Q_k` of loads applied to the leg on each coordinate.

    ``applied``: ``(segment, point, force, couple)`` in the pelvis frame; only the loads on the
    segments distal to a joint count for it.
    """
    axes = joint_axes(pose)
    out = np.zeros(len(coordinates))
    for k, c in enumerate(coordinates):
        axis, centre, distal = axes[c]
        total = np.zeros(3)
        for segment, point, force, couple in applied:
            if segment in distal:
                total += cross3(np.asarray(point) - centre, force) + np.asarray(couple)
        out[k] = axis @ total
    return out


def equilibrium_residuals(
    loads: InstantLoads,
    forces_n: np.ndarray,
    *,
    translation_m: np.ndarray,
    joint_force_n: np.ndarray,
    joint_moment_nm: np.ndarray,
    head_centre_m: np.ndarray,
    reserve_nm: np.ndarray | None = None,
    crosses_hip: np.ndarray | None = None,
    ligaments=None,
) -> tuple[np.ndarray, np.ndarray]:
    """Net force (N) and net moment about the head centre (N·m) on the leg; zero at equilibrium.

    ``joint_force_n`` / ``joint_moment_nm`` are what the pelvis exerts on the femur through
    the joint (the contact resultant, or the free reaction of the rigid mode). ``ligaments``
    (a :class:`~hipocp.muscles.ligaments.LigamentSet`) adds its springs' tensions, recomputed
    from the loads' attachments and the translation.
    """
    u = np.asarray(translation_m, dtype=float)
    centre = np.asarray(head_centre_m, dtype=float) + u
    hip = slice(None) if crosses_hip is None else np.asarray(crosses_hip, dtype=bool)
    leg = loads.leg_points_m[:, hip] + u[:, None]
    rel = loads.pelvis_points_m[:, hip] - leg
    e = rel / _column_norms(rel)
    muscle_forces = e * np.asarray(forces_n, dtype=float)[hip]
    f_in = np.zeros(3) if loads.inertial_force_n is None else loads.inertial_force_n
    m_in = np.zeros(3) if loads.inertial_couple_nm is None else loads.inertial_couple_nm
    force = (
        muscle_forces.sum(axis=1)
        + loads.grf_n
        + loads.leg_weight_n
        + f_in
        + np.asarray(joint_force_n)
    )
    moment = (
        cross3(leg - centre[:, None], muscle_forces).sum(axis=1)
        + cross3(loads.cop_m - centre, loads.grf_n)
        + loads.free_moment_nm
        + cross3(loads.leg_com_m - centre, loads.leg_weight_n + f_in)
        + m_in
        + np.asarray(joint_moment_nm)
        + (np.zeros(3) if reserve_nm is None else np.asarray(reserve_nm))
    )
    if ligaments is not None:
        from hipocp.muscles.ligaments import ligament_forces

        tension, e_lig = ligament_forces(
            ligaments,
            loads.ligament_pelvis_points_m,
            loads.ligament_femur_points_m,
            translation_m=u,
        )
        f_lig = e_lig * tension
        force = force + f_lig.sum(axis=1)
        moment = moment + cross3(
            loads.ligament_femur_points_m + u[:, None] - centre[:, None], f_lig
        ).sum(axis=1)
    return force, moment


def net_joint_moments(loads: InstantLoads, *, centre_m=None) -> np.ndarray:
    r"""Net internal moments (N·m) about the hip's flexion, adduction and internal-rotation axes
    and about each extra coordinate: what the muscles and the joints' passive structures must
    supply (inverse dynamics of the leg from the ground reaction, gravity and inertia).

    Hip: :math:`-a \cdot M_{ext}` with :math:`M_{ext}` the moment of the external and
    d'Alembert loads about ``centre_m`` (the hip centre, the pelvis origin by default) and
    :math:`a` the axes of :func:`hipocp.model.hip_axes`; knee and ankle: :math:`-Q_k`. Positive
    values are flexion, adduction, internal rotation, knee flexion, ankle dorsiflexion moments.
    """
    from hipocp.model import hip_axes

    c = np.zeros(3) if centre_m is None else np.asarray(centre_m, dtype=float)
    f_in = np.zeros(3) if loads.inertial_force_n is None else loads.inertial_force_n
    m_in = np.zeros(3) if loads.inertial_couple_nm is None else loads.inertial_couple_nm
    external = (
        cross3(loads.cop_m - c, loads.grf_n)
        + loads.free_moment_nm
        + cross3(loads.leg_com_m - c, loads.leg_weight_n + f_in)
        + m_in
    )
    hip = -hip_axes(loads.femur_rotation) @ external
    extra = np.zeros(0) if loads.extra_loads_nm is None else -np.asarray(loads.extra_loads_nm)
    return np.concatenate([hip, extra])


def hip_muscle_moments(
    loads: InstantLoads, forces_n: np.ndarray, crosses_hip: np.ndarray, *, centre_m=None
) -> np.ndarray:
    """Moments (N·m) of every element about the hip's flexion, adduction and rotation axes
    (3 x M; zero for the elements that do not cross the hip), at the given forces."""
    from hipocp.model import hip_axes

    c = np.zeros(3) if centre_m is None else np.asarray(centre_m, dtype=float)
    hip = np.asarray(crosses_hip, dtype=bool)
    out = np.zeros((3, len(hip)))
    p, s = loads.pelvis_points_m[:, hip], loads.leg_points_m[:, hip]
    e = (p - s) / _column_norms(p - s)
    moment = cross3(s - c[:, None], e * np.asarray(forces_n)[hip])
    out[:, hip] = hip_axes(loads.femur_rotation) @ moment
    return out


def _stack(loads_seq, name: str, shape=(3,)) -> np.ndarray:
    """One field of every instant's loads, stacked (zeros where it is ``None``)."""
    return np.stack(
        [np.zeros(shape) if getattr(ld, name) is None else getattr(ld, name) for ld in loads_seq]
    )


def _cross_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross products along axis 1 of (K, 3, ...) arrays (:func:`cross3` per instant)."""
    return np.swapaxes(cross3(np.swapaxes(a, 0, 1), np.swapaxes(b, 0, 1)), 0, 1)


def net_joint_moments_over(loads_seq, *, centre_m=None) -> np.ndarray:
    """:func:`net_joint_moments` of every instant at once, (K, 3 + extra coordinates)."""
    from hipocp.model import hip_axes_over

    c = np.zeros(3) if centre_m is None else np.asarray(centre_m, dtype=float)
    f_in = _stack(loads_seq, "inertial_force_n")
    external = (
        _cross_rows(_stack(loads_seq, "cop_m") - c, _stack(loads_seq, "grf_n"))
        + _stack(loads_seq, "free_moment_nm")
        + _cross_rows(_stack(loads_seq, "leg_com_m") - c, _stack(loads_seq, "leg_weight_n") + f_in)
        + _stack(loads_seq, "inertial_couple_nm")
    )
    axes = hip_axes_over(np.stack([ld.femur_rotation for ld in loads_seq]))
    hip = -(axes @ external[..., None])[..., 0]
    extra = [np.zeros(0) if ld.extra_loads_nm is None else ld.extra_loads_nm for ld in loads_seq]
    return np.concatenate([hip, -np.stack(extra)], axis=1)


def hip_muscle_moments_over(
    loads_seq, forces_n: np.ndarray, crosses_hip: np.ndarray, *, centre_m=None
) -> np.ndarray:
    """:func:`hip_muscle_moments` of every instant at once, (K, 3, M), at the forces
    ``forces_n`` (K, M)."""
    from hipocp.model import hip_axes_over

    c = np.zeros(3) if centre_m is None else np.asarray(centre_m, dtype=float)
    hip = np.asarray(crosses_hip, dtype=bool)
    p = np.stack([ld.pelvis_points_m[:, hip] for ld in loads_seq])
    s = np.stack([ld.leg_points_m[:, hip] for ld in loads_seq])
    d = p - s
    e = d / np.sqrt(np.add.reduce(d * d, axis=1))[:, None, :]
    moment = _cross_rows(s - c[:, None], e * np.asarray(forces_n)[:, None, hip])
    out = np.zeros((len(loads_seq), 3, len(hip)))
    out[:, :, hip] = hip_axes_over(np.stack([ld.femur_rotation for ld in loads_seq])) @ moment
    return out
