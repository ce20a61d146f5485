r"""Cartilage surfaces from mesh files (STL, PLY, OBJ, VTK/VTU, ... through meshio).

The route from a segmented cartilage layer to a :class:`~hipocp.contact.Cartilage`:

1. :func:`read_surface`: triangles (quads split in two), duplicate vertices merged within a
   tolerance relative to the mesh size (STL stores every facet with its own vertices), lengths
   converted to metres. Nothing is dropped without a log message (logger ``"hipocp"``).
2. :func:`validate_surface`: degenerate faces, non-manifold edges (shared by more than two
   faces), inconsistent orientation (two faces traversing their shared edge in the same
   direction) and, for a surface that should be closed, holes (boundary loops). Errors name the
   file, the count and an example index.
3. :func:`fit_sphere`: algebraic least-squares sphere refined by geometric least squares.
4. :func:`split_layer` / :func:`articular_surface`: the articular face of a closed layer
   (articular face + bone-side face + rim). The acetabular articular face is the inner, concave
   sheet; its faces point towards the fitted centre. Rim faces (normals nearly tangential) and
   the bone-side sheet are dropped and reported.
5. :func:`load_cartilage` / :func:`cartilage_from_file`: read, validate, separate, fit the head
   sphere, register the fitted head centre to the model's hip joint centre and rotate the scan
   frame into the pelvis frame of hipocp (X anterior, Y superior, Z right).

Steps 2 and 3, with the ray and cup-axis measurements (:func:`radial_hits`,
:func:`opening_axis`), are in :mod:`hipocp.contact.checks`; their public names are re-exported here.

**Frames.** CT scanner coordinates are usually DICOM patient coordinates, LPS: x towards the
patient's left, y posterior, z superior. The pelvis frame is then

.. math:: X = -y_{LPS}\ (\text{anterior}),\quad Y = z_{LPS}\ (\text{superior}),\quad
          Z = -x_{LPS}\ (\text{right}),

the proper rotation :data:`LPS_TO_PELVIS`. For the shared m1 right-hip surfaces (libhip) LPS is
the frame that fits: the right hip sits at negative x (patient's right in LPS), and the cup's
opening axis (minus the area-weighted mean of the unit directions from the fitted centre to the
face centroids) comes out anterior, inferior and lateral in the pelvis frame, as it must for a
right acetabulum; RAS would make it point medially and posteriorly. The mapping only aligns
axes: a pelvis tilted or rotated in the scanner stays tilted; pass an explicit rotation matrix
(from anatomical landmarks) to correct it. A left hip needs a mirror (a matrix with determinant
-1), which is accepted: the faces are then reversed so that the normals keep facing the head.

**Reference configuration.** With the femoral-head layer (``head_path``) the cartilage is the
two-surface contact of :func:`hipocp.contact.pair.contact_pair`: each acetabular articular
face keeps its own gap to the femoral articular face along its normal (the pair's incongruity;
a clearance is added only when ``clearance_m`` is given), its local thickness and the local
femoral normal, so a non-spherical head carries a contact moment. Without it there is nothing
to measure the gap from: every face is congruent with the head at zero translation, up to the
uniform ``clearance_m`` (default 0), and the sphere fit only fixes the head centre.

**Thickness.** With the femoral layer, the local combined thickness of every contact face is
measured along its normal (:func:`hipocp.contact.pair.layer_thickness`): acetabular layer from
the articular face back to its bone-side sheet, femoral layer from the femoral articular face
on into the head to its bone-side sheet. ``layer_thickness_m`` also reports the radial
measurements from the head centre (area-weighted means of the acetabular and femoral layers,
their sum, the gap between the articular faces, negative where they overlap, and
``fc_articular_to_ac_bone``). Without the femoral layer the thickness is a parameter, by default
the generic 4 mm.
"""

from __future__ import annotations

import inspect
import logging
import warnings
from dataclasses import dataclass, replace
from pathlib import Path

import meshio
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from hipocp.contact.checks import (  # noqa: F401  (re-exported: the mesh half of the API)
    SurfaceCheck,
    _face_components,
    _radial_cos,
    _reversed,
    _signed_volume,
    _submesh,
    check_surface,
    fit_sphere,
    opening_axis,
    radial_hits,
    validate_surface,
)
from hipocp.contact.foundation import Cartilage, SurfaceMesh, validate_against_head
from hipocp.contact.pair import _area_stats, contact_pair, layer_thickness, transformed

