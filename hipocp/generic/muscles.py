"""Hip-crossing muscles of a generic adult right hip, authored from descriptive anatomy.

Reference subject: the 1.75 m, 75 kg adult of :mod:`hipocp.generic.model`; scale with
``Model.scaled``. Thirty-three anatomical muscle parts (the subdivision used by hip models such
as TLEM 2.0) are represented by 97 straight line elements, each muscle part as a fan of lines
between its origin area and its insertion area.

Frames (metres)
---------------
Pelvis: origin at the right hip joint centre (HJC), X anterior, Y superior, Z to the right
(lateral; medial is -Z), pelvis in the anatomical position (both anterior superior iliac spines
and the pubic tubercles in one frontal plane). Femur: origin at the femoral-head centre, parallel
to the pelvis at the neutral pose, knee joint centre at ``(0, -0.42875, 0)``. Tibia: origin at
the knee joint centre, ankle at ``(0, -0.4305, 0)``. The lumbar spine and sacrum are taken as
fixed to the pelvis.

How the geometry was made
-------------------------
The bony landmarks in :data:`PELVIS`, :data:`FEMUR` and :data:`TIBIA` were placed by hand for a
medium-sized adult male from textbook dimensions, and every attachment was then put next to the
landmark its anatomical description names:

* Landmarks of the pelvis relative to the HJC: inter-ASIS width about 0.24 m with the HJC about
  22 % of that width posterior, 30 % inferior and 14 % medial of the ASIS (the regression of
  Bell, Pedersen & Brand 1990, J Biomech 23:617-621), HJC 0.085 m from the midline; iliac crest
  0.11-0.12 m above the HJC, iliac tubercle about 0.055 m lateral of it; ASIS-PSIS distance about
  0.16 m; ischial tuberosity 5-8 cm inferior and about 5 cm posterior of the HJC; pubic
  tubercle 4-5 cm anterior, just inferior and 6 cm medial. Femur: greater trochanter tip 0.065 m
  lateral and 0.01 m inferior of the head centre, lesser trochanter 6 cm below it on the
  posteromedial shaft, linea aspera along the posterior shaft, adductor tubercle on the medial
  condyle 5 cm above the knee centre, condyles about 0.09 m wide. Tibia: tuberosity, pes
  anserinus, Gerdy's tubercle and fibular head from the same texts. Sources: Gray's Anatomy,
  41st ed. (Standring 2016), chapters on the pelvic girdle, gluteal region and thigh; Seireg &
  Arvikar 1975 (J Biomech 8:89-102) and Dostal & Andrews 1981 (J Biomech 14:803-812), who
  describe hip muscle attachments by landmark in a pelvis-centred frame; Brand et al. 1982
  (J Biomech Eng 104:304-310); and the attachment descriptions (origin and insertion areas, muscle
  subdivision) of Klein Horsman et al. 2007 (Clin Biomech 22:239-247). No coordinate was copied
  from a published data set; all numbers here are hand-placed estimates.
* Via points where the muscle does not run straight from origin to insertion: psoas and iliacus
  over the pelvic brim / iliopubic eminence (4 cm anteromedial of the HJC) and then anterior to
  the femoral neck before turning back to the lesser trochanter; gluteus maximus over the
  posterior ilium and ischium and around the posterior greater trochanter; rectus femoris over
  the distal anterior femur to the tibial tuberosity; hamstrings behind the distal femur;
  sartorius and gracilis behind the medial femoral condyle; tensor fasciae latae over the
  anterolateral greater trochanter and the lateral femoral condyle to Gerdy's tubercle;
  piriformis through the greater sciatic notch; obturator internus around the lesser sciatic
  notch; obturator externus below and behind the femoral neck.

PCSA
----
Physiological cross-sectional areas of young adults from Ward et al. 2009 ("Are current
measurements of lower extremity muscle architecture accurate?", Clin Orthop Relat Res
467:1074-1082: psoas, iliacus, gluteus medius, sartorius, rectus femoris, gracilis, the
adductors, the hamstrings), completed for the muscles Ward et al. did not measure (gluteus
maximus and minimus, tensor fasciae latae, pectineus, the short external rotators) with values
rounded from Friederich & Brand 1990 (J Biomech 23:91-95) and Klein Horsman et al. 2007. The
split of a muscle's PCSA between its parts is an estimate in proportion to the part's share of
the muscle's attachment; an element carries its part's PCSA divided by its number of elements.
"""

