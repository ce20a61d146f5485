r"""Muscle contributions to the hip contact force and the hip moments (De Pieri et al. 2018).

At every instant the leg is in equilibrium (Eq. 1 of De Pieri et al., with the inertial load
optional):

.. math:: \mathrm{HCF} + F_{inertial} + F_{gravity} + F_{grf} + F_{lig} + \sum_i F_i = 0,

so muscle element :math:`i` contributes :math:`-F_i = -f_i e_i` to the HCF, and the ground
reaction, gravity, inertia and the hip capsule ligaments (when the model has them) contribute
:math:`-F_{grf}`, :math:`-F_{gravity}`, :math:`-F_{inertial}` and :math:`-F_{lig}`: the
contributions add up to the HCF. Each element's contribution to the
hip moment is the moment of its force on the leg about the femoral-head centre,
:math:`M_i = (s_i - c_0) \times F_i`; their sum (with any reserve and the ligaments' moment) is
the net joint moment that balances the external loads.

The two criteria of De Pieri et al. for implausible muscle geometry, per element and instant:

1. a large HCF contribution with a small moment contribution: ``|F_i|`` at least
   ``hcf_fraction`` of ``|HCF|`` while the effective lever ``|M_i| / |F_i|`` is below
   ``lever_mm`` (the line of action passes close to the head centre); muscle parts (their
   elements summed) by default, as the paper reports muscles;
2. a moment contribution larger than the net joint moment about an axis, ``|M_i,a| >
   |M_net,a|`` (other muscles must then act against it), for elements pulling at least
   ``min_force_bw``, assessed where ``|M_net,a|`` is at least ``min_net_fraction`` of its peak
   over stance (near a zero crossing of the net moment every active muscle would exceed it).

The thresholds are choices of this implementation, not numbers from the paper.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hipocp.problem import Problem
from hipocp.results import Results
from hipocp.trial import InstantLoads

FRAMES = ("pelvis", "femur")
AXES = ("x", "y", "z")


def stance_instant_loads(problem: Problem) -> list[InstantLoads]:
    """The loads of every instant of ``problem``, as :func:`hipocp.solve.solve` uses them."""
    return list(problem.stance_loads().loads)


@dataclass(frozen=True)
class Contributions:
    """Per-instant contributions to the HCF (N) and to the hip moment (N·m), in ``frame``.

    Arrays: ``muscle_hcf_n`` and ``muscle_moment_nm`` (T, M, 3) for the M hip-crossing
    elements; ``grf_n``, ``gravity_n``, ``inertia_n``, ``hcf_n``, ``net_moment_nm`` (T, 3).
    """

    frame: str
    stance_pct: np.ndarray
    body_weight_n: float
    muscle_names: tuple[str, ...]
    muscle_groups: tuple[str, ...]
    muscle_hcf_n: np.ndarray
    grf_n: np.ndarray
    gravity_n: np.ndarray
    inertia_n: np.ndarray
    hcf_n: np.ndarray
    muscle_moment_nm: np.ndarray
    net_moment_nm: np.ndarray
    ligament_n: np.ndarray | None = None

    @property
    def total_n(self) -> np.ndarray:
        """Sum of every contribution (equals ``hcf_n`` at equilibrium)."""
        total = self.muscle_hcf_n.sum(axis=1) + self.grf_n + self.gravity_n + self.inertia_n
        return total if self.ligament_n is None else total + self.ligament_n

    @property
    def residual_bw(self) -> np.ndarray:
        """``total_n - hcf_n`` in BW, per instant and component."""
        return (self.total_n - self.hcf_n) / self.body_weight_n

    @property
    def group_names(self) -> list[str]:
        return list(dict.fromkeys(self.muscle_groups))

    def by_group(self, values: np.ndarray) -> np.ndarray:
        """Sum a (T, M, 3) array over the elements of each muscle part: (T, G, 3)."""
        groups = np.array(self.muscle_groups)
        return np.stack([values[:, groups == g].sum(axis=1) for g in self.group_names], axis=1)

    def flags(
        self,
        *,
        level: str = "muscle",
        hcf_fraction: float = 0.10,
        lever_mm: float = 20.0,
        min_force_bw: float = 0.01,
        min_net_fraction: float = 0.10,
    ) -> tuple[np.ndarray, np.ndarray]:
        """The two criteria (module docstring) per muscle part (``level="muscle"``, elements
        summed) or per element: (T, n) and (T, n, 3) boolean arrays."""
        if level not in ("muscle", "element"):
            raise ValueError(f"level must be 'muscle' or 'element', got {level!r}")
        f, m = self.muscle_hcf_n, self.muscle_moment_nm
        if level == "muscle":
            f, m = self.by_group(f), self.by_group(m)
        force, moment = np.linalg.norm(f, axis=2), np.linalg.norm(m, axis=2)
        hcf = np.linalg.norm(self.hcf_n, axis=1)[:, None]
        pulling = force >= min_force_bw * self.body_weight_n
        with np.errstate(invalid="ignore", divide="ignore"):
            lever = np.where(pulling, moment / np.where(pulling, force, 1.0), np.inf)
        first = pulling & (force >= hcf_fraction * hcf) & (lever < 1e-3 * lever_mm)
        net = np.abs(self.net_moment_nm)
        assessed = net >= min_net_fraction * net.max(axis=0)  # (T, 3)
        second = pulling[:, :, None] & assessed[:, None] & (np.abs(m) > net[:, None])
        return first, second


def _to_frame(vectors: np.ndarray, rotations: np.ndarray, frame: str) -> np.ndarray:
    """Pelvis-frame vectors (T, ..., 3) into ``frame`` (the femur: R_k^T v)."""
    if frame == "pelvis":
        return vectors
    if vectors.ndim == 2:
        return np.einsum("kji,kj->ki", rotations, vectors)
    return np.einsum("kji,kmj->kmi", rotations, vectors)


def muscle_contributions(problem: Problem, res: Results, *, frame: str = "pelvis") -> Contributions:
    """Contributions of every hip-crossing muscle element, the GRF, gravity and inertia.

    Parameters
    ----------
    problem : the problem that was solved (for each instant's loads).
    res : its results (any mode; the head translation counts only in coupled mode).
    frame : ``"pelvis"`` or ``"femur"``.
    """
    if frame not in FRAMES:
        raise ValueError(f"unknown frame {frame!r}; expected one of {FRAMES}")
    loads = stance_instant_loads(problem)
    if len(loads) != res.n_instants:
        raise ValueError(f"{len(loads)} instants in the problem, {res.n_instants} in the results")
    muscles = problem.model.muscle_set
    hip = np.asarray(muscles.crosses_hip, dtype=bool)
    c0 = np.zeros(3)
    if problem.cartilage is not None:
        c0 = np.asarray(problem.cartilage.head_centre_m, dtype=float)
    n, m = res.n_instants, int(hip.sum())
    muscle_f, muscle_m = np.zeros((n, m, 3)), np.zeros((n, m, 3))
    grf, gravity, inertia = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))
    rotations = np.zeros((n, 3, 3))
    for k, ld in enumerate(loads):
        u = res.translation_m[k] if res.mode == "coupled" else np.zeros(3)
        leg = ld.leg_points_m[:, hip] + u[:, None]
        rel = ld.pelvis_points_m[:, hip] - leg
        force = rel / np.linalg.norm(rel, axis=0) * res.forces_n[k, hip]  # F_i, 3 x M
        muscle_f[k] = -force.T
        muscle_m[k] = np.cross(leg - (c0 + u)[:, None], force, axis=0).T
        grf[k], gravity[k] = -ld.grf_n, -ld.leg_weight_n
        inertia[k] = 0.0 if ld.inertial_force_n is None else -ld.inertial_force_n
        rotations[k] = ld.femur_rotation
    # the ligaments' tension at the reported translation (in the uncoupled route the contact
    # force is the cartilage's share, R + F_lig(0) - F_lig(u))
    ligament = None if res.ligament_resultant_n is None else -res.ligament_resultant_n
    net = muscle_m.sum(axis=1)
    if muscles.ligaments is not None:  # the capsule's moment about the head centre
        from hipocp.muscles.ligaments import ligament_forces

        for k, ld in enumerate(loads):
            u = res.translation_m[k] if res.mode == "coupled" else np.zeros(3)
            tension, e = ligament_forces(
                muscles.ligaments,
                ld.ligament_pelvis_points_m,
                ld.ligament_femur_points_m,
                translation_m=u,
            )
            arm = ld.ligament_femur_points_m - c0[:, None]
            net[k] += np.cross(arm, e * tension, axis=0).sum(axis=1)
    if res.reserve_nm is not None:
        net = net + res.reserve_nm[:, :3]
    names = tuple(np.array(muscles.muscle_names)[hip])
    groups = tuple(np.array(muscles.muscle_groups)[hip])
    return Contributions(
        frame=frame,
        stance_pct=res.stance_pct,
        body_weight_n=res.body_weight_n,
        muscle_names=tuple(str(x) for x in names),
        muscle_groups=tuple(str(x) for x in groups),
        muscle_hcf_n=_to_frame(muscle_f, rotations, frame),
        grf_n=_to_frame(grf, rotations, frame),
        gravity_n=_to_frame(gravity, rotations, frame),
        inertia_n=_to_frame(inertia, rotations, frame),
        hcf_n=res.hcf_femur_n if frame == "femur" else res.hcf_pelvis_n,
        muscle_moment_nm=_to_frame(muscle_m, rotations, frame),
        net_moment_nm=_to_frame(net, rotations, frame),
        ligament_n=None if ligament is None else _to_frame(ligament, rotations, frame),
    )


def contribution_rows(con: Contributions, **flag_options) -> list[list]:
    """Long table rows: instant, element, part, HCF contribution (BW), moment (N·m), flags."""
    first, second = con.flags(level="element", **flag_options)
    bw = con.body_weight_n
    rows = []
    for k, pct in enumerate(con.stance_pct):
        for i, (name, group) in enumerate(zip(con.muscle_names, con.muscle_groups, strict=True)):
            f, mo = con.muscle_hcf_n[k, i] / bw, con.muscle_moment_nm[k, i]
            rows.append(
                [k, float(pct), name, group, *f.tolist(), float(np.linalg.norm(f))]
                + mo.tolist()
                + [int(first[k, i]), int(second[k, i].any())]
            )
    return rows


CONTRIBUTION_HEADER = (
    ["instant", "stance_pct", "element", "muscle"]
    + [f"hcf_contribution_{a}_bw" for a in AXES]
    + ["hcf_contribution_mag_bw"]
    + [f"moment_{a}_nm" for a in AXES]
    + ["criterion_1_large_hcf_small_moment", "criterion_2_moment_exceeds_net"]
)


def flag_summary(con: Contributions, **flag_options) -> list[dict]:
    """Per muscle part: peak HCF contribution (BW), peak moment (N·m), smallest effective lever
    while pulling (mm) and the number of instants meeting each criterion (parts' sums)."""
    first, second = con.flags(level="muscle", **flag_options)
    f, m = con.by_group(con.muscle_hcf_n), con.by_group(con.muscle_moment_nm)
    force, moment = np.linalg.norm(f, axis=2), np.linalg.norm(m, axis=2)
    bw = con.body_weight_n
    rows = []
    for j, g in enumerate(con.group_names):
        pulling = force[:, j] >= flag_options.get("min_force_bw", 0.01) * bw
        lever = moment[pulling, j] / force[pulling, j] if pulling.any() else np.array([np.nan])
        rows.append(
            {
                "muscle": g,
                "elements": con.muscle_groups.count(g),
                "peak_hcf_contribution_bw": float(force[:, j].max() / bw),
                "peak_moment_nm": float(moment[:, j].max()),
                "min_lever_mm": float(1e3 * lever.min()),
                "instants_criterion_1": int(first[:, j].sum()),
                "instants_criterion_2": int(second[:, j].any(axis=1).sum()),
                "criterion_2_axes": "".join(a for i, a in enumerate(AXES) if second[:, j, i].any()),
            }
        )
    return rows
