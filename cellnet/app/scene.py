"""Scenes: a run described as data, validated in full before any work starts.

A scene is a nested dict, or a TOML file with the same tables. The top-level key ``model``
picks what is run (default ``"chain"``); ``name`` and ``description`` are free text; a
``[sweep]`` table turns the scene into a parameter grid (``cellnet sweep``)::

    [sweep]                      # "table.key" = [values]: the Cartesian product of the lists
    "parameters.k" = [0.5, 1.0, 2.0]
    "run.t_end" = [1.0, 3.0]

Every model but ``comparison`` can be swept (a validity study is its own sweep). Refused,
naming the swept key: ``self-similar.k`` and ``tip.k`` (the model's own list of ``k``: each
point solves all of them), ``cylinder.dynamic`` (a sweep's points are all steady or all
dynamic) and the dynamic cylinder keys on a steady cylinder. Each point runs as ``cellnet
run`` would run it; :mod:`cellnet.app.sweep` gathers summaries and final profiles into one
file.

``model = "chain"`` (the default; the competition problem of Sec. 3.2, discretely)::

    [chain]                      # geometry: n cells of length cell_length along x
    n = 400
    cell_length = 1.0            # length
    [parameters]
    E = 1.0                      # modulus left of the step (pressure)
    eta = 0.3                    # softening: E = E (1 - eta) right of the step (-)
    step_position = 0.5          # fraction of the chain where the step sits
    tau = 1.0                    # time
    eps_star = 0.0               # strain threshold (-)
    lh_over_l = 10.0             # hydromechanical length in cells: sets kappa
    k = 1.0                      # bulk exchange rate (1/(time pressure))
    psi_star = 0.05              # bulk source water potential (pressure)
    pi = 0.0                     # osmotic pressure (pressure)
    growth = "linear"            # or "green"
    [physics]                    # optional
    osmolytes = "fixed"          # or "conserved"
    division = false
    [run]
    t_end = 3.0                  # time
    n_output = 61
    rtol = 1e-6
    strain0 = 0.025
    [output]                     # optional: what is stored
    fields = ["volume", "grown_volume", "pressure", "water_potential", "osmotic_pressure"]
    times = 61                   # a count of uniform times on [0, t_end], or a list of times

``kappa`` follows from ``L_h = sqrt(K E tau)`` with the chain permeability ``K = kappa l``
(``l`` the cell length): ``kappa = (lh_over_l l)^2 / (l E tau)``.

``model = "network"`` (any cellnet geometry and the full :class:`cellnet.Tissue`)::

    [network]                    # a tissue source (cellnet.tissues.sources)
    kind = "square"              # square | hex | cubic | voronoi | chain | label_image
    nx = 20                      # square, hex, cubic (and ny; nz for cubic)
    spacing = 1.0                # square, hex, cubic, chain (length)
    periodic = false
    # voronoi: n (cells), box = [lx, ly], seed, lloyd_iterations; chain: n, spacing;
    # label_image: path, spacing, background, outline_tolerance
    [parameters]                 # each: a number, a per-cell list (kappa: per wall), or a field
    E = {type = "step", axis = 0, at = 10.0, left = 1.0, right = 0.7}
    tau = 1.0                    # inf: no growth
    eps_star = 0.0
    kappa = {type = "random", low = 1.0, high = 3.0, seed = 4}
    k = 0.0
    psi_star = 0.0
    pi = 0.0
    kappa_outer = {type = "exponential", axis = 0, origin = 0.0, base = 0.0,
                   amplitude = 1.0, length = 5.0}   # base + amplitude exp(-(x - origin)/length)
    psi_outer = 0.0
    [physics]
    growth = "linear"            # or "green"
    osmolytes = "fixed"          # or "conserved"
    division = false             # kind = "chain" only
    [run]                        # t_end, n_output, rtol, strain0
    [output]                     # fields, times (as for the chain)

Fields are functions of the cell position (of the wall midpoint for ``kappa``): ``step``
(``left`` where ``x[axis] < at``, else ``right``), ``exponential``
(``base + amplitude exp(-(x[axis] - origin)/length)``) and ``random`` (uniform on
``[low, high)``, reproducible through ``seed``). Regions give ``inside`` and ``outside``
values (:mod:`cellnet.app.regions`): ``labels`` (a list of segmentation labels), ``disc``,
``ball``, ``box``, ``ellipse`` (cell centres inside) and ``image`` (a second label image's
zones, by majority of each cell's pixels)::

    E = {type = "labels", labels = [12, 40], inside = 0.5, outside = 1.0}
    E = {type = "disc", centre = [30.0, 12.0], radius = 8.0, inside = 0.5, outside = 1.0}

Label images are indexed ``(row, col) = (y, x)`` (3D ``(z, y, x)``), ``spacing`` in the same
order; positions are ``(x, y[, z])`` with ``y`` down the rows (:doc:`/conventions`).

``[units]`` (chain, network, vertex and field models) names the units of the scene's numbers,
stored as CF ``units`` attributes on every variable::

    [units]
    length = "um"
    time = "s"
    pressure = "MPa"

``model = "rod"`` (:class:`continuum.Rod`, nondimensional: ``L_h``, ``tau``, ``E0``)::

    [rod]
    domain = [-10.0, 10.0]       # material extent S0 (L_h)
    n_cells = 200
    growth = "linear"            # or "green"
    hydraulics = "eulerian"      # or "cellular"
    left = "no-flux"             # or {type = "dirichlet", psi = 0.1}
    right = {type = "robin", coefficient = 1.0, psi = 0.1}
    [parameters]                 # number, per-cell list or field of S0 (axis 0)
    stiffness = {type = "step", at = 0.0, left = 1.0, right = 0.7}   # f(S0), E0
    permeability = 1.0
    k = 1.0
    p_star = 0.1
    eps_star = 0.1
    [run]                        # t_end, n_output, rtol, strain0, method
    [output]
    fields = ["p", "eps", "s", "v"]
    times = 11

``model = "cylinder"`` (the steady stem of Sec. 4, :meth:`continuum.Cylinder.steady`)::

    [cylinder]
    A = 1.0                      # reference radius (L_h)
    dtau = 0.5                   # tau_z(R) = 1 + dtau (R/A)^2
    p_a = 0.3
    mu = 1.0
    lam = 1.0
    alpha_star = 1.0
    xi_f = 0.0
    n_points = 101               # profile points from the axis to the surface
    [map]                        # optional: continuum.steady_map over a grid
    A = [0.5, 1.0, 2.0]
    dtau = [0.0, 0.5, 1.0]
    processes = 1
    [output]
    fields = ["R", "r", "p", "t_r", "t_theta", "t_z", "T_z"]

``model = "cylinder"`` with ``dynamic = true`` (the growing stem of Sec. 4.3.2,
:meth:`continuum.Cylinder.simulate`; no ``[map]``)::

    [cylinder]                   # A, dtau, p_a, mu, lam, alpha_star, xi_f as above
    dynamic = true
    t_end = 30.0                 # tau0 (default 30)
    n_output = 301               # uniform output times (default: 0.1 apart)
    N = 12                       # Chebyshev intervals, >= 4 (default 12)
    tau_r = 10.0                 # radial and hoop growth times (default 10; inf: off)
    tau_theta = 10.0
    rtol = 1e-6

The dynamic keys are refused without ``dynamic = true``. Output spacing: coarser output
times broke the water balance of ``Cylinder.simulate`` (measured), so they are refused; a
water-balance warning of the run makes it a numerical failure (exit code 3).

``model = "self-similar"`` (Fig. 2: :func:`continuum.self_similar` across a stiffness step
``f = 1 | 1 - eta`` and :func:`continuum.competition_asymptotic`, for each ``k``)::

    [self-similar]
    k = [1.0, 3.0, 5.0]          # 1/tau, each > 0
    eta = 0.3
    p_star = 0.15                # >= eps_star (the first-order solution needs it)
    eps_star = 0.1
    domain = [-20.0, 20.0]       # L_h, s_left < 0 < s_right
    tol = 1e-8
    kinematics = "linear"        # or "exact"
    growth = "linear"            # or "green"

Stored: ``k`` and, per ``k[i]``, ``k<i>/s, p, v, dv`` (collocation nodes) and
``k<i>/p_asymptotic`` at the same ``s``.

``model = "tip"`` (Fig. 3: :func:`continuum.tip_growth`, full and first order, for each
``k``)::

    [tip]
    k = [0.1, 1.0, 10.0]         # 1/tau, each > 0
    eta = 0.5
    sigma = 1.0                  # L_h
    eps_star = 0.1
    p_star = 0.095               # < eps_star
    threshold = "exact"          # or "linear" (first-order solution)
    s_max = 8.0                  # first-order profiles on n_points of [0, s_max]
    n_points = 401
    tol = 1e-8

Stored: ``k``, ``Sigma_full``, ``Sigma_asymptotic``, ``v_inf_full``, ``v_inf_asymptotic``,
``v_far_full`` (per ``k``) and ``k<i>/full/{s,p,eps,v}``, ``k<i>/asymptotic/{s,p,eps,v}``.

``model = "sphere"`` (Fig. 8(b): :meth:`continuum.Sphere.simulate`)::

    [sphere]
    A = 0.03                     # inner and outer reference radii (L_h), B > A
    B = 0.1
    pi_a = 0.2
    psi_a = 0.0
    k_b = 0.5
    psi_ev = 0.0
    alpha_star = 1.0
    mu = 1.0
    lam = 1.0
    D = 1.0
    tau_r = 1.0
    tau_theta = 1.0
    osmolytes = "quasi-steady"   # or "transient"
    N = 24                       # material cells, >= 4
    initial = "elastic"          # or "uniform"
    method = "BDF"               # or "Radau", "LSODA"
    [run]
    t_end = 80.0
    n_output = 81
    rtol = 1e-6
    [output]
    fields = ["r", "p", "pi", "psi", "T_r", "T_theta"]   # also t_r, t_theta, alpha_*, gamma_*
    times = 81

``model = "comparison"`` (a validity study, :func:`homogenisation.compare.run_validity_study`)::

    [comparison]
    study = "competition"        # any of homogenisation.studies.STUDIES: competition, tip,
    quick = true                 # disc, tissue, vertex, field
    # the study's own knobs (its entry in the table of studies), e.g. etas, hs, k, p_star,
    # eps_star, half_length for the competition; tissue = "SCENE" for the tissue study

``model = "vertex"`` (:class:`cellnet.VertexTissue`, a bounded 2D tissue)::

    [network]                    # a tissue source (cellnet.tissues.sources): hex, square,
    kind = "hex"                 # voronoi (2D box) or label_image (with outline_tolerance)
    nx = 6
    ny = 6
    [parameters]                 # numbers, per-cell lists or fields (walls: their cells' mean)
    Y = 1.0                      # wall modulus
    tau = 1.0
    e_star = 0.0
    kappa = 1.0                  # and k, psi_star, pi, kappa_outer, psi_outer
    [physics]
    osmolytes = "fixed"          # or "conserved"
    outer_wall_factor = 1.0
    division = false
    [run]                        # t_end, n_output, rtol, strain0 (> 0: walls in tension)
    [output]
    fields = ["vertices", "volume", "pressure", "wall_strain"]

``model = "field"`` (:class:`continuum.HydraulicField` on a 2D/3D mesh)::

    [field]
    domain = "rectangle"         # "rectangle" | "box" | "disc" | "file" | "tissue"
    size = [4.0, 4.0]
    cells = [32, 32]
    tissue = {kind = "label_image", path = "builtin:meristem"}   # domain = "tissue"
    boundary = {left = {type = "robin", coefficient = 1.0, psi = 0.2}}
    [parameters]                 # E, tau, eps_star, k, psi_star, pi; K a number or a tensor
    K = 1.0
    [run]                        # t_end, n_output, rtol, strain0, method

``model = "morphoelastic"`` (:class:`continuum.MorphoelasticField`: the poromorphoelastic
field, plane strain, axisymmetric or 3D)::

    [morphoelastic]              # the [field] table's mesh keys, and
    geometry = "plane_strain"    # or "axisymmetric" (x = R)
    water = {right = {type = "robin", coefficient = 1.0, psi = 0.2}}
    mechanics = {left = "symmetry", bottom = "symmetry", top = {type = "traction",
                 value = [0.0, 0.1]}}   # free, symmetry, fixed, traction, displacement,
                                        # roller {axis}, plate {axis, force}
    [parameters]                 # mu, lam, tau, e_star (tau, e_star: or [x, y, z]), K, k,
    mu = 1.0                     # psi_star, pi
    [run]                        # t_end, n_output, rtol, p0 (initial turgor)

Every key of every model, with its default and what a value must be, is listed in the user
guide's scene reference, generated from the adapters' schemas (:doc:`/guide/scenes`).

Every scene is validated in full before any work starts (:func:`validate_scene`, then
:func:`prepare`, which builds the model objects and checks per-cell values; a run builds its
model once, ``load_scene(source, prepared=True)``); a problem raises
:class:`SceneError` naming the key as ``table.key``, its line in the TOML file when the scene
was read from one, and what was expected.

This module gathers the scene functions of the application layer in one namespace (also
importable as ``cellnet.app.scene``); each model's part lives in its adapter
(``cellnet.app.models.<model>``, listed in :mod:`cellnet.app.registry`).
"""
from __future__ import annotations

