"""Agreement of a hipocp hip reaction with a reference series (OpenSim's joint reaction, ...)
and with a measured (in vivo) hip contact force series."""

from __future__ import annotations

import csv
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hipocp.opensim.files import read_storage
from hipocp.results import Results

log = logging.getLogger("hipocp")

# fewer reference samples than this over the compared window: linear interpolation through them
# cuts the double-peaked stance curve (OpenSim's analyses write every step_interval-th frame;
# every 10th frame of a 60 Hz trial is 5-6 samples over a stance, whose interpolation alone
# differs from the full output by about 8 % RMS of the peak)
MIN_REFERENCE_SAMPLES = 20

OPENSIM_HIP_ON_FEMUR = "hip_r_on_femur_r_in_femur_r_f"


def read_reference_reaction(path, *, prefix: str = OPENSIM_HIP_ON_FEMUR):
    """Time (s) and force (N, (T, 3)) of an OpenSim JointReaction ``.sto``, columns
    ``{prefix}x``, ``{prefix}y``, ``{prefix}z``."""
    table = read_storage(path)
    return table.time_s, np.column_stack([table.column(f"{prefix}{a}") for a in "xyz"])


def reaction_agreement(
    res: Results, ref_time_s, ref_force_n, *, frame: str = "femur"
) -> dict[str, float]:
    """RMS and peak differences of the HCF against a reference, over the results' instants.

    The reference is interpolated linearly to the instants (which must lie inside its time
    range); ``reference_samples`` counts its samples over them, and fewer than
    ``MIN_REFERENCE_SAMPLES`` are warned about (e.g. an OpenSim analysis run with a
    ``step_interval`` above 1). ``rms_diff_bw`` is the RMS over instants of the norm of the
    vector difference; ``*_pct_of_peak`` are relative to the reference's peak magnitude over
    the same instants.
    """
    if frame not in ("femur", "pelvis"):
        raise ValueError(f"frame must be 'femur' or 'pelvis', got {frame!r}")
    t = res.time_s
    if t[0] < ref_time_s[0] - 1e-9 or t[-1] > ref_time_s[-1] + 1e-9:
        raise ValueError(
            f"the reference covers {ref_time_s[0]}-{ref_time_s[-1]} s, the results {t[0]}-{t[-1]} s"
        )
    ref_time_s = np.asarray(ref_time_s)
    n_ref = int(np.sum((ref_time_s >= t[0] - 1e-9) & (ref_time_s <= t[-1] + 1e-9)))
    if n_ref < MIN_REFERENCE_SAMPLES:
        log.warning(
            "the reference has %d samples over the results' %.3f-%.3f s (fewer than %d): its "
            "linear interpolation to the instants cuts its peaks and the differences include "
            "that error (write the reference at every frame, e.g. OpenSim's step_interval 1)",
            n_ref,
            t[0],
            t[-1],
            MIN_REFERENCE_SAMPLES,
        )
    ref = np.column_stack([np.interp(t, ref_time_s, c) for c in np.asarray(ref_force_n).T])
    ours = res.hcf_femur_n if frame == "femur" else res.hcf_pelvis_n
    bw = res.body_weight_n
    diff = ours - ref
    ref_mag, our_mag = np.linalg.norm(ref, axis=1), np.linalg.norm(ours, axis=1)
    ref_peak, our_peak = ref_mag.max(), our_mag.max()
    rms = float(np.sqrt(np.mean(np.sum(diff**2, axis=1))))
    return {
        "rms_diff_bw": rms / bw,
        "rms_diff_pct_of_peak": 100 * rms / ref_peak,
        "rms_diff_x_bw": float(np.sqrt(np.mean(diff[:, 0] ** 2)) / bw),
        "rms_diff_y_bw": float(np.sqrt(np.mean(diff[:, 1] ** 2)) / bw),
        "rms_diff_z_bw": float(np.sqrt(np.mean(diff[:, 2] ** 2)) / bw),
        "rms_diff_magnitude_bw": float(np.sqrt(np.mean((our_mag - ref_mag) ** 2)) / bw),
        "peak_bw": float(our_peak / bw),
        "reference_peak_bw": float(ref_peak / bw),
        "peak_diff_bw": float((our_peak - ref_peak) / bw),
        "peak_diff_pct_of_peak": float(100 * (our_peak - ref_peak) / ref_peak),
        "peak_time_s": float(t[np.argmax(our_mag)]),
        "reference_peak_time_s": float(t[np.argmax(ref_mag)]),
        "reference_samples": n_ref,
    }


# ---------------------------------------------------------------- measured HCF (in vivo)

FRAMES = ("femur", "pelvis")
UNITS = {"N": None, "BW": 1.0, "%BW": 0.01}
_TIME_COLUMNS = ("stance_pct", "time_s", "time")


