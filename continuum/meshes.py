"""Triangle and tetrahedron meshes for :class:`continuum.field.HydraulicField`.

The field solver works on linear (P1) simplex meshes of scikit-fem (``skfem.MeshTri``,
``skfem.MeshTet``): this module turns what a user has into one and names the boundary parts
the boundary conditions refer to.

- :func:`as_mesh`: a scikit-fem simplex mesh as is; a ``meshio.Mesh`` or a mesh file in any
  format meshio reads (Gmsh ``.msh``, ``.vtu``, ``.xdmf``, ...), whose tagged line/triangle
  cell sets become named boundary parts (scikit-fem's ``from_meshio``); or a pair
  ``(points (n, dim), simplices (m, dim + 1))``.
- :func:`rectangle`, :func:`box`, :func:`disc`: generated meshes (scikit-fem's generators)
  with the boundary parts ``left``/``right``/``bottom``/``top`` (and ``front``/``back`` in
  3D) or ``rim``.
- :func:`from_cell_complex`: the outline of a bounded tissue (a ``cellnet.CellComplex``),
  each cell cut into simplices around its centroid, so that elements nest in cells.
- :func:`with_parts`: add boundary parts chosen by a predicate on facet midpoints.
- :func:`mesh_size`: the longest edge ``h`` (the mesh size of convergence studies).

Written here by hand (nothing in scikit-fem or meshio does it): the validation of what is
given (simplices only, positive volumes, every vertex in some element, no two vertices at one
position: duplicated vertices crack the mesh and are refused, not merged) with errors naming
the argument; :func:`connected_parts` for the steady state's uniqueness per piece.
"""
from __future__ import annotations

import os

import numpy as np

__all__ = ["as_mesh", "rectangle", "box", "disc", "with_parts", "mesh_size",
           "element_volumes", "from_cell_complex", "connected_parts"]


def _skfem():
    import skfem

    return skfem


def as_mesh(mesh, *, name="mesh"):
    """A scikit-fem triangle (2D) or tetrahedron (3D) mesh from what the user gives.

    Parameters
    ----------
    mesh : skfem.MeshTri, skfem.MeshTet, meshio.Mesh, str, os.PathLike or (points, cells)
        A scikit-fem linear simplex mesh (returned unchanged), a meshio mesh or a file meshio
        can read (its triangles or tetrahedra; tagged facet sets become boundary parts), or
        ``(points (n, dim), cells (m, dim + 1) int)`` with ``dim`` 2 or 3.

    Returns
    -------
    skfem.MeshTri or skfem.MeshTet

    Raises
    ------
    ValueError
        Naming ``name`` when the input is no simplex mesh, has the wrong shapes, unused or
        out-of-range vertex indices, or degenerate elements.
    """
    skfem = _skfem()
    if isinstance(mesh, (skfem.MeshTri1, skfem.MeshTet1)):
        out = mesh
    elif isinstance(mesh, skfem.Mesh):
        raise ValueError(f"{name}: expected a linear triangle or tetrahedron mesh, got a "
                         f"{type(mesh).__name__}")
    elif isinstance(mesh, (str, os.PathLike)):
        import meshio

        try:
            m = meshio.read(os.fspath(mesh))
        except Exception as exc:  # meshio raises many types; say which file failed
            raise ValueError(f"{name}: meshio could not read {os.fspath(mesh)!r}: {exc}") from exc
        out = _from_meshio(m, name)
    elif type(mesh).__name__ == "Mesh" and hasattr(mesh, "cells_dict"):
        out = _from_meshio(mesh, name)
    elif isinstance(mesh, (tuple, list)) and len(mesh) == 2:
        from cellnet.numerics.validation import numeric_array

        points = numeric_array(f"{name} points", mesh[0])  # booleans and strings refused
        cells = np.asarray(mesh[1])
        if points.ndim != 2 or points.shape[1] not in (2, 3):
            raise ValueError(f"{name}: points must have shape (n, 2) or (n, 3), got "
                             f"{points.shape}")
        dim = points.shape[1]
        if (cells.ndim != 2 or cells.shape[1] != dim + 1
                or not np.issubdtype(cells.dtype, np.integer)):
            raise ValueError(f"{name}: cells must be an integer array of shape (m, {dim + 1}) "
                             f"for {dim}D points, got {cells.shape} {cells.dtype}")
        if cells.size and (cells.min() < 0 or cells.max() >= points.shape[0]):
            raise ValueError(f"{name}: cell vertex indices must lie in [0, {points.shape[0]})")
        cls = skfem.MeshTri if dim == 2 else skfem.MeshTet
        out = cls(np.ascontiguousarray(points.T), np.ascontiguousarray(cells.T, dtype=np.int64))
    else:
        raise ValueError(f"{name}: expected a scikit-fem MeshTri/MeshTet, a meshio.Mesh, a mesh "
                         f"file or (points, cells), got {type(mesh).__name__}")
    _check(out, name)
    return out


