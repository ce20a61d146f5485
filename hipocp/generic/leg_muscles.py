"""Muscles of the generic right leg that cross the knee or the ankle but not the hip.

The frames, the reference subject and the way the geometry was made are those of
:mod:`hipocp.generic.muscles`: landmarks hand-placed from textbook dimensions of a medium-sized
adult and every attachment put next to the landmark its anatomical description names (Gray's
Anatomy, 41st ed., Standring 2016, chapters on the thigh, knee, leg and ankle; attachment areas
and lines of action as described by Delp et al. 1990, IEEE Trans Biomed Eng 37:757-767 and
Arnold et al. 2010, Ann Biomed Eng 38:269-279, without any of their coordinates). No
coordinate was copied from a published data set or from the TLEM 2.0 or OpenSim files: all
numbers here are hand-placed estimates. Tibia frame: origin at the knee joint centre, ankle
joint centre at ``(0, -0.4305, 0)``. Foot frame: origin at the ankle joint centre, sole
0.068 m below it, heel 0.067 m behind it, toes 0.20 m in front (:mod:`hipocp.generic.model`).

Where a tendon turns (the quadriceps over the distal anterior femur, the gastrocnemius heads
over the posterior femoral condyles, the Achilles tendon above the calcaneus, the long
plantarflexors behind the malleoli, the dorsiflexors under the extensor retinaculum, the
peroneus longus in the cuboid groove), a via point fixed in the proximal segment holds the
path. Resulting moment arms near the neutral pose, checked in the tests against published
ranges: quadriceps 4-5 cm (knee extension), gastrocnemius 2-3 cm (knee flexion), Achilles tendon
about 5 cm and tibialis anterior about 4 cm at the ankle (Spoor et al. 1990, J Biomech
23:1247-1259; Maganaris et al. 1998, J Physiol 510:977-985; Buford et al. 1997, IEEE Trans
Rehabil Eng 5:367-379).

PCSA: young adults, Ward et al. 2009 (Clin Orthop Relat Res 467:1074-1082), rounded to 0.1 cm^2.
The knee is a hinge about the femur's Z axis (the transepicondylar axis, Churchill et al. 1998,
Clin Orthop 356:111-118) and the ankle a hinge about the shank's Z axis (the talocrural axis
projected on the sagittal plane: Inman 1976 found it inclined about 8 degrees in the frontal and
6 degrees in the transverse plane, which is not modelled); the subtalar joint is not modelled,
so the invertors and evertors act only through their plantar- or dorsiflexion moment arms.
"""

from __future__ import annotations

from hipocp.generic.muscles import _fan, _line, _p
from hipocp.model import MuscleElement

Point = tuple[float, float, float]

FEMUR_DISTAL: dict[str, Point] = {
    "trochlea": (0.044, -0.385, 0.006),
    "posterior_medial_condyle": (-0.022, -0.405, -0.025),
    "posterior_lateral_condyle": (-0.022, -0.405, 0.025),
}
"""Distal femur landmarks, femur frame (head-centre origin, knee centre at y = -0.42875)."""

LEG: dict[str, Point] = {
    "tibial_tuberosity": (0.038, -0.050, 0.005),
    "fibular_head": (-0.014, -0.045, 0.045),
    "achilles_via": (-0.045, -0.375, 0.000),
    "extensor_retinaculum": (0.030, -0.405, 0.000),
    "medial_retromalleolar": (-0.026, -0.428, -0.022),
    "lateral_retromalleolar": (-0.026, -0.432, 0.030),
}
"""Landmarks of the tibia and fibula, tibia frame (knee-centre origin)."""

FOOT: dict[str, Point] = {
    "calcaneal_tuberosity": (-0.055, -0.040, 0.005),
    "navicular_tuberosity": (0.035, -0.038, -0.030),
    "first_metatarsal_base": (0.062, -0.050, -0.025),
    "fifth_metatarsal_base": (0.075, -0.060, 0.038),
    "cuboid_groove": (0.040, -0.060, 0.030),
    "hallux_distal_phalanx": (0.195, -0.062, -0.030),
    "lesser_toes_distal_phalanges": (0.180, -0.062, 0.005),
}
"""Landmarks of the foot, foot frame (ankle-centre origin)."""