log = logging.getLogger("hipocp")

#: Length units of mesh files, in metres.
LENGTH_UNITS = {"mm": 1e-3, "m": 1.0}

#: DICOM patient coordinates (x left, y posterior, z superior) to the pelvis frame.
LPS_TO_PELVIS = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]])
#: RAS coordinates (x right, y anterior, z superior) to the pelvis frame.
RAS_TO_PELVIS = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
FRAMES = {"LPS": LPS_TO_PELVIS, "RAS": RAS_TO_PELVIS, "pelvis": np.eye(3)}

_SPLIT_CELLS = {"triangle": [[0, 1, 2]], "quad": [[0, 1, 2], [0, 2, 3]]}
_PLAUSIBLE_RADIUS_M = (0.010, 0.060)


# --------------------------------------------------------------------------- reading


def read_surface(
    path, *, units: str = "mm", merge_tol: float = 1e-6, file_format: str | None = None
) -> SurfaceMesh:
    """Read a triangulated surface with meshio.

    Parameters
    ----------
    path : str or Path
        Any surface format meshio reads (STL, PLY, OBJ, VTK, VTU, ...).
    units : ``"mm"`` or ``"m"``
        Length unit of the file; ``"mm"`` (the default) is that of CT-derived meshes and of the
        usual STL exports. The result is in metres.
    merge_tol : float
        Vertices closer than ``merge_tol`` times the bounding-box diagonal are merged (STL keeps
        three vertices per facet; meshio merges only the exactly equal ones).
    file_format : str, optional
        meshio format name, when the extension does not tell.

    Returns
    -------
    SurfaceMesh
        Triangle and quad cells (each quad split into two triangles with the same orientation);
        other cell types are ignored with a log message, as are vertices used by no face.
        Faces that collapse when vertices merge are kept (:func:`validate_surface` reports them
        as degenerate).

    Raises
    ------
    FileNotFoundError, ValueError
        Missing file, unreadable file, unknown units, or no triangle/quad cells.
    """
    path = Path(path)
    if units not in LENGTH_UNITS:
        raise ValueError(f"{path}: unknown units {units!r}; expected one of {tuple(LENGTH_UNITS)}")
    if not path.is_file():
        raise FileNotFoundError(f"cartilage mesh not found: {path}")
    try:
        with warnings.catch_warnings():
            # meshio probes an ASCII STL as binary first; the size check may overflow harmlessly
            warnings.filterwarnings("ignore", category=RuntimeWarning, module=r"meshio\.")
            raw = meshio.read(path, file_format=file_format)
    except meshio.ReadError as err:
        raise ValueError(f"{path}: meshio could not read it ({err})") from err
    points = np.asarray(raw.points, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"{path}: expected 3-D points, got an array of shape {points.shape}")
    blocks, ignored = [], {}
    for block in raw.cells:
        data = np.asarray(block.data)
        if block.type in _SPLIT_CELLS and len(data):
            blocks.extend(data[:, corners] for corners in _SPLIT_CELLS[block.type])
        elif len(data):
            ignored[block.type] = ignored.get(block.type, 0) + len(data)
    if not blocks:
        found = ", ".join(f"{n} {t}" for t, n in ignored.items()) or "no cells"
        raise ValueError(f"{path}: no triangle or quad cells to make a surface of ({found})")
    if ignored:
        log.warning(
            "%s: ignored non-surface cells: %s",
            path,
            ", ".join(f"{n} {t}" for t, n in ignored.items()),
        )
    faces = np.concatenate(blocks).astype(np.int64)
    if not np.all(np.isfinite(points[np.unique(faces)])):
        raise ValueError(f"{path}: non-finite vertex coordinates")
    points, faces, n_merged = _merge_vertices(points, faces, merge_tol)
    if n_merged:
        log.info(
            "%s: merged %d duplicate vertices (tolerance %g of the size)", path, n_merged, merge_tol
        )
    used = np.unique(faces)
    if len(used) < len(points):
        log.info("%s: dropped %d vertices used by no face", path, len(points) - len(used))
        remap = np.full(len(points), -1, dtype=np.int64)
        remap[used] = np.arange(len(used))
        points, faces = points[used], remap[faces]
    return SurfaceMesh(points_m=points * LENGTH_UNITS[units], faces=faces)


