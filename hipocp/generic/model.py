"""The embedded generic right lower limb: segment lengths and masses, foot points, muscles.

Reference subject: an adult of 1.75 m and 75 kg (scale it to a subject with ``Model.scaled``).

Segment lengths and mass properties follow the anthropometric table of Winter, *Biomechanics
and Motor Control of Human Movement*, 4th ed. (2009), Table 4.1 (after Dempster 1955): thigh
0.245 H (greater trochanter to femoral condyles, here taken hip centre to knee centre), leg
0.246 H (knee to ankle), foot length 0.152 H, ankle height 0.039 H; segment masses 0.100 M
(thigh), 0.0465 M (leg), 0.0145 M (foot) with centres of mass 0.433, 0.433 of the length from the
proximal joint and at 0.50 of the foot from heel to toe. Radii of gyration about the centre of
mass: 0.323 (thigh) and 0.302 (leg) of the segment length about the transverse axes (Winter
2009, Table 4.1); about the long axis 0.149 (thigh) and 0.103 (leg) of the length, and for the
foot 0.257 (sagittal), 0.245 (vertical) and 0.124 (long axis) of its length (de Leva 1996,
J Biomech 29:1223-1230, Table 4). Muscles: :mod:`hipocp.generic.muscles` (hip-crossing) and
:mod:`hipocp.generic.leg_muscles` (knee and ankle); by default the model imposes the moment
equilibrium about the knee and ankle axes too (whole leg; :meth:`Model.hip_only` for the hip
alone).
"""

from __future__ import annotations

from hipocp.model import LEG_COORDINATES, Model, Segment

REFERENCE_HEIGHT_M = 1.75
REFERENCE_MASS_KG = 75.0


def generic_model(
    *,
    height_m: float | None = None,
    body_mass_kg: float | None = None,
    whole_leg: bool = True,
    ligaments: bool = True,
    ligament_slack: str = "gait_range",
) -> Model:
    """The generic model, optionally scaled linearly to a subject's height and mass.

    ``whole_leg=False`` gives the hip-only model (no knee or ankle equilibrium or muscles);
    ``ligaments=False`` leaves out the hip capsule ligaments (:mod:`hipocp.generic.ligaments`);
    ``ligament_slack`` names their slack-length assumption
    (:data:`hipocp.muscles.ligaments.SLACK_ASSUMPTIONS`).
    """
    from hipocp.generic.leg_muscles import generic_leg_muscles
    from hipocp.generic.ligaments import generic_ligaments
    from hipocp.generic.muscles import generic_muscles

    h, m = REFERENCE_HEIGHT_M, REFERENCE_MASS_KG
    femur, tibia = 0.245 * h, 0.246 * h
    foot_length, ankle_height = 0.152 * h, 0.039 * h
    # heel behind the ankle by about a quarter of the foot length (Winter 2009, Fig. 4.1)
    heel_x = -0.25 * foot_length
    toe_x = heel_x + foot_length
    model = Model(
        name="generic",
        body_mass_kg=m,
        height_m=h,
        femur_length_m=femur,
        tibia_length_m=tibia,
        segments={
            "femur": Segment(
                0.100 * m,
                (0.0, -0.433 * femur, 0.0),
                (0.323 * femur, 0.149 * femur, 0.323 * femur),
            ),
            "tibia": Segment(
                0.0465 * m,
                (0.0, -0.433 * tibia, 0.0),
                (0.302 * tibia, 0.103 * tibia, 0.302 * tibia),
            ),
            "foot": Segment(
                0.0145 * m,
                (heel_x + 0.5 * foot_length, -0.5 * ankle_height, 0.0),
                (0.124 * foot_length, 0.245 * foot_length, 0.257 * foot_length),
            ),
        },
        muscles=generic_muscles(),
        leg_muscles=generic_leg_muscles(),
        extra_coordinates=LEG_COORDINATES,
        ligaments=generic_ligaments(slack=ligament_slack) if ligaments else None,
        foot_points_m={
            "heel": (heel_x, -ankle_height, 0.0),
            "toe": (toe_x, -ankle_height, 0.0),
            "first_metatarsal_head": (toe_x - 0.25 * foot_length, -ankle_height, -0.03),
            "fifth_metatarsal_head": (toe_x - 0.33 * foot_length, -ankle_height, 0.03),
        },
    )
    if not whole_leg:
        model = model.hip_only()
    if height_m is None and body_mass_kg is None:
        return model
    return model.scaled(height_m=height_m or h, body_mass_kg=body_mass_kg or m)