@dataclass(frozen=True)
class MeasuredHCF:
    """A measured hip contact force over stance, in body weights.

    Parameters
    ----------
    stance_pct : (T,) increasing, 0 at heel strike and 100 at toe-off of the measured stance.
    force_bw : (T, 3) force on the femur in hipocp's axes (X anterior, Y superior, Z right).
    frame : ``"femur"`` or ``"pelvis"``, the segment whose axes ``force_bw`` is expressed in.
    source : the file it was read from.
    """

    stance_pct: np.ndarray
    force_bw: np.ndarray
    frame: str
    source: str = "measured"

    def __post_init__(self):
        if self.frame not in FRAMES:
            raise ValueError(f"{self.source}: unknown frame {self.frame!r}; expected {FRAMES}")
        t, f = np.asarray(self.stance_pct, float), np.asarray(self.force_bw, float)
        if t.ndim != 1 or f.shape != (len(t), 3) or len(t) < 2:
            raise ValueError(
                f"{self.source}: need (T,) times and (T, 3) forces, T >= 2; got {t.shape}, "
                f"{f.shape}"
            )
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(f))):
            raise ValueError(f"{self.source}: the measured series has non-finite values")
        if np.any(np.diff(t) <= 0):
            raise ValueError(f"{self.source}: the measured times are not increasing")
        object.__setattr__(self, "stance_pct", t)
        object.__setattr__(self, "force_bw", f)

    @property
    def magnitude_bw(self) -> np.ndarray:
        return np.linalg.norm(self.force_bw, axis=1)


def _axis_map(path, axes) -> tuple[list[int], np.ndarray]:
    index, sign = [], []
    for a in axes:
        text = a.strip().lower()
        s = -1.0 if text.startswith("-") else 1.0
        name = text.lstrip("+-")
        if name not in ("x", "y", "z"):
            raise ValueError(f"{path}: axis {a!r} is not one of x, y, z (optionally signed)")
        index.append("xyz".index(name))
        sign.append(s)
    if sorted(index) != [0, 1, 2]:
        raise ValueError(f"{path}: axes {tuple(axes)} must use each of x, y, z once")
    return index, np.array(sign)


def read_measured_hcf(
    path,
    *,
    frame: str,
    unit: str,
    body_weight_n: float | None = None,
    columns: tuple[str, str, str] | None = None,
    axes: tuple[str, str, str] = ("x", "y", "z"),
    stance_s: tuple[float, float] | None = None,
) -> MeasuredHCF:
    """Read a measured HCF series from a CSV table or an OpenSim ``.sto``.

    Parameters
    ----------
    path : CSV with a header (``#`` lines are skipped) or ``.sto``/``.mot``. Time is the
        column ``stance_pct`` (0-100) or ``time_s``/``time`` (seconds; rescaled so that the
        first sample is heel strike, 0 %, and the last toe-off, 100 %).
    frame : ``"femur"`` or ``"pelvis"``: the axes the series is expressed in.
    unit : ``"N"`` (needs ``body_weight_n``), ``"BW"`` or ``"%BW"``.
    columns : the three force columns in the measured x, y, z order; by default the table's
        three columns besides time (an error if it has more).
    axes : for hipocp's X (anterior), Y (superior) and Z (right), which measured axis they
        are, optionally signed: ``("y", "z", "x")`` for a right hip measured in (lateral,
        anterior, superior) axes; ``"-x"`` flips a sign. The series must be the force *on the
        femur* (of the pelvis on the femoral head).
    stance_s : heel strike and toe-off (s) of the measured stance, for a time series that
        covers more than one stance (a gait cycle, a whole trial): the series is interpolated
        to both and cropped to them before time is rescaled to % stance.
    """
    path = Path(path)
    if frame not in FRAMES:
        raise ValueError(f"{path}: unknown frame {frame!r}; expected one of {FRAMES}")
    if unit not in UNITS:
        raise ValueError(f"{path}: unknown unit {unit!r}; expected one of {tuple(UNITS)}")
    if unit == "N" and not (body_weight_n is not None and body_weight_n > 0):
        raise ValueError(f"{path}: unit 'N' needs the subject's body weight (body_weight_n)")
    index, sign = _axis_map(path, axes)
    if not path.is_file():
        raise ValueError(f"{path}: no such file")
    if path.suffix.lower() in (".sto", ".mot"):
        table = read_storage(path)
        names, time_name = list(table.columns), "time"
        time, data = table.time_s, table.data
    else:
        names, time_name, time, data = _read_csv(path)
    if columns is None:
        if len(names) != 3:
            raise ValueError(
                f"{path}: {len(names)} force columns {names}; say which three are x, y, z "
                "(columns=...)"
            )
        columns = tuple(names)
    missing = [c for c in columns if c not in names]
    if missing:
        raise ValueError(f"{path}: no column(s) {missing}; columns are {names}")
    raw = data[:, [names.index(c) for c in columns]]
    scale = 1.0 / body_weight_n if unit == "N" else UNITS[unit]
    force = raw[:, index] * sign * scale
    if stance_s is not None:
        if time_name == "stance_pct":
            raise ValueError(f"{path}: stance_s needs a time column in seconds, not stance_pct")
        t0, t1 = (float(v) for v in stance_s)
        if not (time[0] <= t0 < t1 <= time[-1]):
            raise ValueError(
                f"{path}: stance {t0}-{t1} s is not inside the series ({time[0]}-{time[-1]} s)"
            )
        inner = (time > t0) & (time < t1)
        ends = np.column_stack([np.interp([t0, t1], time, c) for c in force.T])
        force = np.vstack([ends[:1], force[inner], ends[1:]])
        time = np.concatenate([[t0], time[inner], [t1]])
    if time_name == "stance_pct":
        pct = np.asarray(time, dtype=float)
    else:
        span = time[-1] - time[0]
        if not span > 0:
            raise ValueError(f"{path}: the measured series has zero duration")
        pct = 100.0 * ((time - time[0]) / span)
    return MeasuredHCF(stance_pct=pct, force_bw=force, frame=frame, source=str(path))