def _merge_vertices(points, faces, rel_tol):
    """Merge vertices within ``rel_tol`` x bounding-box diagonal; keep the first of each group,
    in the order of first appearance."""
    used = np.unique(faces)
    diag = float(np.linalg.norm(np.ptp(points[used], axis=0))) if len(used) else 0.0
    tol = rel_tol * diag
    n = len(points)
    if tol <= 0 or n < 2:
        return points, faces, 0
    pairs = cKDTree(points).query_pairs(tol, output_type="ndarray")
    if len(pairs) == 0:
        return points, faces, 0
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, labels = connected_components(graph, directed=False)
    _, first, inverse = np.unique(labels, return_index=True, return_inverse=True)
    order = np.argsort(first)
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    new_index = rank[inverse]
    return points[first[order]], new_index[faces], n - len(first)


# --------------------------------------------------------------------------- layers


@dataclass(frozen=True)
class LayerSplit:
    """A cartilage layer separated into its sheets (face indices into the input mesh).

    ``surface`` is the articular face, oriented with its normals towards the centre for the
    ``"inner"`` sheet and away from it for the ``"outer"`` sheet. Dropped: ``rim_faces``
    (normals within ``rim_cos`` of tangential), ``opposite_faces`` (the other sheet, bone side)
    and ``stray_faces`` (faces of the articular orientation outside its main patch).
    ``flipped`` tells whether the input was oriented inwards and all faces were reversed.
    ``centre_m``, ``radius_m``, ``rms_m`` are the sphere fit of all vertices of the layer;
    ``boundary_loop_lengths_m`` the lengths of the boundary loops of the articular face,
    longest first, and ``holes`` the number of them counted as holes.
    """

    surface: SurfaceMesh
    sheet: str
    centre_m: np.ndarray
    radius_m: float
    rms_m: float
    articular_faces: np.ndarray
    opposite_faces: np.ndarray
    rim_faces: np.ndarray
    stray_faces: np.ndarray
    flipped: bool
    boundary_loop_lengths_m: tuple[float, ...]
    holes: int


