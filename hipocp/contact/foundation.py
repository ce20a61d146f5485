r"""Acetabular cartilage as an elastic foundation (discrete element analysis).

Each face :math:`i` of the acetabular surface, with centroid :math:`x_i`, area :math:`A_i` and
combined cartilage thickness :math:`h`, is a spring between the acetabulum and a rigid spherical
femoral head centred at :math:`c(u) = c_0 + u`. With a congruent reference (the head touches
every face at :math:`u = 0` without load) the penetration is

.. math:: d_i(u) = |x_i - c_0| - |x_i - c(u)| - g,

with an optional radial clearance :math:`g`, and the pressure follows a law of its positive part:

* linear: :math:`p = K d / h`, :math:`K = E (1-\nu) / ((1+\nu)(1-2\nu))`;
* nonlinear: :math:`p = -K \ln(1 - d/h)` (Blankevoort et al. 1991; Bei & Fregly 2004).

The pressure acts on the head along the sphere normal, :math:`(c - x_i)/|c - x_i|`, so it passes
through the head centre (no contact moment about it for a spherical head).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property

import casadi as ca
import numpy as np

from hipocp.vocab import smooth_pos

LAWS = ("linear", "log")


@dataclass(frozen=True)
class SurfaceMesh:
    """A triangulated surface: vertices (P, 3) in metres and faces (F, 3) of vertex indices.

    Faces are ordered counter-clockwise seen from the side their normal points to.
    """

    points_m: np.ndarray
    faces: np.ndarray

    def __post_init__(self):
        pts = np.asarray(self.points_m, dtype=float)
        faces = np.asarray(self.faces)
        if pts.ndim != 2 or pts.shape[1] != 3 or not np.all(np.isfinite(pts)):
            raise ValueError(f"mesh points must be a finite (P, 3) array, got shape {pts.shape}")
        if faces.ndim != 2 or faces.shape[1] != 3 or not np.issubdtype(faces.dtype, np.integer):
            raise ValueError(f"mesh faces must be an integer (F, 3) array, got {faces.shape}")
        if faces.size and (faces.min() < 0 or faces.max() >= len(pts)):
            raise ValueError(
                f"mesh faces index vertices outside 0..{len(pts) - 1} "
                f"(min {faces.min()}, max {faces.max()})"
            )
        object.__setattr__(self, "points_m", pts)
        object.__setattr__(self, "faces", faces.astype(np.int64))

    @cached_property
    def centroids_m(self) -> np.ndarray:
        return self.points_m[self.faces].mean(axis=1)

    @cached_property
    def _cross(self) -> np.ndarray:
        a, b, c = (self.points_m[self.faces[:, k]] for k in range(3))
        return np.cross(b - a, c - a)

    @cached_property
    def areas_m2(self) -> np.ndarray:
        return 0.5 * np.linalg.norm(self._cross, axis=1)

    @cached_property
    def normals(self) -> np.ndarray:
        n = self._cross
        return n / np.linalg.norm(n, axis=1, keepdims=True)


def validate_against_head(mesh: SurfaceMesh, head_centre_m, *, source: str = "mesh") -> None:
    """Check that a cartilage surface can bear on a head at ``head_centre_m``.

    Raises ``ValueError`` naming ``source`` for degenerate (zero-area) faces and for normals that
    do not face the head centre: all inward (the surface is oriented the wrong way round) or
    mixed (inconsistent orientation).
    """
    if len(mesh.faces) == 0:
        raise ValueError(f"{source}: the cartilage mesh has no faces")
    area = mesh.areas_m2
    scale = np.median(area)
    degenerate = np.flatnonzero(area <= 1e-10 * max(scale, 1e-30))
    if degenerate.size:
        raise ValueError(
            f"{source}: {degenerate.size} degenerate (zero-area) face(s), first at index "
            f"{degenerate[0]}"
        )
    towards_head = np.asarray(head_centre_m, dtype=float) - mesh.centroids_m
    facing = np.einsum("ij,ij->i", mesh.normals, towards_head) > 0
    if not facing.any():
        raise ValueError(
            f"{source}: all face normals point away from the femoral head (inward-facing "
            "surface); reverse the vertex order of the faces"
        )
    if not facing.all():
        bad = np.flatnonzero(~facing)
        raise ValueError(
            f"{source}: inconsistent face orientation: {bad.size} of {len(facing)} normals "
            f"point away from the femoral head (first at face {bad[0]})"
        )


@dataclass(frozen=True)
class Cartilage:
    """Acetabular cartilage surface, femoral head and elastic-foundation law.

    Parameters
    ----------
    mesh : acetabular surface, pelvis frame, normals facing the head.
    head_centre_m : head centre at zero translation (the hip joint centre), pelvis frame.
    head_radius_m : femoral head radius (for reporting and mesh checks).
    thickness_m : combined (acetabular + femoral) cartilage thickness h.
    modulus_pa, poisson : Young's modulus E and Poisson's ratio of the cartilage.
    law : ``"linear"`` or ``"log"``.
    clearance_m : radial clearance g at zero translation (0 for a congruent reference).
    smoothing_m : width of the smooth positive part inside the NLP.
    """

    mesh: SurfaceMesh
    head_centre_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    head_radius_m: float = 0.025
    thickness_m: float = 0.004
    modulus_pa: float = 12.0e6
    poisson: float = 0.45
    law: str = "linear"
    clearance_m: float = 0.0
    smoothing_m: float = 1.0e-7
    name: str = "cartilage"

    def __post_init__(self):
        if self.law not in LAWS:
            raise ValueError(f"unknown contact law {self.law!r}; expected one of {LAWS}")
        for key in ("thickness_m", "modulus_pa", "smoothing_m", "head_radius_m"):
            value = getattr(self, key)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"cartilage {key} must be positive, got {value!r}")
        if not 0 <= self.poisson < 0.5:
            raise ValueError(f"cartilage poisson must be in [0, 0.5), got {self.poisson!r}")
        validate_against_head(self.mesh, self.head_centre_m, source=self.name)

    @property
    def aggregate_modulus_pa(self) -> float:
        """:math:`K = E (1-\\nu) / ((1+\\nu)(1-2\\nu))`."""
        nu = self.poisson
        return self.modulus_pa * (1 - nu) / ((1 + nu) * (1 - 2 * nu))

    @property
    def dome_direction(self) -> np.ndarray:
        """Unit vector from the head centre towards the area-weighted centre of the surface."""
        rel = self.mesh.centroids_m - np.asarray(self.head_centre_m, dtype=float)
        rel /= np.linalg.norm(rel, axis=1, keepdims=True)
        v = (self.mesh.areas_m2[:, None] * rel).sum(axis=0)
        return v / np.linalg.norm(v)

    def translation_guess(self, force_on_head_n=None) -> np.ndarray:
        """A start for the head translation (m) that brings some faces into contact: past the
        clearance by a tenth of the thickness, against ``force_on_head_n`` when given,
        towards the dome otherwise."""
        if force_on_head_n is not None and np.linalg.norm(force_on_head_n) > 0:
            direction = -np.asarray(force_on_head_n) / np.linalg.norm(force_on_head_n)
        else:
            direction = self.dome_direction
        return (self.clearance_m + 0.1 * self.thickness_m) * direction

    @property
    def n_faces(self) -> int:
        return len(self.mesh.faces)

    def with_thickness(self, thickness_m: float) -> Cartilage:
        return replace(self, thickness_m=thickness_m)

    def with_modulus(self, modulus_pa: float) -> Cartilage:
        return replace(self, modulus_pa=modulus_pa)


def pressure_law(d, *, law: str, thickness, k_aggregate):
    """Pressure (Pa) of a non-negative penetration ``d`` (m); numpy or CasADi."""
    if law == "linear":
        return k_aggregate * d / thickness
    if law == "log":
        log = ca.log if isinstance(d, (ca.SX, ca.MX, ca.DM)) else np.log
        return -k_aggregate * log(1 - d / thickness)
    raise ValueError(f"unknown contact law {law!r}; expected one of {LAWS}")


def penetration(cartilage: Cartilage, u, x=None):
    """Penetration :math:`d_i(u)` (m) of every face; ``u`` is a 3-vector (numpy or CasADi)."""
    x = cartilage.mesh.centroids_m if x is None else x
    c0 = np.asarray(cartilage.head_centre_m, dtype=float)
    rho = np.linalg.norm(x - c0, axis=1)
    if isinstance(u, (ca.SX, ca.MX)):
        rel = ca.DM(x.T) - ca.repmat(c0 + u, 1, x.shape[0])
        dist = ca.sqrt(ca.sum1(rel**2)).T
        return ca.DM(rho - cartilage.clearance_m) - dist, rel
    rel = (x - (c0 + np.asarray(u, dtype=float))).T
    return rho - cartilage.clearance_m - np.linalg.norm(rel, axis=0), rel


def contact_state(
    cartilage: Cartilage, u, *, smooth: bool = True, thickness=None, k_aggregate=None
):
    """Face pressures (Pa) and the force (N) and moment about the head centre (N·m) on the head.

    With ``smooth=False`` (numpy only) the exact positive part is used, as for reporting.
    ``thickness`` and ``k_aggregate`` override the cartilage's values (they may be CasADi
    parameters, so that one NLP serves several cartilage variants).
    """
    thickness = cartilage.thickness_m if thickness is None else thickness
    k_aggregate = cartilage.aggregate_modulus_pa if k_aggregate is None else k_aggregate
    d, rel = penetration(cartilage, u)
    symbolic = isinstance(u, (ca.SX, ca.MX))
    if smooth:
        d_pos = smooth_pos(d, cartilage.smoothing_m)
    else:
        d_pos = np.maximum(d, 0.0)
    p = pressure_law(d_pos, law=cartilage.law, thickness=thickness, k_aggregate=k_aggregate)
    area = cartilage.mesh.areas_m2
    if symbolic:
        dist = ca.sqrt(ca.sum1(rel**2))
        unit_to_head = -rel / ca.repmat(dist, 3, 1)
        force = unit_to_head @ (p * ca.DM(area))
        moment = ca.DM.zeros(3, 1)  # sphere normals pass through the centre
        return p, force, moment
    unit_to_head = -rel / np.linalg.norm(rel, axis=0)
    face_forces = unit_to_head * (p * area)
    force = face_forces.sum(axis=1)
    moment = np.cross(-unit_to_head, face_forces, axis=0).sum(axis=1)  # lever along the normal
    return p, force, moment
