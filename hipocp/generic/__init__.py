"""The embedded defaults, authored for hipocp from published anatomy and normative gait data
(sources in each module): the generic leg model (:mod:`~hipocp.generic.model`) and its hip
muscles (:mod:`~hipocp.generic.muscles`), the representative walking stance
(:mod:`~hipocp.generic.stance`) and the generic lunate cartilage
(:mod:`~hipocp.generic.cartilage`)."""
