"""hipocp: coupled hip muscle forces, contact force and cartilage pressures during gait.

The names a user starts from are available here; each is imported on first use, so
``import hipocp`` stays cheap::

    import hipocp

    results = hipocp.solve(hipocp.default_problem(n_instants=14))

The package follows the data flow trial -> geometry -> NLP -> results:

* core (this folder): data types (:mod:`~hipocp.model`, :mod:`~hipocp.trial`,
  :mod:`~hipocp.problem`), the per-instant NLP (:mod:`~hipocp.nlp`), the warm-started solve loop
  (:mod:`~hipocp.solve`), objective terms (:mod:`~hipocp.objectives`), equilibrium residuals
  recomputed outside the NLP (:mod:`~hipocp.equilibrium`), labelled results
  (:mod:`~hipocp.results`), tables and meshes (:mod:`~hipocp.io`), figures (:mod:`~hipocp.plots`),
  small maths helpers (:mod:`~hipocp.vocab`) and muscle wrapping (:mod:`~hipocp.wrapping`);
  a run's output folder and terminal summary (:mod:`~hipocp.report`) and the problem scripts'
  shared options and exit codes (:mod:`~hipocp.cli`);
* :mod:`hipocp.generic`: the embedded generic model, representative stance and cartilage;
* :mod:`hipocp.opensim`: OpenSim models and files, read without the ``opensim`` package;
* :mod:`hipocp.tlem`: the TLEM 2.0 muscle model;
* :mod:`hipocp.contact`: the elastic-foundation cartilage contact and cartilage surfaces;
* :mod:`hipocp.muscles`: Hill-type muscles and EMG;
* :mod:`hipocp.studies`: studies on Dask (sensitivity, Monte Carlo, recruitment, muscle
  contributions, validation against measured HCF);
* :mod:`hipocp.export`: loads for finite-element models.
"""

from importlib import import_module

_EXPORTS = {
    "solve": "hipocp.solve",
    "Problem": "hipocp.problem",
    "default_problem": "hipocp.problem",
    "SolverOptions": "hipocp.nlp",
    "Model": "hipocp.model",
    "MuscleSet": "hipocp.model",
    "Trial": "hipocp.trial",
    "StanceLoads": "hipocp.trial",
    "read_trial_csv": "hipocp.trial",
    "Cartilage": "hipocp.contact.foundation",
    "SurfaceMesh": "hipocp.contact.foundation",
    "Term": "hipocp.objectives",
    "builtin_term": "hipocp.objectives",
    "Results": "hipocp.results",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name not in _EXPORTS:
        raise AttributeError(f"module 'hipocp' has no attribute {name!r}")
    value = getattr(import_module(_EXPORTS[name]), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))
