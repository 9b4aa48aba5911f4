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
    "CellNetwork": "tissues.network",
    "CellComplex": "tissues.geometry",
    "chain": "tissues.lattices",
    "square_lattice": "tissues.lattices",
    "hex_lattice": "tissues.lattices",
    "cubic_lattice": "tissues.lattices",
    "voronoi_tissue": "tissues.voronoi",
    "from_networkx": "tissues.graphs",
    "from_label_image": "tissues.label_image",
    "read_label_image": "tissues.label_image",
    "draw_tissue": "io.drawing",
    "write_vtk": "io.export",
    "write_vertex_vtk": "io.export",
    "Tissue": "tissue",
    "TissueResult": "tissue",
    "SteadyState": "tissue",
    "IntegrationError": "tissue",
    "ConservationWarning": "tissue",
    "VertexTissue": "vertex",
    "VertexResult": "vertex",
    "LossOfStability": "vertex",
    "save_result": "io.storage",
    "load_result": "io.storage",
}

__all__ = sorted(_PUBLIC) + ["__version__"]


__getattr__, __dir__ = lazy_exports('cellnet', _PUBLIC, globals())