def _knee() -> tuple[MuscleElement, ...]:
    """Vasti and the short head of biceps femoris."""
    return (
        # Vastus lateralis (35.1 cm^2): intertrochanteric line, greater trochanter base and
        # lateral lip of the linea aspera, over the trochlea (quadriceps tendon, patella,
        # patellar ligament) to the tibial tuberosity.
        *_fan(
            "vastus_lateralis",
            3,
            35.1,
            _line("femur", _p(0.006, -0.060, 0.040), _p(-0.010, -0.220, 0.028)),
            _line("femur", FEMUR_DISTAL["trochlea"]),
            _line("tibia", LEG["tibial_tuberosity"]),
        ),
        # Vastus medialis (20.6 cm^2): medial lip of the linea aspera and the medial
        # supracondylar line.
        *_fan(
            "vastus_medialis",
            3,
            20.6,
            _line("femur", _p(-0.006, -0.120, 0.010), _p(-0.004, -0.330, -0.020)),
            _line("femur", FEMUR_DISTAL["trochlea"]),
            _line("tibia", LEG["tibial_tuberosity"]),
        ),
        # Vastus intermedius (16.7 cm^2): anterior and lateral surfaces of the upper two thirds
        # of the shaft.
        *_fan(
            "vastus_intermedius",
            2,
            16.7,
            _line("femur", _p(0.022, -0.100, 0.018), _p(0.026, -0.280, 0.010)),
            _line("femur", FEMUR_DISTAL["trochlea"]),
            _line("tibia", LEG["tibial_tuberosity"]),
        ),
        # Biceps femoris short head (5.1 cm^2): lateral lip of the linea aspera and lateral
        # supracondylar line, behind the lateral condyle, to the fibular head.
        *_fan(
            "biceps_femoris_short_head",
            2,
            5.1,
            _line("femur", _p(-0.014, -0.220, 0.020), _p(-0.018, -0.320, 0.028)),
            _line("femur", _p(-0.032, -0.385, 0.032)),
            _line("tibia", LEG["fibular_head"]),
        ),
    )


def _triceps_surae() -> tuple[MuscleElement, ...]:
    """Gastrocnemius (two heads) and soleus, through the Achilles tendon to the calcaneus."""
    heel = _line("foot", FOOT["calcaneal_tuberosity"])
    achilles = _line("tibia", LEG["achilles_via"])
    return (
        # Medial head (21.1 cm^2): posterior femur above the medial condyle, over the condyle.
        *_fan(
            "gastrocnemius_medial",
            2,
            21.1,
            _line("femur", FEMUR_DISTAL["posterior_medial_condyle"]),
            _line("tibia", _p(-0.032, -0.060, -0.024), _p(-0.036, -0.120, -0.020)),
            achilles,
            heel,
        ),
        # Lateral head (9.7 cm^2): lateral surface of the lateral condyle.
        *_fan(
            "gastrocnemius_lateral",
            2,
            9.7,
            _line("femur", FEMUR_DISTAL["posterior_lateral_condyle"]),
            _line("tibia", _p(-0.032, -0.060, 0.026), _p(-0.036, -0.120, 0.022)),
            achilles,
            heel,
        ),
        # Soleus (51.8 cm^2): posterior fibular head and upper fibula, soleal line and the
        # middle third of the medial tibial border.
        *_fan(
            "soleus",
            3,
            51.8,
            _line("tibia", _p(-0.022, -0.060, 0.030), _p(-0.020, -0.200, -0.015)),
            achilles,
            heel,
        ),
    )


