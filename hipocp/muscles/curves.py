r"""Hill-type muscle curves and their parameter sets (the curve half of :mod:`hipocp.muscles.hill`).

All quantities are normalised by the maximum isometric force :math:`F_0`, the optimal fibre
length :math:`l_o` and the maximum contraction velocity :math:`v_{max} l_o`. The curves
(:class:`CurveSet`): Gaussian active force-length :math:`f_L = \exp(-(\tilde l - 1)^2/\gamma)`
(:func:`active_force_length`); exponential passive :math:`f_P = (e^{k_{PE} (\tilde l -
1)/\varepsilon_o} - 1) / (e^{k_{PE}} - 1)` for :math:`\tilde l > 1`
(:func:`passive_force_length`); the force-velocity curve of Thelen (2003, J Biomech Eng
125:70-77) solved for the force at full activation (:func:`force_velocity`); the
exponential-linear tendon curve (:func:`tendon_force`). The sets :data:`THELEN2003` (OpenSim's
Thelen2003Muscle defaults) and :data:`CARDIFF` (the seed paper's activation dynamics) also carry
the activation time constants used by :func:`hipocp.muscles.hill.activation_range`.

:mod:`hipocp.muscles.hill` re-exports every name defined here.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np


@dataclass(frozen=True)
class CurveSet:
    """Shape parameters of the Hill-type curves and of the activation dynamics.

    Parameters
    ----------
    name, source : label and where the values come from.
    active_width : :math:`\\gamma` of the Gaussian active force-length curve.
    passive_shape, passive_strain : :math:`k_{PE}` and the fibre strain
        :math:`\\varepsilon_o` at which the passive force equals :math:`F_0`.
    fv_curvature : :math:`A_f`, the curvature of the concentric (Hill) hyperbola.
    fv_eccentric_max : :math:`F_{len}`, the eccentric force asymptote (in :math:`F_0`).
    max_velocity : maximum contraction velocity in optimal fibre lengths per second.
    tendon_strain : tendon strain at :math:`F_0`.
    tendon_toe_shape, tendon_toe_force : :math:`k_{toe}` and the force at the end of the
        exponential toe region (in :math:`F_0`).
    tau_act_s, beta : activation time constant and :math:`\\tau_{act}/\\tau_{deact}`.
    unverified : the fields whose values could not be checked against ``source``.
    """

    name: str
    source: str
    active_width: float
    passive_shape: float
    passive_strain: float
    fv_curvature: float
    fv_eccentric_max: float
    max_velocity: float
    tendon_strain: float
    tendon_toe_shape: float
    tendon_toe_force: float
    tau_act_s: float
    beta: float
    unverified: tuple[str, ...] = ()

    def __post_init__(self):
        positive = (
            "active_width",
            "passive_shape",
            "passive_strain",
            "fv_curvature",
            "max_velocity",
            "tendon_strain",
            "tendon_toe_shape",
            "tau_act_s",
        )
        bad = [k for k in positive if not getattr(self, k) > 0]
        if bad:
            raise ValueError(f"curve set {self.name!r}: {bad} must be positive")
        if not self.fv_eccentric_max > 1:
            raise ValueError(f"curve set {self.name!r}: fv_eccentric_max must exceed 1")
        if not 0 < self.tendon_toe_force < 1:
            raise ValueError(f"curve set {self.name!r}: tendon_toe_force must be in (0, 1)")
        if not 0 < self.beta <= 1:
            raise ValueError(f"curve set {self.name!r}: beta must be in (0, 1]")

    @property
    def tau_deact_s(self) -> float:
        """Deactivation time constant :math:`\\tau_{act} / \\beta`."""
        return self.tau_act_s / self.beta

    @property
    def tendon_toe_strain(self) -> float:
        """Strain at the end of the toe region: where the exponential toe meets the line
        through :math:`(\\varepsilon_{toe}, F_{toe})` and :math:`(\\varepsilon_o, 1)` with the
        same slope (Thelen 2003, whose rounded value is :math:`0.609 \\varepsilon_o`)."""
        k, f = self.tendon_toe_shape, self.tendon_toe_force
        ek = np.exp(k)
        return f * k * ek * self.tendon_strain / ((1 - f) * (ek - 1) + f * k * ek)


THELEN2003 = CurveSet(
    name="thelen2003",
    source=(
        "Thelen 2003, J Biomech Eng 125:70-77; values are the defaults of OpenSim's "
        "Thelen2003Muscle (activation 15 ms, deactivation 50 ms, tendon strain 0.033, fibre "
        "strain 0.6, KshapeActive 0.45, KshapePassive 5, Af 0.25, Flen 1.8), with a maximum "
        "contraction velocity of 10 optimal fibre lengths per second"
    ),
    active_width=0.45,
    passive_shape=5.0,
    passive_strain=0.6,
    fv_curvature=0.25,
    fv_eccentric_max=1.8,
    max_velocity=10.0,
    tendon_strain=0.033,
    tendon_toe_shape=3.0,
    tendon_toe_force=0.33,
    tau_act_s=0.015,
    beta=0.015 / 0.050,
)
"""The curves OpenSim users know. OpenSim scales the time constants with the activation; the
first-order law here uses them as constants."""

CARDIFF = replace(
    THELEN2003,
    name="cardiff",
    source=(
        "Cardiff et al., 'Development of Mapped Stress-Field Boundary Conditions Based on a "
        "Hill-Type Muscle Model' (activation dynamics: tau_act = 0.012 s, beta = 0.5; its "
        "Table I force-velocity shape parameters, exponential passive curve and tendon "
        "curve). The paper's tables were not available when this set was written: only "
        "tau_act and beta are checked (from the issue that quotes them); every other value "
        "is a placeholder equal to the thelen2003 set, listed in `unverified`. Replace them "
        "with dataclasses.replace once read from the paper."
    ),
    tau_act_s=0.012,
    beta=0.5,
    unverified=(
        "active_width",
        "passive_shape",
        "passive_strain",
        "fv_curvature",
        "fv_eccentric_max",
        "max_velocity",
        "tendon_strain",
        "tendon_toe_shape",
        "tendon_toe_force",
    ),
)
"""The seed paper's set (activation dynamics checked; curve values unverified placeholders)."""

