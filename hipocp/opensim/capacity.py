r"""Muscle force capacity as an OpenSim model defines it, and as OpenSim's static optimisation
uses it.

OpenSim's static optimisation with ``use_muscle_physiology`` (``StaticOptimizationTarget``)
makes every muscle an ideal actuator whose force is its activation times the force
``calcInextensibleTendonActiveFiberForce(state, 1)`` returns: with a rigid tendon, the fibre
length and velocity from the path length :math:`L` and its rate :math:`\dot L` (fixed-width
pennation, :math:`h = l_o \sin\alpha_o`),

.. math::

    l_M = \sqrt{h^2 + (L - l_{TS})^2}, \quad \cos\alpha = (L - l_{TS}) / l_M, \quad
    v_M = \dot L \cos\alpha, \qquad
    F = a\, A, \quad A = F_0\, f_L(l_M / l_o)\, f_V\!\big(v_M / (v_{max} l_o)\big) \cos\alpha ,

with :math:`a` the optimisation variable in ``[min_control, max_control]`` (0.01 to 1 for
Thelen and Millard muscles) and **no passive fibre force**: the actuation override replaces
the muscle's whole force. hipocp keeps that as its default and can add the passive force
:math:`P = F_0 f_P(l_M / l_o) \cos\alpha` as a known part of the force, :math:`F = P + a A`
(``passive=True``).

Each muscle's curves are those of its own class and properties (:func:`read_muscle_curves`):

* ``Millard2012EquilibriumMuscle``: its ``ActiveForceLengthCurve``, ``ForceVelocityCurve`` and
  ``FiberForceLengthCurve`` (:mod:`hipocp.muscles.millard`), after the adjustments the muscle
  makes to them on loading;
* ``DeGrooteFregly2016Muscle``: the analytic curves of :mod:`hipocp.muscles.degroote` with its
  ``active_force_width_scale``, ``passive_fiber_strain_at_one_norm_force`` and
  ``ignore_passive_fiber_force``;
* ``Thelen2003Muscle``: the Gaussian active curve (``KshapeActive``), the exponential passive
  curve (``KshapePassive``, ``FmaxMuscleStrain``) and Thelen's force-velocity relation at full
  activation (``Af``, ``Flen``, linear beyond ``fv_linear_extrap_threshold`` of ``Flen``)
  (:func:`hipocp.muscles.curves.thelen_force_velocity`).

Properties a file leaves out take OpenSim's defaults. Other muscle classes are refused with an
error naming the muscle.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path

import numpy as np

from hipocp.muscles import degroote, millard
from hipocp.muscles.curves import THELEN2003, tendon_force, thelen_force_velocity

SUPPORTED = ("Millard2012EquilibriumMuscle", "DeGrooteFregly2016Muscle", "Thelen2003Muscle")
CAPACITY_FLOOR = 1e-3
"""Smallest maximum active force kept, in :math:`F_0` (where a curve vanishes the activation
:math:`(f - P)/A` stays defined)."""


@dataclass(frozen=True)
class MuscleCurves:
    """One muscle's capacity curves (normalised fibre length and velocity in, multiplier out),
    its tendon curve (normalised tendon length in; not used with a rigid tendon), its maximum
    contraction velocity (optimal lengths per second) and activation range."""

    name: str
    kind: str
    active_force_length: Callable
    passive_force_length: Callable
    force_velocity: Callable
    tendon_force_length: Callable
    max_contraction_velocity: float
    min_activation: float
    max_activation: float


def _numbers(el: ET.Element | None, source, what) -> dict[str, float]:
    """The numeric children of ``el`` (empty elements are absent properties)."""
    out = {}
    for child in el if el is not None else ():
        text = (child.text or "").strip()
        if not text or len(child):
            continue
        try:
            out[child.tag] = float(text)
        except ValueError:
            if text.lower() in ("true", "false"):
                out[child.tag] = float(text.lower() == "true")
            else:
                raise ValueError(
                    f"{source}: {what}: <{child.tag}> {text!r} is not a number"
                ) from None
    return out


def _millard(el: ET.Element, props: dict, source, name: str):
    what = f"Millard2012EquilibriumMuscle {name!r}"
    active = _numbers(el.find("ActiveForceLengthCurve"), source, what)
    fv = _numbers(el.find("ForceVelocityCurve"), source, what)
    fiber = _numbers(el.find("FiberForceLengthCurve"), source, what)
    tendon = _numbers(el.find("TendonForceLengthCurve"), source, what)
    damped = props.get("fiber_damping", 0.1) >= 0.001
    rigid = bool(props.get("ignore_tendon_compliance", 0.0))
    active, fv = millard.finalised_properties(active, fv, damped=damped, rigid_tendon=rigid)
    try:
        curves = (
            millard.active_force_length_curve(**active, name=f"{name} ActiveForceLengthCurve"),
            millard.fiber_force_length_curve(**fiber, name=f"{name} FiberForceLengthCurve"),
            millard.force_velocity_curve(**fv, name=f"{name} ForceVelocityCurve"),
            millard.tendon_force_length_curve(**tendon, name=f"{name} TendonForceLengthCurve"),
        )
    except TypeError as err:  # an unknown property name
        raise ValueError(f"{source}: {what}: {err}") from None
    except ValueError as err:
        raise ValueError(f"{source}: {what}: {err}") from None
    return curves, props.get("minimum_activation", 0.01)


def _thelen(props: dict):
    k_active = props.get("KshapeActive", 0.45)
    k_passive, strain = props.get("KshapePassive", 5.0), props.get("FmaxMuscleStrain", 0.6)

    def active(l_norm):
        return np.exp(-((np.asarray(l_norm, dtype=float) - 1.0) ** 2) / k_active)

    def passive(l_norm):
        x = np.maximum(np.asarray(l_norm, dtype=float) - 1.0, 0.0)
        return np.expm1(k_passive * x / strain) / np.expm1(k_passive)

    fv = partial(
        thelen_force_velocity,
        af=props.get("Af", 0.25),
        flen=props.get("Flen", 1.4),
        extrapolation_threshold=props.get("fv_linear_extrap_threshold", 0.95),
    )
    tendon_set = replace(THELEN2003, tendon_strain=props.get("FmaxTendonStrain", 0.04))

    def tendon(lt_norm):
        return tendon_force(np.asarray(lt_norm, dtype=float) - 1.0, tendon_set)

    return (active, passive, fv, tendon), props.get("minimum_activation", 0.01)


def _degroote(props: dict):
    active = partial(
        degroote.active_force_length, width_scale=props.get("active_force_width_scale", 1.0)
    )
    if props.get("ignore_passive_fiber_force", 0.0):

        def passive(l_norm):
            return np.zeros_like(np.asarray(l_norm, dtype=float))
    else:
        passive = partial(
            degroote.passive_force_length,
            strain_at_one_norm_force=props.get("passive_fiber_strain_at_one_norm_force", 0.6),
        )
    tendon = partial(
        degroote.tendon_force_length,
        strain_at_one_norm_force=props.get("tendon_strain_at_one_norm_force", 0.049),
    )
    return (active, passive, degroote.force_velocity, tendon), 0.0


def read_muscle_curves(path, names=None, *, root=None) -> dict[str, MuscleCurves]:
    """The capacity curves of the muscles of an ``.osim`` file (``names``: only these;
    ``root``: the file's XML already parsed, :func:`hipocp.opensim.parse.osim_root`).

    Raises
    ------
    ValueError
        Naming the file and the muscle for a muscle class without capacity curves here, a
        property that is not a number, or curve properties OpenSim would reject.
    """
    path = Path(path)
    wanted = None if names is None else set(names)
    out: dict[str, MuscleCurves] = {}
    if root is None:
        root = ET.parse(path).getroot()
    forceset = root.find(".//ForceSet/objects")
    for el in forceset if forceset is not None else ():
        name = el.get("name", "")
        if not el.tag.endswith("Muscle") or (wanted is not None and name not in wanted):
            continue
        props = _numbers(el, path, f"{el.tag} {name!r}")
        if el.tag == "Millard2012EquilibriumMuscle":
            curves, a_min = _millard(el, props, path, name)
        elif el.tag == "Thelen2003Muscle":
            curves, a_min = _thelen(props)
        elif el.tag == "DeGrooteFregly2016Muscle":
            curves, a_min = _degroote(props)
        else:
            raise ValueError(
                f"{path}: muscle {name!r} is a {el.tag}, whose force-length-velocity curves "
                f"hipocp does not have (supported: {', '.join(SUPPORTED)}); run with "
                "muscle_physiology=False to use its maximum isometric force"
            )
        out[name] = MuscleCurves(
            name=name,
            kind=el.tag,
            active_force_length=curves[0],
            passive_force_length=curves[1],
            force_velocity=curves[2],
            tendon_force_length=curves[3],
            max_contraction_velocity=props.get("max_contraction_velocity", 10.0),
            min_activation=props.get("min_control", a_min),
            max_activation=props.get("max_control", 1.0),
        )
    missing = sorted(wanted - set(out)) if wanted is not None else []
    if missing:
        raise ValueError(f"{path}: no muscles called {missing}")
    return out


@dataclass(frozen=True)
class Capacity:
    """Force capacity of every muscle (columns) at every instant (rows), rigid tendon.

    ``active_max_n`` is :math:`A` (floored at :data:`CAPACITY_FLOOR` :math:`F_0`),
    ``passive_n`` is :math:`P`; the normalised fibre length and velocity, the cosine of the
    pennation and the three multipliers are kept for reports.
    """

    names: tuple[str, ...]
    fibre_length_norm: np.ndarray
    fibre_velocity_norm: np.ndarray
    cos_pennation: np.ndarray
    active_fl: np.ndarray
    force_velocity: np.ndarray
    passive_fl: np.ndarray
    active_max_n: np.ndarray
    passive_n: np.ndarray
    min_activation: np.ndarray
    max_activation: np.ndarray


def rigid_tendon_capacity(
    muscles, curves: dict[str, MuscleCurves], lengths_m, rates_m_s, *, velocity: bool = True
) -> Capacity:
    """Capacity of OpenSim muscles (:class:`~hipocp.opensim.model.Muscle`) from their path
    lengths and lengthening rates, (N, M) arrays (module docstring). ``velocity=False``
    leaves force-velocity out (multiplier 1)."""
    lengths, rates = np.atleast_2d(lengths_m), np.atleast_2d(rates_m_s)
    n, m = lengths.shape
    shape = (n, m)
    out = {k: np.empty(shape) for k in ("ln", "vn", "cos", "fl", "fv", "fp")}
    f0 = np.array([mu.max_isometric_force for mu in muscles])
    for j, mu in enumerate(muscles):
        c = curves[mu.name]
        l_opt = mu.optimal_fiber_length
        width = l_opt * np.sin(mu.pennation_angle_at_optimal)
        along = np.maximum(lengths[:, j] - mu.tendon_slack_length, 1e-6 * l_opt)
        fibre = np.hypot(along, width)
        cos_a = along / fibre
        v_norm = rates[:, j] * cos_a / (c.max_contraction_velocity * l_opt)
        out["ln"][:, j], out["vn"][:, j], out["cos"][:, j] = fibre / l_opt, v_norm, cos_a
        out["fl"][:, j] = c.active_force_length(fibre / l_opt)
        out["fv"][:, j] = c.force_velocity(v_norm) if velocity else 1.0
        out["fp"][:, j] = c.passive_force_length(fibre / l_opt)
    active = f0 * np.maximum(out["fl"] * np.maximum(out["fv"], 0.0) * out["cos"], CAPACITY_FLOOR)
    return Capacity(
        names=tuple(mu.name for mu in muscles),
        fibre_length_norm=out["ln"],
        fibre_velocity_norm=out["vn"],
        cos_pennation=out["cos"],
        active_fl=out["fl"],
        force_velocity=out["fv"],
        passive_fl=out["fp"],
        active_max_n=active,
        passive_n=f0 * np.maximum(out["fp"], 0.0) * out["cos"],
        min_activation=np.array([curves[mu.name].min_activation for mu in muscles]),
        max_activation=np.array([curves[mu.name].max_activation for mu in muscles]),
    )