def split_layer(
    mesh: SurfaceMesh,
    *,
    sheet: str = "inner",
    head_centre=None,
    rim_cos: float = 0.5,
    hole_fraction: float = 0.25,
    allow_holes: bool = False,
    max_stray_fraction: float = 0.05,
    source: str = "mesh",
) -> LayerSplit:
    """Separate the articular face of a cartilage layer.

    Parameters
    ----------
    mesh : SurfaceMesh
        A closed layer (articular face + bone-side face + rim), or an open surface. It must be
        consistently oriented and free of degenerate faces and non-manifold edges.
    sheet : ``"inner"`` or ``"outer"``
        The articular face: the inner, concave sheet for the acetabulum (default), the outer,
        convex sheet for the femoral head.
    head_centre : array_like, optional
        Centre to classify the normals against (the mesh's units); default: a sphere fitted to
        all vertices.
    rim_cos : float
        Faces whose normal makes ``|cos| <= rim_cos`` with the radial direction are rim faces.
    hole_fraction : float
        An interior boundary loop shorter than ``hole_fraction`` times the longest loop is a
        hole. The lunate surface has one boundary loop (outer rim, notch and fossa contour in
        one) or two (rim and fossa contour, when the notch is bridged); a fossa contour is much
        longer than that fraction of the rim, a punched-out defect much shorter.
    allow_holes : bool
        Accept holes (the fovea capitis of the femoral head cartilage is one).
    max_stray_fraction : float
        Articular-oriented faces outside the largest connected patch are dropped when their
        area is below this fraction of it; otherwise the face is not one patch: an error.
    source : str
        Named in errors.

    Returns
    -------
    LayerSplit
    """
    if sheet not in ("inner", "outer"):
        raise ValueError(f"sheet must be 'inner' or 'outer', got {sheet!r}")
    if not 0.0 <= rim_cos < 1.0:
        raise ValueError(f"rim_cos must be in [0, 1), got {rim_cos!r}")
    chk = validate_surface(mesh, closed=False, source=source)
    used = np.unique(mesh.faces)
    fc, fr, frms = fit_sphere(mesh.points_m[used])
    centre = fc if head_centre is None else np.asarray(head_centre, dtype=float)
    cos, radius = _radial_cos(mesh, centre)
    area = mesh.areas_m2
    facing, away = cos < -rim_cos, cos > rim_cos
    rim = ~(facing | away)
    if not (facing.any() or away.any()):
        raise ValueError(f"{source}: no face normal is radial about the fitted centre")

    # orientation: outward for a closed layer (positive volume); otherwise the inner sheet is
    # the one of smaller radius; a single open sheet is oriented as asked
    if chk.closed:
        flipped = _signed_volume(mesh, centre) < 0
    else:
        a_in, a_out = area[facing].sum(), area[away].sum()
        small = max_stray_fraction * (a_in + a_out)
        if a_in > small and a_out > small:
            r_in = np.average(radius[facing], weights=area[facing])
            r_out = np.average(radius[away], weights=area[away])
            flipped = r_in > r_out
        else:  # one sheet: it is the articular face
            flipped = (a_in > a_out) != (sheet == "inner")
    if flipped:
        facing, away = away, facing
    articular = facing if sheet == "inner" else away
    opposite = away if sheet == "inner" else facing
    candidates = np.flatnonzero(articular)
    if len(candidates) == 0:
        raise ValueError(f"{source}: no face of the {sheet} sheet found")
    n_comp, labels = _face_components(mesh.faces[candidates])
    comp_area = np.bincount(labels, weights=area[candidates], minlength=n_comp)
    main = int(np.argmax(comp_area))
    stray_area = comp_area.sum() - comp_area[main]
    if stray_area > max_stray_fraction * comp_area[main]:
        raise ValueError(
            f"{source}: the {sheet} (articular) face is not one connected patch: {n_comp} "
            f"pieces, the largest {comp_area[main] / comp_area.sum():.0%} of its area"
        )
    keep = candidates[labels == main]
    stray = candidates[labels != main]
    surface = _submesh(mesh, keep)
    if flipped:  # stored faces point the wrong way round
        surface = _reversed(surface)
    loops = check_surface(surface).boundary_loops
    lengths = tuple(length for _, length in loops)
    holes = sum(1 for length in lengths[1:] if length < hole_fraction * lengths[0])
    if holes and not allow_holes:
        raise ValueError(
            f"{source}: the articular ({sheet}) face has {holes} hole(s): interior boundary "
            f"loops shorter than {hole_fraction:g} of its longest loop "
            f"({lengths[0] * 1e3:.1f} mm); fill the holes of the segmentation"
        )
    if sheet == "inner":
        validate_against_head(surface, centre, source=f"{source} (articular face)")
    else:
        validate_against_head(_reversed(surface), centre, source=f"{source} (articular face)")
    split = LayerSplit(
        surface=surface,
        sheet=sheet,
        centre_m=fc,
        radius_m=fr,
        rms_m=frms,
        articular_faces=keep,
        opposite_faces=np.flatnonzero(opposite),
        rim_faces=np.flatnonzero(rim),
        stray_faces=stray,
        flipped=bool(flipped),
        boundary_loop_lengths_m=lengths,
        holes=holes,
    )
    log.info(
        "%s: articular (%s) face %d of %d faces; dropped %d rim faces (tangential normals), "
        "%d faces of the opposite sheet, %d stray faces%s",
        source,
        sheet,
        len(keep),
        len(mesh.faces),
        len(split.rim_faces),
        len(split.opposite_faces),
        len(stray),
        "; input orientation reversed" if flipped else "",
    )
    return split


def articular_surface(
    mesh: SurfaceMesh, *, head_centre=None, source: str = "mesh", **options
) -> SurfaceMesh:
    """The articular face of a cartilage layer, normals facing the head centre (inner sheet by
    default); see :func:`split_layer` for the options and for what is dropped."""
    return split_layer(mesh, head_centre=head_centre, source=source, **options).surface


# --------------------------------------------------------------------------- registration


def frame_rotation(frame) -> np.ndarray:
    """Rotation from the scan frame into the pelvis frame: ``"LPS"``, ``"RAS"``, ``"pelvis"``
    (identity) or an orthogonal 3x3 matrix (determinant -1 for a mirrored, left hip)."""
    if isinstance(frame, str):
        if frame not in FRAMES:
            raise ValueError(
                f"unknown frame {frame!r}; expected one of {tuple(FRAMES)} or a 3x3 matrix"
            )
        return FRAMES[frame].copy()
    rot = np.asarray(frame, dtype=float)
    if rot.shape != (3, 3) or not np.allclose(rot @ rot.T, np.eye(3), atol=1e-9):
        raise ValueError(f"frame must be an orthogonal 3x3 matrix, got {rot.tolist()}")
    return rot


