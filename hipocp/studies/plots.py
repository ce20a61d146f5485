"""Figures of the studies: overlaid variants, distributions, stacked contributions, validation.

Each function returns a ``Figure``; :func:`hipocp.plots.save` writes it. They keep the
conventions of :mod:`hipocp.plots`: anatomical component names, legends outside the data,
coinciding runs said to coincide on the figure.
"""

from __future__ import annotations

import numpy as np

from hipocp.plots import (  # noqa: F401  (save re-exported for the studies)
    COINCIDE,
    COLOURS,
    DIRECTIONS,
    coincidence_note,
    line,
    pyplot,
    readable,
    save,
)
from hipocp.results import Results

MOMENT_AXES = ("x (ab/adduction)", "y (rotation)", "z (flexion/extension)")
"""The hip moment components by the motion about each axis (OpenSim's hip_r convention)."""

MIN_RELATIVE_SPAN = 0.05
"""A Monte Carlo histogram spans at least this share of its median, so that a spread of a few
parts per million is not drawn as if it were a wide distribution."""


def _major_groups(res: Results, n: int) -> list[str]:
    forces = res.group_forces_n()
    return [res.group_names[j] for j in np.argsort(forces.max(axis=0))[::-1][:n]]


def _difference(a, b) -> float:
    return float(np.nanmax(np.abs(np.asarray(a, dtype=float) - np.asarray(b, dtype=float))))


def coinciding_runs(values: list[list]) -> dict[int, int]:
    """Runs that coincide with an earlier run on every panel: ``{later: earlier}``.

    ``values[p][r]`` is run ``r``'s series on panel ``p`` (``None`` where absent). Two runs
    coincide when on every panel their largest difference is below :data:`COINCIDE` of the
    panel's range.
    """
    n_runs = len(values[0])
    spans = []
    for panel in values:
        present = [np.asarray(v, dtype=float) for v in panel if v is not None]
        spans.append(max(float(np.ptp(np.concatenate(present))), 1e-12) if present else 1.0)
    same = {}
    for j in range(1, n_runs):
        for i in range(j):
            if i in same:
                continue
            if all(
                panel[i] is None
                or panel[j] is None
                or _difference(panel[i], panel[j]) <= COINCIDE * span
                for panel, span in zip(values, spans, strict=True)
            ):
                same[j] = i
                break
    return same


def plot_overlaid(results: dict[str, Results], *, title: str = "", n_muscles: int = 4):
    """|HCF|, peak pressure, contact area, head translation and the major muscles' forces of
    several runs over stance, one line per run (labelled by the dict keys).

    Panels on which all runs coincide say so with the largest difference; a run that
    coincides with an earlier one on every panel is drawn dashed over it and named in the
    legend (``b (= a)``).
    """
    runs = list(results.items())
    ref = runs[0][1]
    groups = _major_groups(ref, n_muscles)
    fig, axes = pyplot().subplots(2, 4, figsize=(16, 7), sharex=True)

    def scaled(name, factor):
        return lambda r: None if getattr(r, name) is None else getattr(r, name) * factor

    panels = [
        ("|HCF| (BW)", "BW", lambda r: r.hcf_magnitude_n / r.body_weight_n),
        ("peak pressure (MPa)", "MPa", scaled("peak_pressure_pa", 1e-6)),
        ("contact area (mm²)", "mm²", scaled("contact_area_m2", 1e6)),
        (
            "|head translation| (mm)",
            "mm",
            lambda r: 1e3 * np.linalg.norm(r.translation_m, axis=1),
        ),
    ] + [(f"{readable(g)} (N)", "N", lambda r, g=g: r.force(g)) for g in groups]
    panels = panels[: axes.size]
    values = [[value(res) for _, res in runs] for _, _, value in panels]
    same = coinciding_runs(values)
    for ax, (label, unit, _), series in zip(axes.ravel(), panels, values, strict=False):
        for k, ((_name, res), v) in enumerate(zip(runs, series, strict=True)):
            if v is not None:
                ax.plot(res.stance_pct, v, f"C{k}", lw=1.2, ls="--" if k in same else "-")
        ax.set(ylabel=label)
        present = [v for v in series if v is not None]
        span = float(np.ptp(np.concatenate(present))) if present else 0.0
        diff = max((_difference(present[0], v) for v in present[1:]), default=0.0)
        if len(present) > 1 and diff <= COINCIDE * max(span, 1e-12):
            ax.set_title(f"all runs coincide\n(largest difference {diff:.2g} {unit})", fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("stance (%)")
    handles = [
        line(
            color=f"C{k}",
            ls="--" if k in same else "-",
            label=f"{name} (= {runs[same[k]][0]})" if k in same else name,
        )
        for k, (name, _) in enumerate(runs)
    ]
    if same:
        pairs = ", ".join(f"{runs[j][0]} = {runs[i][0]}" for j, i in same.items())
        title = f"{title}\n{pairs} on every panel (drawn dashed over it)"
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=9, frameon=False)
    return fig


