r"""EMG: read channels, process them to excitations and activations, track them in the NLP.

The chain (:func:`process_emg`), every filter a zero-phase Butterworth
(:func:`scipy.signal.sosfiltfilt`, so the order doubles and no lag is added):

1. band-pass (default 20-400 Hz; ``None`` skips it, for recordings filtered already);
2. full-wave rectification;
3. low-pass, 20 Hz by default as in the Hill-type seed paper (Cardiff et al.);
4. normalisation to the maximum of each channel over the whole recording, or to given
   maxima (e.g. of maximum voluntary contractions), clipped to [0, 1]: the excitation
   :math:`u`;

then :func:`emg_activations` turns excitations into activations with the first-order
activation dynamics of :mod:`hipocp.muscles.hill` and samples them at the stance instants, and
:func:`emg_tracking_term` is an objective term that tracks them,
:math:`w \sum_j (a_j - \hat a_{c(j)})^2` over the elements :math:`j` mapped to a channel
:math:`c(j)`, with the targets :math:`\hat a` a per-instant parameter ``emg_target``.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from hipocp.muscles.hill import CARDIFF, CurveSet, activation_from_excitation, hill_activations
from hipocp.objectives import Term


@dataclass(frozen=True)
class EmgRecording:
    """EMG channels sampled at a constant rate.

    ``data`` is (N, C), one column per channel of ``channels``; ``rate_hz`` comes from the time
    column.
    """

    source: Path
    channels: tuple[str, ...]
    time_s: np.ndarray
    data: np.ndarray
    rate_hz: float

    def channel(self, name: str) -> np.ndarray:
        if name not in self.channels:
            raise ValueError(
                f"{self.source}: no EMG channel {name!r}; channels are {list(self.channels)}"
            )
        return self.data[:, self.channels.index(name)]


def sampling_rate(time_s, source, *, rtol: float = 0.01) -> float:
    """Sampling rate (Hz) of an equally spaced time column; a clear error otherwise."""
    t = np.asarray(time_s, dtype=float)
    if t.ndim != 1 or len(t) < 2 or not np.all(np.isfinite(t)):
        raise ValueError(
            f"{source}: cannot read the sampling rate: the time column needs at least two "
            "finite samples"
        )
    steps = np.diff(t)
    step = float(np.median(steps))
    if not step > 0 or np.abs(steps - step).max() > rtol * step:
        raise ValueError(
            f"{source}: cannot read the sampling rate from the time column: steps range "
            f"from {steps.min():.6g} to {steps.max():.6g} s (median {step:.6g} s); resample "
            "the EMG to a constant rate first"
        )
    return 1.0 / step


def read_emg(path) -> EmgRecording:
    """Read EMG channels from an OpenSim ``.mot``/``.sto`` table or a CSV file.

    A CSV file has one header row, ``time`` (any case, seconds) first, then one column per
    channel; ``#`` lines are comments. The sampling rate is read from the time column, which
    must be equally spaced.
    """
    path = Path(path)
    if path.suffix.lower() in (".mot", ".sto"):
        from hipocp.opensim.files import read_storage

        table = read_storage(path)
        channels, time, data = table.columns, table.time_s, table.data
    elif path.suffix.lower() == ".csv":
        channels, time, data = _read_csv(path)
    else:
        raise ValueError(f"{path}: EMG must be a .mot, .sto or .csv file")
    if not channels:
        raise ValueError(f"{path}: no EMG channels besides time")
    return EmgRecording(
        source=path,
        channels=tuple(channels),
        time_s=time,
        data=data,
        rate_hz=sampling_rate(time, path),
    )


def _read_csv(path: Path):
    with path.open(newline="") as fh:
        rows = [r for r in csv.reader(fh) if r and not r[0].lstrip().startswith("#")]
    if not rows:
        raise ValueError(f"{path}: empty EMG table")
    header = [c.strip() for c in rows[0]]
    if header[0].lower() not in ("time", "time_s"):
        raise ValueError(
            f"{path}: the first column must be the time ('time' or 'time_s'), got {header[0]!r}"
        )
    values = []
    for i, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise ValueError(f"{path}: row {i} has {len(row)} values, expected {len(header)}")
        try:
            values.append([float(c) for c in row])
        except ValueError:
            raise ValueError(f"{path}: row {i} has a value that is not a number") from None
    table = np.array(values, dtype=float).reshape(len(values), len(header))
    return header[1:], table[:, 0], table[:, 1:]


@dataclass(frozen=True)
class EmgEnvelope:
    """Processed EMG: the normalised linear envelope (excitation, in [0, 1]) of each channel,
    the maxima it was normalised by, and how it was processed."""

    source: Path
    channels: tuple[str, ...]
    time_s: np.ndarray
    excitation: np.ndarray
    maxima: np.ndarray
    band_hz: tuple[float, float] | None
    lowpass_hz: float
    order: int

    def channel(self, name: str) -> np.ndarray:
        if name not in self.channels:
            raise ValueError(f"no processed EMG channel {name!r}; have {list(self.channels)}")
        return self.excitation[:, self.channels.index(name)]


def _check_cutoff(f_hz: float, rate_hz: float, what: str, source) -> None:
    nyquist = 0.5 * rate_hz
    if not 0 < f_hz < nyquist:
        raise ValueError(
            f"{source}: {what} cut-off {f_hz:g} Hz must be between 0 and the Nyquist "
            f"frequency {nyquist:g} Hz of the {rate_hz:g} Hz recording"
        )


def process_emg(
    recording: EmgRecording,
    *,
    channels=None,
    band_hz: tuple[float, float] | None = (20.0, 400.0),
    lowpass_hz: float = 20.0,
    order: int = 4,
    maxima=None,
) -> EmgEnvelope:
    """Band-pass, rectify, low-pass and normalise EMG channels (module docstring).

    Parameters
    ----------
    recording : the raw channels.
    channels : the channels to process (default: all).
    band_hz : band-pass cut-offs (low, high), or ``None`` to skip the band-pass.
    lowpass_hz : cut-off of the linear-envelope low-pass (20 Hz as in the seed paper).
    order : Butterworth order of each filter (applied forwards and backwards).
    maxima : ``None`` to normalise each channel to its maximum over the recording, or a
        ``{channel: maximum}`` mapping (in the units of the processed envelope) for every
        processed channel.
    """
    from scipy.signal import butter, sosfiltfilt  # only when filtering (a slow import)

    names = tuple(recording.channels if channels is None else channels)
    for name in names:
        recording.channel(name)
    data = np.column_stack([recording.channel(n) for n in names])
    rate = recording.rate_hz
    if band_hz is not None:
        lo, hi = band_hz
        _check_cutoff(lo, rate, "band-pass low", recording.source)
        _check_cutoff(hi, rate, "band-pass high", recording.source)
        if not lo < hi:
            raise ValueError(f"band-pass cut-offs must increase, got {band_hz}")
        data = sosfiltfilt(
            butter(order, [lo, hi], btype="bandpass", fs=rate, output="sos"), data, axis=0
        )
    data = np.abs(data)
    _check_cutoff(lowpass_hz, rate, "low-pass", recording.source)
    envelope = sosfiltfilt(butter(order, lowpass_hz, fs=rate, output="sos"), data, axis=0)
    envelope = np.maximum(envelope, 0.0)
    if maxima is None:
        peak = envelope.max(axis=0)
    else:
        missing = [n for n in names if n not in maxima]
        if missing:
            raise ValueError(f"normalisation maxima missing for channels {missing}")
        peak = np.array([float(maxima[n]) for n in names])
    if np.any(~(peak > 0)):
        bad = [n for n, p in zip(names, peak, strict=True) if not p > 0]
        raise ValueError(f"EMG channels {bad} have a zero or invalid normalisation maximum")
    return EmgEnvelope(
        source=recording.source,
        channels=names,
        time_s=recording.time_s,
        excitation=np.clip(envelope / peak, 0.0, 1.0),
        maxima=peak,
        band_hz=None if band_hz is None else (float(band_hz[0]), float(band_hz[1])),
        lowpass_hz=float(lowpass_hz),
        order=order,
    )


@dataclass(frozen=True)
class ChannelMap:
    """Which model elements each EMG channel stands for.

    ``elements[c]`` are the indices (into the model's element list) of the elements that
    channel ``channels[c]`` drives; built by :func:`map_channels`.
    """

    channels: tuple[str, ...]
    elements: tuple[tuple[int, ...], ...]
    muscle_names: tuple[str, ...]

    @property
    def tracked(self) -> np.ndarray:
        """Element indices of every tracked element, channel by channel."""
        return np.array([j for group in self.elements for j in group], dtype=int)

    @property
    def channel_of_tracked(self) -> np.ndarray:
        """The channel index of each entry of :attr:`tracked`."""
        return np.array([c for c, group in enumerate(self.elements) for _ in group], dtype=int)


def map_channels(mapping: dict, muscle_names, muscle_groups=None, *, available=None) -> ChannelMap:
    """Resolve ``{channel: [muscle or element names]}`` against a model.

    A name may be an element (``muscle_names``) or a muscle part (``muscle_groups``, all its
    elements). ``available`` are the recording's channels. Raises a ValueError naming the
    channel for a channel not in the recording, a channel that maps to nothing, or a name
    that is neither an element nor a muscle of the model.
    """
    names = tuple(muscle_names)
    groups = tuple(muscle_groups) if muscle_groups is not None else names
    if not mapping:
        raise ValueError("the EMG channel map is empty")
    channels, elements = [], []
    for channel, targets in mapping.items():
        if available is not None and channel not in available:
            raise ValueError(
                f"EMG channel {channel!r} is not in the recording; channels are {sorted(available)}"
            )
        targets = [targets] if isinstance(targets, str) else list(targets)
        if not targets:
            raise ValueError(f"EMG channel {channel!r} maps to no muscle")
        idx = []
        for t in targets:
            hit = [j for j, n in enumerate(names) if n == t] or [
                j for j, g in enumerate(groups) if g == t
            ]
            if not hit:
                raise ValueError(
                    f"EMG channel {channel!r} maps to {t!r}, which is neither a muscle nor an "
                    f"element of the model"
                )
            idx += hit
        channels.append(channel)
        elements.append(tuple(dict.fromkeys(idx)))
    taken = [j for e in elements for j in e]
    dup = sorted({names[j] for j in taken if taken.count(j) > 1})
    if dup:
        raise ValueError(f"elements {dup} are mapped to more than one EMG channel")
    return ChannelMap(channels=tuple(channels), elements=tuple(elements), muscle_names=names)


def emg_activations(
    envelope: EmgEnvelope,
    channels,
    times_s,
    *,
    curves: CurveSet = CARDIFF,
    delay_s: float = 0.0,
) -> np.ndarray:
    """Activations of ``channels`` at ``times_s`` (N, C): the excitations through the
    first-order activation dynamics over the whole recording, shifted by an electromechanical
    ``delay_s`` and interpolated at the instants."""
    t = np.asarray(times_s, dtype=float)
    lo, hi = envelope.time_s[0] + delay_s, envelope.time_s[-1] + delay_s
    if t.min() < lo or t.max() > hi:
        raise ValueError(
            f"{envelope.source}: the instants {t.min():.4g}-{t.max():.4g} s are outside the EMG "
            f"recording {lo:.4g}-{hi:.4g} s (delay included)"
        )
    u = np.column_stack([envelope.channel(c) for c in channels])
    a = activation_from_excitation(envelope.time_s, u, curves)
    return np.column_stack([np.interp(t, envelope.time_s + delay_s, col) for col in a.T])


def emg_targets(channel_map: ChannelMap, activations) -> np.ndarray:
    """(N, T) target of every tracked element (:attr:`ChannelMap.tracked`) from the (N, C)
    activations of the channels."""
    a = np.asarray(activations, dtype=float)
    return a[:, channel_map.channel_of_tracked]


def emg_tracking_term(channel_map: ChannelMap, *, weight: float = 1.0, hill: bool = True):
    """Objective term :math:`\\sum_j (a_j - \\hat a_j)^2` over the tracked elements.

    ``hill=True`` tracks the Hill-type activations :math:`(f - P)/A` (a problem made by
    :func:`hipocp.muscles.hill.with_hill`), otherwise ``f / f_max``. Set the targets with
    ``problem.parameter_values["emg_target"] = emg_targets(channel_map, activations)``.
    """
    tracked = [int(j) for j in channel_map.tracked]

    def emg_tracking(ctx):
        a = hill_activations(ctx) if hill else ctx.activations
        target = ctx.parameter("emg_target", len(tracked))
        return ca.sumsqr(a[tracked] - target)

    return Term("emg_tracking", emg_tracking, weight)


def tracking_error(channel_map: ChannelMap, activations, targets, groups=None) -> dict:
    """Per channel: RMS and maximum error of the tracked elements' activations against their
    targets over the instants, and the correlation of the channel's mean activation with its
    target. ``activations``: (N, M) activations of all elements; ``targets``: (N, C) of the
    channels."""
    a = np.asarray(activations, dtype=float)
    e = np.asarray(targets, dtype=float)
    out = {}
    for c, (channel, elements) in enumerate(
        zip(channel_map.channels, channel_map.elements, strict=True)
    ):
        block = a[:, list(elements)]
        diff = block - e[:, [c]]
        mean = block.mean(axis=1)
        corr = (
            float(np.corrcoef(mean, e[:, c])[0, 1])
            if np.std(mean) > 0 and np.std(e[:, c]) > 0
            else float("nan")
        )
        out[channel] = {
            "muscles": sorted({(groups or channel_map.muscle_names)[j] for j in elements}),
            "rms_error": float(np.sqrt(np.mean(diff**2))),
            "max_abs_error": float(np.abs(diff).max()),
            "correlation": corr,
            "mean_activation": float(mean.mean()),
            "mean_target": float(e[:, c].mean()),
        }
    return out