from __future__ import annotations

import numpy as np

from hipocp.model import MuscleElement, PathPoint

CM2 = 1.0e-4
"""One square centimetre in m^2."""

Point = tuple[float, float, float]

# --------------------------------------------------------------------------------------------
# Bony landmarks (metres, own segment frame). Hand-placed, see the module docstring.
# --------------------------------------------------------------------------------------------

PELVIS: dict[str, Point] = {
    "asis": (0.050, 0.080, 0.035),
    "aiis": (0.037, 0.040, 0.018),
    "iliac_tubercle": (0.005, 0.115, 0.055),
    "iliac_crest_top": (-0.030, 0.122, 0.040),
    "psis": (-0.110, 0.100, -0.045),
    "piis": (-0.095, 0.065, -0.040),
    "sacral_promontory": (-0.025, 0.105, -0.085),
    "coccyx_tip": (-0.090, -0.020, -0.085),
    "greater_sciatic_notch": (-0.062, 0.030, -0.018),
    "ischial_spine": (-0.052, -0.020, -0.032),
    "lesser_sciatic_notch": (-0.058, -0.033, -0.025),
    "ischial_tuberosity": (-0.052, -0.060, -0.022),
    "iliopubic_eminence": (0.030, 0.012, -0.028),
    "pubic_tubercle": (0.045, -0.015, -0.060),
    "pubic_symphysis_top": (0.040, -0.020, -0.085),
    "obturator_foramen_centre": (0.008, -0.055, -0.032),
}
"""Landmarks of the right hemipelvis, sacrum and lumbar spine, pelvis frame (HJC origin)."""

FEMUR: dict[str, Point] = {
    "head_centre": (0.0, 0.0, 0.0),
    "greater_trochanter_tip": (-0.008, -0.010, 0.065),
    "trochanteric_fossa": (-0.015, -0.010, 0.048),
    "lesser_trochanter": (-0.010, -0.060, 0.020),
    "quadrate_tubercle": (-0.028, -0.048, 0.040),
    "gluteal_tuberosity": (-0.018, -0.100, 0.045),
    "linea_aspera_mid": (-0.011, -0.200, 0.020),
    "adductor_tubercle": (-0.010, -0.375, -0.040),
    "medial_epicondyle": (-0.005, -0.410, -0.045),
    "lateral_epicondyle": (-0.005, -0.410, 0.045),
    "knee_centre": (0.0, -0.42875, 0.0),
}
"""Landmarks of the right femur, femur frame (femoral-head centre origin)."""

TIBIA: dict[str, Point] = {
    "tibial_tuberosity": (0.038, -0.050, 0.005),
    "pes_anserinus": (0.014, -0.068, -0.022),
    "gerdys_tubercle": (0.025, -0.025, 0.038),
    "fibular_head": (-0.014, -0.045, 0.045),
    "medial_condyle_posterior": (-0.020, -0.030, -0.028),
}
"""Landmarks of the right tibia and fibula, tibia frame (knee joint centre origin)."""


# --------------------------------------------------------------------------------------------
# Helper: a fan of line elements
# --------------------------------------------------------------------------------------------


def _line(segment: str, start: Point, end: Point | None = None) -> tuple[str, Point, Point]:
    """An attachment (or via) line on ``segment``; a single point when ``end`` is omitted."""
    return segment, start, start if end is None else end