def plot_monte_carlo(rows: list[dict], outputs: dict[str, str]):
    """Histogram of each Monte Carlo output (fully solved samples) with its 5th, 50th and
    95th percentiles; ``outputs`` maps each row key to its axis label.

    Each axis spans at least :data:`MIN_RELATIVE_SPAN` of the median and states the 5-95 %
    range relative to the median, so that a negligible spread looks negligible; counts are
    integers.
    """
    from matplotlib.ticker import MaxNLocator

    solved = [r for r in rows if r["instants_failed"] == 0]
    fig, axes = pyplot().subplots(1, len(outputs), figsize=(4 * len(outputs), 3.6))
    for ax, (name, label) in zip(np.atleast_1d(axes), outputs.items(), strict=True):
        v = np.array([r[name] for r in solved], dtype=float)
        ax.set(xlabel=label, ylabel="samples")
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        if v.size == 0:
            ax.text(0.5, 0.5, "no fully solved sample", ha="center", transform=ax.transAxes)
            continue
        p5, p50, p95 = np.percentile(v, [5, 50, 95])
        half = max(0.5 * MIN_RELATIVE_SPAN * abs(p50), 0.55 * (v.max() - v.min()), 1e-12)
        centre = 0.5 * (v.max() + v.min())
        lo, hi = centre - half, centre + half
        ax.hist(v, bins=np.linspace(lo, hi, 31), color="0.6")
        ax.set_xlim(lo, hi)
        ax.xaxis.set_major_locator(MaxNLocator(4))
        for q, ls in ((p5, ":"), (p50, "-"), (p95, ":")):
            ax.axvline(q, color="tab:red", ls=ls, lw=1)
        spread = 100 * (p95 - p5) / abs(p50) if p50 else float("nan")
        digits = 4  # enough significant digits to tell p5 from p95
        if p95 > p5 and p50:
            digits = max(4, int(np.ceil(np.log10(abs(p50) / (p95 - p5)))) + 2)
        ax.set_title(
            f"median {p50:.{digits}g}, 5-95 %: {p5:.{digits}g}-{p95:.{digits}g}\n"
            f"({spread:.2g} % of the median)",
            fontsize=8,
        )
    fig.suptitle(
        f"Monte Carlo over the contact model: {len(solved)} of {len(rows)} samples solved "
        "(red: 5th, 50th, 95th percentiles)",
        fontsize=10,
    )
    fig.tight_layout()
    return fig


def _stack(ax, x, parts: dict[str, np.ndarray], colours: dict, total=None, total_label="total"):
    """Stacked areas of signed contributions: positives above zero, negatives below."""
    pos, neg = np.zeros_like(x), np.zeros_like(x)
    for label, v in parts.items():
        colour = colours[label]
        up, down = np.maximum(v, 0), np.minimum(v, 0)
        ax.fill_between(x, pos, pos + up, color=colour, lw=0, label=label)
        ax.fill_between(x, neg, neg + down, color=colour, lw=0)
        pos, neg = pos + up, neg + down
    if total is not None:
        ax.plot(x, total, "k", lw=1.5, label=total_label)
    ax.axhline(0, color="0.5", lw=0.5)


def plot_contributions(con, *, n_muscles: int = 8):
    """Stacked contributions to each HCF component (BW) and each hip moment component (N·m):
    the ``n_muscles`` largest muscle parts, the other muscles, and the GRF, gravity and inertia;
    the HCF and the net joint moment as black lines."""
    bw = con.body_weight_n
    f, m = con.by_group(con.muscle_hcf_n), con.by_group(con.muscle_moment_nm)
    order = list(np.argsort(np.abs(f).sum(axis=(0, 2)))[::-1])
    top, rest = order[:n_muscles], order[n_muscles:]
    names = [readable(con.group_names[j]) for j in top]
    labels = names + ["other muscles", "GRF", "gravity", "inertia"]
    palette = pyplot().cm.tab20(np.linspace(0, 1, 20))
    colours = {label: palette[i % 20] for i, label in enumerate(labels)}
    fig, axes = pyplot().subplots(2, 3, figsize=(16, 8), sharex=True)
    x = con.stance_pct
    for i in range(3):
        parts = {name: f[:, j, i] / bw for name, j in zip(names, top, strict=True)}
        parts["other muscles"] = f[:, rest, i].sum(axis=1) / bw
        parts |= {
            "GRF": con.grf_n[:, i] / bw,
            "gravity": con.gravity_n[:, i] / bw,
            "inertia": con.inertia_n[:, i] / bw,
        }
        _stack(axes[0, i], x, parts, colours, con.hcf_n[:, i] / bw, "HCF / net joint moment")
        axes[0, i].set(
            ylabel=f"contribution, {con.frame} frame (BW)",
            title=f"HCF, {DIRECTIONS[i]} (+{'xyz'[i]}) component",
        )
        moments = {name: m[:, j, i] for name, j in zip(names, top, strict=True)}
        moments["other muscles"] = m[:, rest, i].sum(axis=1)
        _stack(axes[1, i], x, moments, colours, con.net_moment_nm[:, i], "net joint moment")
        axes[1, i].set(
            xlabel="stance (%)",
            ylabel=f"hip moment about {MOMENT_AXES[i]} (N·m)",
            title=f"hip moment about {'xyz'[i]}",
        )
    handles, texts = axes[0, 0].get_legend_handles_labels()
    fig.tight_layout(rect=(0, 0, 0.86, 1))
    fig.legend(handles, texts, loc="center right", fontsize=8, frameon=False)
    return fig


