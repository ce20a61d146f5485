"""An OpenSim trial as a hipocp problem: its stance, a cartilage and an objective.

:func:`opensim_problem` is what ``problems/opensim_trial.py`` solves:
:func:`hipocp.opensim.stance.opensim_stance` for the muscles and the stance's loads, the
generic cartilage (or a segmented one from a mesh file) unless the mode is rigid, one built-in
objective term, and heavily penalised reserve moments (whole-leg equilibrium needs them where
the model's muscles cannot balance a joint). :func:`stance_line` says which stance was taken.
:func:`tutorial_problem` is OpenSim's own gait tutorial (gait2392 subject01 walk 1) set up as
its static optimisation is, for ``problems/opensim_tutorial.py`` and the benchmarks.
"""

from __future__ import annotations

from pathlib import Path

from hipocp.objectives import builtin_term
from hipocp.problem import Problem


def opensim_problem(
    model_path,
    kinematics_path,
    external_loads_path,
    *,
    mode: str = "coupled",
    objective: str = "activation_squared",
    cartilage_path=None,
    cartilage_units: str = "mm",
    n_instants: int = 101,
    reserve_weight: float = 1e6,
    **stance_options,
):
    """The problem of one OpenSim stance, and the stance's :class:`StanceInfo`.

    Parameters
    ----------
    model_path, kinematics_path, external_loads_path : the ``.osim`` model, its coordinates
        (``.mot``/``.sto``) and the ExternalLoads ``.xml``.
    mode : ``"coupled"``, ``"rigid"`` (no cartilage) or ``"uncoupled"``.
    objective : a built-in term (:data:`hipocp.objectives.BUILTIN_TERMS`); the default is
        OpenSim's static optimisation criterion.
    cartilage_path, cartilage_units : a segmented acetabular cartilage mesh and its length
        unit; ``None`` takes the generic cartilage.
    n_instants : instants over the stance.
    reserve_weight : penalty weight of the reserve moments.
    **stance_options : passed to :func:`hipocp.opensim.stance.opensim_stance` (``grf_path``,
        ``side``, ``threshold_n``, cut-offs, ``equilibrium``, ``inertia``, ``start_s``,
        ``end_s``, ``passive_force``, ``allow_implausible``, ``fill_gaps``).
    """
    from hipocp.opensim.stance import opensim_stance

    muscles, stance, info = opensim_stance(
        model_path, kinematics_path, external_loads_path, n_instants=n_instants, **stance_options
    )
    cartilage = None
    if mode != "rigid":
        if cartilage_path is not None:
            from hipocp.contact.surfaces import cartilage_from_file

            cartilage = cartilage_from_file(cartilage_path, units=cartilage_units)
        else:
            from hipocp.generic.cartilage import generic_cartilage

            cartilage = generic_cartilage()
    problem = Problem(
        model=muscles,
        trial=stance,
        cartilage=cartilage,
        mode=mode,
        n_instants=n_instants,
        terms=(builtin_term(objective),),
        name=Path(kinematics_path).stem,
    ).with_options(reserve_weight=reserve_weight)
    return problem, info


#: Folder of OpenSim's gait tutorial under the data folder.
TUTORIAL_TRIAL = "opensim-gait2392"


def tutorial_problem(data_dir, *, n_instants: int = 81, ligaments=None, **options):
    """OpenSim's tutorial stance (gait2392 subject01 walk 1, right) as a rigid hipocp problem.

    Muscle capacity as OpenSim's static optimisation uses it, the sum of squared activations,
    the setup's unfiltered kinematics (its ``lowpass_cutoff_frequency_for_coordinates`` is -1)
    and heavily penalised reserves.

    Parameters
    ----------
    data_dir : the data folder holding :data:`TUTORIAL_TRIAL`.
    n_instants : instants over the stance.
    ligaments : a ligament file (:func:`hipocp.muscles.ligaments.write_ligament_csv`), or
        ``None`` for none, as OpenSim's static optimisation has none.
    **options : passed to :func:`hipocp.opensim.stance.opensim_stance`: ``equilibrium``
        (``"leg"``), ``inertia`` (on), ``passive_force`` (off, as OpenSim's), ...

    Returns
    -------
    The problem and the stance's :class:`~hipocp.opensim.stance.StanceInfo`.
    """
    from hipocp.opensim.stance import opensim_stance

    options = {"equilibrium": "leg", "inertia": True} | options
    d = Path(data_dir) / TUTORIAL_TRIAL
    muscles, stance, info = opensim_stance(
        d / "subject01_simbody_adjusted.osim",
        d / "subject01_walk1_Kinematics.sto",
        d / "foot_floor_loads.xml",
        grf_path=d / "subject01_walk1_grf.mot",
        n_instants=n_instants,
        kinematics_cutoff_hz=None,
        ligaments=ligaments,
        **options,
    )
    problem = Problem(
        model=muscles,
        trial=stance,
        cartilage=None,
        mode="rigid",
        n_instants=n_instants,
        terms=(builtin_term("activation_squared"),),
        name=f"subject01_walk1_{options['equilibrium']}",
    ).with_options(reserve_weight=1e6)
    return problem, info


def stance_line(info) -> str:
    """One line on the stance taken and the others found in the search window."""
    others = ", ".join(f"{a:g}-{b:g} s" for a, b in info.stances_found_s)
    lo, hi = info.search_window_s
    return (
        f"stance {info.start_s:g}-{info.end_s:g} s ({info.side} side; stances above "
        f"{info.threshold_n:g} N between {lo:g} and {hi:g} s: {others})"
    )