def _fan(
    muscle: str, n: int, pcsa_cm2: float, *lines: tuple[str, Point, Point]
) -> tuple[MuscleElement, ...]:
    """``n`` elements of one muscle part, interpolated along its attachment lines.

    Parameters
    ----------
    muscle : anatomical muscle part; elements are named ``f"{muscle}_{k}"``, k = 1..n.
    n : number of line elements.
    pcsa_cm2 : PCSA of the whole part in cm^2, shared equally by its elements.
    *lines : from origin to insertion, ``(segment, start, end)`` as made by :func:`_line`.
        Element k takes the point at the centre of the k-th of n equal pieces of every line,
        so that the elements stand for equal strips of the muscle.

    Returns
    -------
    tuple of MuscleElement
    """
    elements = []
    for k in range(n):
        t = (k + 0.5) / n
        path = tuple(
            PathPoint(seg, tuple(float(c) for c in (1 - t) * np.array(a) + t * np.array(b)))
            for seg, a, b in lines
        )
        elements.append(MuscleElement(f"{muscle}_{k + 1}", muscle, path, pcsa_cm2 * CM2 / n))
    return tuple(elements)


def _p(*xyz: float) -> Point:
    return tuple(float(c) for c in xyz)  # type: ignore[return-value]


# --------------------------------------------------------------------------------------------
# The muscles
# --------------------------------------------------------------------------------------------


def _gluteal() -> tuple[MuscleElement, ...]:
    """Gluteus maximus, medius and minimus."""
    return (
        # Gluteus maximus (Friederich & Brand 1990 / Klein Horsman 2007: about 36 cm^2 in all).
        # Superior part: posterior iliac crest behind the posterior gluteal line to the PSIS,
        # over the posterior ilium, behind the greater trochanter into the iliotibial tract.
        *_fan(
            "gluteus_maximus_superior",
            5,
            14.0,
            _line("pelvis", _p(-0.080, 0.118, 0.012), PELVIS["psis"]),
            _line("pelvis", _p(-0.080, 0.060, 0.032), _p(-0.098, 0.050, 0.010)),
            _line("femur", _p(-0.030, -0.020, 0.078), _p(-0.042, -0.030, 0.072)),
            _line("femur", _p(-0.002, -0.090, 0.072), _p(-0.008, -0.110, 0.068)),
        ),
        # Middle part: PSIS and dorsal sacrum, over the posterior ischium and the posterior
        # greater trochanter, to the upper gluteal tuberosity and the tract.
        *_fan(
            "gluteus_maximus_middle",
            5,
            12.0,
            _line("pelvis", _p(-0.114, 0.085, -0.052), _p(-0.116, 0.045, -0.068)),
            _line("pelvis", _p(-0.092, 0.025, 0.008), _p(-0.092, 0.000, 0.000)),
            _line("femur", _p(-0.040, -0.040, 0.068), _p(-0.042, -0.055, 0.062)),
            _line("femur", _p(-0.015, -0.085, 0.052), _p(-0.018, -0.100, 0.047)),
        ),
        # Inferior part: lower sacrum, coccyx and sacrotuberous ligament, over the ischial
        # tuberosity, to the lower gluteal tuberosity.
        *_fan(
            "gluteus_maximus_inferior",
            5,
            10.0,
            _line("pelvis", _p(-0.112, 0.025, -0.075), PELVIS["coccyx_tip"]),
            _line("pelvis", _p(-0.078, -0.030, -0.008), _p(-0.074, -0.055, -0.010)),
            _line("femur", _p(-0.020, -0.105, 0.044), _p(-0.016, -0.130, 0.040)),
        ),
        # Gluteus medius (Ward et al. 2009: 33.8 cm^2), outer ilium between the anterior and
        # posterior gluteal lines below the crest, to the lateral and superoposterior facets
        # of the greater trochanter.
        *_fan(
            "gluteus_medius_anterior",
            4,
            11.3,
            _line("pelvis", _p(0.040, 0.088, 0.042), _p(0.015, 0.108, 0.050)),
            _line("femur", _p(0.003, -0.020, 0.070), _p(-0.003, -0.016, 0.071)),
        ),
        *_fan(
            "gluteus_medius_middle",
            4,
            11.3,
            _line("pelvis", _p(0.000, 0.115, 0.050), _p(-0.035, 0.115, 0.036)),
            _line("femur", _p(-0.006, -0.015, 0.071), _p(-0.011, -0.011, 0.070)),
        ),
        *_fan(
            "gluteus_medius_posterior",
            4,
            11.2,
            _line("pelvis", _p(-0.050, 0.105, 0.022), _p(-0.068, 0.072, 0.008)),
            _line("femur", _p(-0.016, -0.006, 0.066), _p(-0.020, -0.002, 0.062)),
        ),
        # Gluteus minimus (about 12 cm^2), outer ilium between the anterior and inferior
        # gluteal lines, to the anterior facet of the greater trochanter.
        *_fan(
            "gluteus_minimus_anterior",
            3,
            4.0,
            _line("pelvis", _p(0.036, 0.056, 0.032), _p(0.020, 0.072, 0.038)),
            _line("femur", _p(0.012, -0.012, 0.060), _p(0.008, -0.010, 0.062)),
        ),
        *_fan(
            "gluteus_minimus_middle",
            3,
            4.0,
            _line("pelvis", _p(0.002, 0.078, 0.040), _p(-0.020, 0.078, 0.034)),
            _line("femur", _p(0.004, -0.008, 0.062), _p(0.000, -0.006, 0.062)),
        ),
        *_fan(
            "gluteus_minimus_posterior",
            3,
            4.0,
            _line("pelvis", _p(-0.036, 0.064, 0.026), _p(-0.048, 0.045, 0.020)),
            _line("femur", _p(-0.004, -0.004, 0.060), _p(-0.008, -0.002, 0.058)),
        ),
    )


