"""OpenSim models and files, read without the ``opensim`` package (it breaks CasADi when both
are imported in one process).

* :mod:`~hipocp.opensim.files`: ``.mot``/``.sto`` tables, ExternalLoads ``.xml``, ``.sto``
  writers;
* :mod:`~hipocp.opensim.parse`, :mod:`~hipocp.opensim.elements`,
  :mod:`~hipocp.opensim.functions`, :mod:`~hipocp.opensim.model`: the ``.osim`` reader, its
  elements, OpenSim's functions and the frozen model data;
* :mod:`~hipocp.opensim.kinematics`: forward kinematics, muscle paths, lengths, moment arms at
  one pose;
* :mod:`~hipocp.opensim.geometry`, :mod:`~hipocp.opensim.paths`,
  :mod:`~hipocp.opensim.wraps`: coordinates as OpenSim resolves them (defaults, couplers),
  wrapped paths, lengths and moment arms over many frames at once;
  :mod:`~hipocp.opensim.tables`: those in OpenSim's geometry table format;
* :mod:`~hipocp.opensim.stance`: an OpenSim trial turned into the loads of one stance;
* :mod:`~hipocp.opensim.plates`: which force plate carries which foot, and an ExternalLoads
  file for a plate.
* :mod:`~hipocp.opensim.problem`: an OpenSim trial as a hipocp problem (stance, cartilage,
  objective), and OpenSim's gait tutorial set up as its static optimisation.
"""
