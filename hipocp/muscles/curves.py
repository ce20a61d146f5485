r"""Hill-type muscle curves and their parameter sets (the curve half of :mod:`hipocp.muscles.hill`).

All quantities are normalised by the maximum isometric force :math:`F_0`, the optimal fibre
length :math:`l_o` and the maximum contraction velocity :math:`v_{max} l_o`. The curves
(:class:`CurveSet`): Gaussian active force-length :math:`f_L = \exp(-(\tilde l - 1)^2/\gamma)`
(:func:`active_force_length`); the passive curve (:func:`passive_force_length`): Thelen's
:math:`(e^{k_{PE} (\tilde l - 1)/\varepsilon_o} - 1) / (e^{k_{PE}} - 1)` or Cardiff's
exponential; the force-velocity curve (:func:`force_velocity`): Thelen's (2003, J Biomech Eng
125:70-77) relation solved for the force at full activation, or Hill's hyperbola
(:func:`hill_force_velocity`); the tendon curve (:func:`tendon_force`): Thelen's
exponential-linear or Cardiff's quadratic-linear. The sets :data:`THELEN2003` (OpenSim's
Thelen2003Muscle defaults) and :data:`CARDIFF` (Cardiff et al., every constant cited to its
equation or table; docs/hill_curves.md resolves the paper's inconsistencies) also carry the
activation time constants used by :func:`hipocp.muscles.hill.activation_range`.
:func:`thelen_force_velocity` is the force-velocity multiplier of OpenSim's Thelen2003Muscle
(with its linear extrapolation), used for OpenSim models.

:mod:`hipocp.muscles.hill` re-exports every name defined here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FORMS = {
    "fv_form": ("thelen", "hill"),
    "passive_form": ("thelen", "exponential"),
    "tendon_form": ("thelen", "quadratic"),
}


@dataclass(frozen=True)
class CurveSet:
    """Shape parameters of the Hill-type curves and of the activation dynamics.

    Parameters
    ----------
    name, source : label and where the values come from.
    active_width : :math:`\\gamma` of the Gaussian active force-length curve.
    passive_shape, passive_strain : :math:`k_{PE}` and the fibre strain
        :math:`\\varepsilon_o` at which the passive force equals :math:`F_0`.
    fv_curvature : :math:`A_f` (Thelen form) or :math:`a/F_{max}` (Hill form), the curvature of
        the concentric hyperbola.
    fv_eccentric_max : :math:`F_{len}` or :math:`F_{ecc}`, the eccentric force asymptote.
    max_velocity : maximum contraction velocity in optimal fibre lengths per second.
    tendon_strain : tendon strain at :math:`F_0`.
    tendon_toe_shape, tendon_toe_force : :math:`k_{toe}` and the force at the end of the
        exponential toe region (in :math:`F_0`), Thelen form.
    tau_act_s, beta : activation time constant and :math:`\\tau_{act}/\\tau_{deact}`.
    fv_form : ``"thelen"`` (:func:`force_velocity`) or ``"hill"`` (Hill's hyperbola with
        :math:`a/F_{max}` = ``fv_curvature``, :math:`b/v_{max}` = ``fv_b``, and the eccentric
        constants ``fv_curvature_ecc``, ``fv_b_ecc``).
    passive_form : ``"thelen"`` or ``"exponential"``,
        :math:`e^{k_{PE} (\\tilde l - 1)} / e^{n}` for :math:`\\tilde l \\ge 1` with
        :math:`n` = ``passive_normaliser``.
    tendon_form : ``"thelen"`` or ``"quadratic"``, :math:`c \\varepsilon^2` up to
        ``tendon_toe_end`` then :math:`k \\varepsilon + d` (``tendon_toe_coefficient``,
        ``tendon_slope``, ``tendon_offset``).
    damping_ns_per_m : fibre damping :math:`B_m`; the damping force is :math:`B_m v_M` (N).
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
    fv_form: str = "thelen"
    fv_b: float = 0.25
    fv_curvature_ecc: float = 0.25
    fv_b_ecc: float = 0.25
    passive_form: str = "thelen"
    passive_normaliser: float = 5.0
    tendon_form: str = "thelen"
    tendon_toe_coefficient: float = 0.0
    tendon_toe_end: float = 0.0
    tendon_slope: float = 0.0
    tendon_offset: float = 0.0
    damping_ns_per_m: float = 0.0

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
            "fv_b",
            "fv_b_ecc",
        )
        bad = [k for k in positive if not getattr(self, k) > 0]
        if bad:
            raise ValueError(f"curve set {self.name!r}: {bad} must be positive")
        for key, allowed in FORMS.items():
            if getattr(self, key) not in allowed:
                raise ValueError(
                    f"curve set {self.name!r}: {key} {getattr(self, key)!r} is not one of {allowed}"
                )
        if not self.fv_eccentric_max > 1:
            raise ValueError(f"curve set {self.name!r}: fv_eccentric_max must exceed 1")
        if not 0 < self.tendon_toe_force < 1:
            raise ValueError(f"curve set {self.name!r}: tendon_toe_force must be in (0, 1)")
        if not 0 < self.beta <= 1:
            raise ValueError(f"curve set {self.name!r}: beta must be in (0, 1]")
        if self.damping_ns_per_m < 0:
            raise ValueError(f"curve set {self.name!r}: damping_ns_per_m must be >= 0")
        if self.tendon_form == "quadratic" and not (
            self.tendon_toe_coefficient > 0 and self.tendon_toe_end > 0 and self.tendon_slope > 0
        ):
            raise ValueError(
                f"curve set {self.name!r}: the quadratic tendon needs positive "
                "tendon_toe_coefficient, tendon_toe_end and tendon_slope"
            )

    @property
    def tau_deact_s(self) -> float:
        """Deactivation time constant :math:`\\tau_{act} / \\beta`."""
        return self.tau_act_s / self.beta

    @property
    def tendon_toe_strain(self) -> float:
        """Strain at the end of the toe region. Thelen form: where the exponential toe meets
        the line through :math:`(\\varepsilon_{toe}, F_{toe})` and :math:`(\\varepsilon_o, 1)`
        with the same slope (Thelen 2003, whose rounded value is :math:`0.609
        \\varepsilon_o`); quadratic form: ``tendon_toe_end``."""
        if self.tendon_form == "quadratic":
            return self.tendon_toe_end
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

