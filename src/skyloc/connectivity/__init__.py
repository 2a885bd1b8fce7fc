"""Directional-antenna meshes (ch. 6): DF-RGG / DI-RGG random graphs and their connectivity.

See :mod:`skyloc.connectivity.graphs` (models and builders) and
:mod:`skyloc.connectivity.components` (largest component, union–find); the gain functions and
optimal powers are in :mod:`skyloc.model.gain`.
"""

from .components import (
    ConnectivityResult,
    UnionFind,
    component_labels,
    component_labels_reference,
    connectivity,
    largest_component_fraction,
)
from .graphs import (
    BUILDERS,
    DISC_RADIUS,
    BeamParams,
    Mesh,
    canonical_edges,
    df_rgg,
    di_rgg,
    edges_brute,
    edges_fast,
    edges_naive,
    iter_edges,
    link_mask_reference,
    omni_rgg,
    sample_mesh,
)

__all__ = [
    "BUILDERS",
    "DISC_RADIUS",
    "BeamParams",
    "ConnectivityResult",
    "Mesh",
    "UnionFind",
    "canonical_edges",
    "component_labels",
    "component_labels_reference",
    "connectivity",
    "df_rgg",
    "di_rgg",
    "edges_brute",
    "edges_fast",
    "edges_naive",
    "iter_edges",
    "largest_component_fraction",
    "link_mask_reference",
    "mesh_connectivity",
    "omni_rgg",
    "sample_mesh",
]


def mesh_connectivity(mesh: Mesh, method: str = "fast") -> ConnectivityResult:
    """Build ``mesh``'s graph chunk by chunk and return its component summary."""
    return connectivity(mesh.m, iter_edges(mesh, method))
