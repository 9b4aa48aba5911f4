r"""Validity of the continuum on the user's own tissue, 2D and 3D (:doc:`/theory/homogenisation`).

The question: *does the continuum* :class:`continuum.HydraulicField` *with the tissue's
permeability tensor describe this tissue, with these parameters, at this* ``L_h/l``?
:func:`tissue_validity_study` answers it on any bounded :class:`cellnet.Tissue` whose network has a
shape: a polygonal cell complex (lattices, Voronoi tissues, ``polygons=True`` label images),
a label image (2D or 3D, passed as ``labels``), or a mesh the user gives.

What is run
-----------
* **The network model**: the user's :class:`cellnet.Tissue` itself (every per-cell
  parameter, the outer-wall exchange), with every wall permeability ``kappa`` multiplied by
  ``s`` to set ``L_h/l`` (``K`` scales by the same ``s``; ``L_h`` by ``sqrt(s)``).
* **The continuum**: :class:`continuum.HydraulicField` on a mesh of the tissue's own outline
  (2D) or volume (3D) (:func:`tissue_mesh`): the cells cut into simplices
  (:func:`continuum.meshes.from_cell_complex`), or the label image's pixels/voxels (blocks of
  ``block`` pixels, each taking its majority label; 2 triangles per square, 6 tetrahedra per
  cube), so every element lies in one cell. Its per-node parameters are the cells' own values
  averaged with the lumped mass (a node on a wall gets the volume-weighted mean of the cells
  around it); with ``fields`` the continuum is also run on the user's smooth fields
  evaluated at the nodes. ``K`` is the tensor of :func:`bounded_permeability` times ``s``.
* **The same boundary conditions**: no flux where the network has none; the outer-wall
  exchange ``kappa_outer A_outer (psi_outer - psi)`` of each cell becomes a Robin condition on
  the mesh facets of that cell whose coefficient is scaled so that each cell exchanges
  through the same conductance ``kappa_outer A_outer`` as in the network (the staircase of a
  pixel outline is longer than the wall the network measures); ``boundary="dirichlet"``
  holds ``psi = psi_outer`` on the outline instead (a bath at the outline, as in the disc of
  ``cellnet compare disc``).
* **Compared**: at ``t_end`` (``mode="simulate"``, default ``t_end = tau``) the turgor ``p``
  and the relative growth ``G/G0`` of each cell against the continuum's ``p`` and ``g`` at the
  cell's position (its centroid; a centroid outside the mesh, as in a crescent-shaped outer
  cell, takes the mean over the cell's elements); with ``mode="steady"`` the elastic steady
  states (:meth:`cellnet.Tissue.steady_state`, :meth:`continuum.HydraulicField.steady_state`)
  are compared.

The permeability of a bounded tissue
------------------------------------
:func:`bounded_permeability`, ``method="interior"`` (default): the cell problem on the
interior. The outer layer of cells (those with an outer wall) is held at the affine
potential ``psi = x_a``, one solve per axis ``a``; the potential of the other cells solves
``sum_j g_ij (psi_j - psi_i) = 0``. On the *core* (cells at least ``depth`` walls from the
outer layer, default 2) the mean flux density ``J = (1/|core|) sum_b w_b q_b d_b`` (``q_b``
the flux across wall ``b`` along its bond ``d_b``, ``w_b = 1`` for a wall between two core
cells and ``1/2`` for a wall with one) and the mean gradient ``G`` (volume-weighted
least-squares fit of ``psi`` on the core) give the full tensor
``K = -[J_1 .. J_d] [G_1 .. G_d]^-1``, symmetrised (its asymmetry is reported). On a lattice
the affine potential solves the network exactly and ``K`` is exact; on irregular tissues it
is the finite-window estimate of the homogenised tensor, with a boundary-layer bias that
shrinks with the core.
``method="measured"``: the same averages from ``d`` independent bath-to-bath experiments
(:func:`homogenisation.measure_permeability` along each axis, what a user assembles by
hand), on the core without the bath cells.

The error and its parts (relative to the continuum's range of the quantity over the tissue)
---------------------------------------------------------------------------------------------
* ``model``: network against the *reference* continuum (interior ``K``, the cells' own
  values, Richardson-extrapolated from the mesh and its refinement): the continuum's error
  in describing this tissue. The verdict is on this error (RMS over cells of the turgor and
  of the growth, each against ``tolerance``, default :data:`DEFAULT_TOLERANCE` = 5 %).
* ``mesh``: the reference's own estimated error (a third of the coarse-fine difference).
* ``K``: the continuum with the ``measured`` tensor against the one with the ``interior``
  tensor (how much the estimator of ``K`` moves the answer).
* ``fields`` (when given): the continuum on the user's smooth fields against the one on the
  cells' values, on the refined mesh (a stiffness step drawn by the cells is jagged at cell
  scale; the smooth field's step is not); ``fields_coarse`` the same on the unrefined mesh,
  where a step sampled at the nodes also depends on whether it falls on a node line.
* ``outline`` (a label image whose network also carries its cells' polygons,
  ``from_label_image(polygons=True)``): the continuum on the polygons' outline (cells cut into
  simplices) against the one on the image's pixels, both with the cells' values.
* ``outer`` / ``inner``: the model error over the outer layer of cells and over the rest (a
  boundary layer shows as ``outer >> inner``).
* ``user``: network against the continuum a user builds by hand (measured ``K``, the smooth
  fields if given, the unrefined mesh): what the issue's hand-made comparison measured.

Why the error on one tissue need not shrink as ``L_h/l`` grows
---------------------------------------------------------------
On one tissue ``L_h/l`` grows by making ``L_h`` longer while the cells stay the same
fraction of the tissue. The homogenisation error is ``O((l/lambda)^2)`` (lattices;
``O(l/lambda)`` for irregular cells and at outlines) with ``lambda`` the shortest length on
which the solution varies: ``L_h`` while ``L_h`` is shorter than the tissue and its
stiffness pattern, then the tissue's width and the pattern's own length (a step: one cell).
Beyond that point raising ``L_h/l`` cannot reduce the error: it levels off (or rises, when
the pressure range it is measured against shrinks faster than the error). The study reports
``cells_across`` (the tissue's extent in cells) beside ``L_h/l`` and says when the error
stopped shrinking.

A 1D reduction (``cellnet compare tissue``)
-------------------------------------------
A 1D profile along an axis describes the tissue only when the continuum's solution varies
along that axis alone. :func:`tissue_validity_study` reports, for each axis, the RMS over cells of
the reference continuum's deviation from its mean over slabs one cell thick across that axis
(the error of the best possible 1D profile, relative to the range) and the variation of the
slabs' cross-section (a dome's width); when every axis's deviation exceeds the tolerance,
or the 1D study's preconditions fail (non-uniform ``tau``, ``k``, ``psi*``, ``eps*``; outer-wall
exchange), it says that a 1D reduction does not apply, and why.

Measured
--------
See :doc:`/theory/homogenisation` (section "Validity on your own tissue") for the numbers
of the lattice (order 2), the disc and the meristem with a stiffness step.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

__all__ = ["DEFAULT_TOLERANCE", "bounded_permeability", "tissue_mesh", "tissue_validity_study",
           "TissueValidity", "run_tissue_validity", "K_METHODS"]

#: Default tolerance of the verdict: RMS over cells of the turgor and growth errors, each
#: relative to the continuum's range of that quantity over the tissue.
DEFAULT_TOLERANCE = 0.05
K_METHODS = ("interior", "measured")
MODES = ("simulate", "steady")
BOUNDARIES = ("robin", "dirichlet")
#: Fields of the continuum a user may give as smooth callables of position.
FIELD_NAMES = ("E", "tau", "eps_star", "k", "psi_star", "pi")
_DEFINITION_K = {
    "interior": "cell problem on the interior: the outer layer of cells held at psi = x_a "
                "(one solve per axis), K = -J G^-1 from the mean flux density J and the "
                "fitted gradient G over the cells at least `depth` walls inside",
    "measured": "d bath-to-bath measurements (measure_permeability along each axis), "
                "K = -J G^-1 from the mean flux density and the fitted gradient over the "
                "same interior core without the bath cells",
}


# ------------------------------------------------------------------------------------------
# the permeability tensor of a bounded tissue
# ------------------------------------------------------------------------------------------

def _wall_depth(network):
    """Walls between each cell and the outer layer (cells with an outer wall: 0)."""
    import scipy.sparse as sp

    outer = np.asarray(network.outer_area) > 0
    if not outer.any():
        raise ValueError("network: no cell has an outer wall (outer_area is zero everywhere), "
                         "so the tissue has no outer layer to hold; is it bounded?")
    n = network.n_cells
    e = network.edges
    A = sp.coo_matrix((np.ones(2 * len(e)), (np.r_[e[:, 0], e[:, 1]], np.r_[e[:, 1], e[:, 0]])),
                      shape=(n, n)).tocsr()
    depth = np.full(n, -1)
    depth[outer] = 0
    front = outer.astype(float)
    k = 0
    while (depth < 0).any():
        k += 1
        reach = (A @ front) > 0
        new = reach & (depth < 0)
        if not new.any():
            break
        depth[new] = k
        front = new.astype(float)
    depth[depth < 0] = k + 1  # cells not connected to the outer layer (walls missing)
    return depth


def _window_averages(network, g, psi, core):
    """Mean flux density ``J`` and fitted gradient ``G`` of ``psi`` over the ``core`` cells."""
    i, j = network.edges[:, 0], network.edges[:, 1]
    d = network.bond_vectors()
    q = g * (psi[i] - psi[j])  # along the bond, from i to j
    w = 0.5 * (core[i].astype(float) + core[j].astype(float))
    vol = np.asarray(network.volume, float)
    J = (w * q) @ d / vol[core].sum()
    x = network.position[core]
    wt = vol[core]
    xc = x - (wt @ x) / wt.sum()
    pc = psi[core] - (wt @ psi[core]) / wt.sum()
    G = np.linalg.solve((xc.T * wt) @ xc, (xc.T * wt) @ pc)
    return J, G


def bounded_permeability(network, kappa=1.0, *, method="interior", depth=2):
    """The full permeability tensor of a bounded tissue (see the module notes).

    Parameters
    ----------
    network : cellnet.CellNetwork
        Bounded, with ``outer_area`` marking the outer layer.
    kappa : float or (n_walls,) array
        Wall permeability per unit wall area, length/(time pressure) (e.g. ``tissue.kappa``).
    method : {"interior", "measured"}
        ``"interior"``: the cell problem on the interior (the outer layer held at the affine
        potential ``psi = x_a``); ``"measured"``: ``dim`` bath-to-bath measurements
        (:func:`homogenisation.measure_permeability`). Both average over the core.
    depth : int
        The core holds the cells at least ``depth`` walls from the outer layer (``>= 1``);
        lowered while fewer than ``dim + 2`` cells are that deep, down to 0 (every cell:
        a tissue too thin for a core; the estimate then carries the outer layer's bias).

    Returns
    -------
    dict
        ``K`` ((dim, dim), length^2/(time pressure), symmetrised), ``asymmetry`` (largest
        ``|K - K^T|`` over largest ``|K|`` before symmetrising), ``method``, ``depth`` (the one
        used), ``n_core``, ``core`` (mask of cells), ``definition`` (in words).

    Raises
    ------
    ValueError
        A periodic network, an unknown ``method``, a ``depth`` < 1, a tissue with no outer
        layer, or one too thin to have a core.
    """
    from homogenisation.measured import _dirichlet_potential, _kappa_array, \
        measure_permeability

    if network.periodic:
        raise ValueError("network: bounded_permeability needs a bounded network (for a "
                         "periodic one use homogenisation.effective_permeability)")
    if method not in K_METHODS:
        raise ValueError(f"method: expected one of {K_METHODS}, got {method!r}")
    if network.dim < 1 or network.n_cells < network.dim + 2:
        raise ValueError(f"network: {network.n_cells} cells are too few to estimate a "
                         f"{network.dim}D tensor")
    if isinstance(depth, bool) or int(depth) != depth or depth < 1:
        raise ValueError(f"depth: expected an integer >= 1, got {depth!r}")
    dim = network.dim
    g = _kappa_array(network, kappa) * network.wall_area
    hops = _wall_depth(network)
    used = int(depth)
    core = hops >= used
    while core.sum() < dim + 2 and used > 0:
        used -= 1  # depth 0: a tissue too thin for a core averages over all its cells
        core = hops >= used
    Js, Gs = [], []
    for a in range(dim):
        if method == "interior":
            fixed = hops == 0
            psi = _dirichlet_potential(network, g, fixed, np.where(fixed, network.position[:, a],
                                                                   0.0))
            window = core
        else:
            dpsi = 1e-3
            res = measure_permeability(network, kappa=kappa, direction=a, dpsi=dpsi)
            psi = res["water_potential"]
            window = core & (np.abs(np.abs(psi) - 0.5 * dpsi) > 1e-12 * dpsi)
            if window.sum() < dim + 2:
                raise ValueError(f"network: the core holds {int(window.sum())} cells between "
                                 f"the baths along axis {a}; too few for method 'measured'")
            if used == 0 and not np.any(hops > 0):
                raise ValueError("network: every cell is in the outer layer; no interior")
        J, G = _window_averages(network, g, psi, window)
        Js.append(J)
        Gs.append(G)
    Jm, Gm = np.array(Js).T, np.array(Gs).T
    K = -Jm @ np.linalg.inv(Gm)
    scale = float(np.max(np.abs(K)))
    asym = float(np.max(np.abs(K - K.T))) / scale if scale > 0 else 0.0
    K = 0.5 * (K + K.T)
    if np.min(np.linalg.eigvalsh(K)) <= 0:
        raise ValueError(f"network: the {method} estimate of K is not positive definite "
                         f"(eigenvalues {np.linalg.eigvalsh(K)}); the core is too small")
    return dict(K=K, asymmetry=asym, method=method, depth=used, n_core=int(core.sum()),
                core=core, definition=_DEFINITION_K[method])


# ------------------------------------------------------------------------------------------
# the mesh of the tissue's outline or volume
# ------------------------------------------------------------------------------------------

def _image_cells(network, labels, spacing, background):
    """The cell index of each pixel (-1 outside), in (x, y[, z]) axis order, and the pixel
    size per coordinate: the array's axis order (axis d = coordinate d, or the reverse,
    (row, col) = (y, x)) is the one under which the pixel centroids are the cells'
    positions."""
    from cellnet.tissues.label_image import cell_labels

    arr = np.asarray(labels)
    if arr.ndim != network.dim:
        raise ValueError(f"labels: a {arr.ndim}D image for a {network.dim}D network")
    if not np.issubdtype(arr.dtype, np.integer):
        raise ValueError(f"labels: expected an integer image, got {arr.dtype}")
    cells = cell_labels(arr, background)
    if cells.size != network.n_cells:
        raise ValueError(f"labels: the image has {cells.size} cells, the network "
                         f"{network.n_cells}; give the image the network was read from")
    idx = np.searchsorted(cells, arr)
    fg = np.ones(arr.shape, bool) if background is None else arr != background
    idx = np.where(fg, idx, -1)
    counts = np.bincount(idx[fg], minlength=cells.size).astype(float)
    if spacing is None:
        h0 = (float(np.sum(network.volume)) / fg.sum()) ** (1.0 / arr.ndim)
        spacing = np.full(arr.ndim, h0)
    h = np.broadcast_to(np.asarray(spacing, float), (arr.ndim,)).copy()
    if not np.all(np.isfinite(h) & (h > 0)):
        raise ValueError(f"spacing: expected lengths > 0, got {spacing!r}")
    best = None
    for order in (tuple(range(arr.ndim)), tuple(reversed(range(arr.ndim)))):
        im = np.transpose(idx, order)
        hh = h[list(order)]
        centroid = np.zeros((cells.size, arr.ndim))
        for d in range(arr.ndim):
            coord = (np.arange(im.shape[d]) + 0.5) * hh[d]
            shape = [1] * arr.ndim
            shape[d] = -1
            full = np.broadcast_to(coord.reshape(shape), im.shape)
            centroid[:, d] = np.bincount(im[im >= 0], weights=full[im >= 0],
                                         minlength=cells.size) / counts
        miss = float(np.max(np.abs(centroid - network.position)))
        if best is None or miss < best[0]:
            best = (miss, im, hh)
    if best[0] > 0.5 * float(np.max(h)):
        raise ValueError(f"labels, spacing: the image's cells do not sit at the network's "
                         f"positions (off by {best[0]:.3g} at best, either axis order); "
                         "give the image and spacing the network was read from")
    return best[1], best[2]


def _block_majority(im, block):
    """Each ``block^dim`` block's majority cell index (-1 for outside) and the grid of
    blocks."""
    if block == 1:
        return im
    dim = im.ndim
    pad = [(0, (-s) % block) for s in im.shape]
    im = np.pad(im, pad, constant_values=-1)
    m = [s // block for s in im.shape]
    shape = sum(([mi, block] for mi in m), [])
    b = im.reshape(shape).transpose(list(range(0, 2 * dim, 2)) + list(range(1, 2 * dim, 2)))
    b = b.reshape(int(np.prod(m)), block ** dim)
    n = int(im.max()) + 2
    key = (np.arange(b.shape[0])[:, None] * n + (b + 1)).ravel()
    uniq, counts = np.unique(key, return_counts=True)
    blk, val = uniq // n, uniq % n - 1
    order = np.lexsort((counts, blk))
    last = np.r_[blk[order][1:] != blk[order][:-1], True]
    out = np.full(b.shape[0], -1)
    out[blk[order][last]] = val[order][last]
    return out.reshape(m)


def _pixel_mesh(im, h):
    """Simplices of the pixels/voxels with ``im >= 0`` (2 triangles per square, alternating
    diagonals; 6 tetrahedra per cube, Freudenthal) and the cell of each."""
    dim = im.ndim
    shape = np.array(im.shape)
    corner = np.arange(int(np.prod(shape + 1))).reshape(tuple(shape + 1))
    where = np.argwhere(im >= 0)
    cell = im[tuple(where.T)]

    def vert(offset):
        return corner[tuple((where + np.array(offset)).T)]

    if dim == 2:
        a, b, c, d = vert((0, 0)), vert((1, 0)), vert((1, 1)), vert((0, 1))
        flip = (where.sum(axis=1) % 2) == 1
        t1 = np.where(flip, np.stack([a, b, d]), np.stack([a, b, c]))
        t2 = np.where(flip, np.stack([b, c, d]), np.stack([a, c, d]))
        simplices = np.hstack([t1, t2]).T
        owner = np.r_[cell, cell]
    else:
        from itertools import permutations

        tets = []
        for p in permutations(range(3)):
            path = [np.zeros(3, int)]
            for axis in p:
                step = path[-1].copy()
                step[axis] = 1
                path.append(step)
            tets.append(np.stack([vert(tuple(v)) for v in path]))
        simplices = np.hstack(tets).T
        owner = np.tile(cell, 6)
    grid = np.stack(np.unravel_index(np.arange(corner.size), tuple(shape + 1)), axis=1) * h
    used = np.zeros(corner.size, bool)
    used[simplices.ravel()] = True
    renum = np.cumsum(used) - 1
    p, t = grid[used], renum[simplices]
    # positive orientation
    e = np.stack([p[t[:, k]] - p[t[:, 0]] for k in range(1, dim + 1)], axis=1)
    neg = np.linalg.det(e) < 0
    t[neg, 0], t[neg, 1] = t[neg, 1].copy(), t[neg, 0].copy()
    return p, t, owner


def tissue_mesh(network, *, labels=None, spacing=None, background=0, mesh=None, block=None,
                nodes=None):
    """A simplex mesh of the region the tissue occupies, and the cell of each element.

    Parameters
    ----------
    network : cellnet.CellNetwork
        Bounded, 2D or 3D.
    labels : array of int, optional
        The label image the network was read from (:func:`cellnet.from_label_image`); its
        pixels (or blocks of ``block`` pixels, each taking its majority label) are meshed.
        Either axis order is accepted (``axis d = coordinate d`` or ``(row, col) = (y, x)``):
        the one whose pixel centroids are the network's positions.
    spacing : float or sequence, optional
        Pixel size per array axis (length); default the isotropic size that makes the
        image's foreground the network's total volume.
    background : int or None
        The image's outside label.
    mesh : mesh, optional
        A mesh of the user's own (anything :func:`continuum.meshes.as_mesh` reads); each
        element belongs to the cell whose position is nearest its centroid.
    block : int, optional
        Pixels per block side (label images); default the smallest giving at most ``nodes``
        mesh nodes; lowered until every cell keeps a block.
    nodes : int, optional
        Target number of nodes of the mesh (before the reference's refinement): 2D 6000, 3D
        4000. Cell complexes are refined until they have at least this many.

    Returns
    -------
    dict
        ``mesh`` (skfem mesh, boundary part ``outline``), ``element_cell``, ``source`` (in
        words), ``volume_mismatch`` (mesh volume over the network's total volume, minus 1).
    """
    from scipy.spatial import cKDTree

    from continuum import meshes

    if network.periodic:
        raise ValueError("network: the tissue must be bounded (a periodic tissue has no "
                         "outline)")
    dim = network.dim
    if dim not in (2, 3):
        raise ValueError(f"network: expected a 2D or 3D tissue, got dim {dim}")
    if nodes is None:
        nodes = 6000 if dim == 2 else 4000
    if isinstance(nodes, bool) or int(nodes) != nodes or nodes < 10:
        raise ValueError(f"nodes: expected an integer >= 10, got {nodes!r}")
    if mesh is not None:
        m = meshes.as_mesh(mesh, name="mesh")
        if m.dim() != dim:
            raise ValueError(f"mesh: {m.dim()}D for a {dim}D tissue")
        centroids = m.p[:, m.t].mean(axis=1).T
        owner = cKDTree(network.position).query(centroids)[1]
        source = f"the given mesh ({m.nvertices} nodes; elements to the nearest cell centre)"
    elif labels is not None:
        im, h = _image_cells(network, labels, spacing, background)
        if block is None:
            block = 1
            while np.count_nonzero(im >= 0) / block ** dim > nodes:
                block += 1
        if isinstance(block, bool) or int(block) != block or block < 1:
            raise ValueError(f"block: expected an integer >= 1, got {block!r}")
        block = int(block)
        coarse = _block_majority(im, block)
        while block > 1 and np.unique(coarse[coarse >= 0]).size < network.n_cells:
            block -= 1  # a small cell lost every block to its neighbours: finer blocks
            coarse = _block_majority(im, block)
        p, t, owner = _pixel_mesh(coarse, h * block)
        m = meshes.as_mesh((p, t), name="labels")
        source = (f"the label image's {'pixels' if dim == 2 else 'voxels'} in blocks of "
                  f"{block}^{dim} ({m.nvertices} nodes)")
    elif getattr(network, "geometry", None) is not None:
        try:
            base, owner = meshes.from_cell_complex(network, refinements=0)
            r = 0
            while base.nvertices * (2 ** dim) ** r < nodes:
                r += 1
            m, owner = (base, owner) if r == 0 else meshes.from_cell_complex(network,
                                                                            refinements=r)
        except ValueError as exc:
            raise ValueError(f"network: its cells cannot be cut into simplices ({exc}); give "
                             "the label image (labels=) or a mesh (mesh=)") from exc
        source = f"its cells cut into simplices, refined {r} times ({m.nvertices} nodes)"
    else:
        raise ValueError("network: has no cell geometry to mesh (a label image's network "
                         "keeps only outlines); give labels= (the image it was read from) or "
                         "mesh=")
    m = m.with_boundaries({"outline": lambda x: np.full(x.shape[1], True)})
    vol = float(np.sum(np.abs(meshes.element_volumes(m))))
    return dict(mesh=m, element_cell=np.asarray(owner, dtype=np.int64), source=source,
                volume_mismatch=vol / float(np.sum(network.volume)) - 1.0)


# ------------------------------------------------------------------------------------------
# transfer between cells and nodes
# ------------------------------------------------------------------------------------------

def _element_volumes(mesh):
    from continuum.meshes import element_volumes

    return np.abs(element_volumes(mesh))


def _node_average(mesh, owner, cell_values):
    """Per-node values: the lumped-mass average of the cells' values around each node."""
    vol = _element_volumes(mesh)
    d1 = mesh.t.shape[0]
    w = np.repeat((vol / d1)[None, :], d1, axis=0)
    n = mesh.nvertices
    m = np.bincount(mesh.t.ravel(), weights=w.ravel(), minlength=n)
    v = np.asarray(cell_values, float)[owner]
    return np.bincount(mesh.t.ravel(), weights=(w * v[None, :]).ravel(), minlength=n) / m


def _locate(mesh, points, k=12):
    """The element holding each point (``-1`` outside the mesh) and its barycentric
    coordinates: the ``k`` elements with the nearest centroids are tried (scikit-fem's finder
    compares every point with every element, 16 GB for 6.5e4 points on 1.6e4 triangles)."""
    from scipy.spatial import cKDTree

    dim = mesh.dim()
    pts = np.asarray(points, float)
    cen = mesh.p[:, mesh.t].mean(axis=1).T
    k = min(k, mesh.nelements)
    _, cand = cKDTree(cen).query(pts, k=k)
    cand = cand.reshape(pts.shape[0], k)
    elem = np.full(pts.shape[0], -1)
    lam_out = np.zeros((pts.shape[0], dim + 1))
    scale = np.max(np.ptp(mesh.p, axis=1))
    for j in range(k):
        todo = np.flatnonzero(elem < 0)
        if todo.size == 0:
            break
        e = cand[todo, j]
        t = mesh.t[:, e]
        p0 = mesh.p[:, t[0]].T
        B = np.stack([mesh.p[:, t[a]].T - p0 for a in range(1, dim + 1)], axis=2)
        lam = np.linalg.solve(B, (pts[todo] - p0)[..., None])[..., 0]
        lam = np.column_stack([1.0 - lam.sum(axis=1), lam])
        hit = np.all(lam >= -1e-10 * max(scale, 1.0), axis=1)
        elem[todo[hit]] = e[hit]
        lam_out[todo[hit]] = lam[hit]
    return elem, lam_out


def _probe_matrix(mesh, owner, points, n_cells):
    """Sparse ``(n_cells, n_nodes)`` interpolation of a P1 field at the cells' positions;
    a position outside the mesh takes the mean over its cell's elements."""
    import scipy.sparse as sp

    dim = mesh.dim()
    elem, lam = _locate(mesh, points)
    rows, cols, vals = [], [], []
    inside = np.flatnonzero(elem >= 0)
    if inside.size:
        rows.append(np.repeat(inside, dim + 1))
        cols.append(mesh.t[:, elem[inside]].T.ravel())
        vals.append(lam[inside].ravel())
    outside = np.flatnonzero(elem < 0)
    if outside.size:
        vol = _element_volumes(mesh)
        for c in outside:
            es = np.flatnonzero(owner == c)
            if es.size == 0:
                raise ValueError(f"mesh: cell {int(c)} has no element and its position lies "
                                 "outside the mesh")
            w = np.repeat(vol[es] / (dim + 1), dim + 1) / vol[es].sum()
            rows.append(np.full(w.size, c))
            cols.append(mesh.t[:, es].T.ravel())
            vals.append(w)
    P = sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(n_cells, mesh.nvertices)).tocsr()
    return P, int(outside.size)


def _fine_owner(coarse, coarse_owner, fine):
    """The cell of each element of ``coarse.refined()``: its centroid lies in its parent."""
    elem, _ = _locate(coarse, fine.p[:, fine.t].mean(axis=1).T)
    if np.any(elem < 0):
        raise RuntimeError("tissue_mesh: a refined element lies outside its parent mesh")
    return coarse_owner[elem]


def _robin_nodes(mesh, owner, network, kappa_outer, psi_outer):
    """Nodal Robin coefficient and outside potential such that each cell exchanges through
    the network's conductance ``kappa_outer A_outer`` over its own boundary facets."""
    facets = mesh.boundary_facets()
    elem = mesh.f2t[0, facets]
    cell = owner[elem]
    fv = mesh.facets[:, facets]  # (dim, nf)
    dim = mesh.dim()
    if dim == 2:
        meas = np.linalg.norm(mesh.p[:, fv[1]] - mesh.p[:, fv[0]], axis=0)
    else:
        meas = 0.5 * np.linalg.norm(np.cross((mesh.p[:, fv[1]] - mesh.p[:, fv[0]]).T,
                                             (mesh.p[:, fv[2]] - mesh.p[:, fv[0]]).T), axis=1)
    n = network.n_cells
    per_cell = np.bincount(cell, weights=meas, minlength=n)
    C = np.asarray(kappa_outer, float) * np.asarray(network.outer_area, float)
    lost = (C > 0) & (per_cell <= 0)
    coef = np.where(per_cell > 0, C / np.where(per_cell > 0, per_cell, 1.0), 0.0)[cell]
    nn = mesh.nvertices
    share = np.repeat(meas / dim, dim)
    b = np.bincount(fv.T.ravel(), weights=share, minlength=nn)
    ck = np.bincount(fv.T.ravel(), weights=share * np.repeat(coef, dim), minlength=nn)
    cp = np.bincount(fv.T.ravel(), weights=share * np.repeat(coef * np.asarray(psi_outer,
                                                                              float)[cell],
                                                              dim), minlength=nn)
    with np.errstate(invalid="ignore", divide="ignore"):
        k_out = np.where(b > 0, ck / np.where(b > 0, b, 1.0), 0.0)
        p_out = np.where(ck > 0, cp / np.where(ck > 0, ck, 1.0),
                         np.bincount(fv.T.ravel(), weights=share * np.repeat(
                             np.asarray(psi_outer, float)[cell], dim), minlength=nn)
                         / np.where(b > 0, b, 1.0))
    return k_out, p_out, int(lost.sum())


# ------------------------------------------------------------------------------------------
# the study
# ------------------------------------------------------------------------------------------

@dataclass
class TissueValidity:
    """Result of :func:`tissue_validity_study`.

    Attributes
    ----------
    rows : list of dict
        One per ``L_h/l`` (increasing): ``cells_per_Lh``, ``L_h`` (length), ``scale`` (the
        factor on ``kappa``), ``err_p``/``err_p_rms`` and ``err_g``/``err_g_rms`` (the model
        error, max and RMS over cells, relative to the range), the parts ``mesh_p``,
        ``K_p``, ``fields_p`` (NaN without fields), ``outer_p``, ``inner_p``, ``user_p``
        (all RMS of the turgor, relative) and their ``_g`` twins, ``p_range``, ``g_range``
        (the continuum's ranges), ``valid`` (bool), ``worst_cell``.
    cell_error_p, cell_error_g : list of ndarray
        Per row, the signed model error of each cell relative to the range.
    K : dict
        ``interior`` and ``measured`` tensors at the user's ``kappa`` (each the output of
        :func:`bounded_permeability` without the mask), ``used`` (the reference's).
    one_d : dict
        Per axis ``best_1d_rms`` and ``width_variation``; ``applies`` and ``reasons``.
    verdict : str
    lines : list of str
        The answer in plain words.
    mesh : dict
        :func:`tissue_mesh`'s output and the refined node count.
    """

    rows: list
    cell_error_p: list
    cell_error_g: list
    K: dict
    one_d: dict
    verdict: str
    lines: list
    mesh: dict
    tolerance: float
    own_cells_per_Lh: float
    mode: str
    network: object = field(repr=False, default=None)
    labels: object = field(repr=False, default=None)
    outer: np.ndarray = field(repr=False, default=None)

    def table(self):
        """The rows without the arrays (for CSV)."""
        return [{k: v for k, v in r.items() if np.ndim(v) == 0} for r in self.rows]

    def draw(self, path=None, *, row=None, quantity="p"):
        """The error per cell on the tissue and the errors against ``L_h/l``.

        2D tissues are drawn as their cells (:func:`cellnet.io.drawing.draw_tissue`; a label
        image as its pixels when it has no outlines); 3D label images as the middle section
        of the image, other 3D tissues as their cell centres. ``row``: index into
        :attr:`rows` (default the user's own ``L_h/l``, else the finest).
        Returns the figure (saved to ``path`` when given).
        """
        import matplotlib

        if path is not None:
            matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from cellnet.io.drawing import draw_tissue, draw_label_image

        if row is None:
            own = [k for k, r in enumerate(self.rows) if r["own"]]
            row = own[0] if own else len(self.rows) - 1
        r = self.rows[row]
        err = (self.cell_error_p if quantity == "p" else self.cell_error_g)[row]
        name = "turgor" if quantity == "p" else "growth G/G0"
        fig = plt.figure(figsize=(11, 4.4), constrained_layout=True)
        net = self.network
        lim = float(np.max(np.abs(err))) or 1.0
        title = (f"{name}: (network - continuum) / range, L_h/l = {r['cells_per_Lh']:.3g}")
        if net.dim == 2:
            ax = fig.add_subplot(1, 2, 1)
            try:
                draw_tissue(net, err, ax=ax, label="error / range", cmap="RdBu_r", vmin=-lim,
                            vmax=lim)
            except ValueError:  # no polygons: the image's pixels, or the cell centres
                if self.labels is not None:
                    draw_label_image(self.labels, err, ax=ax, label="error / range",
                                     cmap="RdBu_r", background=self._background)
                else:
                    art = ax.scatter(*net.position.T, c=err, cmap="RdBu_r", vmin=-lim,
                                     vmax=lim, s=12)
                    fig.colorbar(art, ax=ax, label="error / range")
                    ax.set_aspect("equal")
        elif self.labels is not None:
            ax = fig.add_subplot(1, 2, 1)
            im, _ = _image_cells(net, self.labels, self._spacing, self._background)
            k = im.shape[2] // 2
            sl = im[:, :, k]
            vals = np.where(sl >= 0, err[np.maximum(sl, 0)], np.nan)
            art = ax.imshow(vals.T, origin="lower", cmap="RdBu_r", vmin=-lim, vmax=lim)
            fig.colorbar(art, ax=ax, label="error / range")
            ax.set(xlabel="x [pixel]", ylabel="y [pixel]")
            title += f" (section z = {k})"
        else:
            ax = fig.add_subplot(1, 2, 1, projection="3d")
            x = net.position
            art = ax.scatter(x[:, 0], x[:, 1], x[:, 2], c=err, cmap="RdBu_r", vmin=-lim,
                             vmax=lim)
            fig.colorbar(art, ax=ax, label="error / range")
        ax.set_title(title, fontsize=9)
        ax2 = fig.add_subplot(1, 2, 2)
        x = [q["cells_per_Lh"] for q in self.rows]
        q = quantity
        for key, lab, style in ((f"err_{q}_rms", "model (network vs reference)", "o-"),
                                (f"user_{q}", "by hand (measured K, unrefined mesh)", "s--"),
                                (f"mesh_{q}", "mesh (reference's own error)", "^:"),
                                (f"K_{q}", "K estimator (measured vs interior)", "v:"),
                                (f"fields_{q}", "fields (smooth vs per cell)", "d:"),
                                (f"outer_{q}", "model, outer layer of cells", "x-."),
                                (f"inner_{q}", "model, inner cells", "+-.")):
            y = np.array([row_[key] for row_ in self.rows], float)
            if np.all(~np.isfinite(y)) or np.all(y <= 0):
                continue
            ax2.loglog(x, np.where(y > 0, y, np.nan), style, label=lab)
        ax2.axhline(self.tolerance, color="k", lw=0.8, ls="--", label="tolerance")
        ax2.set(xlabel="L_h / l (cells per hydromechanical length)",
                ylabel=f"RMS {name} error / range")
        ax2.grid(True, which="both", alpha=0.3)
        ax2.legend(fontsize=7)
        if path is not None:
            fig.savefig(path, dpi=120)
            plt.close(fig)
        return fig

    _spacing = None
    _background = 0


def _tissue_like(tissue, scale):
    import cellnet

    return cellnet.Tissue(tissue.network, E=tissue.E, tau=tissue.tau, eps_star=tissue.eps_star,
                          kappa=tissue.kappa * scale, k=tissue.k, psi_star=tissue.psi_star,
                          pi=tissue.pi, growth=tissue.growth, kappa_outer=tissue.kappa_outer,
                          psi_outer=tissue.psi_outer)


def _check_inputs(tissue, mode, boundary, tolerance, fields, t_end, cells_per_Lh=None,
                  strain0=None):
    from cellnet import Tissue

    if not isinstance(tissue, Tissue):
        raise ValueError(f"tissue: expected a cellnet.Tissue, got {type(tissue).__name__}")
    if tissue.network.periodic:
        raise ValueError("tissue: the network must be bounded (the continuum runs on its "
                         "outline)")
    if tissue.network.dim not in (2, 3):
        raise ValueError(f"tissue: a 2D or 3D network is compared (got dim "
                         f"{tissue.network.dim}; for chains use cellnet compare tissue)")
    if tissue.osmolytes != "fixed":
        raise ValueError("tissue: osmolytes must be 'fixed' (the continuum's osmotic pressure "
                         "is fixed)")
    if tissue.division:
        raise ValueError("tissue: division is not compared")
    if mode not in MODES:
        raise ValueError(f"mode: expected one of {MODES}, got {mode!r}")
    if boundary not in BOUNDARIES:
        raise ValueError(f"boundary: expected one of {BOUNDARIES}, got {boundary!r}")
    if isinstance(tolerance, bool) or not isinstance(tolerance, (int, float, np.number)) \
            or not (np.isfinite(tolerance) and tolerance > 0):
        raise ValueError(f"tolerance: expected a number > 0, got {tolerance!r}")
    if isinstance(cells_per_Lh, str):
        if cells_per_Lh not in ("own", "quick"):
            raise ValueError(f"cells_per_Lh: expected numbers, 'own' or 'quick', got "
                             f"{cells_per_Lh!r}")
    elif cells_per_Lh is not None:
        try:
            values = np.atleast_1d(np.asarray(cells_per_Lh, dtype=float))
        except (TypeError, ValueError):
            values = np.array([np.nan])
        if values.ndim != 1 or values.size == 0 or not np.all(np.isfinite(values) &
                                                              (values > 0)):
            raise ValueError(f"cells_per_Lh: expected numbers > 0, got {cells_per_Lh!r}")
    if strain0 is not None:
        n = tissue.network.n_cells
        v = np.asarray(strain0, dtype=float)
        if v.shape not in ((), (n,)) or not np.all(np.isfinite(v) & (v > -1)):
            raise ValueError(f"strain0: expected a number or ({n},) values > -1, got shape "
                             f"{v.shape}")
    for name in (fields or {}):
        if name not in FIELD_NAMES:
            raise ValueError(f"fields: unknown {name!r} (the continuum's fields: "
                             f"{FIELD_NAMES})")
        if not callable(fields[name]) and np.ndim(fields[name]) != 0:
            raise ValueError(f"fields[{name!r}]: expected a callable of positions (n, dim) or "
                             f"a number")
    if t_end is not None and not (np.isfinite(t_end) and t_end > 0):
        raise ValueError(f"t_end: expected a time > 0, got {t_end!r}")
    if boundary == "dirichlet" and not np.any(tissue.kappa_outer * tissue.network.outer_area
                                              > 0):
        raise ValueError("boundary: 'dirichlet' holds psi = psi_outer where the network "
                         "exchanges through its outer walls, but kappa_outer is zero")


def _one_d(network, p_ref, tissue, tolerance, p_range, l, mesh):
    """The error of the best 1D profile along each axis, the width variation (the mesh's
    volume per slab one cell thick, the outer slabs left out), and whether the 1D study
    would apply."""
    out = dict(axes=[], applies=False, reasons=[])
    vol = np.asarray(network.volume, float)
    ev = _element_volumes(mesh)
    ec = mesh.p[:, mesh.t].mean(axis=1).T
    for a in range(network.dim):
        x = network.position[:, a]
        bins = np.floor((x - x.min()) / l).astype(int)
        nb = bins.max() + 1
        wsum = np.bincount(bins, weights=vol, minlength=nb)
        mean = np.bincount(bins, weights=vol * p_ref, minlength=nb) / np.where(wsum > 0, wsum,
                                                                                 1.0)
        dev = (p_ref - mean[bins]) / p_range if p_range > 0 else np.zeros_like(p_ref)
        rms = float(np.sqrt(np.average(dev ** 2, weights=vol)))
        lo, hi = ec[:, a].min(), ec[:, a].max()
        mb = max(1, int(round((hi - lo) / l)))
        slab = np.bincount(np.minimum(((ec[:, a] - lo) / (hi - lo) * mb).astype(int), mb - 1),
                           weights=ev, minlength=mb)
        cut = max(1, mb // 10)
        inner = slab[cut:mb - cut] if mb > 2 * cut else slab
        inner = inner[inner > 0]
        var = float(inner.max() / inner.min()) if inner.size else 1.0
        out["axes"].append(dict(axis=a, best_1d_rms=rms, width_variation=var))
    best = min(out["axes"], key=lambda r: r["best_1d_rms"])
    out["best_axis"] = best["axis"]
    reasons = []
    if best["best_1d_rms"] > tolerance:
        reasons.append(f"the best 1D profile (along axis {best['axis']}) leaves "
                       f"{100 * best['best_1d_rms']:.2g} % RMS of the turgor range, above the "
                       f"tolerance: the pressure varies across every axis")
    if best["width_variation"] > 1.25:
        reasons.append(f"the tissue's cross-section varies by a factor "
                       f"{best['width_variation']:.2g} along axis {best['axis']}")
    for name in ("tau", "k", "psi_star", "eps_star"):
        v = getattr(tissue, name)
        if not np.allclose(v, v[0], rtol=1e-12, atol=0.0):
            reasons.append(f"{name} is not uniform (the 1D study needs it uniform)")
    if np.any(tissue.kappa_outer * network.outer_area > 0):
        reasons.append("the outer walls exchange water (the 1D study has no-flux ends)")
    out["reasons"] = reasons
    out["applies"] = not reasons
    return out


def tissue_validity_study(tissue, *, cells_per_Lh=None, mode="simulate", t_end=None, strain0=None,
                    fields=None, K=None, labels=None, spacing=None, background=0, mesh=None,
                    block=None, nodes=None, boundary="robin", tolerance=DEFAULT_TOLERANCE,
                    depth=2, rtol=1e-7):
    """The network model on the user's tissue against the continuum on its outline.

    See the module notes for what is run and compared, the estimator of ``K`` and the parts
    of the error.

    Parameters
    ----------
    tissue : cellnet.Tissue
        The user's tissue: a bounded 2D/3D network and its parameters (osmolytes fixed, no
        division). Its own ``L_h/l`` is ``sqrt(k_K E tau) / l`` with ``k_K = det(K)^(1/dim)``
        of the interior ``K``, ``E`` and ``tau`` the cells' means, ``l`` the cell size
        (:func:`homogenisation.lengths.cell_size`).
    cells_per_Lh : sequence of float, optional
        The ``L_h/l`` values compared (every wall's ``kappa`` scaled by ``(ratio/own)^2``);
        default the tissue's own value times ``1/4, 1/2, 1, 2, 4``; ``"own"``: the tissue as
        given only; ``"quick"``: its own times ``1/2, 1, 2``. ``mode="steady"`` with
        ``tau = inf`` compares the tissue as given only.
    mode : {"simulate", "steady"}
        ``"simulate"``: both models from the same start to ``t_end`` (default the mean
        ``tau``); ``"steady"``: the elastic steady states (needs exchange with the outside).
    t_end : float, optional
        End time (time).
    strain0 : float, (n_cells,) array, optional
        Initial elastic strain (the continuum's nodes take the lumped average of the cells');
        default ``(psi* + pi)/E`` per cell, each cell at the potential of its bulk source.
    fields : dict, optional
        The user's smooth fields (``E``, ``tau``, ``eps_star``, ``k``, ``psi_star``, ``pi``:
        callables of positions ``(n, dim)`` or numbers) for the continuum's ``fields`` part
        and the by-hand comparison; the reference always uses the cells' own values.
    K : (dim, dim) array, optional
        The reference continuum's ``K`` at the user's ``kappa`` instead of the interior
        estimate (length^2/(time pressure)).
    labels, spacing, background, mesh, block, nodes
        The mesh (:func:`tissue_mesh`).
    boundary : {"robin", "dirichlet"}
        The continuum's outline: the network's outer-wall conductances as a Robin condition
        (default), or ``psi = psi_outer`` held there.
    tolerance : float
        The verdict's tolerance on the RMS turgor and growth errors relative to their
        ranges (default :data:`DEFAULT_TOLERANCE`, 5 %).
    depth : int
        Core depth of :func:`bounded_permeability`.
    rtol : float
        Relative tolerance of both time integrations.

    Returns
    -------
    TissueValidity

    Raises
    ------
    ValueError
        Bad input, named, before any run: no tissue, a periodic or 1D network, conserved
        osmolytes, an unknown mode, boundary or field, a tolerance <= 0, a network with
        nothing to mesh, labels that are not the network's image.
    """
    from continuum.field import HydraulicField

    from homogenisation.lengths import cell_size

    _check_inputs(tissue, mode, boundary, tolerance, fields, t_end, cells_per_Lh, strain0)
    start = time.perf_counter()
    net = tissue.network
    dim = net.dim
    l = cell_size(net)
    geo = tissue_mesh(net, labels=labels, spacing=spacing, background=background, mesh=mesh,
                      block=block, nodes=nodes)
    coarse, owner = geo["mesh"], geo["element_cell"]
    fine = type(coarse)(coarse.p, coarse.t).refined()  # no named parts to invalidate
    fine = fine.with_boundaries({"outline": lambda x: np.full(x.shape[1], True)})
    fine_owner = _fine_owner(coarse, owner, fine)
    # a label image that also carries its cells' polygons: the polygons' outline as a second
    # mesh (what a continuum on "the tissue's outline" built from them sees)
    poly = None
    if labels is not None and mesh is None and getattr(net, "geometry", None) is not None:
        try:
            poly = tissue_mesh(net, nodes=coarse.nvertices)
        except ValueError as exc:
            poly = dict(error=str(exc))
    K_int = bounded_permeability(net, tissue.kappa, method="interior", depth=depth)
    try:
        K_meas = bounded_permeability(net, tissue.kappa, method="measured", depth=depth)
    except ValueError as exc:
        K_meas = dict(K=None, error=str(exc), method="measured")
    K_ref = K_int["K"] if K is None else np.asarray(K, float)
    if K_ref.shape != (dim, dim):
        raise ValueError(f"K: expected shape ({dim}, {dim}), got {K_ref.shape}")
    kbar = float(np.linalg.det(K_ref)) ** (1.0 / dim)
    E_mean, tau_mean = float(np.mean(tissue.E)), float(np.mean(tissue.tau))
    own = math.sqrt(kbar * E_mean * tau_mean) / l if np.isfinite(tau_mean) else math.inf
    if isinstance(cells_per_Lh, str):
        if cells_per_Lh not in ("own", "quick"):
            raise ValueError(f"cells_per_Lh: expected numbers, 'own' or 'quick', got "
                             f"{cells_per_Lh!r}")
        ratios = [own] if cells_per_Lh == "own" or not np.isfinite(own) else [
            own * f for f in (0.5, 1, 2)]
    elif cells_per_Lh is None:
        ratios = [own] if not np.isfinite(own) else [own * f for f in (0.25, 0.5, 1, 2, 4)]
    else:
        ratios = sorted(float(r) for r in np.atleast_1d(cells_per_Lh))
        if not np.isfinite(own):
            raise ValueError("cells_per_Lh: the tissue's tau is infinite, so L_h is; a steady "
                             "study compares the tissue as given (leave cells_per_Lh out)")
        if any(not (np.isfinite(r) and r > 0) for r in ratios):
            raise ValueError(f"cells_per_Lh: expected numbers > 0, got {cells_per_Lh!r}")
    if mode == "simulate" and not np.isfinite(tau_mean) and t_end is None:
        raise ValueError("t_end: needed when tau is infinite (no growth time scale)")
    t_end = tau_mean if t_end is None else float(t_end)
    outer = np.asarray(net.outer_area) > 0
    has_exchange = np.any(tissue.kappa_outer * net.outer_area > 0)

    # per-node parameters: the cells' own values, and the user's fields
    def nodal(m, own_, name):
        return _node_average(m, own_, getattr(tissue, name))

    def params(m, own_, smooth):
        out = {}
        for name in FIELD_NAMES:
            if smooth and fields and name in fields:
                f = fields[name]
                out[name] = f if callable(f) else float(f)
            else:
                out[name] = nodal(m, own_, name)
        return out

    if strain0 is None:
        eps_cells = (tissue.psi_star + tissue.pi) / tissue.E
    else:
        eps_cells = np.broadcast_to(np.asarray(strain0, float), (net.n_cells,)).copy()
    if np.any(eps_cells <= -1):
        raise ValueError("strain0: must be > -1 in every cell")
    lost = 0

    def run_field(m, own_, Kt, smooth):
        nonlocal lost
        pr = params(m, own_, smooth)
        bc = None
        if has_exchange:
            k_out, p_out, lost = _robin_nodes(m, own_, net, tissue.kappa_outer,
                                              tissue.psi_outer)
            if boundary == "dirichlet":
                lost = 0  # the outline holds psi_outer wherever a cell touches it
            bc = {"outline": ("dirichlet", p_out) if boundary == "dirichlet" else
                  ("robin", k_out, p_out)}
        f = HydraulicField(m, K=Kt, boundary=bc, growth=tissue.growth, **pr)
        if mode == "steady":
            st = f.steady_state()
            return st.pressure, np.ones(f.n_nodes)
        eps0 = _node_average(m, own_, eps_cells)
        # tetrahedra: the direct stage solver (as field_validity: AMG-CG on 3D fields held
        # gigabytes for tens of thousands of nodes)
        res = f.simulate((0.0, t_end), strain0=eps0, t_eval=[t_end], rtol=rtol,
                         solver="ldl" if dim == 3 else "auto")
        return res.pressure[-1], res.growth[-1]

    Pc, out_c = _probe_matrix(coarse, owner, net.position, net.n_cells)
    Pf, _ = _probe_matrix(fine, fine_owner, net.position, net.n_cells)
    rows, errs_p, errs_g = [], [], []
    vol = np.asarray(net.volume, float)

    def rms(v, mask=None):
        v = np.asarray(v)
        if mask is not None:
            if not mask.any():
                return float("nan")
            return float(np.sqrt(np.average(v[mask] ** 2, weights=vol[mask])))
        return float(np.sqrt(np.average(v ** 2, weights=vol)))

    one_d = None
    for ratio in ratios:
        s = 1.0 if not np.isfinite(own) else (ratio / own) ** 2
        tis = _tissue_like(tissue, s)
        if mode == "steady":
            p_net = tis.steady_state().pressure
            g_net = np.ones(net.n_cells)
        else:
            res = tis.simulate((0.0, t_end), strain0=eps_cells, t_eval=[t_end], rtol=rtol)
            p_net, g_net = res.pressure[-1], res.grown_volume[-1] / vol
        pc, gc = run_field(coarse, owner, K_ref * s, False)
        pf, gf = run_field(fine, fine_owner, K_ref * s, False)
        p_rng, g_rng = float(np.ptp(pf)), float(np.ptp(gf))
        # a uniform field has no range to measure errors by: relative to its level instead
        p_level, g_level = float(np.max(np.abs(pf))), float(np.max(np.abs(gf)))
        p_uniform = not p_rng > 1e-9 * p_level
        g_uniform = not g_rng > 1e-9 * g_level
        p_den = p_rng if not p_uniform else (p_level if p_level > 0 else 1.0)
        g_den = g_rng if not g_uniform else (g_level if g_level > 0 else 1.0)
        p_ref = (4.0 * (Pf @ pf) - Pc @ pc) / 3.0
        g_ref = (4.0 * (Pf @ gf) - Pc @ gc) / 3.0
        ep, eg = (p_net - p_ref) / p_den, (g_net - g_ref) / g_den
        row = dict(cells_per_Lh=ratio, L_h=ratio * l, scale=s, own=bool(np.isclose(ratio, own)),
                   n_cells=net.n_cells, p_range=p_rng, g_range=g_rng,
                   p_uniform=p_uniform, g_uniform=g_uniform and mode == "simulate",
                   err_p=float(np.max(np.abs(ep))), err_p_rms=rms(ep),
                   err_g=float(np.max(np.abs(eg))) if mode == "simulate" else float("nan"),
                   err_g_rms=rms(eg) if mode == "simulate" else float("nan"),
                   mesh_p=rms((Pf @ pf - Pc @ pc) / 3.0 / p_den),
                   mesh_g=rms((Pf @ gf - Pc @ gc) / 3.0 / g_den),
                   outer_p=rms(ep, outer), inner_p=rms(ep, ~outer),
                   outer_g=rms(eg, outer), inner_g=rms(eg, ~outer),
                   worst_cell=int(np.argmax(np.abs(ep))))
        if poly is not None and "mesh" in poly:
            Pp, _ = _probe_matrix(poly["mesh"], poly["element_cell"], net.position, net.n_cells)
            po, go = run_field(poly["mesh"], poly["element_cell"], K_ref * s, False)
            row.update(outline_p=rms((Pp @ po - Pc @ pc) / p_den),
                       outline_g=rms((Pp @ go - Pc @ gc) / g_den))
        else:
            row.update(outline_p=float("nan"), outline_g=float("nan"))
        if K_meas["K"] is not None:
            pm, gm = run_field(coarse, owner, K_meas["K"] * s, False)
            row.update(K_p=rms(Pc @ (pm - pc) / p_den), K_g=rms(Pc @ (gm - gc) / g_den))
        else:
            pm, gm = pc, gc
            row.update(K_p=float("nan"), K_g=float("nan"))
        if fields:
            ps, gs = run_field(coarse, owner, (K_ref if K_meas["K"] is None else K_meas["K"])
                               * s, True)
            pcs, gcs = run_field(coarse, owner, K_ref * s, True)
            pfs, gfs = run_field(fine, fine_owner, K_ref * s, True)
            # on the refined mesh: a discontinuous field sampled at the nodes moves with them
            # (a step on a node line or between two), which the unrefined mesh's part mixes in
            row.update(fields_p=rms(Pf @ (pfs - pf) / p_den),
                       fields_g=rms(Pf @ (gfs - gf) / g_den),
                       fields_coarse_p=rms(Pc @ (pcs - pc) / p_den),
                       fields_coarse_g=rms(Pc @ (gcs - gc) / g_den))
        else:
            ps, gs = pm, gm
            row.update(fields_p=float("nan"), fields_g=float("nan"),
                       fields_coarse_p=float("nan"), fields_coarse_g=float("nan"))
        row.update(user_p=rms((p_net - Pc @ ps) / p_den),
                   user_g=rms((g_net - Pc @ gs) / g_den),
                   user_p_max=float(np.max(np.abs(p_net - Pc @ ps))) / p_den)
        if mode == "steady":
            for key in ("err_g", "err_g_rms", "mesh_g", "outer_g", "inner_g", "K_g",
                        "fields_g", "user_g"):
                row[key] = float("nan")
        row["valid"] = bool(row["err_p_rms"] <= tolerance and
                            (mode == "steady" or row["err_g_rms"] <= tolerance))
        rows.append(row)
        errs_p.append(ep)
        errs_g.append(eg)
        if one_d is None or row["own"]:
            one_d = _one_d(net, p_ref, tissue, tolerance, p_rng, l, coarse)
    extent = net.position.max(axis=0) - net.position.min(axis=0) + l
    cells_across = float(np.min(extent) / l)
    K_info = dict(interior={k: v for k, v in K_int.items() if k != "core"},
                  measured={k: v for k, v in K_meas.items() if k != "core"},
                  used=K_ref, source="given" if K is not None else "interior")
    if poly is not None and "error" in poly:
        geo = dict(geo, outline_error=poly["error"])
    elif poly is not None:
        geo = dict(geo, outline_source=poly["source"],
                   outline_volume_mismatch=poly["volume_mismatch"])
    mesh_info = dict(geo, fine_nodes=fine.nvertices, coarse_nodes=coarse.nvertices,
                     cells_outside_mesh=out_c, cells_without_outline=lost)
    result = TissueValidity(rows=rows, cell_error_p=errs_p, cell_error_g=errs_g, K=K_info,
                            one_d=one_d, verdict="", lines=[], mesh=mesh_info,
                            tolerance=float(tolerance), own_cells_per_Lh=own, mode=mode,
                            network=net, labels=labels, outer=outer)
    result._spacing, result._background = spacing, background
    result.verdict, result.lines = _words(result, cells_across, l,
                                          time.perf_counter() - start)
    return result


def _pc(x):
    return "n/a" if not np.isfinite(x) else f"{100 * x:.2g} %"


def _words(res, cells_across, l, seconds):
    rows, tol = res.rows, res.tolerance
    lines = []
    Ki = res.K["interior"]
    Km = res.K["measured"]
    fmt = np.array2string(np.asarray(res.K["used"]), precision=4, separator=", ")
    lines.append(f"K (the continuum's permeability, at the tissue's kappa): {fmt}, "
                 f"{'given' if res.K['source'] == 'given' else Ki['definition']} "
                 f"({Ki['n_core']} core cells, depth {Ki['depth']}; asymmetry "
                 f"{Ki['asymmetry']:.1g})" + (
                     "" if Km["K"] is None else
                     f"; the measured estimate differs by "
                     f"{np.linalg.norm(Km['K'] - Ki['K']) / np.linalg.norm(Ki['K']):.2g} "
                     "(relative, Frobenius)"))
    if Km["K"] is None:
        lines.append(f"the measured K (bath to bath) could not be taken: {Km['error']}")
    lines.append(f"mesh: {res.mesh['source']}; refined to {res.mesh['fine_nodes']} nodes "
                 f"for the reference; its volume is the tissue's "
                 f"{'+' if res.mesh['volume_mismatch'] >= 0 else ''}"
                 f"{100 * res.mesh['volume_mismatch']:.2g} %")
    if "outline_source" in res.mesh:
        lines.append(f"the cells' polygons: {res.mesh['outline_source']}; their volume is the "
                     f"tissue's {100 * res.mesh['outline_volume_mismatch']:+.2g} %")
    elif "outline_error" in res.mesh:
        lines.append(f"the cells' polygons could not be meshed: {res.mesh['outline_error']}")
    if res.mesh["cells_without_outline"]:
        lines.append(f"warning: {res.mesh['cells_without_outline']} cells exchange through "
                     "outer walls but have no facet on the mesh's outline: their exchange is "
                     "lost in the continuum")
    for r in rows:
        if r["p_uniform"]:
            lines.append(f"L_h/l = {r['cells_per_Lh']:.3g}: the continuum's turgor is uniform "
                         f"across the tissue (range {r['p_range']:.3g}): nothing varies to "
                         "compare, so the errors below are relative to its level, not its "
                         "range")
        where = res.network.position[r["worst_cell"]]
        text = (f"L_h/l = {r['cells_per_Lh']:.3g}{' (yours)' if r['own'] else ''}: the "
                f"network's turgor differs from the continuum's by {_pc(r['err_p_rms'])} RMS "
                f"over the {r['n_cells']} cells (max {_pc(r['err_p'])}, cell "
                f"{r['worst_cell']} at {np.array2string(where, precision=3)}) of the turgor "
                f"range {r['p_range']:.3g}")
        if res.mode == "simulate":
            text += f"; growth G/G0 {_pc(r['err_g_rms'])} RMS (max {_pc(r['err_g'])})"
        text += (f". Parts: mesh {_pc(r['mesh_p'])}, K estimator {_pc(r['K_p'])}"
                 + (f", the cells' polygons' outline instead of the pixels "
                    f"{_pc(r['outline_p'])}" if np.isfinite(r["outline_p"]) else "")
                 + (f", stiffness/fields drawn per cell vs smooth {_pc(r['fields_p'])} "
                    f"({_pc(r['fields_coarse_p'])} on the unrefined mesh)"
                    if np.isfinite(r["fields_p"]) else "")
                 + f"; outer layer of cells {_pc(r['outer_p'])} against {_pc(r['inner_p'])} "
                   f"inside" + (" (a boundary layer)" if r["outer_p"] > 2 * r["inner_p"] else "")
                 + f"; by hand ({'measured' if Km['K'] is not None else 'interior'} K"
                   f"{', smooth fields' if np.isfinite(r['fields_p']) else ''}"
                   f", unrefined mesh) {_pc(r['user_p'])}. "
                 + ("Valid" if r["valid"] else "Not valid") + f" within {_pc(tol)}.")
        lines.append(text)
    errs = [r["err_p_rms"] for r in rows]
    if len(rows) > 1:
        drops = [b < 0.9 * a or a < 1e-8 for a, b in zip(errs, errs[1:])]
        if not all(drops):
            k = drops.index(False)
            lines.append(
                f"the error stops shrinking beyond L_h/l = {rows[k]['cells_per_Lh']:.3g}: on "
                f"one tissue a longer L_h does not make the cells smaller against the tissue "
                f"({cells_across:.3g} cells across) or its stiffness pattern, which then set "
                f"the length on which the pressure varies; the error levels off at the "
                f"cells' scale instead of vanishing (see the parts above for what it is "
                f"made of)")
    valid = [r for r in rows if r["valid"]]
    own = [r for r in rows if r["own"]]
    if own:
        r = own[0]
        verdict = (f"{'VALID' if r['valid'] else 'NOT VALID'} at your L_h/l = "
                   f"{r['cells_per_Lh']:.3g}: the continuum's RMS turgor"
                   + (" and growth errors are" if res.mode == "simulate" else " error is")
                   + f" {'within' if r['valid'] else 'above'} the tolerance {_pc(tol)}")
    else:
        verdict = ("VALID" if valid else "NOT VALID") + " at " + (
            ", ".join(f"{r['cells_per_Lh']:.3g}" for r in valid) if valid else
            "any of the compared L_h/l") + f" (tolerance {_pc(tol)})"
    if own and len(rows) > 1:
        verdict += ("; valid at L_h/l = " + ", ".join(f"{r['cells_per_Lh']:.3g}"
                                                      for r in valid) if valid else
                    "; not valid at any compared L_h/l")
    lines.append("verdict: " + verdict)
    for r in rows:
        named = {"mesh_p": r["mesh_p"], "K_p": r["K_p"], "fields_p": r["fields_p"],
                 "outline_p": r["outline_p"], "err_p_rms": r["err_p_rms"]}
        named = {k: v for k, v in named.items() if np.isfinite(v)}
        top = max(named, key=named.get)
        if r["user_p"] > 1e-6 and (r["user_p"] > tol or top != "err_p_rms"):
            what = {"mesh_p": "the mesh (refine it)", "K_p": "the estimator of K",
                    "outline_p": "the outline of the cells' polygons against the image's "
                                 "pixels",
                    "fields_p": "the smooth fields against the cells' own values (a step "
                                "drawn by the cells is jagged at cell scale: give the "
                                "continuum the cells' values)",
                    "err_p_rms": "the continuum's own error (the cells are too coarse for "
                                 "the pattern)"}[top]
            lines.append(f"at L_h/l = {r['cells_per_Lh']:.3g} the largest part of the "
                         f"by-hand error ({_pc(r['user_p'])}) is {what}: {_pc(named[top])}")
    od = res.one_d
    if od["applies"]:
        lines.append(f"a 1D reduction along axis {od['best_axis']} would apply (the best 1D "
                     f"profile leaves {_pc(od['axes'][od['best_axis']]['best_1d_rms'])})")
    else:
        lines.append("a 1D reduction (cellnet compare tissue) would not apply: "
                     + "; ".join(od["reasons"]))
    lines.append(f"({seconds:.1f} s)")
    return verdict, lines


# ------------------------------------------------------------------------------------------
# files
# ------------------------------------------------------------------------------------------

COLUMNS = {
    "cells_per_Lh": "L_h / l: cells per hydromechanical length (-)",
    "L_h": "hydromechanical length sqrt(det(K)^(1/dim) E tau) ([L])",
    "scale": "factor on every wall's kappa giving this L_h/l (-)",
    "own": "True for the tissue's own parameters",
    "n_cells": "number of cells",
    "p_range": "range of the continuum's turgor over the tissue (pressure)",
    "g_range": "range of the continuum's G/G0 over the tissue (-)",
    "err_p": "max over cells |p_i - p(x_i)| / p_range, network vs reference continuum (-)",
    "err_p_rms": "volume-weighted RMS of the same (-)",
    "err_g": "max over cells |G_i/G0_i - g(x_i)| / g_range (-)",
    "err_g_rms": "RMS of the same (-)",
    "mesh_p": "RMS estimated error of the reference (coarse-fine difference / 3) / p_range",
    "mesh_g": "the same for the growth",
    "K_p": "RMS change of the continuum's turgor with the measured instead of the interior K",
    "K_g": "the same for the growth",
    "fields_p": "RMS change of the continuum's turgor with the user's smooth fields instead "
                "of the cells' values",
    "fields_g": "the same for the growth",
    "fields_coarse_p": "fields_p on the unrefined mesh (a step sampled at its nodes)",
    "fields_coarse_g": "the same for the growth",
    "outer_p": "RMS turgor error over the outer layer of cells",
    "inner_p": "RMS turgor error over the other cells",
    "outer_g": "RMS growth error over the outer layer", "inner_g": "over the other cells",
    "outline_p": "RMS change of the continuum's turgor on the outline of the cells' "
                 "polygons instead of the image's pixels (label images with polygons)",
    "outline_g": "the same for the growth",
    "user_p": "RMS turgor error against the by-hand continuum (measured K, smooth fields, "
              "unrefined mesh)",
    "user_g": "the same for the growth",
    "user_p_max": "max turgor error against the by-hand continuum",
    "worst_cell": "cell of the largest turgor error",
    "valid": "err_p_rms and err_g_rms within the tolerance",
    "p_uniform": "True: the continuum's turgor is uniform; errors relative to its level",
    "g_uniform": "the same for the growth",
}


def run_tissue_validity(out_dir, tissue, **options):
    """:func:`tissue_validity_study` into ``out_dir``: ``tissue_validity.csv`` (one row per
    ``L_h/l``), ``tissue_validity.json`` (rows, ``K``, 1D check, verdict, words, column
    meanings), ``tissue_validity_cells.csv`` (the per-cell errors), ``tissue_validity.png``
    (the error per cell and the errors against ``L_h/l``; with matplotlib).

    Returns
    -------
    dict
        ``result`` (:class:`TissueValidity`), ``lines``, ``files``.
    """
    import csv
    import json
    from pathlib import Path

    res = tissue_validity_study(tissue, **options)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    path = out / "tissue_validity.csv"
    table = res.table()
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(table[0]))
        w.writeheader()
        w.writerows(table)
    files.append(path)
    path = out / "tissue_validity_cells.csv"
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        head = ["cell"] + [f"{n}_err_{q}_at_{r['cells_per_Lh']:.4g}" for r in res.rows
                           for q, n in (("p", "turgor"), ("g", "growth"))]
        w.writerow(head)
        for c in range(res.network.n_cells):
            w.writerow([c] + [f"{v[c]:.6g}" for ep, eg in zip(res.cell_error_p,
                                                              res.cell_error_g)
                              for v in (ep, eg)])
    files.append(path)

    def plain(v):
        if isinstance(v, np.ndarray):
            return v.tolist()
        if isinstance(v, dict):
            return {k: plain(x) for k, x in v.items()}
        return v

    path = out / "tissue_validity.json"
    path.write_text(json.dumps(dict(rows=table, K=plain(res.K), one_d=res.one_d,
                                    verdict=res.verdict, lines=res.lines, columns=COLUMNS,
                                    tolerance=res.tolerance, mode=res.mode,
                                    mesh={k: v for k, v in res.mesh.items() if k in (
                                        "source", "volume_mismatch", "fine_nodes",
                                        "coarse_nodes")}),
                               indent=1, default=float))
    files.append(path)
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        pass
    else:
        path = out / "tissue_validity.png"
        res.draw(path)
        files.append(path)
    return dict(result=res, lines=res.lines, files=files)