from .builtin import BUILTIN_SCENES, DEFAULT_SCENE
from .models._tissue import TISSUE_FIELDS, summarise_network
from .models.chain import summarise
from .models.cylinder import CYLINDER_FIELDS, CYLINDER_MAX_OUTPUT_STEP
from .models.network import NETWORK_KINDS
from .models.rod import ROD_FIELDS
from .models.sphere import SPHERE_FIELDS
from .outcome import Outcome
from .registry import MODELS, adapter
from .runs import compute, save_outcome, simulated_time, summary_lines
from .schema import (SceneError, boolean, boundary, choice, field_names, field_value,
                     integer, make_field, number, numbers, optional, output_times,
                     output_times_of)
from .validate import expand_sweep, key_lines, line_of, load_scene, prepare, validate_scene

__all__ = ["BUILTIN_SCENES", "DEFAULT_SCENE", "MODELS", "TISSUE_FIELDS", "ROD_FIELDS",
           "CYLINDER_FIELDS", "SPHERE_FIELDS", "CYLINDER_MAX_OUTPUT_STEP", "NETWORK_KINDS",
           "SceneError", "Outcome", "validate_scene", "expand_sweep", "load_scene",
           "key_lines", "line_of", "prepare", "compute", "save_outcome", "summary_lines",
           "simulated_time", "output_times_of", "make_field", "build_network",
           "build_tissue", "build_rod", "build_cylinder", "build_sphere", "summarise",
           "summarise_network", "number", "integer", "boolean", "choice", "numbers",
           "field_value", "boundary", "field_names", "output_times", "optional"]


def build_network(scene: dict):
    """The :class:`cellnet.CellNetwork` of a validated network (or chain) scene."""
    return adapter(scene["model"]).build_network(scene)


def build_tissue(scene: dict):
    """The :class:`cellnet.Tissue` of a validated chain or network scene."""
    return adapter(scene["model"]).build(scene)


def build_rod(scene: dict):
    """The :class:`continuum.Rod` of a validated rod scene."""
    return adapter("rod").build(scene)


def build_cylinder(scene: dict):
    """The :class:`continuum.Cylinder` of a validated cylinder scene."""
    return adapter("cylinder").build(scene)


def build_sphere(scene: dict):
    """The :class:`continuum.Sphere` of a validated sphere scene."""
    return adapter("sphere").build(scene)