def plot_validation(res: Results, measured, metrics: dict):
    """Model and measured HCF components and magnitude (BW) in the measured frame."""
    model = (res.hcf_femur_n if measured.frame == "femur" else res.hcf_pelvis_n) / res.body_weight_n
    fig, ax = pyplot().subplots(figsize=(8, 4.5))
    for i in range(3):
        ax.plot(res.stance_pct, model[:, i], color=COLOURS[i])
        ax.plot(measured.stance_pct, measured.force_bw[:, i], "--", color=COLOURS[i])
    ax.plot(res.stance_pct, np.linalg.norm(model, axis=1), "k", lw=2)
    ax.plot(measured.stance_pct, measured.magnitude_bw, "k--", lw=2)
    ax.set(
        xlabel="stance (%)",
        ylabel=f"HCF on the femur, {measured.frame} frame (BW)",
        title=(
            f"RMSE |HCF| {metrics['rmse_magnitude_bw']:.3f} BW, MAPE {metrics['mape_pct']:.1f} %, "
            f"peak {metrics['peak_error_bw']:+.2f} BW at {metrics['peak_timing_error_pct']:+.0f} %"
        ),
    )
    ax.axhline(0, color="0.8", lw=0.5)
    handles = [
        line(color=c, label=f"{d} (+{a})")
        for c, d, a in zip(COLOURS, DIRECTIONS, "xyz", strict=True)
    ] + [
        line(color="k", lw=2, label="|HCF|"),
        line(color="k", label="model"),
        line(color="k", ls="--", label="measured"),
    ]
    ax.legend(
        handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1), fontsize=8, frameon=False
    )
    fig.tight_layout()
    return fig


def plot_reaction_agreement(runs: dict[str, Results], ref_t, ref_f, *, title: str = ""):
    """Hip reaction on the femur in the femur frame (BW) of hipocp runs against a reference
    (OpenSim's JointReaction: times ``ref_t``, forces ``ref_f`` in N)."""
    fig, ax = pyplot().subplots(figsize=(8, 4.5))
    first = next(iter(runs.values()))
    bw = first.body_weight_n
    mask = (ref_t >= first.time_s[0]) & (ref_t <= first.time_s[-1])
    for i in range(3):
        ax.plot(ref_t[mask], ref_f[mask, i] / bw, color=COLOURS[i], lw=3, alpha=0.35)
    ax.plot(ref_t[mask], np.linalg.norm(ref_f[mask], axis=1) / bw, "k", lw=4, alpha=0.3)
    styles = ["-", "--", ":"]
    vectors = {}
    for (label, res), ls in zip(runs.items(), styles, strict=False):
        v = vectors[label] = res.hcf_femur_n / bw
        for i in range(3):
            ax.plot(res.time_s, v[:, i], ls, color=COLOURS[i], lw=1.2)
        ax.plot(res.time_s, np.linalg.norm(v, axis=1), ls, color="k", lw=1.5)
    notes = []
    labels = list(vectors)
    for j in range(1, len(labels)):
        for i in range(j):
            a, b = vectors[labels[i]], vectors[labels[j]]
            if a.shape == b.shape and (
                note := coincidence_note([a, b], [labels[i], labels[j]], "BW")
            ):
                notes.append(note)
                break
    if notes:
        title = "\n".join([title, *notes]) if title else "\n".join(notes)
    ax.set(xlabel="time (s)", ylabel="hip reaction on the femur, femur frame (BW)")
    ax.set_title(title, fontsize=10 if notes else 12)
    handles = [
        line(color=c, label=f"{d} (+{a})")
        for c, d, a in zip(COLOURS, DIRECTIONS, "xyz", strict=True)
    ]
    handles += [line(color="k", lw=2, label="|F|")]
    handles += [line(color="0.5", lw=4, alpha=0.5, label="OpenSim (wide, pale)")]
    handles += [
        line(color="k", ls=ls, label=f"hipocp {label}")
        for label, ls in zip(runs, styles, strict=False)
    ]
    ax.legend(
        handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1), fontsize=8, frameon=False
    )
    fig.tight_layout()
    return fig
