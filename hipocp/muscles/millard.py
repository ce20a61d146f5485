r"""The curves of OpenSim's ``Millard2012EquilibriumMuscle``, built from their properties.

Millard et al. (2013, J Biomech Eng 135:021005) describe each curve by a few physiological
properties and build it as a chain of quintic Bézier corners (:mod:`hipocp.muscles.bezier`).
The functions here take the properties exactly as an ``.osim`` file names them (defaults are
OpenSim's when a property is absent) and place the corners as OpenSim's
``SmoothSegmentedFunctionFactory`` does; the curviness :math:`c` of the properties maps to the
corner parameter :math:`0.1 + 0.8 c`.

* :func:`active_force_length_curve` (``ActiveForceLengthCurve``): five corners through
  :math:`(l_0, f_{min})`, the steep ascending limb to the transition length :math:`l_1`, the
  shallow ascending limb of slope ``shallow_ascending_slope`` to the plateau at
  :math:`(1, 1)` (a shoulder of half-width :math:`0.05`), the descending limb to
  :math:`(l_3, f_{min})`; constant :math:`f_{min}` outside :math:`[l_0, l_3]`.
* :func:`force_velocity_curve` (``ForceVelocityCurve``): four corners through
  :math:`(-1, 0)`, :math:`(-0.9, \cdot)`, :math:`(0, 1)` with the isometric slope,
  :math:`(0.9, \cdot)` and :math:`(1, F_{ecc})`; normalised fibre velocity, shortening negative.
* :func:`fiber_force_length_curve` (``FiberForceLengthCurve``): two corners from zero force at
  strain :math:`\varepsilon_0` (a foot of low stiffness) to 1 at :math:`\varepsilon_1` with the
  stiffness at one normalised force; linear beyond.
* :func:`tendon_force_length_curve` (``TendonForceLengthCurve``): two corners from
  :math:`(1, 0)` through the toe region to the linear region that passes through
  :math:`(1 + \varepsilon_0, 1)` with the stiffness at one normalised force.

:func:`finalised_properties` applies the adjustments a ``Millard2012EquilibriumMuscle`` makes
to its own curves when the model is loaded (damped or rigid-tendon model: minimum active force
0 and force-velocity slopes at :math:`\pm v_{max}` 0; classic Hill model with an elastic tendon:
minimum active force at least 0.1 and slopes at :math:`\pm v_{max}` at least half the slopes
near them).
"""

from __future__ import annotations

from hipocp.muscles.bezier import SegmentedCurve, corner_control_points

ACTIVE_DEFAULTS = {
    "min_norm_active_fiber_length": 0.47 - 0.0259,
    "transition_norm_fiber_length": 0.73,
    "max_norm_active_fiber_length": 1.8123,
    "shallow_ascending_slope": 0.8616,
    "minimum_value": 0.1,
}
FORCE_VELOCITY_DEFAULTS = {
    "concentric_slope_at_vmax": 0.0,
    "concentric_slope_near_vmax": 0.25,
    "isometric_slope": 5.0,
    "eccentric_slope_at_vmax": 0.0,
    "eccentric_slope_near_vmax": 0.15,
    "max_eccentric_velocity_force_multiplier": 1.4,
    "concentric_curviness": 0.6,
    "eccentric_curviness": 0.9,
}
FIBER_DEFAULTS = {"strain_at_zero_force": 0.0, "strain_at_one_norm_force": 0.7}
FIBER_OPTIONAL = ("stiffness_at_low_force", "stiffness_at_one_norm_force", "curviness")
TENDON_DEFAULTS = {"strain_at_one_norm_force": 0.049}
TENDON_OPTIONAL = ("stiffness_at_one_norm_force", "norm_force_at_toe_end", "curviness")
"""OpenSim's defaults of each curve's properties (the values a model file may leave out)."""


def _corner_parameter(curviness: float) -> float:
    return 0.1 + 0.8 * curviness


