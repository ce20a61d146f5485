r"""Hill-type muscles: pose- and velocity-dependent force bounds of every element, every instant.

Each element is a contractile element with a parallel passive element, in series with a tendon,
all normalised by the maximum isometric force :math:`F_0`, the optimal fibre length
:math:`l_o` and the maximum contraction velocity :math:`v_{max} l_o`. The force along the
tendon at activation :math:`a` is

.. math::

    F = F_0 \left[ a\, f_L(\tilde l)\, f_V(\tilde v) + f_P(\tilde l) \right] \cos\alpha
      = P + a A ,

with the fibre length :math:`\tilde l = l_M / l_o`, the fibre velocity
:math:`\tilde v = v_M / (v_{max} l_o)` (negative when shortening) and the pennation angle
:math:`\alpha` from a constant-width fibre, :math:`l_M \sin\alpha = l_o \sin\alpha_o` (so
:math:`\alpha` varies with the fibre length).

**Rigid tendon** (default): :math:`l_M \cos\alpha = l_{MT} - l_{TS}`, and the fibre velocity
follows from the rate of the path length between instants, :math:`v_M = \cos\alpha \,
\dot l_{MT}` (central differences over the instants, :func:`numpy.gradient`). The force is
then affine in the activation: the **passive force** :math:`P = F_0 f_P \cos\alpha` is a known
part of the force, and the maximum **active force** :math:`A = F_0 f_L f_V \cos\alpha` scales
the activation. In the NLP the force of element :math:`j` at instant :math:`k` is bounded by
:math:`P_{jk} \le f_{jk} \le P_{jk} + A_{jk}` (lower bound through the force-bounds hook of
:func:`hipocp.solve.solve`, upper bound as the instant's ``f_max_n``), and the activation is
:math:`a = (f - P) / A`: the unknown of the effort term :func:`hill_activation_squared`.

**Compliant tendon** (``tendon="compliant"``): the tendon-fibre equilibrium
:math:`f_T(\varepsilon) = [a f_L f_V + f_P] \cos\alpha` with
:math:`l_{MT} = l_{TS}(1 + \varepsilon) + l_M \cos\alpha` is solved **outside the NLP**, per
instant and element, for the fibre length at :math:`a = 0` and :math:`a = 1` (a bracketed
root, :func:`scipy.optimize.brentq`). The fibre velocity is the rigid-tendon estimate (the
tendon's share of the length change is neglected in :math:`f_V`). In the NLP the force is then
taken affine between the two equilibria, :math:`P = F(0)`, :math:`A = F(1) - F(0)`: exact at
the bounds, an approximation of :math:`a(f)` between them.

**Activation dynamics** across instants (:func:`activation_range`): the first-order law
:math:`\dot a = (u - a)/\tau` with the excitation :math:`u \in [0, 1]`, :math:`\tau =
\tau_{act}` while :math:`u \ge a` and :math:`\tau_{deact} = \tau_{act}/\beta` otherwise
(steady state :math:`a = u`), bounds the activation at instant :math:`k` by what full
excitation and no excitation reach from the activation of instant :math:`k - 1` over the
step. Zajac's (1989, Crit Rev Biomed Eng 17:359-411) bilinear form
:math:`\dot a = [u - (\beta + (1 - \beta) u) a]/\tau_{act}` has the same two extremes, hence
the same bounds, but the steady state :math:`u/(\beta + (1 - \beta) u)`; which of the two the
seed paper integrates was not checked, and the asymmetric law is used for EMG.

Curves (:class:`CurveSet`, :mod:`hipocp.muscles.curves`): Gaussian active force-length
:math:`f_L = \exp(-(\tilde l - 1)^2/\gamma)`; the passive, force-velocity and tendon curves
of Thelen (2003), or those of Cardiff et al. (the ``cardiff`` set: exponential passive curve,
Hill's hyperbola, quadratic-linear tendon). A set with fibre damping :math:`B_m` adds the
damping force :math:`B_m v_M` (N, rigid-tendon fibre velocity) to the passive part
:math:`P` (floored at 0).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np
from scipy.optimize import brentq

from hipocp.model import Model, leg_pose
from hipocp.muscles.curves import (  # noqa: F401  (re-exported: the curve half of the API)
    CARDIFF,
    CURVE_SETS,
    THELEN2003,
    CurveSet,
    active_force_length,
    curve_set,
    force_velocity,
    hill_force_velocity,
    passive_force_length,
    tendon_force,
)
from hipocp.problem import Problem
from hipocp.trial import StanceLoads, Trial

TENDONS = ("rigid", "compliant")


# --------------------------------------------------------------------------- parameters


@dataclass(frozen=True)
class MuscleParameters:
    """Architecture of every element: names, :math:`F_0` (N), optimal fibre length and tendon
    slack length (m), pennation at the optimal length (rad), and where they come from."""

    names: tuple[str, ...]
    f0_n: np.ndarray
    optimal_fibre_m: np.ndarray
    tendon_slack_m: np.ndarray
    pennation_rad: np.ndarray
    source: str = ""

    def __post_init__(self):
        m = len(self.names)
        for key in ("f0_n", "optimal_fibre_m", "tendon_slack_m", "pennation_rad"):
            value = np.asarray(getattr(self, key), dtype=float)
            if value.shape != (m,):
                raise ValueError(f"muscle parameters: {key} must have {m} entries")
            object.__setattr__(self, key, value)
        bad = [n for n, lo in zip(self.names, self.optimal_fibre_m, strict=True) if not lo > 0]
        if bad or np.any(self.f0_n <= 0) or np.any(self.tendon_slack_m < 0):
            raise ValueError(
                f"muscle parameters: F0 and optimal fibre lengths must be positive and tendon "
                f"slack lengths non-negative{f' (bad: {bad})' if bad else ''}"
            )
        if np.any((self.pennation_rad < 0) | (self.pennation_rad >= np.pi / 2)):
            raise ValueError("muscle parameters: pennation angles must be in [0, pi/2)")


def path_lengths(model: Model, pose) -> np.ndarray:
    """Length (m) of every element's path at a pose: the polyline through its path points,
    with the hip-crossing segment replaced by its wrapping path where it has a cylinder."""
    from hipocp.wrapping import wrap_path

    out = np.empty(len(model.all_muscles))
    for j, m in enumerate(model.all_muscles):
        pts = [pose.to_pelvis(p.segment, p.xyz_m) for p in m.path]
        seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        if m.wrap is not None:
            k, w = m.crossing_index, m.wrap
            wrapped = wrap_path(
                pts[k - 1],
                pts[k],
                centre=pose.to_pelvis(w.segment, w.centre_m),
                axis=pose.rotation[w.segment] @ np.asarray(w.axis, dtype=float),
                radius=w.radius_m,
                direction=w.direction,
            )
            seg[k - 1] = wrapped.length_m
        out[j] = seg.sum()
    return out


REFERENCE_POSE = ((np.deg2rad(15.0), 0.0, 0.0), np.deg2rad(15.0), 0.0)
"""Default pose of the generic architecture: hip flexion 15°, knee flexion 15° (radians)."""


def generic_parameters(
    model: Model,
    *,
    fibre_ratio: float = 0.5,
    pennation_rad: float = 0.0,
    reference_pose: tuple | None = None,
) -> MuscleParameters:
    r"""Generic fibre and tendon lengths for a model without them (the embedded generic model).

    Every element is taken at its optimal fibre length in a reference pose, and its optimal
    fibre length is the fraction ``fibre_ratio`` of :math:`l_o + l_{TS}`:

    .. math::

        l_o \cos\alpha_o + l_{TS} = L_{MT}(\text{reference}), \qquad
        \frac{l_o}{l_o + l_{TS}} = r .

    The default :math:`r = 0.5` is a round, generic value, not a measured one: it is close to
    the median of that ratio over the hip-crossing muscles of the gait2392 model (Delp et al.
    1990, IEEE Trans Biomed Eng 37:757-767; a test checks it lies within their inter-quartile
    range when the model is at hand), whose individual ratios spread widely (hamstrings low,
    the short external rotators high). ``pennation_rad`` is the pennation at the optimal length
    of every element (the generic model carries none; 0 by default).

    ``reference_pose`` = (hip angles, knee flexion, ankle dorsiflexion), radians; by default
    :data:`REFERENCE_POSE`, 15 degrees of hip and knee flexion, about the middle of their
    stance-phase range in walking, since lower-limb muscles work near the plateau of their
    force-length curves in walking (Arnold & Delp 2011, Phil Trans R Soc B 366:1530-1539).
    With the neutral (standing) pose instead, ``((0, 0, 0), 0, 0)``, the hip extensors of the
    generic model are stretched to about 1.5 optimal lengths at heel strike and their passive
    force (about 1 kN in all on the default stance) dominates the early-stance HCF. All of these
    are assumptions to replace with measured architecture where it exists.
    """
    if not 0 < fibre_ratio < 1:
        raise ValueError(f"fibre_ratio must be in (0, 1), got {fibre_ratio}")
    if not 0 <= pennation_rad < np.pi / 2:
        raise ValueError(f"pennation_rad must be in [0, pi/2), got {pennation_rad}")
    hip, knee, ankle = REFERENCE_POSE if reference_pose is None else reference_pose
    lengths = path_lengths(model, leg_pose(model, np.asarray(hip, dtype=float), knee, ankle))
    r, c = fibre_ratio, np.cos(pennation_rad)
    l_opt = r * lengths / (1.0 - r * (1.0 - c))
    m = len(model.all_muscles)
    return MuscleParameters(
        names=tuple(model.muscle_names),
        f0_n=model.f_max_n,
        optimal_fibre_m=l_opt,
        tendon_slack_m=lengths - l_opt * c,
        pennation_rad=np.full(m, pennation_rad),
        source=(
            f"generic: optimal at the reference pose (hip {np.round(hip, 4).tolist()}, knee "
            f"{knee:.4g}, ankle {ankle:.4g} rad), l_o/(l_o + l_TS) = {fibre_ratio:g}, "
            f"pennation {pennation_rad:g} rad"
        ),
    )


def osim_parameters(osim, names) -> MuscleParameters:
    """Architecture of the named muscles of an OpenSim model
    (:class:`~hipocp.opensim.model.OsimModel`)."""
    muscles = [osim.muscle(n) for n in names]
    return MuscleParameters(
        names=tuple(names),
        f0_n=np.array([m.max_isometric_force for m in muscles]),
        optimal_fibre_m=np.array([m.optimal_fiber_length for m in muscles]),
        tendon_slack_m=np.array([m.tendon_slack_length for m in muscles]),
        pennation_rad=np.array([m.pennation_angle_at_optimal for m in muscles]),
        source=f"OpenSim model {osim.path.name}",
    )


def osim_musculotendon_lengths(
    osim, kinematics_path, times_s, names, *, kinematics_cutoff_hz: float | None = 6.0
) -> np.ndarray:
    """(N, M) path lengths of OpenSim muscles at ``times_s``, from the kinematics processed as
    :func:`hipocp.opensim.stance.opensim_stance` does (zero-phase low-pass, cubic spline).

    Path wrapping is not computed (as everywhere in :mod:`hipocp.opensim.kinematics`).
    """
    from scipy.interpolate import CubicSpline

    from hipocp.opensim.files import read_storage
    from hipocp.opensim.kinematics import coordinates_from_storage
    from hipocp.opensim.kinematics import path_lengths as osim_lengths
    from hipocp.opensim.stance import lowpass

    kin = read_storage(kinematics_path, require_in_degrees=True)
    q = coordinates_from_storage(osim, kin)
    coords = list(q)
    values = np.column_stack([q[c] for c in coords])
    if kinematics_cutoff_hz is not None:
        step = np.diff(kin.time_s)
        if np.abs(step - np.median(step)).max() > 0.01 * np.median(step):
            raise ValueError(f"{kinematics_path}: samples are not equally spaced; cannot filter")
        values = lowpass(values, 1.0 / np.median(step), kinematics_cutoff_hz)
    spline = CubicSpline(kin.time_s, values, axis=0)
    return np.array(
        [
            osim_lengths(osim, names, dict(zip(coords, spline(t), strict=True)))
            for t in np.asarray(times_s, dtype=float)
        ]
    )


# --------------------------------------------------------------------------- the stance


@dataclass(frozen=True)
class HillStance:
    """The Hill-type state of every element (columns) at every instant (rows).

    ``passive_n`` (:math:`P`) and ``active_max_n`` (:math:`A`) give the force bounds
    :math:`[P, P + A]`; the other arrays are the normalised fibre length and velocity, the
    cosine of the pennation and the three curve values, for reports.
    """

    curves: CurveSet
    tendon: str
    parameters: MuscleParameters
    time_s: np.ndarray
    musculotendon_m: np.ndarray
    fibre_length_norm: np.ndarray
    fibre_velocity_norm: np.ndarray
    cos_pennation: np.ndarray
    active_fl: np.ndarray
    force_velocity: np.ndarray
    passive_fl: np.ndarray
    passive_n: np.ndarray
    active_max_n: np.ndarray
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def names(self) -> tuple[str, ...]:
        return self.parameters.names

    @property
    def upper_n(self) -> np.ndarray:
        """Maximum force of every element at every instant, :math:`P + A`."""
        return self.passive_n + self.active_max_n

    def activations(self, forces_n) -> np.ndarray:
        """:math:`a = (f - P) / A` of forces given per instant and element."""
        return (np.asarray(forces_n, dtype=float) - self.passive_n) / self.active_max_n


ACTIVE_FLOOR = 1e-6
"""Smallest maximum active force, in :math:`F_0`, kept so that :math:`a = (f - P)/A` is defined
where the active force-length or force-velocity curve vanishes."""


def hill_stance(
    parameters: MuscleParameters,
    musculotendon_m,
    time_s,
    *,
    curves: CurveSet = CARDIFF,
    tendon: str = "rigid",
) -> HillStance:
    """Fibre state and force bounds from the musculotendon lengths of every instant.

    Parameters
    ----------
    parameters : architecture of the elements (columns of ``musculotendon_m``).
    musculotendon_m : (N, M) path lengths at the stance instants.
    time_s : (N,) instant times; the length rate is their central difference.
    curves : the curve set; ``tendon``: ``"rigid"`` or ``"compliant"`` (module docstring).
    """
    if tendon not in TENDONS:
        raise ValueError(f"unknown tendon model {tendon!r}; expected one of {TENDONS}")
    lmt = np.asarray(musculotendon_m, dtype=float)
    t = np.asarray(time_s, dtype=float)
    m = len(parameters.names)
    if lmt.ndim != 2 or lmt.shape != (len(t), m) or len(t) < 2:
        raise ValueError(
            f"musculotendon lengths have shape {lmt.shape}, expected ({len(t)}, {m}) "
            "(instants, elements), at least two instants"
        )
    l_opt, l_ts = parameters.optimal_fibre_m, parameters.tendon_slack_m
    width = l_opt * np.sin(parameters.pennation_rad)
    rate = np.gradient(lmt, t, axis=0)
    along = np.maximum(lmt - l_ts, 1e-6 * l_opt)
    fibre = np.hypot(along, width)
    cos_a = along / fibre
    v_norm = cos_a * rate / (curves.max_velocity * l_opt)
    notes = []
    if np.any(lmt - l_ts <= 0):
        count = int(np.sum(np.any(lmt - l_ts <= 0, axis=0)))
        notes.append(
            f"{count} elements are shorter than their tendon slack length at some instant: "
            "their fibre length is floored at 1e-6 l_o there"
        )
    fv = force_velocity(v_norm, curves)
    f0 = parameters.f0_n
    if tendon == "rigid":
        l_norm = fibre / l_opt
        fl, fp = active_force_length(l_norm, curves), passive_force_length(l_norm, curves)
        passive = f0 * fp * cos_a
        active = f0 * fl * fv * cos_a
        if curves.damping_ns_per_m:  # B_m v_M in newtons, along the tendon
            passive = np.maximum(passive + curves.damping_ns_per_m * cos_a**2 * rate, 0.0)
    else:
        if np.any(l_ts <= 0):
            raise ValueError("a compliant tendon needs positive tendon slack lengths")
        l_norm = np.empty_like(lmt)
        passive, total = np.empty_like(lmt), np.empty_like(lmt)
        for k in range(len(t)):
            for j in range(m):
                arch = (l_opt[j], l_ts[j], width[j])
                l0, f_0 = _equilibrium(lmt[k, j], arch, 0.0, fv[k, j], curves)
                l1, f_1 = _equilibrium(lmt[k, j], arch, 1.0, fv[k, j], curves)
                l_norm[k, j], passive[k, j], total[k, j] = l1 / l_opt[j], f_0, f_1
        passive, active = passive * f0, (total - passive) * f0
        if curves.damping_ns_per_m:  # B_m v_M (N), rigid-tendon fibre velocity
            passive = np.maximum(passive + curves.damping_ns_per_m * cos_a**2 * rate, 0.0)
        fl, fp = active_force_length(l_norm, curves), passive_force_length(l_norm, curves)
        cos_a = np.sqrt(np.maximum(1.0 - (width / (l_norm * l_opt)) ** 2, 0.0))
        notes.append(
            "compliant tendon: equilibria at a = 0 and a = 1 outside the NLP, fibre velocity "
            "from the rigid-tendon estimate, force affine in activation between them"
        )
    active = np.maximum(active, ACTIVE_FLOOR * f0)
    return HillStance(
        curves=curves,
        tendon=tendon,
        parameters=parameters,
        time_s=t,
        musculotendon_m=lmt,
        fibre_length_norm=l_norm,
        fibre_velocity_norm=v_norm,
        cos_pennation=cos_a,
        active_fl=fl,
        force_velocity=fv,
        passive_fl=fp,
        passive_n=passive,
        active_max_n=active,
        notes=tuple(notes),
    )


def _equilibrium(lmt: float, arch, a: float, fv: float, curves: CurveSet):
    """Fibre length (m) and tendon force (in F0) of the tendon-fibre equilibrium at ``a``.

    Unknown: the fibre length along the tendon :math:`x = l_M \\cos\\alpha`. The residual,
    tendon force minus fibre force along the tendon, is :math:`\\le 0` at
    :math:`x = l_{MT} - l_{TS}` (slack tendon) and positive as :math:`x \\to 0` (the tendon
    takes the whole length), so a bracketed root exists; a unit shorter than its tendon slack
    length carries no force.
    """
    l_opt, l_ts, width = arch

    def residual(x):
        fibre = np.hypot(x, width)
        ln = fibre / l_opt
        fm = a * active_force_length(ln, curves) * fv + passive_force_length(ln, curves)
        return float(tendon_force((lmt - x) / l_ts - 1.0, curves) - fm * x / fibre)

    hi, lo = lmt - l_ts, 1e-9 * l_opt
    if hi <= lo:
        return float(np.hypot(max(hi, lo), width)), 0.0
    if residual(hi) >= 0:
        x = hi
    elif residual(lo) <= 0:
        x = lo
    else:
        x = brentq(residual, lo, hi, xtol=1e-12 * l_opt, rtol=1e-14)
    return float(np.hypot(x, width)), float(tendon_force((lmt - x) / l_ts - 1.0, curves))


# --------------------------------------------------------------------------- activation dynamics


def activation_range(a_previous, dt_s: float, curves: CurveSet):
    r"""Lowest and highest activation reachable from ``a_previous`` after ``dt_s``.

    With the first-order law of the module docstring and a constant excitation the solution
    is exact; since :math:`\dot a` increases with :math:`u`, full excitation gives the highest
    activation and none the lowest:

    .. math::

        a_{hi} = 1 - (1 - a_0) e^{-\Delta t / \tau_{act}}, \qquad
        a_{lo} = a_0 e^{-\Delta t / \tau_{deact}} .
    """
    a0 = np.clip(np.asarray(a_previous, dtype=float), 0.0, 1.0)
    if not dt_s > 0:
        raise ValueError(f"the time step must be positive, got {dt_s}")
    hi = 1.0 - (1.0 - a0) * np.exp(-dt_s / curves.tau_act_s)
    lo = a0 * np.exp(-dt_s / curves.tau_deact_s)
    return lo, hi


def activation_from_excitation(time_s, excitation, curves: CurveSet, *, a0=None):
    r"""Integrate the first-order activation dynamics for an excitation sampled at ``time_s``.

    The excitation is held constant over each step (zero-order hold), for which the solution
    is exact, :math:`a(t + h) = u + (a - u) e^{-h/\tau}` with :math:`\tau = \tau_{act}` when
    :math:`u \ge a`, :math:`\tau_{deact}` otherwise (the activation never crosses :math:`u`
    within the step). ``excitation`` is (N,) or (N, C) in [0, 1]; ``a0`` defaults to the first
    excitation sample.
    """
    t = np.asarray(time_s, dtype=float)
    u = np.clip(np.asarray(excitation, dtype=float), 0.0, 1.0)
    if u.shape[0] != len(t):
        raise ValueError(f"excitation has {u.shape[0]} samples for {len(t)} times")
    a = np.empty_like(u)
    a[0] = u[0] if a0 is None else a0
    for i in range(1, len(t)):
        h, ui = t[i] - t[i - 1], u[i - 1]
        tau = np.where(ui >= a[i - 1], curves.tau_act_s, curves.tau_deact_s)
        a[i] = ui + (a[i - 1] - ui) * np.exp(-h / tau)
    return a


@dataclass(frozen=True)
class HillBounds:
    """Force bounds of a Hill stance for :func:`hipocp.solve.solve` (``force_bounds=``).

    Without dynamics: :math:`[P_k, P_k + A_k]`. With dynamics: the activation bounds of
    :func:`activation_range` from the previous instant's activation :math:`(f_{k-1} -
    P_{k-1})/A_{k-1}`, mapped to forces, :math:`[P_k + a_{lo} A_k, P_k + a_{hi} A_k]`; at the
    first instant and after one Ipopt did not solve, the activation is free in
    ``[a_min, 1]``. Every call is kept in ``log`` (instant, lower, upper activation); the log
    starts again at instant 0, so one instance serves one solve at a time.
    """

    hill: HillStance
    dynamics: bool = True
    a_min: float = 0.0
    log: list = field(default_factory=list, compare=False)

    def __call__(self, k: int, previous_forces_n):
        h = self.hill
        if k == 0:
            self.log.clear()
        lo, hi = np.full(len(h.names), self.a_min), np.ones(len(h.names))
        if self.dynamics and previous_forces_n is not None and k > 0:
            a_prev = (np.asarray(previous_forces_n) - h.passive_n[k - 1]) / h.active_max_n[k - 1]
            lo, hi = activation_range(a_prev, h.time_s[k] - h.time_s[k - 1], h.curves)
            lo = np.maximum(lo, self.a_min)
            hi = np.maximum(hi, lo)
        self.log.append((k, lo, hi))
        return h.passive_n[k] + lo * h.active_max_n[k], h.passive_n[k] + hi * h.active_max_n[k]


# --------------------------------------------------------------------------- in the NLP


def hill_activations(ctx):
    """The activations :math:`(f - P)/A` of a Hill problem, from the per-instant parameters
    ``hill_passive_n`` and ``hill_active_max_n`` (set by :func:`with_hill`)."""
    m = len(ctx.muscle_names)
    passive = ctx.parameter("hill_passive_n", m)
    active = ctx.parameter("hill_active_max_n", m)
    return (ctx.forces_n - passive) / active


def hill_activation_squared(ctx):
    r""":math:`\sum_j a_j^2` with the Hill-type activations :math:`a = (f - P)/A`."""
    return ca.sumsqr(hill_activations(ctx))


def stance_loads(problem: Problem) -> StanceLoads:
    """The problem's stance instant by instant (:meth:`hipocp.problem.Problem.stance_loads`)."""
    return problem.stance_loads()


def generic_musculotendon_lengths(model: Model, trial: Trial) -> np.ndarray:
    """(N, M) path lengths of the generic model's elements at every sample of ``trial``."""
    return np.array(
        [
            path_lengths(
                model,
                leg_pose(
                    model,
                    trial.hip_rad[k],
                    trial.knee_flexion_rad[k],
                    trial.ankle_dorsiflexion_rad[k],
                ),
            )
            for k in range(trial.n_samples)
        ]
    )


def with_hill(problem: Problem, hill: HillStance, *, terms=None) -> Problem:
    """The problem with Hill-type muscles: per-instant maxima :math:`P + A`, the parameters
    ``hill_passive_n`` and ``hill_active_max_n``, and the objective ``terms`` (default: the
    Hill activations squared). Solve it with ``force_bounds=HillBounds(hill)``, which adds the
    lower bound :math:`P` (and, with dynamics, the activation bounds)."""
    from hipocp.objectives import Term

    stance = stance_loads(problem)
    names = tuple(problem.model.muscle_set.muscle_names)
    if hill.names != names:
        raise ValueError("the Hill stance's elements differ from the problem's muscles")
    if len(hill.time_s) != stance.n_samples or not np.allclose(hill.time_s, stance.time_s):
        raise ValueError("the Hill stance's instants differ from the problem's instants")
    upper = hill.upper_n
    loads = tuple(replace(ld, f_max_n=upper[k]) for k, ld in enumerate(stance.loads))
    terms = terms or (Term("activation_squared", hill_activation_squared),)
    values = dict(problem.parameter_values)
    values |= {"hill_passive_n": hill.passive_n, "hill_active_max_n": hill.active_max_n}
    return replace(
        problem,
        trial=replace(stance, loads=loads),
        terms=tuple(terms),
        parameter_values=values,
        name=f"{problem.name}_hill",
    )


def at_bound(hill: HillStance, forces_n, *, rtol: float = 1e-6) -> np.ndarray:
    """(N, M) mask of the element forces at their force-length-velocity maximum
    :math:`P + A` (within ``rtol`` of :math:`A`)."""
    f = np.asarray(forces_n, dtype=float)
    return f >= hill.upper_n - rtol * hill.active_max_n - 1e-9