CURVE_SETS = {c.name: c for c in (CARDIFF, THELEN2003)}


def curve_set(name: str) -> CurveSet:
    """The curve set called ``name`` (``"cardiff"`` or ``"thelen2003"``)."""
    if name not in CURVE_SETS:
        raise ValueError(f"unknown curve set {name!r}; expected one of {sorted(CURVE_SETS)}")
    return CURVE_SETS[name]


# --------------------------------------------------------------------------- the curves


def active_force_length(l_norm, curves: CurveSet):
    """:math:`f_L(\\tilde l) = \\exp(-(\\tilde l - 1)^2 / \\gamma)`; 1 at the optimal length."""
    return np.exp(-((np.asarray(l_norm, dtype=float) - 1.0) ** 2) / curves.active_width)


def passive_force_length(l_norm, curves: CurveSet):
    """:math:`f_P = (e^{k (\\tilde l - 1)/\\varepsilon_o} - 1)/(e^k - 1)` above the optimal
    length, 0 below; 1 at :math:`\\tilde l = 1 + \\varepsilon_o`."""
    x = np.asarray(l_norm, dtype=float) - 1.0
    k = curves.passive_shape
    value = np.expm1(k * np.maximum(x, 0.0) / curves.passive_strain) / np.expm1(k)
    return np.where(x > 0, value, 0.0)