def active_force_length_curve(
    *,
    min_norm_active_fiber_length: float = ACTIVE_DEFAULTS["min_norm_active_fiber_length"],
    transition_norm_fiber_length: float = ACTIVE_DEFAULTS["transition_norm_fiber_length"],
    max_norm_active_fiber_length: float = ACTIVE_DEFAULTS["max_norm_active_fiber_length"],
    shallow_ascending_slope: float = ACTIVE_DEFAULTS["shallow_ascending_slope"],
    minimum_value: float = ACTIVE_DEFAULTS["minimum_value"],
    name: str = "active_force_length",
) -> SegmentedCurve:
    """Active force-length multiplier against normalised fibre length (1 at 1)."""
    x0, x1, x2, x3 = (
        min_norm_active_fiber_length,
        transition_norm_fiber_length,
        1.0,
        max_norm_active_fiber_length,
    )
    ylow, slope = minimum_value, shallow_ascending_slope
    if not (x0 >= 0 and x1 > x0 and x2 > x1 and x3 > x2):
        raise ValueError(
            f"{name}: need 0 <= min_norm_active_fiber_length ({x0}) < "
            f"transition_norm_fiber_length ({x1}) < 1 < max_norm_active_fiber_length ({x3})"
        )
    if not 0 <= slope < (1 - ylow) / (x2 - x1):
        raise ValueError(
            f"{name}: shallow_ascending_slope {slope} must be in [0, {(1 - ylow) / (x2 - x1):g})"
        )
    if ylow < 0:
        raise ValueError(f"{name}: minimum_value {ylow} must be >= 0")
    c = _corner_parameter(1.0)
    delta = 0.05 * x2  # half-width of the plateau's shoulder
    xs = x2 - delta
    y1 = 1.0 - slope * (xs - x1)
    x01, y01, dydx01 = x0 + 0.5 * (x1 - x0), 0.5 * y1, 1.25 * y1 / (x1 - x0)
    x1s, y1s = x1 + 0.5 * (xs - x1), y1 + 0.5 * (1.0 - y1)
    x23 = (x2 + delta) + 0.5 * (x3 - (x2 + delta))
    dydx23 = -1.0 / ((x3 - delta) - (x2 + delta))
    corners = [
        corner_control_points(x0, ylow, 0.0, x01, y01, dydx01, c),
        corner_control_points(x01, y01, dydx01, x1s, y1s, slope, c),
        corner_control_points(x1s, y1s, slope, x2, 1.0, 0.0, c),
        corner_control_points(x2, 1.0, 0.0, x23, 0.5, dydx23, c),
        corner_control_points(x23, 0.5, dydx23, x3, ylow, 0.0, c),
    ]
    return SegmentedCurve.from_corners(corners, start=(x0, ylow, 0.0), end=(x3, ylow, 0.0),
                                       name=name)  # fmt: skip


