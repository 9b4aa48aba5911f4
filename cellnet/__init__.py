"""cellnet: networks of Lockhart cells that grow by taking up water.

The models are described in :doc:`/theory/cell` and :doc:`/theory/network`.

Public names are imported lazily so that ``import cellnet`` stays cheap (no numba compile,
no scipy) until a name is used.
"""
from ._lazy import lazy_exports

__version__ = "0.1.0"

_PUBLIC = {
    "LockhartCell": "cell",
    "CellResult": "cell",
    "CellNetwork": "network",
    "CellComplex": "geometry",
    "chain": "network",
    "square_lattice": "network",
    "hex_lattice": "network",
    "cubic_lattice": "network",
    "voronoi_tissue": "network",
    "from_networkx": "network",
    "from_label_image": "label_image",
    "draw_tissue": "drawing",
    "write_vtk": "export",
    "write_vertex_vtk": "export",
    "Tissue": "tissue",
    "TissueResult": "tissue",
    "SteadyState": "tissue",
    "IntegrationError": "tissue",
    "ConservationWarning": "tissue",
    "VertexTissue": "vertex",
    "VertexResult": "vertex",
    "LossOfStability": "vertex",
    "save_result": "storage",
    "load_result": "storage",
}

__all__ = sorted(_PUBLIC) + ["__version__"]


__getattr__, __dir__ = lazy_exports('cellnet', _PUBLIC, globals())
