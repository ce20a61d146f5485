"""The seed papers' studies, one Dask task per run (:mod:`~hipocp.studies.engine`,
:mod:`~hipocp.studies.cluster`): cartilage sensitivity (:mod:`~hipocp.studies.sensitivity`),
Monte Carlo over the contact model (:mod:`~hipocp.studies.montecarlo`, distributions in
:mod:`~hipocp.studies.distributions`), recruitment criteria (:mod:`~hipocp.studies.recruitment`),
muscle contributions to the HCF (:mod:`~hipocp.studies.contributions`), validation against a
measured HCF (:mod:`~hipocp.studies.validation`) and their figures
(:mod:`~hipocp.studies.plots`)."""