def force_velocity_curve(
    *,
    concentric_slope_at_vmax: float = FORCE_VELOCITY_DEFAULTS["concentric_slope_at_vmax"],
    concentric_slope_near_vmax: float = FORCE_VELOCITY_DEFAULTS["concentric_slope_near_vmax"],
    isometric_slope: float = FORCE_VELOCITY_DEFAULTS["isometric_slope"],
    eccentric_slope_at_vmax: float = FORCE_VELOCITY_DEFAULTS["eccentric_slope_at_vmax"],
    eccentric_slope_near_vmax: float = FORCE_VELOCITY_DEFAULTS["eccentric_slope_near_vmax"],
    max_eccentric_velocity_force_multiplier: float = FORCE_VELOCITY_DEFAULTS[
        "max_eccentric_velocity_force_multiplier"
    ],
    concentric_curviness: float = FORCE_VELOCITY_DEFAULTS["concentric_curviness"],
    eccentric_curviness: float = FORCE_VELOCITY_DEFAULTS["eccentric_curviness"],
    name: str = "force_velocity",
) -> SegmentedCurve:
    """Force-velocity multiplier against normalised fibre velocity (-1: shortening at
    :math:`v_{max}`, 0 at -1, 1 at 0, :math:`F_{ecc}` at 1)."""
    fmax = max_eccentric_velocity_force_multiplier
    dc, dnc, diso = concentric_slope_at_vmax, concentric_slope_near_vmax, isometric_slope
    de, dne = eccentric_slope_at_vmax, eccentric_slope_near_vmax
    checks = {
        "max_eccentric_velocity_force_multiplier > 1": fmax > 1,
        "0 <= concentric_slope_at_vmax < 1": 0 <= dc < 1,
        "concentric_slope_at_vmax < concentric_slope_near_vmax <= 1": dc < dnc <= 1,
        "isometric_slope > 1": diso > 1,
        "0 <= eccentric_slope_at_vmax < F_ecc - 1": 0 <= de < fmax - 1,
        "eccentric_slope_at_vmax <= eccentric_slope_near_vmax < F_ecc - 1": de <= dne < fmax - 1,
        "curviness in [0, 1]": 0 <= concentric_curviness <= 1 and 0 <= eccentric_curviness <= 1,
    }
    bad = [k for k, ok in checks.items() if not ok]
    if bad:
        raise ValueError(f"{name}: properties violate {bad}")
    cc, ce = _corner_parameter(concentric_curviness), _corner_parameter(eccentric_curviness)
    x_nc, x_ne = -0.9, 0.9
    y_nc = 0.5 * dnc * (x_nc + 1.0) + 0.5 * dc * (x_nc + 1.0)
    y_ne = fmax + 0.5 * dne * (x_ne - 1.0) + 0.5 * de * (x_ne - 1.0)
    corners = [
        corner_control_points(-1.0, 0.0, dc, x_nc, y_nc, dnc, cc),
        corner_control_points(x_nc, y_nc, dnc, 0.0, 1.0, diso, cc),
        corner_control_points(0.0, 1.0, diso, x_ne, y_ne, dne, ce),
        corner_control_points(x_ne, y_ne, dne, 1.0, fmax, de, ce),
    ]
    return SegmentedCurve.from_corners(
        corners, start=(-1.0, 0.0, dc), end=(1.0, fmax, de), name=name
    )


def fiber_force_length_curve(
    *,
    strain_at_zero_force: float = FIBER_DEFAULTS["strain_at_zero_force"],
    strain_at_one_norm_force: float = FIBER_DEFAULTS["strain_at_one_norm_force"],
    stiffness_at_low_force: float | None = None,
    stiffness_at_one_norm_force: float | None = None,
    curviness: float | None = None,
    name: str = "fiber_force_length",
) -> SegmentedCurve:
    """Passive fibre force-length multiplier against normalised fibre length.

    The three optional properties are given all together or not at all; without them OpenSim's
    reference values are used: stiffness :math:`2/(\\varepsilon_1 - \\varepsilon_0)` at one
    normalised force, 0.2 at low force, curviness 0.75.
    """
    e0, e1 = strain_at_zero_force, strain_at_one_norm_force
    given = [
        v is not None for v in (stiffness_at_low_force, stiffness_at_one_norm_force, curviness)
    ]
    if any(given) and not all(given):
        raise ValueError(f"{name}: give all of {list(FIBER_OPTIONAL)} or none of them")
    if not all(given):
        stiffness_at_low_force, stiffness_at_one_norm_force, curviness = 0.2, 2.0 / (e1 - e0), 0.75
    k_low, k_iso = stiffness_at_low_force, stiffness_at_one_norm_force
    if not e1 > e0:
        raise ValueError(f"{name}: strain_at_one_norm_force {e1} must exceed {e0}")
    if not k_iso > 1.0 / (e1 - e0):
        raise ValueError(f"{name}: stiffness_at_one_norm_force must exceed {1.0 / (e1 - e0):g}")
    if not 0 < k_low < 1.0 / (e1 - e0):
        raise ValueError(f"{name}: stiffness_at_low_force must be in (0, {1.0 / (e1 - e0):g})")
    c = _corner_parameter(curviness)
    x_zero, x_iso = 1.0 + e0, 1.0 + e1
    dx = min(0.1 / k_iso, 0.1 * (x_iso - x_zero))
    x_low = x_zero + dx
    y_low = k_low * (x_low - (x_zero + 0.5 * dx))
    corners = [
        corner_control_points(x_zero, 0.0, 0.0, x_low, y_low, k_low, c),
        corner_control_points(x_low, y_low, k_low, x_iso, 1.0, k_iso, c),
    ]
    return SegmentedCurve.from_corners(
        corners, start=(x_zero, 0.0, 0.0), end=(x_iso, 1.0, k_iso), name=name
    )


