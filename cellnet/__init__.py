"""cellnet: networks of Lockhart cells that grow by taking up water (DESIGN.md §2.1-2.2).

Public names are imported lazily so that ``import cellnet`` stays cheap (no numba compile,
no scipy) until a name is used.
"""
from importlib import import_module

__version__ = "0.1.0"

_PUBLIC = {
    "LockhartCell": "cell",
    "CellResult": "cell",
    "CellNetwork": "network",
    "chain": "network",
    "square_lattice": "network",
    "hex_lattice": "network",
    "cubic_lattice": "network",
    "voronoi_tissue": "network",
    "from_networkx": "network",
    "Tissue": "tissue",
    "TissueResult": "tissue",
    "SteadyState": "tissue",
    "IntegrationError": "tissue",
    "ConservationWarning": "tissue",
    "save_result": "storage",
    "load_result": "storage",
}

__all__ = sorted(_PUBLIC) + ["__version__"]


def __getattr__(name):
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module 'cellnet' has no attribute {name!r}")
    value = getattr(import_module(f"cellnet.{module}"), name)
    globals()[name] = value
    return value


def __dir__():
    return __all__