def _from_meshio(m, name):
    from skfem.io.meshio import from_meshio

    kinds = set(m.cells_dict)
    if not ({"triangle", "tetra"} & kinds):
        raise ValueError(f"{name}: the meshio mesh has no triangles or tetrahedra (cells: "
                         f"{sorted(kinds)}); only linear simplex meshes are supported")
    force = "tetra" if "tetra" in kinds else "triangle"
    return from_meshio(m, force_meshio_type=force)


def element_volumes(mesh):
    """Areas (2D) or volumes (3D) of the elements, signed by orientation (length^dim)."""
    p, t = mesh.p, mesh.t
    d = p.shape[0]
    edges = np.stack([p[:, t[k]] - p[:, t[0]] for k in range(1, d + 1)], axis=-1)  # (d, m, d)
    det = np.linalg.det(np.moveaxis(edges, 0, 1))  # (m, d, d) rows = coordinates
    return det / (2.0 if d == 2 else 6.0)


def _check(mesh, name):
    if mesh.nelements == 0:
        raise ValueError(f"{name}: the mesh has no elements")
    if not np.all(np.isfinite(mesh.p)):
        raise ValueError(f"{name}: vertex coordinates must be finite")
    vol = np.abs(element_volumes(mesh))
    scale = mesh_size(mesh) ** mesh.dim()
    bad = vol <= 1e-12 * scale
    if bad.any():
        raise ValueError(f"{name}: element {int(np.flatnonzero(bad)[0])} is degenerate "
                         f"(volume {vol[bad][0]:.3g})")
    # every stored point, not scikit-fem's nvertices (which counts up to the largest index
    # the elements use, so that a last point in no element went unnoticed)
    n_points = mesh.p.shape[1]
    used = np.zeros(n_points, dtype=bool)
    used[mesh.t.ravel()] = True
    if not used.all():
        raise ValueError(f"{name}: vertex {int(np.flatnonzero(~used)[0])} belongs to no "
                         "element (remove unused vertices, e.g. mesh.remove_unused_nodes())")
    _check_duplicates(mesh, name)


#: points closer than this fraction of the mesh size are the same point given twice
DUPLICATE_TOLERANCE = 1e-9


def _check_duplicates(mesh, name):
    """Refuse two vertices at one position (closer than ``DUPLICATE_TOLERANCE`` times the
    mesh size): elements on either side of such a pair share no node, so the mesh is cracked
    there and the crack acts as an internal no-flux wall (a pressure 30 % off the conforming
    mesh's was measured). They are refused, not merged: merging renumbers the vertices that
    per-node arrays refer to."""
    from scipy.spatial import cKDTree

    pairs = cKDTree(mesh.p.T).query_pairs(DUPLICATE_TOLERANCE * mesh_size(mesh),
                                          output_type="ndarray")
    if len(pairs):
        i, j = (int(v) for v in np.sort(pairs[np.lexsort(pairs.T[::-1])][0]))
        where = ", ".join(f"{c:.6g}" for c in mesh.p[:, i])
        raise ValueError(f"{name}: vertices {i} and {j} are duplicates (both at ({where}); "
                         f"{len(pairs)} such pair(s)): the elements on either side share no "
                         "vertex, a crack that acts as an internal no-flux wall. Merge them "
                         "(one vertex index for both) before building the field")


