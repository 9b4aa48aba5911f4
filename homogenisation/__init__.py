"""homogenisation: effective permeability of periodic cell networks (:doc:`/theory/homogenisation`).

``effective_permeability`` solves the discrete periodic cell problem, ``wiener_bounds`` gives
the arithmetic (Voigt) upper and a Reuss-type lower bound beside it, and ``lengths`` turns a
permeability into the hydromechanical length ``L_h = sqrt(K E tau)``; ``vertex_elasticity``
gives the in-plane moduli of a pressurised periodic vertex tissue (a periodic cell problem,
module ``vertex_moduli``), the elasticity of the vertex model's continuum.

Public names are imported lazily so that ``import homogenisation`` stays cheap (no scipy) until
a name is used.
"""
from cellnet._lazy import lazy_exports

_PUBLIC = {
    "effective_permeability": "permeability",
    "wiener_bounds": "permeability",
    "hydromechanical_length": "lengths",
    "chain_permeability": "lengths",
    "cells_per_hydromechanical_length": "lengths",
    "paper_parameter_estimate": "lengths",
    "anisotropy": "lengths",
    "cell_size": "lengths",
    "PrincipalLengths": "lengths",
    "measured_permeability": "measured",
    "measure_permeability": "measured",
    "voronoi_finite_size": "random_tissues",
    "random_conductance_study": "random_tissues",
    "ema_conductance": "random_tissues",
    "ema_lognormal": "random_tissues",
    "run_validity_study": "compare",
    "tip_study": "compare",
    "disc_study": "compare",
    "field_validity_study": "field_validity",
    "vertex_elasticity": "vertex_moduli",
    "VertexElasticity": "vertex_moduli",
    "honeycomb_moduli": "vertex_moduli",
    "tissue_validity_study": "tissue_validity",
    "bounded_permeability": "tissue_validity",
    "rectangular_lattice": "lattices",
    "triangular_cell_lattice": "lattices",
    "brick_lattice": "lattices",
    "bcc_lattice": "lattices",
    "move_nodes": "lattices",
    "LATTICE_PREFACTORS": "lattices",
    "prefactor_per_cell_size": "lattices",
}

__all__ = sorted(_PUBLIC)


__getattr__, __dir__ = lazy_exports('homogenisation', _PUBLIC, globals())
