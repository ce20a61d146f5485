"""Cartilage contact: the elastic-foundation model and the surfaces it works on.

* :mod:`~hipocp.contact.foundation`: the cartilage data type, penetration, pressure laws and the
  contact state (pressures, resultant) as CasADi or numpy expressions;
* :mod:`~hipocp.contact.surfaces`: segmented cartilage layers from any meshio format,
  separated, registered and measured;
* :mod:`~hipocp.contact.checks`: checks and measurements of triangulated surfaces.

The generic lunate cartilage is in :mod:`hipocp.generic.cartilage`.
"""

from hipocp.contact.foundation import (
    LAWS,
    Cartilage,
    SurfaceMesh,
    contact_state,
    penetration,
    pressure_law,
    validate_against_head,
)

__all__ = [
    "LAWS",
    "Cartilage",
    "SurfaceMesh",
    "contact_state",
    "penetration",
    "pressure_law",
    "validate_against_head",
]
