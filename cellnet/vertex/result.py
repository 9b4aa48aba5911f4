"""What a vertex run returns (:class:`VertexResult`) and the error of a tissue that loses
its stability (:class:`LossOfStability`)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from cellnet.numerics.results import RunResult
from cellnet.tissue import IntegrationError


# -- results -------------------------------------------------------------------------------
@dataclass
class VertexResult(RunResult):
    """Trajectory of a :meth:`VertexTissue.simulate` run (time-first arrays).

    Attributes
    ----------
    t : ndarray (n_t,)
        Output times (time).
    vertices : ndarray (n_t, n_vertices, 2)
        Vertex positions (length), on the equilibrium manifold (Newton-polished).
    volume, pressure, water_potential, osmotic_pressure : ndarray (n_t, n_cells)
        Water volumes (length^2, unit thickness) and pressures (pressure).
    rest_length, wall_length, wall_strain, tension : ndarray (n_t, n_walls)
        Rest lengths and current lengths (length), elastic strains ``l/L - 1`` (-) and
        tensions ``Y e`` (force per unit thickness).
    stats : dict
        ``steps``, ``rejected_steps``, ``factorisations``, ``linear_solves``,
        ``rhs_evaluations``, ``jacobian_evaluations``, ``newton_iterations`` (initial state
        and output polishing), ``exchanged_volume``, ``water_balance_error`` (relative),
        ``equilibrium_residual`` (largest scaled residual at an output, after polishing),
        ``step_residual`` (largest scaled residual of the integrator's own state after an
        accepted step: the DAE's local error in the constraints), ``method``,
        ``linear_solver``, ``compile_seconds``, ``run_seconds``, ``unknowns``, and the split
        of the run time (seconds): ``analysis_seconds`` (pattern and ordering, once per
        topology), ``assembly_seconds`` (Jacobians and stage matrices),
        ``factor_seconds`` (numeric LU of the stage matrices), ``solve_seconds``.
    success : bool
    message : str
    cell_vertices : list of int arrays
        Each cell's counter-clockwise vertex cycle (indices into ``vertices``); after
        divisions, one such list per output time.
    n_cells : ndarray (n_t,) of int
        Number of cells at each output (changes with division; the fields are then lists of
        per-output arrays, as in :class:`cellnet.TissueResult`).
    wall_vertices : (n_walls, 2) int array
        The two vertices of each wall (indices into ``vertices``); after divisions, one such
        array per output time.
    topology : ndarray (n_t,) of int
        The topology of each output, numbered from 0 (a new one after each division): the
        outputs with the same number share their cells, walls and vertex numbering.
    """

    t: np.ndarray
    vertices: np.ndarray
    volume: np.ndarray
    pressure: np.ndarray
    water_potential: np.ndarray
    osmotic_pressure: np.ndarray
    rest_length: np.ndarray
    wall_length: np.ndarray
    wall_strain: np.ndarray
    tension: np.ndarray
    cell_vertices: list = field(default_factory=list)
    n_cells: np.ndarray = None
    wall_vertices: object = None
    topology: np.ndarray = None

    @property
    def divided(self):
        """True when cells divided during the run (the fields are then per-output lists)."""
        if self.topology is not None:  # a result read back may lack volume, never topology
            return bool(np.unique(self.topology).size > 1)
        return isinstance(self.volume, list)

    def polygons(self, i):
        """The cells at output ``i`` as a list of ``(m_c, 2)`` vertex arrays (for drawing,
        e.g. with ``matplotlib.collections.PolyCollection``)."""
        X = self.vertices[i]
        cycles = self.cell_vertices[i] if self.divided else self.cell_vertices
        return [X[c] for c in cycles]

    def walls(self, i):
        """The walls at output ``i`` as segments, ``(n_walls, 2, 2)`` (end points)."""
        wv = self.wall_vertices[i] if self.divided else self.wall_vertices
        return np.asarray(self.vertices[i])[np.asarray(wv)]


class LossOfStability(IntegrationError):
    """The tissue left the stable regime: a wall lost its tension, a cell folded, or the
    equilibrium Jacobian became singular. ``.partial`` holds the result so far."""