def force_velocity(v_norm, curves: CurveSet):
    r"""Force-velocity multiplier at full activation and optimal length.

    Thelen's (2003) velocity-of-force relation, :math:`\tilde v = (f - 1)/b` with
    :math:`b = 1 + f/A_f` when shortening and :math:`b = (2 + 2/A_f)(F_{len} - f)/(F_{len} -
    1)` when lengthening, solved for :math:`f`:

    .. math::

        f_V = \frac{1 + \tilde v}{1 - \tilde v / A_f} \quad (-1 \le \tilde v \le 0), \qquad
        f_V = \frac{1 + c F_{len}}{1 + c}, \; c = \frac{(2 + 2/A_f)\, \tilde v}{F_{len} - 1}
        \quad (\tilde v > 0),

    so :math:`f_V(0) = 1`, :math:`f_V(-1) = 0` (0 beyond), :math:`f_V \to F_{len}` as
    :math:`\tilde v \to \infty`, and the eccentric slope at 0 is twice the concentric one.
    The activation scaling of :math:`v_{max}` in Thelen's model is left out (so the force
    stays affine in the activation).
    """
    v = np.asarray(v_norm, dtype=float)
    af, flen = curves.fv_curvature, curves.fv_eccentric_max
    short = np.clip(v, -1.0, 0.0)
    concentric = (1.0 + short) / (1.0 - short / af)
    c = (2.0 + 2.0 / af) * np.maximum(v, 0.0) / (flen - 1.0)
    eccentric = (1.0 + c * flen) / (1.0 + c)
    return np.where(v > 0, eccentric, concentric)


def tendon_force(strain, curves: CurveSet):
    r"""Tendon force (in :math:`F_0`) at a tendon strain: exponential toe
    :math:`F_{toe} (e^{k \varepsilon/\varepsilon_{toe}} - 1)/(e^k - 1)` up to
    :math:`\varepsilon_{toe}`, then linear through :math:`(\varepsilon_o, 1)`; 0 when slack."""
    e = np.asarray(strain, dtype=float)
    k, f_toe = curves.tendon_toe_shape, curves.tendon_toe_force
    e_toe = curves.tendon_toe_strain
    k_lin = (1.0 - f_toe) / (curves.tendon_strain - e_toe)
    toe = f_toe * np.expm1(k * np.clip(e, 0.0, e_toe) / e_toe) / np.expm1(k)
    return np.where(e <= 0, 0.0, np.where(e > e_toe, f_toe + k_lin * (e - e_toe), toe))


def thelen_force_velocity(
    v_norm, *, af: float, flen: float, extrapolation_threshold: float | None = 0.95
):
    r"""Force-velocity multiplier of OpenSim's ``Thelen2003Muscle`` at full activation.

    The relation of :func:`force_velocity` (Thelen 2003, Eqs. 6-7 at :math:`a = 1`, where the
    active force-length value cancels), as OpenSim inverts it: zero at and below
    :math:`\tilde v = -1`, and, beyond ``extrapolation_threshold`` :math:`\times F_{len}`
    (``fv_linear_extrap_threshold``, 0.95 by default), the straight line that continues the
    eccentric branch with its slope there,

    .. math::

        f_V = f_0 + (\tilde v - \tilde v_0) \frac{k (F_{len} - f_0)^2}{(F_{len} - 1)^2},
        \quad k = 2 + 2/A_f,\; f_0 = \theta F_{len},\;
        \tilde v_0 = \frac{(f_0 - 1)(F_{len} - 1)}{k (F_{len} - f_0)} .

    ``extrapolation_threshold=None`` keeps the hyperbola (asymptote :math:`F_{len}`).
    """
    v = np.asarray(v_norm, dtype=float)
    short = np.clip(v, -1.0, 0.0)
    concentric = (1.0 + short) / (1.0 - short / af)
    k = 2.0 + 2.0 / af
    c = k * np.maximum(v, 0.0) / (flen - 1.0)
    eccentric = (1.0 + c * flen) / (1.0 + c)
    if extrapolation_threshold is not None:
        f0 = extrapolation_threshold * flen
        if not 1.0 < f0 < flen:
            raise ValueError(
                f"fv_linear_extrap_threshold {extrapolation_threshold} must lie between "
                f"1/Flen ({1 / flen:g}) and 1"
            )
        v0 = (f0 - 1.0) * (flen - 1.0) / (k * (flen - f0))
        line = f0 + (v - v0) * k * (flen - f0) ** 2 / (flen - 1.0) ** 2
        eccentric = np.where(v > v0, line, eccentric)
    return np.where(v > 0, eccentric, concentric)
