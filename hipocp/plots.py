"""Figures of a stance solve. Each function takes an ``Axes`` (or makes one) and returns it.

matplotlib (Agg backend) is imported when the first figure is made, not with this module, so
that a run that draws nothing does not pay for it.
"""

from __future__ import annotations

import numpy as np

from hipocp.contact.foundation import Cartilage
from hipocp.results import Results

PHASES = {
    "heel strike": 0.0,
    "weight acceptance": 17.0,
    "mid-stance": 50.0,
    "push-off": 80.0,
    "toe-off": 100.0,
}


def pyplot():
    """``matplotlib.pyplot`` on the Agg backend, imported on first use."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _axes(ax):
    if ax is None:
        _, ax = pyplot().subplots(figsize=(6, 4))
    return ax


def plot_hcf(results: list[Results], *, frame: str = "pelvis", ax=None):
    """HCF components and magnitude (BW) over % stance; one line style per result."""
    ax = _axes(ax)
    styles = ["-", "--", ":", "-."]
    colours = {"x": "tab:red", "y": "tab:green", "z": "tab:blue", "mag": "k"}
    for res, ls in zip(results, styles, strict=False):
        v = (res.hcf_pelvis_n if frame == "pelvis" else res.hcf_femur_n) / res.body_weight_n
        for i, a in enumerate("xyz"):
            ax.plot(res.stance_pct, v[:, i], ls, color=colours[a], label=f"{a} ({res.mode})")
        ax.plot(
            res.stance_pct,
            np.linalg.norm(v, axis=1),
            ls,
            color="k",
            lw=2,
            label=f"|HCF| ({res.mode})",
        )
    ax.axhline(0, color="0.8", lw=0.5)
    ax.set(xlabel="stance (%)", ylabel=f"HCF on femur, {frame} frame (BW)")
    ax.legend(fontsize=7, ncol=2)
    return ax


def plot_muscle_forces(res: Results, *, n_major: int = 8, ax=None):
    """Forces of the ``n_major`` muscle parts with the largest peaks (N)."""
    ax = _axes(ax)
    forces = res.group_forces_n()
    order = np.argsort(forces.max(axis=0))[::-1][:n_major]
    for j in order:
        ax.plot(res.stance_pct, forces[:, j], label=res.group_names[j])
    ax.set(xlabel="stance (%)", ylabel="muscle force (N)", title=f"major muscles ({res.mode})")
    ax.legend(fontsize=7)
    return ax


def plot_contact(results: list[Results], *, ax=None):
    """Peak pressure (MPa, left axis) and contact area (mm², right axis) over % stance."""
    ax = _axes(ax)
    twin = ax.twinx()
    for res, ls in zip(results, ["-", "--", ":"], strict=False):
        ax.plot(
            res.stance_pct,
            res.peak_pressure_pa / 1e6,
            ls,
            color="tab:red",
            label=f"peak pressure ({res.mode})",
        )
        twin.plot(
            res.stance_pct,
            res.contact_area_m2 * 1e6,
            ls,
            color="tab:blue",
            label=f"contact area ({res.mode})",
        )
    ax.set(xlabel="stance (%)", ylabel="peak pressure (MPa)")
    twin.set_ylabel("contact area (mm²)")
    lines = ax.get_lines() + twin.get_lines()
    ax.legend(lines, [ln.get_label() for ln in lines], fontsize=7)
    return ax


def plot_translation(results: list[Results], *, ax=None):
    """Femoral-head translation components (mm) over % stance."""
    ax = _axes(ax)
    for res, ls in zip(results, ["-", "--", ":"], strict=False):
        for i, (a, c) in enumerate(zip("xyz", ["tab:red", "tab:green", "tab:blue"], strict=True)):
            ax.plot(
                res.stance_pct,
                res.translation_m[:, i] * 1e3,
                ls,
                color=c,
                label=f"u_{a} ({res.mode})",
            )
    ax.set(xlabel="stance (%)", ylabel="head translation, pelvis frame (mm)")
    ax.legend(fontsize=7, ncol=2)
    return ax


def _map_coordinates(cartilage: Cartilage):
    """Orthographic projection of the surface, seen from the head along the mean face normal."""
    normals = cartilage.mesh.normals * cartilage.mesh.areas_m2[:, None]
    view = -normals.sum(axis=0)
    view /= np.linalg.norm(view)  # from the head towards the cup
    up = np.array([0.0, 1.0, 0.0]) - view[1] * view
    up /= np.linalg.norm(up)
    right = np.cross(up, view)
    pts = cartilage.mesh.points_m - np.asarray(cartilage.head_centre_m)
    return 1e3 * pts @ right, 1e3 * pts @ up


def plot_pressure_map(res: Results, cartilage: Cartilage, k: int, *, vmax=None, ax=None):
    """Pressure (MPa) on the acetabular surface at instant ``k``, seen from the head."""
    from matplotlib.tri import Triangulation

    ax = _axes(ax)
    x, y = _map_coordinates(cartilage)
    tri = Triangulation(x, y, cartilage.mesh.faces)
    p = res.pressures_pa[k] / 1e6
    art = ax.tripcolor(
        tri,
        facecolors=p,
        vmin=0,
        vmax=vmax or max(p.max(), 1e-9),
        cmap="inferno",
        edgecolors="none",
    )
    ax.set_aspect("equal")
    ax.set(
        xlabel="in-plane (mm)",
        ylabel="superior (mm)",
        title=f"{res.stance_pct[k]:.0f} % stance, peak {p.max():.1f} MPa",
    )
    return ax, art


def pressure_map_figure(res: Results, cartilage: Cartilage):
    """Pressure maps at heel strike, weight acceptance, mid-stance, push-off and toe-off."""
    fig, axes = pyplot().subplots(1, len(PHASES), figsize=(3.2 * len(PHASES), 3.4))
    vmax = res.peak_pressure_pa.max() / 1e6
    art = None
    for i, (ax, (label, pct)) in enumerate(zip(axes, PHASES.items(), strict=True)):
        k = int(np.argmin(np.abs(res.stance_pct - pct)))
        _, art = plot_pressure_map(res, cartilage, k, vmax=vmax, ax=ax)
        if i:
            ax.set_ylabel("")
        ax.set_title(
            f"{label}\n{res.stance_pct[k]:.0f} %, peak {res.pressures_pa[k].max() / 1e6:.1f} MPa",
            fontsize=9,
        )
    fig.colorbar(art, ax=axes, label="pressure (MPa)", shrink=0.8)
    return fig


def save(fig_or_ax, path) -> None:
    """Save the figure of an ``Axes`` or ``Figure`` as PNG and close it."""
    fig = fig_or_ax if hasattr(fig_or_ax, "savefig") else fig_or_ax.figure
    fig.savefig(path, dpi=130, bbox_inches="tight")
    pyplot().close(fig)