def tendon_force_length_curve(
    *,
    strain_at_one_norm_force: float = TENDON_DEFAULTS["strain_at_one_norm_force"],
    stiffness_at_one_norm_force: float | None = None,
    norm_force_at_toe_end: float | None = None,
    curviness: float | None = None,
    name: str = "tendon_force_length",
) -> SegmentedCurve:
    """Tendon force multiplier against normalised tendon length (0 at slack length 1).

    The optional properties are given all together or not at all; without them OpenSim's
    reference values: stiffness :math:`1.375/\\varepsilon_0`, toe end at 2/3, curviness 0.5.
    """
    e_iso = strain_at_one_norm_force
    given = [v is not None for v in (stiffness_at_one_norm_force, norm_force_at_toe_end, curviness)]
    if any(given) and not all(given):
        raise ValueError(f"{name}: give all of {list(TENDON_OPTIONAL)} or none of them")
    if not all(given):
        stiffness_at_one_norm_force, norm_force_at_toe_end, curviness = 1.375 / e_iso, 2 / 3, 0.5
    k_iso, f_toe = stiffness_at_one_norm_force, norm_force_at_toe_end
    if not e_iso > 0:
        raise ValueError(f"{name}: strain_at_one_norm_force {e_iso} must be positive")
    if not 0 < f_toe < 1:
        raise ValueError(f"{name}: norm_force_at_toe_end {f_toe} must be in (0, 1)")
    if not k_iso > 1.0 / e_iso:
        raise ValueError(f"{name}: stiffness_at_one_norm_force must exceed {1.0 / e_iso:g}")
    c = _corner_parameter(curviness)
    x_iso = 1.0 + e_iso
    x_toe = (f_toe - 1.0) / k_iso + x_iso
    x_foot = 1.0 + (x_toe - 1.0) / 10.0
    y_mid = 0.5 * f_toe
    x_mid = (y_mid - 1.0) / k_iso + x_iso
    slope_mid = y_mid / (x_mid - x_foot)
    x_ctrl = x_foot + 0.5 * (x_mid - x_foot)
    y_ctrl = slope_mid * (x_ctrl - x_foot)
    corners = [
        corner_control_points(1.0, 0.0, 0.0, x_ctrl, y_ctrl, slope_mid, c),
        corner_control_points(x_ctrl, y_ctrl, slope_mid, x_toe, f_toe, k_iso, c),
    ]
    return SegmentedCurve.from_corners(
        corners, start=(1.0, 0.0, 0.0), end=(x_toe, f_toe, k_iso), name=name
    )


def finalised_properties(
    active: dict, force_velocity: dict, *, damped: bool, rigid_tendon: bool
) -> tuple[dict, dict]:
    """The active force-length and force-velocity properties as a
    ``Millard2012EquilibriumMuscle`` adjusts them when the model is loaded (module docstring).

    ``damped``: the muscle's ``fiber_damping`` is at least 0.001; ``rigid_tendon``: its
    ``ignore_tendon_compliance``. Properties absent from the dictionaries take their defaults.
    """
    a = ACTIVE_DEFAULTS | active
    fv = FORCE_VELOCITY_DEFAULTS | force_velocity
    if not rigid_tendon and not damped:  # the classic Hill model with an elastic tendon
        a["minimum_value"] = max(a["minimum_value"], 0.1)
        fv["concentric_slope_at_vmax"] = max(
            fv["concentric_slope_at_vmax"], 0.5 * fv["concentric_slope_near_vmax"]
        )
        fv["eccentric_slope_at_vmax"] = max(
            fv["eccentric_slope_at_vmax"], 0.5 * fv["eccentric_slope_near_vmax"]
        )
    else:
        a["minimum_value"] = 0.0
        fv["concentric_slope_at_vmax"] = 0.0
        fv["eccentric_slope_at_vmax"] = 0.0
    return a, fv