def _material_defaults() -> dict:
    from hipocp.generic.cartilage import generic_cartilage

    params = inspect.signature(generic_cartilage).parameters
    keys = ("thickness_m", "modulus_pa", "poisson", "law", "clearance_m", "smoothing_m")
    return {k: params[k].default for k in keys}


@dataclass(frozen=True)
class CartilageImport:
    """A cartilage read from files, with what was measured on the way (scan frame in metres
    unless the name says ``pelvis``).

    ``layer_fit`` and ``articular_fit`` are (centre, radius, rms) sphere fits of all acetabular
    vertices and of its articular face; ``head_fit`` that of the femoral head's articular face
    (or the acetabular articular fit without a femoral file). ``layer_thickness_m`` holds the
    measured acetabular and femoral layer thicknesses, the combined thickness and the gap
    between the two articular faces (negative where they overlap), each an area-weighted mean
    along rays from the head centre through the acetabular articular faces (empty without a
    femoral file). ``thickness_source`` is ``"measured"``, ``"parameter"`` or ``"default"``.
    ``pair_summary`` describes the two-surface contact (gaps, local thicknesses, faces left out;
    :func:`hipocp.contact.pair.contact_pair`) when the femoral layer is given.
    """

    cartilage: Cartilage
    source: str
    head_source: str | None
    rotation: np.ndarray
    n_faces_total: int
    split: LayerSplit
    femoral_split: LayerSplit | None
    layer_fit: tuple[np.ndarray, float, float]
    articular_fit: tuple[np.ndarray, float, float]
    head_fit: tuple[np.ndarray, float, float]
    thickness_m: float
    thickness_source: str
    layer_thickness_m: dict
    opening_axis_pelvis: np.ndarray
    pair_summary: dict | None = None

    @property
    def n_faces_articular(self) -> int:
        return self.cartilage.n_faces


def _thickness_along_rays(centre, directions, weights, sheets) -> dict:
    """Layer thicknesses (m) along rays from ``centre``: area-weighted means over the rays that
    hit every sheet involved, with the fraction of the weight they carry (``*_coverage``)."""
    r = {name: radial_hits(mesh, centre, directions) for name, mesh in sheets.items()}
    acetabular = r["ac_bone"] - r["ac_articular"]
    femoral = r["fc_articular"] - r["fc_bone"]
    values = {
        "acetabular": acetabular,
        "femoral": femoral,
        "combined": acetabular + femoral,  # the two layers, without the gap between them
        "gap": r["ac_articular"] - r["fc_articular"],
        "fc_articular_to_ac_bone": r["ac_bone"] - r["fc_articular"],
    }
    out = {}
    for name, value in values.items():
        ok = np.isfinite(value)
        out[name] = float(np.average(value[ok], weights=weights[ok])) if ok.any() else np.nan
        out[f"{name}_coverage"] = float(weights[ok].sum() / weights.sum())
    return out