def connected_parts(mesh):
    """``(n_parts, labels)``: the connected pieces of the mesh (elements joined through
    shared vertices) and each vertex's piece (0 ... n_parts - 1)."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    t = mesh.t
    n = mesh.p.shape[1]
    rows = np.repeat(t[0], t.shape[0] - 1)
    cols = t[1:].T.ravel()
    graph = sp.coo_matrix((np.ones(rows.size), (rows, cols)), shape=(n, n))
    return connected_components(graph, directed=False)


def mesh_size(mesh):
    """The longest element edge (length)."""
    p, t = mesh.p, mesh.t
    n = t.shape[0]
    h = 0.0
    for a in range(n):
        for b in range(a + 1, n):
            h = max(h, float(np.max(np.linalg.norm(p[:, t[a]] - p[:, t[b]], axis=0))))
    return h


def with_parts(mesh, **parts):
    """The mesh with extra named boundary parts: ``name=predicate(x)`` on facet midpoints.

    ``predicate`` receives the midpoints as an array ``(dim, n_facets)`` (scikit-fem's
    convention) and returns a boolean array; only boundary facets are considered.
    """
    return mesh.with_boundaries(dict(parts))


def rectangle(x, y, *, diagonal="alternate"):
    """A triangle mesh of the rectangle spanned by the sorted grid lines ``x`` and ``y``.

    Every grid rectangle is cut into two right triangles; ``diagonal="alternate"`` flips
    the cut in a checkerboard (no preferred direction), ``"uniform"`` cuts all the same way
    (the P1 stiffness is then exactly the five-point stencil). Boundary parts ``left``,
    ``right``, ``bottom``, ``top``.
    """
    skfem = _skfem()
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    for nm, g in (("x", x), ("y", y)):
        if g.ndim != 1 or g.size < 2 or np.any(np.diff(g) <= 0) or not np.all(np.isfinite(g)):
            raise ValueError(f"{nm}: grid lines must be a finite increasing 1D array of >= 2")
    if diagonal not in ("alternate", "uniform"):
        raise ValueError(f"diagonal: expected 'alternate' or 'uniform', got {diagonal!r}")
    nx, ny = x.size, y.size
    X, Y = np.meshgrid(x, y, indexing="ij")
    points = np.stack([X.ravel(), Y.ravel()])
    idx = np.arange(nx * ny).reshape(nx, ny)
    a = idx[:-1, :-1].ravel()
    b = idx[1:, :-1].ravel()
    c = idx[1:, 1:].ravel()
    d = idx[:-1, 1:].ravel()
    flip = np.zeros(a.size, dtype=bool)
    if diagonal == "alternate":
        I, J = np.meshgrid(np.arange(nx - 1), np.arange(ny - 1), indexing="ij")
        flip = ((I + J) % 2 == 1).ravel()
    t1 = np.where(flip, np.stack([a, b, d]), np.stack([a, b, c]))
    t2 = np.where(flip, np.stack([b, c, d]), np.stack([a, c, d]))
    mesh = skfem.MeshTri(points, np.hstack([t1, t2]))
    return _box_parts(mesh, [(x[0], x[-1]), (y[0], y[-1])])


def box(x, y, z):
    """A tetrahedron mesh of the box spanned by the grid lines ``x``, ``y``, ``z``
    (scikit-fem's ``MeshTet.init_tensor``); boundary parts ``left``/``right`` (x),
    ``bottom``/``top`` (y), ``front``/``back`` (z)."""
    skfem = _skfem()
    grids = [np.asarray(g, float) for g in (x, y, z)]
    for nm, g in zip("xyz", grids):
        if g.ndim != 1 or g.size < 2 or np.any(np.diff(g) <= 0) or not np.all(np.isfinite(g)):
            raise ValueError(f"{nm}: grid lines must be a finite increasing 1D array of >= 2")
    mesh = skfem.MeshTet.init_tensor(*grids)
    return _box_parts(mesh, [(g[0], g[-1]) for g in grids])


def _box_parts(mesh, bounds):
    names = [("left", "right"), ("bottom", "top"), ("front", "back")]
    parts = {}
    for axis, (lo, hi) in enumerate(bounds):
        tol = 1e-10 * (hi - lo)
        parts[names[axis][0]] = lambda x, a=axis, v=lo, e=tol: np.abs(x[a] - v) < e
        parts[names[axis][1]] = lambda x, a=axis, v=hi, e=tol: np.abs(x[a] - v) < e
    return _same_topology(mesh, mesh.with_boundaries(parts))


def _same_topology(source, mesh):
    """``mesh`` (a copy of ``source`` with named parts) given the facets ``source`` already
    built: scikit-fem's copy builds them again (a sort of all facets, a second or more at
    10^5 nodes)."""
    if mesh.t.shape == source.t.shape and np.array_equal(mesh.t, source.t):
        for name in ("_facets", "_t2f", "_f2t"):
            if name in vars(source):
                setattr(mesh, name, getattr(source, name))
    return mesh


def disc(radius=1.0, *, refinements=4, centre=(0.0, 0.0)):
    """A triangle mesh of the disc ``|x - centre| < radius`` with the boundary part ``rim``.

    scikit-fem's ``MeshTri.init_circle`` (boundary vertices on the circle after each
    refinement); ``refinements`` halvings of the mesh size (``h ~ radius 2^-refinements``).
    """
    skfem = _skfem()
    r = float(radius)
    if not (np.isfinite(r) and r > 0):
        raise ValueError(f"radius: must be finite and > 0, got {radius!r}")
    if isinstance(refinements, bool) or int(refinements) != refinements or refinements < 0:
        raise ValueError(f"refinements: must be an integer >= 0, got {refinements!r}")
    mesh = skfem.MeshTri.init_circle(int(refinements))
    mesh = mesh.scaled(r).translated(tuple(float(c) for c in centre))
    return mesh.with_boundaries({"rim": lambda x: np.full(x.shape[1], True)})


def from_cell_complex(geometry, *, refinements=0):
    """A simplex mesh of the region a bounded tissue occupies (the union of its cells).

    2D: each cell polygon is cut into triangles joining its vertex centroid to its walls;
    3D: each face polygon into triangles around the face's vertex centroid, and each cell
    into tetrahedra joining its vertex centroid to those triangles. Shared walls/faces are cut
    the same way from both sides, so the mesh is conforming, and every element lies in one
    cell (``element_cell`` gives which). Vertex centroids keep this valid for convex cells
    (lattices, Voronoi); a non-star-shaped cell raises ``ValueError``. ``refinements``
    halvings follow (scikit-fem's ``refined``).

    Parameters
    ----------
    geometry : cellnet.CellComplex or cellnet.CellNetwork
        A bounded (non-periodic) 2D or 3D cell complex, or a network carrying one.
    refinements : int
        Uniform refinements after the cut.

    Returns
    -------
    mesh : skfem.MeshTri or skfem.MeshTet
        With the boundary part ``outline`` (the outer walls).
    element_cell : ndarray of int (n_elements,)
        The cell each element lies in.
    """
    skfem = _skfem()
    geo = getattr(geometry, "geometry", geometry)
    if geo is None or not hasattr(geo, "cell_walls"):
        raise ValueError("geometry: expected a cellnet.CellComplex or a CellNetwork that "
                         "carries one (network.geometry is None for graph-only networks)")
    if geo.periodic:
        raise ValueError("geometry: a periodic complex has no outline; build the tissue with "
                         "periodic=False")
    if isinstance(refinements, bool) or int(refinements) != refinements or refinements < 0:
        raise ValueError(f"refinements: must be an integer >= 0, got {refinements!r}")
    verts = np.asarray(geo.vertices, dtype=float)
    nv = verts.shape[0]
    points = [verts]
    simplices, owner = [], []
    if geo.dim == 2:
        centres = np.array([verts[c].mean(axis=0) for c in geo.cell_vertices])
        points.append(centres)
        for c, cyc in enumerate(geo.cell_vertices):
            k = cyc.size
            for j in range(k):
                simplices.append((nv + c, cyc[j], cyc[(j + 1) % k]))
                owner.append(c)
    else:
        faces = geo.face_vertices
        face_centre = np.array([verts[f].mean(axis=0) for f in faces])
        cell_centre = np.array([verts[np.unique(np.concatenate([faces[f] for f in cf]))]
                                .mean(axis=0) for cf in geo.cell_faces])
        nf = len(faces)
        points += [face_centre, cell_centre]
        for c, cf in enumerate(geo.cell_faces):
            for f in cf:
                poly = faces[f]
                k = poly.size
                for j in range(k):
                    simplices.append((nv + nf + c, nv + f, poly[j], poly[(j + 1) % k]))
                    owner.append(c)
    p = np.vstack(points)
    t = np.array(simplices, dtype=np.int64)
    owner = np.array(owner, dtype=np.int64)
    d = geo.dim
    edges = np.stack([p[t[:, k]] - p[t[:, 0]] for k in range(1, d + 1)], axis=1)
    det = np.linalg.det(edges)
    scale = np.max(np.abs(det))
    if np.any(np.abs(det) <= 1e-12 * scale):
        bad = int(owner[np.argmin(np.abs(det))])
        raise ValueError(f"geometry: cell {bad} is not star-shaped about its vertex centroid "
                         "(a degenerate simplex); cannot cut it")
    used = np.zeros(p.shape[0], dtype=bool)
    used[t.ravel()] = True
    renum = np.cumsum(used) - 1
    cls = skfem.MeshTri if d == 2 else skfem.MeshTet
    mesh = cls(np.ascontiguousarray(p[used].T), np.ascontiguousarray(renum[t].T))
    if refinements:
        coarse = mesh
        mesh = mesh.refined(int(refinements))
        centroids = mesh.p[:, mesh.t].mean(axis=1)  # each lies inside its parent element
        owner = owner[coarse.element_finder()(*centroids)]
    mesh = mesh.with_boundaries({"outline": lambda x: np.full(x.shape[1], True)})
    return mesh, owner