CARDIFF = CurveSet(
    name="cardiff",
    source=(
        "Cardiff P, Karac A, FitzPatrick D, Flavin R, Ivankovic A. Development of mapped "
        "stress-field boundary conditions based on a Hill-type muscle model. Int J Numer Meth "
        "Biomed Eng 2014: Table I (force-velocity), Eq. 2 (force-velocity, normalised by "
        "F_max), Eq. 3 (passive), Eq. 4 (damping, N s/m), Eqs. 5-6 (activation), Eq. 7 "
        "(tendon). The paper's active force-length constant is not among them: the Gaussian "
        "width of Thelen (2003), 0.45, is used. Readings of the paper's inconsistencies: "
        "docs/hill_curves.md"
    ),
    active_width=0.45,  # not in the paper's constants: Thelen 2003 (docs/hill_curves.md)
    passive_form="exponential",  # Eq. 3: f_pl = exp(10 (l - 1)) / exp(5), l >= 1
    passive_shape=10.0,  # Eq. 3, strain coefficient
    passive_normaliser=5.0,  # Eq. 3, exp(5) in the denominator
    passive_strain=0.5,  # Eq. 3 reaches F_max at l = 1 + 5/10 (implied, not a constant)
    fv_form="hill",  # Eq. 2, divided by F_max
    fv_curvature=0.25,  # Table I, a / F_max
    fv_b=0.25,  # Table I, b / v_max
    fv_curvature_ecc=0.25,  # Table I, a' / F_max
    fv_b_ecc=0.25,  # Table I, b' / v_max
    fv_eccentric_max=1.8,  # Table I, F_ecc
    max_velocity=10.0,  # Table I, v_max in optimal fibre lengths per second
    tendon_form="quadratic",  # Eq. 7
    tendon_toe_coefficient=1480.3,  # Eq. 7, F_t/F_max = 1480.3 eps^2 in the toe
    tendon_toe_end=0.0127,  # Eq. 7, end of the toe region
    tendon_slope=37.5,  # Eq. 7, linear part 37.5 eps - 0.2375
    tendon_offset=-0.2375,  # Eq. 7
    tendon_strain=(1.0 + 0.2375) / 37.5,  # Eq. 7 at F_t = F_max (0.033, implied)
    tendon_toe_shape=3.0,  # unused by the quadratic tendon (Thelen form only)
    tendon_toe_force=1480.3 * 0.0127**2,  # Eq. 7 at the end of the toe (0.239, implied)
    damping_ns_per_m=1.0,  # Eq. 4, B_m
    tau_act_s=0.012,  # Eqs. 5-6, tau_act
    beta=0.5,  # Eqs. 5-6, tau_deact = tau_act / beta (K_act = 1)
)
"""The seed paper's curves (Cardiff et al.), each constant cited to its equation or table."""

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
    """Thelen form: :math:`f_P = (e^{k (\\tilde l - 1)/\\varepsilon_o} - 1)/(e^k - 1)` above the
    optimal length, 0 below; 1 at :math:`\\tilde l = 1 + \\varepsilon_o`. Exponential form
    (Cardiff Eq. 3): :math:`e^{k (\\tilde l - 1)}/e^{n}` from the optimal length on (a step of
    :math:`e^{-n}` there), 0 below."""
    x = np.asarray(l_norm, dtype=float) - 1.0
    k = curves.passive_shape
    if curves.passive_form == "exponential":
        return np.where(x >= 0, np.exp(k * np.maximum(x, 0.0) - curves.passive_normaliser), 0.0)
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
    stays affine in the activation). With ``fv_form="hill"``: :func:`hill_force_velocity`.
    """
    if curves.fv_form == "hill":
        return hill_force_velocity(v_norm, curves)
    v = np.asarray(v_norm, dtype=float)
    af, flen = curves.fv_curvature, curves.fv_eccentric_max
    short = np.clip(v, -1.0, 0.0)
    concentric = (1.0 + short) / (1.0 - short / af)
    c = (2.0 + 2.0 / af) * np.maximum(v, 0.0) / (flen - 1.0)
    eccentric = (1.0 + c * flen) / (1.0 + c)
    return np.where(v > 0, eccentric, concentric)


def hill_force_velocity(v_norm, curves: CurveSet):
    r"""Hill's hyperbola, normalised (Cardiff Eq. 2 divided by :math:`F_{max}`).

    Fibre velocity :math:`	ilde v = v/v_{max}`, negative when shortening:

    .. math::

        f_V = rac{b + a 	ilde v}{b - 	ilde v} \quad (-1 \le 	ilde v \le 0), \qquad
        f_V = F_{ecc} - rac{(F_{ecc} - 1)\, c}{c + 	ilde v}, \;
        c = rac{(F_{ecc} - 1)\, b'}{1 + a'} \quad (	ilde v > 0),

    with :math:`a, b, a', b'` of Table I in units of :math:`F_{max}` and :math:`v_{max}`. The
    concentric branch is 1 at rest and 0 at :math:`	ilde v = -1` (when :math:`a = b`; 0 also
    beyond); the eccentric branch is the hyperbola that rises from 1 to the asymptote
    :math:`F_{ecc}` with the slope :math:`(1 + a')/b'` at rest, the mirror image of the
    concentric slope :math:`(1 + a)/b` (docs/hill_curves.md: the reading of Eq. 2's second
    branch and its sign convention).
    """
    v = np.asarray(v_norm, dtype=float)
    a, b = curves.fv_curvature, curves.fv_b
    f_ecc = curves.fv_eccentric_max
    short = np.clip(v, -1.0, 0.0)
    concentric = np.maximum((b + a * short) / (b - short), 0.0)
    c = (f_ecc - 1.0) * curves.fv_b_ecc / (1.0 + curves.fv_curvature_ecc)
    eccentric = f_ecc - (f_ecc - 1.0) * c / (c + np.maximum(v, 0.0))
    return np.where(v > 0, eccentric, concentric)


def tendon_force(strain, curves: CurveSet):
    r"""Tendon force (in :math:`F_0`) at a tendon strain; 0 when slack. Thelen form:
    exponential toe :math:`F_{toe} (e^{k arepsilon/arepsilon_{toe}} - 1)/(e^k - 1)` up to
    :math:`arepsilon_{toe}`, then linear through :math:`(arepsilon_o, 1)`. Quadratic form
    (Cardiff Eq. 7): :math:`c arepsilon^2` up to the toe end, then :math:`k arepsilon + d`."""
    e = np.asarray(strain, dtype=float)
    if curves.tendon_form == "quadratic":
        toe = curves.tendon_toe_coefficient * np.maximum(e, 0.0) ** 2
        line = curves.tendon_slope * e + curves.tendon_offset
        return np.where(e <= 0, 0.0, np.where(e > curves.tendon_toe_end, line, toe))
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