def _adductors() -> tuple[MuscleElement, ...]:
    """Adductor longus, brevis and magnus, gracilis and pectineus."""
    return (
        # Adductor longus (Ward et al. 2009: 6.5 cm^2): anterior pubic body below the pubic
        # tubercle to the middle third of the linea aspera.
        *_fan(
            "adductor_longus",
            4,
            6.5,
            _line("pelvis", _p(0.042, -0.030, -0.060), _p(0.038, -0.040, -0.070)),
            _line("femur", _p(-0.008, -0.160, 0.025), _p(-0.011, -0.250, 0.016)),
        ),
        # Adductor brevis (Ward et al. 2009: 5.0 cm^2): body and inferior ramus of the pubis,
        # below the longus, to the pectineal line and the upper linea aspera.
        *_fan(
            "adductor_brevis_proximal",
            2,
            1.7,
            _line("pelvis", _p(0.028, -0.045, -0.060), _p(0.024, -0.050, -0.068)),
            _line("femur", _p(-0.008, -0.082, 0.030), _p(-0.009, -0.098, 0.030)),
        ),
        *_fan(
            "adductor_brevis_mid",
            2,
            1.7,
            _line("pelvis", _p(0.020, -0.055, -0.060), _p(0.016, -0.060, -0.068)),
            _line("femur", _p(-0.010, -0.104, 0.030), _p(-0.010, -0.120, 0.028)),
        ),
        *_fan(
            "adductor_brevis_distal",
            2,
            1.6,
            _line("pelvis", _p(0.012, -0.064, -0.058), _p(0.008, -0.070, -0.064)),
            _line("femur", _p(-0.010, -0.126, 0.028), _p(-0.011, -0.142, 0.026)),
        ),
        # Adductor magnus (Ward et al. 2009: 20.5 cm^2). Proximal part ("adductor minimus"):
        # inferior pubic ramus to the medial lip of the gluteal tuberosity.
        *_fan(
            "adductor_magnus_proximal",
            4,
            5.5,
            _line("pelvis", _p(0.005, -0.072, -0.056), _p(-0.006, -0.078, -0.050)),
            _line("femur", _p(-0.015, -0.072, 0.036), _p(-0.014, -0.115, 0.031)),
        ),
        # Mid part: ischial ramus to the linea aspera.
        *_fan(
            "adductor_magnus_mid",
            4,
            7.0,
            _line("pelvis", _p(-0.014, -0.082, -0.046), _p(-0.030, -0.082, -0.038)),
            _line("femur", _p(-0.013, -0.140, 0.027), _p(-0.012, -0.280, 0.013)),
        ),
        # Distal (ischiocondylar) part: inferolateral ischial tuberosity to the medial
        # supracondylar line and the adductor tubercle.
        *_fan(
            "adductor_magnus_distal",
            4,
            8.0,
            _line("pelvis", _p(-0.040, -0.082, -0.030), _p(-0.050, -0.074, -0.024)),
            _line("femur", _p(-0.014, -0.300, -0.006), FEMUR["adductor_tubercle"]),
        ),
        # Gracilis (Ward et al. 2009: 2.2 cm^2): lower pubic body and inferior ramus, behind
        # the medial femoral condyle, to the pes anserinus.
        *_fan(
            "gracilis",
            2,
            2.2,
            _line("pelvis", _p(0.030, -0.055, -0.078), _p(0.010, -0.085, -0.070)),
            _line("femur", _p(-0.022, -0.395, -0.050), _p(-0.024, -0.398, -0.048)),
            _line("tibia", _p(0.013, -0.072, -0.024), _p(0.012, -0.076, -0.022)),
        ),
        # Pectineus (about 4 cm^2): pecten pubis to the pectineal line below the lesser
        # trochanter.
        *_fan(
            "pectineus",
            3,
            4.0,
            _line("pelvis", _p(0.030, 0.005, -0.035), _p(0.042, -0.008, -0.058)),
            _line("femur", _p(-0.006, -0.065, 0.024), _p(-0.008, -0.090, 0.028)),
        ),
    )