def load_cartilage(
    path,
    *,
    hip_joint_centre_m=(0.0, 0.0, 0.0),
    frame="LPS",
    head_path=None,
    thickness_m: float | None = None,
    units: str = "mm",
    head_units: str | None = None,
    closed: bool = True,
    rim_cos: float = 0.5,
    hole_fraction: float = 0.25,
    check_opening: bool = True,
    max_gap_m: float = 3.0e-3,
    name: str | None = None,
    **material,
) -> CartilageImport:
    """Read an acetabular cartilage layer (and optionally the femoral-head layer) into a
    :class:`~hipocp.contact.Cartilage`, with the measurements made on the way.

    Parameters
    ----------
    path : str or Path
        Acetabular cartilage layer, closed unless ``closed=False``.
    hip_joint_centre_m : 3 floats
        Model hip joint centre in the pelvis frame; the fitted head centre is moved there.
    frame : ``"LPS"`` (default), ``"RAS"``, ``"pelvis"`` or an orthogonal 3x3 matrix
        The scan frame, mapped into the pelvis frame (X anterior, Y superior, Z right).
    head_path : str or Path, optional
        Femoral-head cartilage layer of the same hip (same scan frame). The head centre and
        radius are then fitted to its articular (outer) face, and the combined thickness is
        measured; its fovea may leave a hole in its articular face.
    thickness_m : float, optional
        Combined thickness, the same at every face; overrides the measured local thicknesses.
        Default: measured face by face with ``head_path``, else that of
        :func:`~hipocp.generic.cartilage.generic_cartilage` (4 mm).
    units, closed : passed to :func:`read_surface` / :func:`validate_surface`.
    head_units : units of ``head_path`` (default ``units``); the two layers' sphere fits must
        then agree in size, or the units disagree (an error).
    max_gap_m : passed to :func:`~hipocp.contact.pair.contact_pair`.
    rim_cos, hole_fraction : passed to :func:`split_layer`.
    check_opening : bool
        Require the cup opening axis to point inferiorly and laterally in the pelvis frame (a
        right hip in the right scan frame); ``False`` skips the check.
    name : str, optional
        Cartilage name (default: the file name).
    **material
        ``modulus_pa``, ``poisson``, ``law``, ``clearance_m``, ``smoothing_m``; defaults from
        :func:`~hipocp.generic.cartilage.generic_cartilage` (``clearance_m`` 0: with the
        femoral layer the measured gaps are used as they are, a clearance is added to them only
        when given).

    Returns
    -------
    CartilageImport
        With ``head_path``, its cartilage is the two-surface contact of
        :func:`~hipocp.contact.pair.contact_pair` (per-face gap, local thickness and femoral
        normal); without it, the acetabular articular face alone, congruent with the head at
        every face up to ``clearance_m``.
    """
    defaults = _material_defaults()
    unknown = set(material) - (set(defaults) - {"thickness_m"})
    if unknown:
        raise TypeError(f"unknown cartilage parameter(s): {sorted(unknown)}")
    source = str(path)
    rot = frame_rotation(frame)
    hjc = np.asarray(hip_joint_centre_m, dtype=float).reshape(3)

    layer = read_surface(path, units=units)
    validate_surface(layer, closed=closed, source=source)
    split = split_layer(
        layer, sheet="inner", rim_cos=rim_cos, hole_fraction=hole_fraction, source=source
    )
    layer_fit = (split.centre_m, split.radius_m, split.rms_m)
    articular_fit = fit_sphere(split.surface.points_m)
    head_fit, femoral_split, head_source = articular_fit, None, None
    sheets = {
        "ac_articular": split.surface,
        "ac_bone": _submesh(layer, split.opposite_faces),
    }
    if head_path is not None:
        head_source = str(head_path)
        head_layer = read_surface(head_path, units=units if head_units is None else head_units)
        validate_surface(head_layer, closed=closed, source=head_source)
        femoral_split = split_layer(
            head_layer,
            sheet="outer",
            rim_cos=rim_cos,
            hole_fraction=hole_fraction,
            allow_holes=True,  # the fovea capitis
            source=head_source,
        )
        head_fit = fit_sphere(femoral_split.surface.points_m)
        sheets["fc_articular"] = femoral_split.surface
        sheets["fc_bone"] = _submesh(head_layer, femoral_split.opposite_faces)
    centre, head_radius = head_fit[0], head_fit[1]
    if head_path is not None and not 0.7 < head_radius / articular_fit[1] < 1.4:
        raise ValueError(
            f"{source}, {head_source}: the mesh units disagree: the femoral articular face "
            f"fits a sphere of {head_radius:.4g} m and the acetabular one {articular_fit[1]:.4g} "
            f"m (read as units={units!r} and head_units={head_units or units!r}); the two "
            "layers of one hip have nearly the same radius"
        )
    lo, hi = _PLAUSIBLE_RADIUS_M
    for label, radius in (("acetabular articular face", articular_fit[1]), ("head", head_radius)):
        if not lo <= radius <= hi:
            raise ValueError(
                f"{head_source if label == 'head' and head_source else source}: the {label} "
                f"sphere fit has radius {radius * 1e3:.4g} mm, outside {lo * 1e3:g}-{hi * 1e3:g} "
                f"mm; are the units right (units={units!r}; scripts: --cartilage-units)?"
            )
    if head_path is not None:
        off = np.linalg.norm(centre - articular_fit[0])
        if off > 0.25 * head_radius:
            raise ValueError(
                f"{head_source}: the femoral head centre is {off * 1e3:.1f} mm from the "
                f"acetabular sphere centre of {source}; are both files of the same hip and scan?"
            )

    surface = split.surface
    rel = surface.centroids_m - centre
    dist = np.linalg.norm(rel, axis=1)
    measured = {}
    if head_path is not None:
        measured = _thickness_along_rays(centre, rel / dist[:, None], surface.areas_m2, sheets)
    if thickness_m is not None:
        thickness, how = float(thickness_m), "parameter"
    elif head_path is not None:
        if not measured["combined_coverage"] > 0.5 or not measured["combined"] > 0:
            raise ValueError(
                f"{source}, {head_source}: could not measure the combined cartilage thickness "
                f"(bone-side sheets cover {measured['combined_coverage']:.0%} of the articular "
                "face); pass thickness_m"
            )
        thickness, how = measured["combined"], "measured"
    else:
        thickness, how = float(defaults["thickness_m"]), "default"

    # register: head centre to the hip joint centre, scan axes to pelvis axes
    points = (surface.points_m - centre) @ rot.T + hjc
    faces = surface.faces if np.linalg.det(rot) > 0 else surface.faces[:, ::-1]
    mesh = SurfaceMesh(points_m=points, faces=faces)
    axis = opening_axis(mesh, hjc)
    if check_opening and not (axis[1] < 0 and axis[2] > 0):
        raise ValueError(
            f"{source}: the cup opening axis in the pelvis frame is "
            f"({axis[0]:+.2f}, {axis[1]:+.2f}, {axis[2]:+.2f}) (X anterior, Y superior, Z right); "
            f"a right acetabulum opens inferiorly (Y < 0) and laterally (Z > 0): check frame="
            f"{frame if isinstance(frame, str) else 'matrix'!r} (or pass check_opening=False)"
        )
    params = {k: material.get(k, defaults[k]) for k in defaults if k != "thickness_m"}
    pair_summary = None
    if head_path is None:
        cartilage = Cartilage(
            mesh=mesh,
            head_centre_m=tuple(float(v) for v in hjc),
            head_radius_m=float(head_radius),
            thickness_m=thickness,
            name=name or Path(path).name,
            **params,
        )
    else:
        clearance = params.pop("clearance_m")
        pair = contact_pair(
            surface,
            femoral_split.surface,
            face_thickness_m=1.0 if thickness_m is None else thickness,  # measured below
            head_centre_m=centre,
            head_radius_m=head_radius,
            clearance_m=clearance,
            max_gap_m=max_gap_m,
            source=source,
            femoral_source=head_source,
            name=name or Path(path).name,
            **params,
        )
        pair_summary = dict(pair.summary)
        scan = pair.cartilage
        if thickness_m is None:
            local, info = layer_thickness(pair, sheets["ac_bone"], sheets["fc_bone"])
            area = scan.mesh.areas_m2
            thickness = float(np.average(local, weights=area))
            scan = replace(scan, face_thickness_m=local, thickness_m=thickness)
            pair_summary["thickness_mm"] = {
                k: 1e3 * v for k, v in _area_stats(local, area).items()
            } | info
        else:
            pair_summary["thickness_mm"] = {"uniform": thickness * 1e3}
        pair_summary["thickness_source"] = how
        cartilage = transformed(scan, rot, centre, hjc)
    return CartilageImport(
        cartilage=cartilage,
        source=source,
        head_source=head_source,
        rotation=rot,
        n_faces_total=len(layer.faces),
        split=split,
        femoral_split=femoral_split,
        layer_fit=layer_fit,
        articular_fit=articular_fit,
        head_fit=head_fit,
        thickness_m=thickness,
        thickness_source=how,
        layer_thickness_m=measured,
        opening_axis_pelvis=axis,
        pair_summary=pair_summary,
    )


def cartilage_from_file(
    path,
    *,
    hip_joint_centre_m=(0.0, 0.0, 0.0),
    frame="LPS",
    head_path=None,
    thickness_m: float | None = None,
    **options,
) -> Cartilage:
    """The registered :class:`~hipocp.contact.Cartilage` of :func:`load_cartilage` (articular
    face of the acetabular layer in the pelvis frame, head centre at ``hip_joint_centre_m``);
    ``options`` as for :func:`load_cartilage`."""
    return load_cartilage(
        path,
        hip_joint_centre_m=hip_joint_centre_m,
        frame=frame,
        head_path=head_path,
        thickness_m=thickness_m,
        **options,
    ).cartilage
