"""The TLEM 2.0 musculoskeletal dataset (Carbone et al. 2015) as a hipocp model
(:mod:`~hipocp.tlem.model`)."""