def _flexors() -> tuple[MuscleElement, ...]:
    """Iliopsoas, sartorius, tensor fasciae latae and rectus femoris."""
    return (
        # Iliacus (Ward et al. 2009: 9.9 cm^2): iliac fossa, over the pelvic brim lateral of
        # the iliopubic eminence, anterior to the femoral neck, to the lesser trochanter and
        # the shaft just below it.
        *_fan(
            "iliacus_lateral",
            3,
            5.0,
            _line("pelvis", _p(0.032, 0.082, 0.025), _p(-0.015, 0.112, 0.022)),
            _line("pelvis", _p(0.036, 0.010, -0.004), _p(0.036, 0.010, -0.010)),
            _line("femur", _p(0.022, -0.036, 0.010), _p(0.020, -0.036, 0.008)),
            _line("femur", _p(-0.006, -0.064, 0.022), _p(-0.006, -0.072, 0.024)),
        ),
        *_fan(
            "iliacus_medial",
            3,
            4.9,
            _line("pelvis", _p(-0.035, 0.105, 0.000), _p(-0.040, 0.070, -0.030)),
            _line("pelvis", _p(0.035, 0.010, -0.014), _p(0.035, 0.010, -0.018)),
            _line("femur", _p(0.020, -0.036, 0.006), _p(0.018, -0.036, 0.004)),
            _line("femur", _p(-0.008, -0.060, 0.020), _p(-0.008, -0.066, 0.021)),
        ),
        # Psoas major (Ward et al. 2009: 7.7 cm^2): bodies and transverse processes of T12-L4
        # (L1 about 0.27 m above the HJC, lordotic curve behind the promontory), over the
        # pelvic brim at the iliopubic eminence, then with the iliacus to the lesser
        # trochanter.
        *_fan(
            "psoas_major",
            5,
            7.7,
            _line("pelvis", _p(-0.048, 0.275, -0.062), _p(-0.012, 0.150, -0.050)),
            _line("pelvis", _p(0.034, 0.010, -0.026), _p(0.034, 0.010, -0.020)),
            _line("femur", _p(0.018, -0.036, 0.000), _p(0.018, -0.036, 0.004)),
            _line("femur", FEMUR["lesser_trochanter"]),
        ),
        # Sartorius (Ward et al. 2009: 1.9 cm^2): ASIS, obliquely over the anterior thigh,
        # behind the medial femoral condyle, to the pes anserinus.
        *_fan(
            "sartorius",
            2,
            1.9,
            _line("pelvis", PELVIS["asis"], _p(0.046, 0.073, 0.033)),
            _line("femur", _p(0.048, -0.120, 0.000), _p(0.046, -0.122, -0.004)),
            _line("femur", _p(-0.018, -0.390, -0.052), _p(-0.020, -0.392, -0.050)),
            _line("tibia", _p(0.015, -0.064, -0.024), _p(0.014, -0.068, -0.022)),
        ),
        # Tensor fasciae latae (about 3 cm^2): outer lip of the iliac crest just behind the
        # ASIS, over the anterolateral greater trochanter and the lateral femoral condyle,
        # through the iliotibial tract to Gerdy's tubercle.
        *_fan(
            "tensor_fasciae_latae",
            2,
            3.0,
            _line("pelvis", _p(0.046, 0.080, 0.044), _p(0.032, 0.090, 0.052)),
            _line("femur", _p(0.022, -0.030, 0.080), _p(0.016, -0.030, 0.082)),
            _line("femur", _p(0.005, -0.400, 0.052)),
            _line("tibia", TIBIA["gerdys_tubercle"]),
        ),
        # Rectus femoris (Ward et al. 2009: 13.5 cm^2): straight head on the AIIS, reflected
        # head on the superior acetabular rim, over the distal anterior femur (quadriceps
        # tendon and patella), to the tibial tuberosity.
        *_fan(
            "rectus_femoris",
            2,
            13.5,
            _line("pelvis", _p(0.039, 0.044, 0.016), _p(0.030, 0.036, 0.026)),
            _line("femur", _p(0.044, -0.370, 0.006), _p(0.044, -0.370, 0.004)),
            _line("tibia", TIBIA["tibial_tuberosity"]),
        ),
    )