def _read_csv(path: Path):
    with path.open() as fh:
        rows = [r for r in csv.reader(line for line in fh if not line.startswith("#")) if r]
    if len(rows) < 3:
        raise ValueError(f"{path}: expected a header and at least two rows")
    header = [h.strip() for h in rows[0]]
    times = [c for c in _TIME_COLUMNS if c in header]
    if not times:
        raise ValueError(f"{path}: no time column; expected one of {_TIME_COLUMNS}")
    try:
        values = np.array([[float(x) for x in r] for r in rows[1:]])
    except ValueError as err:
        raise ValueError(f"{path}: a value is not a number ({err})") from None
    if values.shape[1] != len(header):
        raise ValueError(f"{path}: rows have {values.shape[1]} values for {len(header)} columns")
    t = header.index(times[0])
    names = [h for i, h in enumerate(header) if i != t]
    return names, times[0], values[:, t], np.delete(values, t, axis=1)


def hcf_errors(
    model_pct, model_bw, measured: MeasuredHCF, *, mape_floor_bw: float = 0.1
) -> dict[str, float]:
    """Errors of a model HCF series against a measured one, both in body weights.

    The measured series is interpolated linearly to the model's instants that lie inside its
    range. RMSE per component and of the magnitude (``|model| - |measured|``); mean absolute
    percentage error of the magnitude over the instants where the measured magnitude exceeds
    ``mape_floor_bw``; peak magnitude and timing errors, each peak taken on its own samples
    (model instants; measured samples).
    """
    t = np.asarray(model_pct, dtype=float)
    model = np.asarray(model_bw, dtype=float)
    inside = (t >= measured.stance_pct[0] - 1e-9) & (t <= measured.stance_pct[-1] + 1e-9)
    if inside.sum() < 2:
        raise ValueError(f"{measured.source}: fewer than two model instants lie inside it")
    t, model = t[inside], model[inside]
    ref = np.column_stack([np.interp(t, measured.stance_pct, c) for c in measured.force_bw.T])
    diff = model - ref
    mag, ref_mag = np.linalg.norm(model, axis=1), np.linalg.norm(ref, axis=1)
    loaded = ref_mag > mape_floor_bw
    if not loaded.any():
        raise ValueError(f"{measured.source}: the measured magnitude never exceeds the floor")
    k, j = int(np.argmax(mag)), int(np.argmax(measured.magnitude_bw))
    peak, ref_peak = float(mag[k]), float(measured.magnitude_bw[j])
    return {
        "n_instants": int(inside.sum()),
        "rmse_x_bw": float(np.sqrt(np.mean(diff[:, 0] ** 2))),
        "rmse_y_bw": float(np.sqrt(np.mean(diff[:, 1] ** 2))),
        "rmse_z_bw": float(np.sqrt(np.mean(diff[:, 2] ** 2))),
        "rmse_magnitude_bw": float(np.sqrt(np.mean((mag - ref_mag) ** 2))),
        "mape_pct": float(100 * np.mean(np.abs(mag - ref_mag)[loaded] / ref_mag[loaded])),
        "mape_instants": int(loaded.sum()),
        "peak_bw": peak,
        "measured_peak_bw": ref_peak,
        "peak_error_bw": peak - ref_peak,
        "peak_error_pct": 100 * (peak / ref_peak - 1),
        "peak_time_pct": float(t[k]),
        "measured_peak_time_pct": float(measured.stance_pct[j]),
        "peak_timing_error_pct": float(t[k] - measured.stance_pct[j]),
    }


def validate_hcf(res: Results, measured: MeasuredHCF, **options) -> dict[str, float]:
    """:func:`hcf_errors` of a solve's HCF, taken in the measured series' frame."""
    model = res.hcf_femur_n if measured.frame == "femur" else res.hcf_pelvis_n
    return {"frame": measured.frame} | hcf_errors(
        res.stance_pct, model / res.body_weight_n, measured, **options
    )
