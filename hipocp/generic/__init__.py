"""The embedded defaults, authored for hipocp from published anatomy and normative gait data
(sources in each module): the generic leg model (:mod:`~hipocp.generic.model`), its hip
muscles (:mod:`~hipocp.generic.muscles`), knee and ankle muscles
(:mod:`~hipocp.generic.leg_muscles`) and hip capsule ligaments
(:mod:`~hipocp.generic.ligaments`), the representative walking stance
(:mod:`~hipocp.generic.stance`), the normative data it is checked against
(:mod:`~hipocp.generic.normative`, figures in :mod:`~hipocp.generic.figures`) and the generic
lunate cartilage (:mod:`~hipocp.generic.cartilage`)."""