def _hamstrings() -> tuple[MuscleElement, ...]:
    """Biceps femoris long head, semimembranosus, semitendinosus."""
    return (
        # Biceps femoris long head (Ward et al. 2009: 11.3 cm^2): inferomedial facet of the
        # ischial tuberosity, behind the lateral femoral condyle, to the fibular head.
        *_fan(
            "biceps_femoris_long_head",
            2,
            11.3,
            _line("pelvis", _p(-0.056, -0.058, -0.020), _p(-0.057, -0.064, -0.023)),
            _line("femur", _p(-0.034, -0.370, 0.028)),
            _line("tibia", TIBIA["fibular_head"], _p(-0.012, -0.040, 0.042)),
        ),
        # Semimembranosus (Ward et al. 2009: 18.4 cm^2): superolateral facet of the ischial
        # tuberosity, behind the medial femoral condyle, to the posteromedial tibial condyle.
        *_fan(
            "semimembranosus",
            2,
            18.4,
            _line("pelvis", _p(-0.046, -0.052, -0.014), _p(-0.049, -0.058, -0.017)),
            _line("femur", _p(-0.036, -0.370, -0.020)),
            _line("tibia", TIBIA["medial_condyle_posterior"], _p(-0.018, -0.034, -0.030)),
        ),
        # Semitendinosus (Ward et al. 2009: 4.9 cm^2): inferomedial facet of the tuberosity
        # (with the biceps), behind the medial condyle, to the pes anserinus.
        *_fan(
            "semitendinosus",
            2,
            4.9,
            _line("pelvis", _p(-0.054, -0.061, -0.025), _p(-0.054, -0.066, -0.028)),
            _line("femur", _p(-0.032, -0.380, -0.036)),
            _line("tibia", _p(0.012, -0.080, -0.020), _p(0.011, -0.084, -0.019)),
        ),
    )


