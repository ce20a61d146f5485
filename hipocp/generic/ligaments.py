"""Hip capsule ligaments of the generic right hip, authored from descriptive anatomy.

Frames and reference subject as in :mod:`hipocp.generic.muscles` (pelvis: hip-centre origin;
femur: head-centre origin; 1.75 m adult). Attachments were hand-placed next to the landmarks
that the anatomical descriptions name (Gray's Anatomy, 41st ed., Standring 2016, the hip joint;
Fuss & Bacher 1991, Am J Anat 192:1-13; Wagner et al. 2012, Clin Anat 25:861-870, on the
acetabular and femoral footprints of the capsular ligaments; Bardakos & Villar 2009, JBJS-Br
91:8-15, on the ligamentum teres): the acetabular rim is about 27 mm from the hip centre, the
capsule inserts along the intertrochanteric line in front and about the middle of the neck
behind. No coordinate was copied from the TLEM 2.0 or OpenSim files; all are estimates.

* iliofemoral ligament (Y ligament) from the anterior inferior iliac spine and the rim below it:
  its superior (lateral) band to the upper intertrochanteric line near the greater trochanter,
  its inferior (medial) band to the lower intertrochanteric line above the lesser trochanter;
* pubofemoral ligament from the iliopubic eminence, the superior pubic ramus and the obturator
  crest to the inferior neck, blending with the inferior iliofemoral band;
* ischiofemoral ligament from the ischium behind and below the acetabulum, spiralling over the
  posterior neck to its superolateral part in front of the trochanteric fossa;
* ligamentum teres from the acetabular notch and transverse ligament to the fovea of the head.

Springs per ligament and their stiffness: :data:`hipocp.muscles.ligaments.ZOU_SPRINGS`.
Slack lengths: by default slack up to the edge of the normal gait range of hip motion, or zero
strain at the neutral pose (:func:`hipocp.muscles.ligaments.slack_at_pose`), a stated assumption
whose effect on the HCF is reported by ``problems/walking_default.py``.
"""

from __future__ import annotations

import numpy as np

from hipocp.muscles.ligaments import ZOU_SPRINGS, LigamentSet, slack_at_pose, spread

# (pelvis attachment line, femur attachment line), metres, each from start to end
ATTACHMENTS = {
    "iliofemoral_superior": (
        ((0.030, 0.030, 0.016), (0.025, 0.026, 0.022)),
        ((0.020, -0.022, 0.052), (0.024, -0.032, 0.046)),
    ),
    "iliofemoral_inferior": (
        ((0.031, 0.028, 0.010), (0.030, 0.020, 0.004)),
        ((0.022, -0.045, 0.036), (0.018, -0.058, 0.026)),
    ),
    "pubofemoral": (
        ((0.026, 0.000, -0.020), (0.016, -0.022, -0.024)),
        ((0.012, -0.052, 0.022), (0.004, -0.056, 0.020)),
    ),
    "ischiofemoral": (
        ((-0.024, -0.020, -0.016), (-0.028, 0.002, -0.012)),
        ((-0.012, -0.020, 0.040), (-0.014, -0.008, 0.042)),
    ),
    "ligamentum_teres": (
        ((0.004, -0.022, -0.010), (-0.006, -0.022, -0.010)),
        ((-0.004, -0.012, -0.019), (-0.006, -0.010, -0.020)),
    ),
}


def generic_ligaments(*, slack: str = "gait_range") -> LigamentSet:
    """The generic hip capsule ligaments (1.75 m reference subject), slack lengths after
    ``slack`` (:data:`hipocp.muscles.ligaments.SLACK_ASSUMPTIONS`)."""
    bundles = {
        name: (spread(*pelvis, ZOU_SPRINGS[name][0]), spread(*femur, ZOU_SPRINGS[name][0]))
        for name, (pelvis, femur) in ATTACHMENTS.items()
    }
    return slack_at_pose(bundles, np.eye(3), pose="the generic model", slack=slack)
