"""Figures of the studies: overlaid variants, distributions, stacked contributions, validation.

Each function returns a ``Figure``; :func:`hipocp.plots.save` writes it.
"""

from __future__ import annotations

import numpy as np

from hipocp.plots import pyplot, save  # noqa: F401  (save re-exported for the studies)
from hipocp.results import Results


def _major_groups(res: Results, n: int) -> list[str]:
    forces = res.group_forces_n()
    return [res.group_names[j] for j in np.argsort(forces.max(axis=0))[::-1][:n]]


def plot_overlaid(results: dict[str, Results], *, title: str = "", n_muscles: int = 4):
    """|HCF|, peak pressure, contact area, head translation and the major muscles' forces of
    several runs over stance, one line per run (labelled by the dict keys)."""
    runs = list(results.items())
    ref = runs[0][1]
    groups = _major_groups(ref, n_muscles)
    plt = pyplot()
    fig, axes = plt.subplots(2, 4, figsize=(16, 7), sharex=True)

    def scaled(name, factor):
        return lambda r: None if getattr(r, name) is None else getattr(r, name) * factor

    panels = [
        ("|HCF| (BW)", lambda r: r.hcf_magnitude_n / r.body_weight_n),
        ("peak pressure (MPa)", scaled("peak_pressure_pa", 1e-6)),
        ("contact area (mm²)", scaled("contact_area_m2", 1e6)),
        ("|head translation| (mm)", lambda r: 1e3 * np.linalg.norm(r.translation_m, axis=1)),
    ] + [(f"{g} (N)", lambda r, g=g: r.force(g)) for g in groups]
    for ax, (label, value) in zip(axes.ravel(), panels, strict=False):
        for name, res in runs:
            v = value(res)
            if v is not None:
                ax.plot(res.stance_pct, v, label=name, lw=1.2)
        ax.set(ylabel=label)
    for ax in axes[-1]:
        ax.set_xlabel("stance (%)")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def plot_monte_carlo(rows: list[dict], outputs: dict[str, str]):
    """Histogram of each Monte Carlo output (fully solved samples) with its 5th, 50th and
    95th percentiles; ``outputs`` maps each row key to its axis label."""
    solved = [r for r in rows if r["instants_failed"] == 0]
    plt = pyplot()
    fig, axes = plt.subplots(1, len(outputs), figsize=(4 * len(outputs), 3.4))
    for ax, (name, label) in zip(axes, outputs.items(), strict=True):
        v = np.array([r[name] for r in solved], dtype=float)
        ax.set(xlabel=label, ylabel="samples")
        if v.size == 0:
            ax.text(0.5, 0.5, "no fully solved sample", ha="center", transform=ax.transAxes)
            continue
        ax.hist(v, bins=max(10, min(40, len(v) // 5)), color="0.6")
        for p, ls in ((5, ":"), (50, "-"), (95, ":")):
            q = np.percentile(v, p)
            ax.axvline(q, color="tab:red", ls=ls, label=f"p{p} {q:.5g}")
        ax.legend(fontsize=7)
    fig.suptitle(f"Monte Carlo over the contact model: {len(solved)} of {len(rows)} samples")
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
    labels = [con.group_names[j] for j in top] + ["other muscles", "GRF", "gravity", "inertia"]
    plt = pyplot()
    palette = plt.cm.tab20(np.linspace(0, 1, 20))
    colours = {label: palette[i % 20] for i, label in enumerate(labels)}
    fig, axes = plt.subplots(2, 3, figsize=(16, 8), sharex=True)
    x = con.stance_pct
    for i, a in enumerate("xyz"):
        parts = {con.group_names[j]: f[:, j, i] / bw for j in top}
        parts["other muscles"] = f[:, rest, i].sum(axis=1) / bw
        parts |= {
            "GRF": con.grf_n[:, i] / bw,
            "gravity": con.gravity_n[:, i] / bw,
            "inertia": con.inertia_n[:, i] / bw,
        }
        _stack(axes[0, i], x, parts, colours, con.hcf_n[:, i] / bw, "HCF")
        axes[0, i].set(ylabel=f"contribution to HCF {a}, {con.frame} frame (BW)")
        moments = {con.group_names[j]: m[:, j, i] for j in top}
        moments["other muscles"] = m[:, rest, i].sum(axis=1)
        _stack(axes[1, i], x, moments, colours, con.net_moment_nm[:, i], "net joint moment")
        axes[1, i].set(xlabel="stance (%)", ylabel=f"hip moment about {a} (N·m)")
    axes[0, 0].legend(fontsize=6, loc="lower left")
    axes[1, 0].legend(fontsize=6, loc="lower left")
    fig.tight_layout()
    return fig


def plot_validation(res: Results, measured, metrics: dict):
    """Model and measured HCF components and magnitude (BW) in the measured frame."""
    model = (res.hcf_femur_n if measured.frame == "femur" else res.hcf_pelvis_n) / res.body_weight_n
    fig, ax = pyplot().subplots(figsize=(7, 4.5))
    colours = {"x": "tab:red", "y": "tab:green", "z": "tab:blue"}
    for i, a in enumerate("xyz"):
        ax.plot(res.stance_pct, model[:, i], color=colours[a], label=f"{a} model")
        ax.plot(
            measured.stance_pct,
            measured.force_bw[:, i],
            "--",
            color=colours[a],
            label=f"{a} measured",
        )
    ax.plot(res.stance_pct, np.linalg.norm(model, axis=1), "k", lw=2, label="|HCF| model")
    ax.plot(measured.stance_pct, measured.magnitude_bw, "k--", lw=2, label="|HCF| measured")
    ax.set(
        xlabel="stance (%)",
        ylabel=f"HCF on femur, {measured.frame} frame (BW)",
        title=(
            f"RMSE |HCF| {metrics['rmse_magnitude_bw']:.3f} BW, MAPE {metrics['mape_pct']:.1f} %, "
            f"peak {metrics['peak_error_bw']:+.2f} BW at {metrics['peak_timing_error_pct']:+.0f} %"
        ),
    )
    ax.axhline(0, color="0.8", lw=0.5)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    return fig
