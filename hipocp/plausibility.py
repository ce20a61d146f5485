"""Plausibility checks applied to a stance before anything is solved.

Input that parses can still be nonsense that an optimiser will happily "solve": angles in
degrees read as radians (a hip flexion of 1700°), radians labelled as degrees (0.6° of hip
flexion all stance long), a ground reaction scaled by 1e4, a NaN that moves the detected stance
to another step. These checks refuse such input with an
:class:`~hipocp.errors.ImplausibleInputError` naming the file, the column and the value, unless
the caller explicitly allows it (``--allow-implausible``), in which case each finding is logged
as a warning and the stance is solved as given.

The limits are chosen, not measured, and deliberately generous:

* rotational coordinates may leave the model's range by at most :data:`RANGE_MARGIN_DEG`;
  a trial table (generic model) is held to :data:`TABLE_RANGES_DEG`, wide bounds around the
  hip, knee and ankle ranges of OpenSim's gait2392 model;
* a table in degrees whose rotational coordinates all stay within ±:data:`RADIAN_LIKE_DEG`
  degrees over the stance looks like radians labelled as degrees (walking flexes the hip
  by 30-50°);
* the peak GRF magnitude over the stance must lie within :data:`GRF_BW` body weights (walking
  peaks near 1.1-1.3 BW, running near 2.5-3 BW).

Gaps (NaN, or a time step over :data:`GAP_STEPS` times the median step) inside the stance
window are refused, or filled by linear interpolation in time only when asked
(``fill_gaps``).
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence

import numpy as np

from hipocp.errors import ImplausibleInputError, InputError

log = logging.getLogger(__name__)

RANGE_MARGIN_DEG = 20.0
RADIAN_LIKE_DEG = 3.2
GRF_BW = (0.3, 5.0)
GAP_STEPS = 5.0
#: Bounds (degrees) for a trial table's angles: gait2392's ranges widened to whole turns of
#: the pelvis and full hip and knee flexion.
TABLE_RANGES_DEG = {
    "pelvis_tilt_deg": (-90.0, 90.0),
    "pelvis_list_deg": (-90.0, 90.0),
    "pelvis_rotation_deg": (-180.0, 180.0),
    "hip_flexion_deg": (-30.0, 120.0),
    "hip_adduction_deg": (-50.0, 30.0),
    "hip_rotation_deg": (-40.0, 40.0),
    "knee_flexion_deg": (-10.0, 140.0),
    "ankle_dorsiflexion_deg": (-40.0, 30.0),
}


def enforce(findings: Sequence[str], *, allow: bool = False) -> None:
    """Raise :class:`~hipocp.errors.ImplausibleInputError` for the first finding (and say how
    many more), or, with ``allow``, log each as a warning."""
    if not findings:
        return
    if allow:
        for f in findings:
            log.warning("implausible input solved as given (--allow-implausible): %s", f)
        return
    more = f" (and {len(findings) - 1} more)" if len(findings) > 1 else ""
    raise ImplausibleInputError(f"{findings[0]}{more}; pass --allow-implausible to solve it anyway")


def range_findings(
    time_s: np.ndarray,
    angles_rad: Mapping[str, np.ndarray],
    ranges_rad: Mapping[str, tuple[float, float]],
    *,
    source,
    what: str = "the model's range",
    margin_deg: float = RANGE_MARGIN_DEG,
) -> list[str]:
    """Angles beyond their range by more than ``margin_deg`` (first sample named)."""
    out, largest = [], 0.0
    margin = np.deg2rad(margin_deg)
    for name, values in angles_rad.items():
        if name not in ranges_rad:
            continue
        lo, hi = ranges_rad[name]
        bad = (values < lo - margin) | (values > hi + margin)
        if bad.any():
            k = int(np.argmax(bad))
            largest = max(largest, float(np.abs(values).max()))
            out.append(
                f"{source}: {name} is {np.rad2deg(values[k]):.4g}° at t = {time_s[k]:.6g} s, "
                f"outside {what} [{np.rad2deg(lo):.4g}, {np.rad2deg(hi):.4g}]° by more than "
                f"{margin_deg:g}°"
            )
    if out and (len(out) >= 3 or largest > 2 * np.pi):
        out[0] += "; degrees read as radians? (check inDegrees / the _deg columns)"
    return out


def radian_like_findings(angles_rad: Mapping[str, np.ndarray], *, source) -> list[str]:
    """Angles given in degrees that all stay within ±RADIAN_LIKE_DEG (radians labelled as
    degrees), provided they move at all."""
    if not angles_rad:
        return []
    values = np.rad2deg(np.concatenate([np.ravel(v) for v in angles_rad.values()]))
    largest = float(np.abs(values).max())
    if 0 < largest <= RADIAN_LIKE_DEG:
        return [
            f"{source}: every angle ({', '.join(angles_rad)}) stays within ±{largest:.3g}° over "
            "the stance; are these radians labelled as degrees?"
        ]
    return []


def grf_findings(grf_n: np.ndarray, body_weight_n: float, time_s, *, source) -> list[str]:
    """Peak GRF magnitude outside :data:`GRF_BW` body weights."""
    mag = np.linalg.norm(np.asarray(grf_n, dtype=float), axis=1)
    k = int(np.argmax(mag))
    ratio = mag[k] / body_weight_n
    lo, hi = GRF_BW
    if not lo <= ratio <= hi:
        return [
            f"{source}: the GRF peaks at {mag[k]:.4g} N ({ratio:.3g} body weights of "
            f"{body_weight_n:.4g} N) at t = {time_s[k]:.6g} s; expected {lo:g}-{hi:g} body "
            "weights (wrong units, or the wrong body mass?)"
        ]
    return []


def _median(x: np.ndarray) -> float:
    """The median of a 1-D array (``np.median`` imports ``numpy.ma`` at its first call, about
    15 ms)."""
    s = np.sort(x)
    return float(0.5 * (s[(s.size - 1) // 2] + s[s.size // 2]))


def gaps_in_window(
    time_s: np.ndarray,
    values: np.ndarray,
    labels: Sequence[str],
    window: tuple[float, float],
    *,
    source,
    fill: bool = False,
) -> np.ndarray:
    """``values`` (N, C) with NaN/inf inside ``window`` refused (:class:`InputError` naming the
    column and time) or, with ``fill``, interpolated linearly in time; samples outside the
    window are filled the same way (they do not enter the stance). Large time gaps inside the
    window are refused unless ``fill``."""
    values = np.array(values, dtype=float, copy=True)
    inside = (time_s >= window[0]) & (time_s <= window[1])
    bad = ~np.isfinite(values)
    if not fill:
        hit = bad & inside[:, None]
        if hit.any():
            k, c = np.argwhere(hit)[0]
            raise InputError(
                f"{source}: column {labels[c]!r} is {float(values[k, c])} at "
                f"t = {time_s[k]:.6g} s, "
                f"inside the stance ({window[0]:.6g}-{window[1]:.6g} s); {int(hit.sum())} "
                "bad values there in all (fill them by interpolation with --fill-gaps)"
            )
        t_in = time_s[inside]
        if t_in.size > 2:
            steps = np.diff(t_in)
            median = _median(steps)
            if steps.max() > GAP_STEPS * median:
                k = int(np.argmax(steps))
                raise InputError(
                    f"{source}: no samples from t = {t_in[k]:.6g} s to {t_in[k + 1]:.6g} s, "
                    f"inside the stance (the median step is {median:.3g} s; interpolate "
                    "across it with --fill-gaps)"
                )
    for c in np.flatnonzero(bad.any(axis=0)):
        ok = ~bad[:, c]
        if ok.sum() < 2:
            raise InputError(f"{source}: column {labels[c]!r} has fewer than 2 finite values")
        values[~ok, c] = np.interp(time_s[~ok], time_s[ok], values[ok, c])
        if fill and (~ok & inside).any():
            log.warning(
                "%s: %d bad values of %r inside the stance filled by linear interpolation",
                source,
                int((~ok & inside).sum()),
                labels[c],
            )
    return values


def trial_findings(trial, *, source=None) -> list[str]:
    """Every finding for a :class:`~hipocp.trial.Trial` (angles and GRF)."""
    from hipocp.trial import COLUMNS
    from hipocp.vocab import GRAVITY_M_S2

    source = source or trial.source
    angles, ranges = {}, {}
    for field_name, cols in COLUMNS.items():
        if not cols[0].endswith("_deg"):
            continue
        block = np.asarray(getattr(trial, field_name)).reshape(trial.n_samples, -1)
        for j, col in enumerate(cols):
            angles[col] = block[:, j]
            ranges[col] = tuple(np.deg2rad(TABLE_RANGES_DEG[col]))
    findings = range_findings(
        trial.time_s, angles, ranges, source=source, what="the plausible range"
    )
    findings += radian_like_findings(
        {k: v for k, v in angles.items() if not k.startswith("pelvis")}, source=source
    )
    findings += grf_findings(
        trial.grf_n, trial.body_mass_kg * GRAVITY_M_S2, trial.time_s, source=source
    )
    return findings


def check_trial(trial, *, allow: bool = False, source=None) -> None:
    """Refuse (or, with ``allow``, warn about) an implausible trial table."""
    enforce(trial_findings(trial, source=source), allow=allow)