def _rotators() -> tuple[MuscleElement, ...]:
    """Piriformis, obturators, gemelli and quadratus femoris."""
    fossa = FEMUR["trochanteric_fossa"]
    return (
        # Piriformis (about 4.5 cm^2): anterior sacrum between the S2-S4 foramina, through the
        # greater sciatic notch, to the upper medial greater trochanter.
        *_fan(
            "piriformis",
            2,
            4.5,
            _line("pelvis", _p(-0.085, 0.065, -0.060), _p(-0.080, 0.030, -0.062)),
            _line("pelvis", _p(-0.062, 0.035, -0.018), _p(-0.062, 0.025, -0.018)),
            _line("femur", _p(-0.010, 0.002, 0.056), _p(-0.012, -0.002, 0.055)),
        ),
        # Obturator externus (about 4 cm^2): outer surface of the obturator membrane and the
        # surrounding rami, below and behind the femoral neck, to the trochanteric fossa.
        *_fan(
            "obturator_externus",
            3,
            4.0,
            _line("pelvis", _p(0.020, -0.045, -0.034), _p(-0.012, -0.075, -0.030)),
            _line("femur", _p(-0.022, -0.040, 0.024), _p(-0.026, -0.036, 0.026)),
            _line("femur", _p(fossa[0] - 0.004, fossa[1] - 0.008, fossa[2] - 0.002)),
        ),
        # Obturator internus (about 3.5 cm^2): inner surface of the obturator membrane and its
        # bony margin, around the lesser sciatic notch, to the trochanteric fossa.
        *_fan(
            "obturator_internus",
            2,
            3.5,
            _line("pelvis", _p(0.015, -0.040, -0.040), _p(-0.015, -0.062, -0.036)),
            _line("pelvis", PELVIS["lesser_sciatic_notch"], _p(-0.058, -0.038, -0.025)),
            _line("femur", _p(fossa[0] + 0.001, fossa[1] + 0.002, fossa[2] + 0.002), fossa),
        ),
        # Gemellus superior (about 1 cm^2): outer ischial spine to the trochanteric fossa.
        *_fan(
            "gemellus_superior",
            1,
            1.0,
            _line("pelvis", _p(-0.055, -0.022, -0.025)),
            _line("femur", _p(-0.014, -0.006, 0.050)),
        ),
        # Gemellus inferior (about 1 cm^2): upper ischial tuberosity to the trochanteric fossa.
        *_fan(
            "gemellus_inferior",
            1,
            1.0,
            _line("pelvis", _p(-0.052, -0.045, -0.018)),
            _line("femur", _p(-0.016, -0.013, 0.049)),
        ),
        # Quadratus femoris (about 4 cm^2): lateral border of the ischial tuberosity to the
        # quadrate tubercle on the intertrochanteric crest.
        *_fan(
            "quadratus_femoris",
            2,
            4.0,
            _line("pelvis", _p(-0.046, -0.055, -0.012), _p(-0.046, -0.072, -0.015)),
            _line("femur", _p(-0.028, -0.040, 0.040), _p(-0.026, -0.062, 0.038)),
        ),
    )


def generic_muscles() -> tuple[MuscleElement, ...]:
    """The hip-crossing muscle elements of the generic right hip (1.75 m reference subject).

    Returns
    -------
    tuple of MuscleElement
        97 line elements of 33 muscle parts; ``muscle`` is the part's name (e.g.
        ``"gluteus_medius_anterior"``), ``name`` is unique (``"gluteus_medius_anterior_2"``).
    """
    return _gluteal() + _adductors() + _flexors() + _hamstrings() + _rotators()