def _ankle() -> tuple[MuscleElement, ...]:
    """Dorsiflexors, the deep posterior group and the peronei."""
    retinaculum = _line("tibia", LEG["extensor_retinaculum"])
    medial = _line("tibia", LEG["medial_retromalleolar"])
    lateral = _line("tibia", LEG["lateral_retromalleolar"])
    return (
        # Tibialis anterior (10.9 cm^2): lateral condyle and upper half of the lateral tibia,
        # under the extensor retinaculum, to the medial cuneiform and first metatarsal base.
        *_fan(
            "tibialis_anterior",
            2,
            10.9,
            _line("tibia", _p(0.022, -0.060, 0.020), _p(0.020, -0.220, 0.012)),
            _line("tibia", _p(0.032, -0.400, -0.008)),
            _line("foot", FOOT["first_metatarsal_base"]),
        ),
        # Extensor digitorum longus (5.6 cm^2): lateral tibial condyle and anterior fibula, to
        # the dorsal aponeurosis of the lesser toes.
        *_fan(
            "extensor_digitorum_longus",
            1,
            5.6,
            _line("tibia", _p(0.008, -0.150, 0.035)),
            retinaculum,
            _line("foot", FOOT["lesser_toes_distal_phalanges"]),
        ),
        # Extensor hallucis longus (2.7 cm^2): middle anterior fibula and interosseous membrane,
        # to the distal phalanx of the hallux.
        *_fan(
            "extensor_hallucis_longus",
            1,
            2.7,
            _line("tibia", _p(0.010, -0.230, 0.025)),
            retinaculum,
            _line("foot", FOOT["hallux_distal_phalanx"]),
        ),
        # Tibialis posterior (14.4 cm^2): interosseous membrane and adjoining tibia and fibula,
        # behind the medial malleolus, to the navicular tuberosity.
        *_fan(
            "tibialis_posterior",
            2,
            14.4,
            _line("tibia", _p(-0.012, -0.090, 0.012), _p(-0.012, -0.250, 0.006)),
            medial,
            _line("foot", FOOT["navicular_tuberosity"]),
        ),
        # Flexor digitorum longus (4.4 cm^2): posterior tibia below the soleal line, behind the
        # medial malleolus, under the foot to the lesser toes.
        *_fan(
            "flexor_digitorum_longus",
            1,
            4.4,
            _line("tibia", _p(-0.016, -0.200, -0.012)),
            medial,
            _line("foot", _p(0.020, -0.055, -0.028)),
            _line("foot", FOOT["lesser_toes_distal_phalanges"]),
        ),
        # Flexor hallucis longus (6.9 cm^2): lower two thirds of the posterior fibula, behind
        # the medial malleolus and under the sustentaculum tali, to the hallux.
        *_fan(
            "flexor_hallucis_longus",
            1,
            6.9,
            _line("tibia", _p(-0.020, -0.250, 0.025)),
            _line("tibia", _p(-0.028, -0.428, -0.012)),
            _line("foot", _p(0.005, -0.055, -0.025)),
            _line("foot", FOOT["hallux_distal_phalanx"]),
        ),
        # Peroneus longus (10.4 cm^2): fibular head and upper lateral fibula, behind the lateral
        # malleolus, through the cuboid groove under the foot to the first metatarsal base.
        *_fan(
            "peroneus_longus",
            1,
            10.4,
            _line("tibia", _p(-0.008, -0.110, 0.048)),
            lateral,
            _line("foot", FOOT["cuboid_groove"]),
            _line("foot", FOOT["first_metatarsal_base"]),
        ),
        # Peroneus brevis (4.9 cm^2): lower lateral fibula, behind the lateral malleolus, to
        # the tuberosity of the fifth metatarsal.
        *_fan(
            "peroneus_brevis",
            1,
            4.9,
            _line("tibia", _p(-0.006, -0.290, 0.040)),
            lateral,
            _line("foot", FOOT["fifth_metatarsal_base"]),
        ),
    )


def generic_leg_muscles() -> tuple[MuscleElement, ...]:
    """Elements of the generic right leg that cross the knee or ankle but not the hip.

    Returns
    -------
    tuple of MuscleElement
        15 muscles in 27 elements (1.75 m reference subject).
    """
    return _knee() + _triceps_surae() + _ankle()
