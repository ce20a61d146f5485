"""Loads for finite-element models: hip load curves (:mod:`~hipocp.export.loads`) and muscle
forces as boundary conditions on a bone surface (:mod:`~hipocp.export.muscles`), both from a
results folder (:mod:`~hipocp.export.folder`)."""
