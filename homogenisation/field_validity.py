r"""Validity of the 2D/3D continuum: a tissue of cells against :class:`continuum.HydraulicField`.

The question a user asks of a real tissue: *does the continuum with the homogenised
permeability describe it at this ``l/L_h``?* Both models run on one scene and the error
norms of pressure and growth are reported against ``l/L_h``, with fitted orders.

Scene ``"soft-patch"`` (nondimensional: ``E0 = tau = 1``, lengths in ``L_h``)
-------------------------------------------------------------------------------
The square ``[0, X]^2`` (``X = 4``; 3D: the cube ``[0, X]^3`` with ``X = 2``,
:data:`SOFT_PATCH_3D`), closed outer walls (no flux in
both models, so the boundary conditions agree exactly), water supplied in the bulk at the
rate ``k (psi* - psi)`` (``k = 1``, ``psi* = 0.15``), growth above ``eps* = 0.1`` (linear law),
and a smooth soft patch ``E(x) = 1 - eta exp(-|x - c|^2/(2 w^2))`` (``eta = 0.3``,
``w = 0.6``, ``c`` the centre). The patch grows faster, takes more water and pulls it from
its surroundings over the hydraulic length: a pressure dip of width ``~ L_h`` and a growth
bump. Start at the uniform strain ``0.15``; compare at ``t = 1``.

Tissues (``kind``), each with cell size ``l = (mean cell volume)^(1/dim)``
--------------------------------------------------------------------------
- ``"rectangle"``: ``a x b`` rectangular cells elongated along x (``a/b = aspect``),
  ``a = l sqrt(aspect)``; ``K = kappa diag(a, b)``
  (:func:`homogenisation.lattices.rectangular_lattice`).
- ``"hex"``: regular hexagons (:func:`cellnet.hex_lattice`, centre distance ``s``); the
  bounded patch's outline is jagged, so the continuum runs on the outline itself
  (:func:`continuum.meshes.from_cell_complex`). ``K`` isotropic.
- ``"voronoi"``: a bounded Voronoi tissue of the box (Lloyd-relaxed twice), stretched by
  ``diag(sqrt(aspect), 1/sqrt(aspect))`` (cells elongated along x); ``K`` the mean of
  :func:`homogenisation.effective_permeability` over periodic samples of the same statistics
  (``k_samples`` seeds of 400 cells); several seeds of the tissue.
- ``"label_image"``: the stretched Voronoi tissue of ``"voronoi"`` (same seeds) as a
  segmented image: rasterised on square pixels, ``pixels_per_cell`` (default 24) pixels per
  ``l``, so about 48 pixels along a cell's long side and 12 across (aspect 4), and read by
  :func:`cellnet.from_label_image` as a user's image would be (every label a cell, the
  pixel size ``side / N`` making the image the domain; walls by the vector-area estimator,
  distances between pixel centroids) (:func:`stretched_voronoi_label_image`). ``K`` the
  mean of the cell problem over ``k_samples`` periodic images of 400 cells of the same
  statistics (``from_label_image(periodic=True)``), so it carries the image's estimators.
- ``"cubic"``: 3D cubic cells (:func:`cellnet.cubic_lattice`), ``K = kappa l I``.
- ``"brick"``: 3D cuboid cells ``a x b x b`` elongated along x (``a = aspect b``,
  :func:`brick_sides`; :func:`cuboid_tissue`), ``K`` from the periodic cell problem
  (``kappa diag(a, b, b)``); the sizes that tile the cube are :func:`brick_ratios`.
- ``"voronoi3d"``: a bounded (or, ``periodic=True``, periodic) 3D Voronoi tissue of the box,
  Lloyd-relaxed twice, stretched by ``diag(s, s^-1/2, s^-1/2)`` with ``s^(3/2) = aspect``;
  ``K`` the mean over periodic samples of 343 cells.

3D continuum: P1 tetrahedra of the box (``n`` grid cells per side); with ``K`` along the
axes the scene is mirror-symmetric about the mid-planes and the reference is solved on one
octant (no flux on the mid-planes), 8 times fewer nodes at the same mesh size. A periodic
Voronoi tissue is compared with the same no-flux continuum: by that mirror symmetry the
periodic solution with the stiffness extended evenly across the faces is the box's.

The wall permeability is ``kappa = 1/l``, so ``K`` (in units of ``L_h^2/(tau E0)``) is a fixed
tensor with ``det K = 1`` for the rectangles (``L_h = (det K)^(1/(2 dim)) sqrt(E tau) = 1``):
only the cell size changes along a study, and the continuum is solved once per scene.

Measured (``err_*`` relative to the continuum's range over the domain, at the cell
positions, the network's ``position``): ``err_p`` (max) and ``err_p_rms`` of the turgor,
``err_g``/``err_g_rms`` of the grown volume per cell volume ``G/G0``. The continuum
reference is Richardson-extrapolated from two nested meshes (P1, second order), with
``continuum_err_p`` its own estimated error; it is kept well below the tissue errors.
With ``isotropic=True`` the continuum uses ``K = kappa l I`` (the cell-size guess that
ignores the cell shape) instead: for elongated cells that error does not shrink with ``l``.

Measured (default scene, ``rtol = 1e-8``; RMS pressure error ``err_p_rms``)
---------------------------------------------------------------------------
- rectangles 4:1 (``n = 64``), ``l/L_h = 1/2 ... 1/16``: 1.1e-2, 5.0e-3, 1.2e-3, 3.1e-4,
  fitted order 2.0 (max error 1.7, growth 1.9); with ``K = kappa l I`` (``n = 32``):
  7.5e-2, 8.1e-2, 8.3e-2 at ``1/2 ... 1/8``, no convergence (the anisotropy is 4);
- hexagons on their own outline (``n = 32``), ``1/2 ... 1/8``: 1.0e-2, 2.5e-3, 7.5e-4,
  order 1.9 (max error and growth 2.0);
- stretched bounded Voronoi tissues (aspect 4, Lloyd twice, seeds 0 and 1; ``K`` anisotropy
  about 9.5 from three periodic samples, spread 0.08), ``1/2 ... 1/8``: 3.0e-2, 1.4e-2,
  8.9e-3, order 0.9 (random cells: first order, the seeds agree within 15 %); with
  ``K = kappa l I``: 0.11, 0.12, 0.12, no convergence;
- the same stretched Voronoi cells as a label image (``"label_image"``, 24 pixels per ``l``,
  seeds 0 to 3, ``n = 64``; ``K`` from three periodic images, ``K_xx = 4.18``,
  ``K_yy = 0.460``, anisotropy 9.1, spread 0.07), ``l/L_h = 1/2 ... 1/16`` (64 to 4096
  cells, 192^2 to 1536^2 pixels): RMS pressure error 2.8e-2, 1.3e-2, 8.0e-3, 5.3e-3 (the
  seeds within 15 %), fitted order 0.63 over the three finest sizes (0.60 over the last
  halving); max pressure error 0.10, 4.7e-2, 3.0e-2, 2.4e-2 (order 0.49); RMS growth
  9.6e-3, 4.1e-3, 2.6e-3, 1.7e-3 (0.64), max growth 3.9e-2, 1.9e-2, 1.0e-2, 9.6e-3;
  reference error 2e-4. In plain words: the segmented image is described by the continuum
  as well as the polygonal tissue it was drawn from (those, seeds 0 to 3: 1.40e-2, 8.8e-3,
  5.6e-3 at ``1/4 ... 1/16``, order 0.67), because its ``K`` comes from images with the
  same wall estimators; at 48 pixels per ``l`` (seeds 0, 1) ``K_xx = 4.25`` moves towards
  the polygons' 4.32 but the errors stay within 3 % (1.26e-2, 8.3e-3, 5.2e-3). With
  ``K = kappa l I`` (seeds 0, 1): 0.11, 0.12, 0.12 at ``1/2 ... 1/8``, no convergence, 15
  times the cell problem's error at ``1/8``. Run time 47 s for the four seeds and sizes
  (the largest image: 3 s to rasterise and read, 4 s to run), 13 s for the isotropic
  contrast (2 shared cores, loaded).

3D (:data:`SOFT_PATCH_3D`, ``rtol = 1e-6``, octant reference ``n = 12``)
-------------------------------------------------------------------------
- bricks 4:1, ``l/L_h = 0.397, 0.198, 0.099`` (128, 1024, 8192 cells): 3.6e-2, 1.7e-2,
  4.5e-3, order 1.95 over the last halving (1.5 over the three; two cells along x at the
  coarsest); growth 6.7e-3, 3.5e-3, 9.2e-4 (1.92); reference error bound 4e-3 (max norm).
  With ``K = kappa l I``: 8.2e-2, 9.0e-2, 9.1e-2, no convergence (20 times worse at 0.099);
- bounded stretched 3D Voronoi tissues (aspect 4, ``K`` anisotropy about 8), seeds 0 and
  1: 0.21 at ``l/L_h = 1/2`` (64 cells, most on the boundary), 2.8e-2 at 1/4 (512 cells).
"""
from __future__ import annotations

import time

import numpy as np

__all__ = ["SOFT_PATCH", "SOFT_PATCH_3D", "rectangle_tissue", "cuboid_tissue", "brick_sides",
           "brick_ratios", "stretched_voronoi_label_image", "tissue_network",
           "tissue_permeability", "continuum_reference", "compare_tissue",
           "field_validity_study", "tissue_field_study", "run_tissue_field_study",
           "seed_statistics", "randomness_floor"]

#: The default scene (see the module docstring).
SOFT_PATCH = dict(side=4.0, eta=0.3, width=0.6, k=1.0, psi_star=0.15, eps_star=0.1,
                  strain0=0.15, t_end=1.0)
#: The 3D scene: the same patch in the cube ``[0, 2]^3`` (a 3D tissue of 4 x 4 x 4 ``L_h`` would
#: need 10^5 cells already at ``l/L_h = 1/8``).
SOFT_PATCH_3D = dict(SOFT_PATCH, side=2.0)
KINDS = ("rectangle", "hex", "voronoi", "label_image", "cubic", "brick", "voronoi3d")
KINDS_3D = ("cubic", "brick", "voronoi3d")
#: Kinds with random cells: several seeds, a seed table and a randomness floor.
RANDOM_KINDS = ("voronoi", "label_image", "voronoi3d")
#: Pixels per cell size ``l`` of the ``"label_image"`` kind.
PIXELS_PER_CELL = 24


def _stiffness(scene, dim):
    c = np.full(dim, scene["side"] / 2.0)

    def E(x):
        r2 = np.sum((np.asarray(x)[:, :dim] - c) ** 2, axis=1)
        return 1.0 - scene["eta"] * np.exp(-r2 / (2.0 * scene["width"] ** 2))

    return E


def rectangle_tissue(nx, ny, a, b):
    """A bounded ``nx x ny`` patch of ``a x b`` rectangular cells (a ``cellnet.CellNetwork``).

    Walls between x-neighbours have length ``b`` and centre distance ``a``, between
    y-neighbours length ``a`` and distance ``b``; outer areas accordingly.
    """
    import cellnet

    sq = cellnet.square_lattice(nx, ny)  # its walls and cell numbering
    e = sq.edges
    pos = np.stack([(np.arange(nx * ny) % nx + 0.5) * a,
                    (np.arange(nx * ny) // nx + 0.5) * b], axis=1)
    along_x = np.abs(pos[e[:, 1], 0] - pos[e[:, 0], 0]) > 0.5 * a
    area = np.where(along_x, b, a)
    dist = np.where(along_x, a, b)
    ix, iy = np.arange(nx * ny) % nx, np.arange(nx * ny) // nx
    outer = (b * ((ix == 0).astype(float) + (ix == nx - 1)) +
             a * ((iy == 0).astype(float) + (iy == ny - 1)))
    return cellnet.CellNetwork(np.full(nx * ny, a * b), pos, e, area, dist, outer)


def cuboid_tissue(counts, sides, *, periodic=False):
    """A box of ``counts`` cuboid cells with the side lengths ``sides`` (2D or 3D).

    The grid tissue of :func:`cellnet.square_lattice`/:func:`cellnet.cubic_lattice` with its
    walls rescaled per axis: a wall normal to axis ``d`` has the area ``prod(sides)/sides[d]``
    and the centre distance ``sides[d]``; outer areas the same on the box faces. Periodic:
    lattice vectors ``diag(counts * sides)`` (for the cell problem). No cell geometry.
    """
    import cellnet

    counts, sides = tuple(int(c) for c in counts), np.asarray(sides, dtype=float)
    dim = len(counts)
    unit = (cellnet.square_lattice if dim == 2 else cellnet.cubic_lattice)(*counts,
                                                                           periodic=periodic)
    axis = np.argmax(np.abs(unit.bond_vectors()), axis=1)  # the axis each wall is normal to
    volume = float(np.prod(sides))
    pos = unit.position * sides  # unit spacing: cell centres at (index + 1/2)
    area, dist = volume / sides[axis], sides[axis]
    if periodic:
        return cellnet.CellNetwork(np.full(unit.n_cells, volume), pos, unit.edges, area, dist,
                                   periodic=True, lattice_vectors=np.diag(np.array(counts) *
                                                                          sides),
                                   offset=unit.offset)
    index = np.round(unit.position - 0.5).astype(int)
    outer = np.zeros(unit.n_cells)
    for d in range(dim):
        on_faces = (index[:, d] == 0).astype(float) + (index[:, d] == counts[d] - 1)
        outer += on_faces * volume / sides[d]
    return cellnet.CellNetwork(np.full(unit.n_cells, volume), pos, unit.edges, area, dist,
                               outer)


def brick_sides(l, aspect):
    """Sides ``(a, b, b)`` of a cuboid cell of volume ``l^3`` elongated along x (``a = aspect
    b``)."""
    b = l * aspect ** (-1.0 / 3.0)
    return np.array([aspect * b, b, b])


def brick_ratios(counts_x, *, aspect=4.0, side=SOFT_PATCH_3D["side"]):
    """The cell sizes ``l`` at which ``counts_x`` bricks (see :func:`brick_sides`) fill the
    side along x (and ``aspect`` times as many along y and z)."""
    return tuple(float(side / (n * aspect ** (2.0 / 3.0))) for n in counts_x)


def _stretch(aspect, dim):
    """The diagonal map elongating cells along x by ``aspect`` at unchanged volume."""
    if dim == 2:
        r = np.sqrt(aspect)
        return np.array([r, 1.0 / r])
    s = aspect ** (2.0 / 3.0)
    return np.array([s, s ** -0.5, s ** -0.5])


def _stretched_voronoi(n, side, aspect, dim, seed, periodic):
    """``n`` Voronoi cells (Lloyd-relaxed twice) filling ``[0, side]^dim`` after the stretch
    :func:`_stretch` (elongated along x by ``aspect``); periodic or bounded."""
    import cellnet

    r = _stretch(aspect, dim)
    return cellnet.voronoi_tissue(n, box=tuple(side / r), seed=seed, lloyd_iterations=2,
                                  periodic=periodic, affine=np.diag(r))


def _sample_permeability(make, k_samples):
    """Mean ``K / (kappa l)`` over the periodic networks ``make(1000 + s)``, ``s <
    k_samples`` (seeds apart from the study's tissues), and the largest deviation of one
    sample from it (the ``K_spread``)."""
    from homogenisation.permeability import effective_permeability

    Ks = []
    for s in range(k_samples):
        net = make(1000 + s)
        l = float(np.mean(net.volume)) ** (1.0 / net.dim)
        Ks.append(effective_permeability(net, kappa=1.0 / l))
    Ks = np.array(Ks)
    return Ks.mean(axis=0), float(np.max(np.abs(Ks - Ks.mean(axis=0))))


def stretched_voronoi_label_image(l, *, side=SOFT_PATCH["side"], aspect=4.0, seed=0,
                                  pixels_per_cell=PIXELS_PER_CELL, periodic=False):
    """A segmented-tissue image of the stretched Voronoi tissue of the ``"voronoi"`` kind.

    The cells of :func:`cellnet.voronoi_tissue` (``(side/l)^2`` generators, Lloyd-relaxed
    twice, stretched by ``diag(sqrt(aspect), 1/sqrt(aspect))``) rasterised on square pixels:
    each pixel gets the label of the cell its centre lies in (the nearest generator in the
    stretched metric, :func:`cellnet.tissues.label_image.voronoi_label_image`), labels ``1..n``
    (label ``k + 1`` for the Voronoi tissue's cell ``k``). The pixels of a cell that came
    out in several pieces, apart from its largest, join the neighbouring cells
    (:func:`cellnet.tissues.label_image.merge_fragments`), as in a segmentation's output.

    Parameters
    ----------
    l : float
        Cell size ``(mean cell area)^(1/2)``, ``[L]`` (``L_h`` in the study).
    side : float
        Side of the square image ``[0, side]^2``, ``[L]``.
    aspect : float
        Cell elongation along x (> 0): a cell spans about ``sqrt(aspect) l`` along x and
        ``l / sqrt(aspect)`` along y.
    seed : int
        Seed of the generators.
    pixels_per_cell : float
        Pixels per cell size ``l`` (> 0; about ``pixels_per_cell^2`` pixels per cell, and
        ``pixels_per_cell / sqrt(aspect)`` across a cell's short side).
    periodic : bool
        One period of a periodic tissue (for the cell problem) instead of a bounded one.

    Returns
    -------
    (labels, spacing)
        ``labels``: int32 array of shape ``(N, N)``, indexed ``(row, col) = (y, x)`` as
        :func:`cellnet.from_label_image` reads images, with
        ``N = round(side pixels_per_cell / l)``; ``spacing``: the pixel size ``side / N``,
        ``[L]``, so that the image covers the square exactly.

    Raises
    ------
    ValueError
        ``l``, ``side``, ``aspect`` or ``pixels_per_cell`` not a finite number > 0, or
        fewer than two cells.
    """
    from cellnet.tissues.label_image import merge_fragments, voronoi_label_image

    for name, v in (("l", l), ("side", side), ("aspect", aspect),
                    ("pixels_per_cell", pixels_per_cell)):
        if isinstance(v, bool) or not isinstance(v, (int, float, np.number)) \
                or not (np.isfinite(v) and v > 0):
            raise ValueError(f"{name}: must be a finite number > 0 (got {v!r})")
    n = int(round((side / l) ** 2))
    if n < 2:
        raise ValueError(f"l: {l} leaves {n} cell(s) in the side {side}; need two or more")
    r = _stretch(aspect, 2)
    net = _stretched_voronoi(n, side, aspect, 2, seed, periodic)
    N = int(round(side * pixels_per_cell / l))
    # rasterise in the unstretched box side/r, where the cells are the plain Voronoi cells
    # of the generators; its N x N pixel centres map onto those of the square image
    box = side / r
    points = net.position / r
    if periodic:
        points = np.mod(points, box)  # the division can round a point onto the period
        points[points >= box] = 0.0
    labels = voronoi_label_image(points, box, (N, N), periodic=periodic, first_label=1)
    # a thin oblique cell can rasterise into pieces whose pixels do not touch (seed 2 at
    # l = 1/16: 2 pixels of label 435); a segmentation's cells are connected, so the stray
    # pixels join their neighbours
    return merge_fragments(labels, background=None, periodic=periodic), side / N


def tissue_network(kind, l, *, scene=None, aspect=4.0, seed=0, periodic=False,
                   pixels_per_cell=PIXELS_PER_CELL):
    """The bounded (Voronoi kinds: or periodic) tissue of ``kind`` with cell size ``l``
    filling the scene's domain (default :data:`SOFT_PATCH`, 3D kinds :data:`SOFT_PATCH_3D`).

    ``"label_image"``: :func:`cellnet.from_label_image` of
    :func:`stretched_voronoi_label_image` (``pixels_per_cell`` pixels per ``l``).
    """
    import cellnet
    from cellnet.tissues.sources import build_tissue

    if scene is None:
        scene = SOFT_PATCH_3D if kind in KINDS_3D else SOFT_PATCH
    X = scene["side"]
    if kind == "rectangle":
        a, b = l * np.sqrt(aspect), l / np.sqrt(aspect)
        nx, ny = int(round(X / a)), int(round(X / b))
        if abs(nx * a - X) > 1e-9 * X or abs(ny * b - X) > 1e-9 * X:
            raise ValueError(f"l: {l} with aspect {aspect} does not tile the side {X}")
        return rectangle_tissue(nx, ny, a, b)
    if kind == "hex":
        s = l * (2.0 / np.sqrt(3.0)) ** 0.5  # hexagon area sqrt(3)/2 s^2 = l^2
        n = int(round(X / s))
        return build_tissue({"kind": "hex", "nx": n, "ny": int(round(X / (s * np.sqrt(3) / 2))),
                             "spacing": s})
    if kind in ("voronoi", "voronoi3d"):
        dim = 2 if kind == "voronoi" else 3
        return _stretched_voronoi(int(round((X / l) ** dim)), X, aspect, dim, seed, periodic)
    if kind == "label_image":
        labels, spacing = stretched_voronoi_label_image(l, side=X, aspect=aspect, seed=seed,
                                                        pixels_per_cell=pixels_per_cell)
        # read as a user's segmented image: every label a cell, no background
        return cellnet.from_label_image(labels, spacing=spacing, background=None)
    if kind == "cubic":
        n = int(round(X / l))
        return build_tissue({"kind": "cubic", "nx": n, "ny": n, "nz": n, "spacing": X / n})
    if kind == "brick":
        sides = brick_sides(l, aspect)
        counts = np.round(X / sides).astype(int)
        if np.any(np.abs(counts * sides - X) > 1e-9 * X):
            raise ValueError(f"l: {l} with aspect {aspect} does not tile the side {X} "
                             "(use brick_ratios)")
        return cuboid_tissue(counts, sides)
    raise ValueError(f"kind: expected one of {KINDS}, got {kind!r}")


def tissue_permeability(kind, *, aspect=4.0, k_samples=3, pixels_per_cell=PIXELS_PER_CELL):
    """``K / (kappa l)`` of the kind's periodic cell problem (dimensionless tensor).

    With ``kappa = 1/l`` this is ``K`` in the study's units. Voronoi: the mean over
    ``k_samples`` periodic tissues of 400 cells (3D: 343 cells) and the largest deviation of
    a sample from it as ``K_spread``. Label image: the same over periodic label images of
    400 cells (:func:`stretched_voronoi_label_image` with ``periodic=True``, read by
    :func:`cellnet.from_label_image`), so that ``K`` carries the image's wall estimator.
    """
    import cellnet
    from cellnet.tissues.sources import build_tissue
    from homogenisation.lattices import rectangular_lattice
    from homogenisation.permeability import effective_permeability

    if kind == "rectangle":
        a, b = np.sqrt(aspect), 1.0 / np.sqrt(aspect)  # l = 1
        return effective_permeability(rectangular_lattice(a, b), kappa=1.0), 0.0
    if kind == "hex":
        s = (2.0 / np.sqrt(3.0)) ** 0.5
        K = effective_permeability(build_tissue({"kind": "hex", "nx": 1, "ny": 2, "spacing": s,
                                                 "periodic": True}), kappa=1.0)
        return K, 0.0
    if kind in ("voronoi", "voronoi3d"):
        dim = 2 if kind == "voronoi" else 3
        n_cells, side = (400, 20.0) if dim == 2 else (343, 7.0)
        return _sample_permeability(
            lambda seed: _stretched_voronoi(n_cells, side, aspect, dim, seed, True), k_samples)
    if kind == "label_image":
        # the same statistics as the study's images: 400 cells of l = 1, periodic images
        def sample(seed):
            labels, spacing = stretched_voronoi_label_image(
                1.0, side=20.0, aspect=aspect, seed=seed, pixels_per_cell=pixels_per_cell,
                periodic=True)
            return cellnet.from_label_image(labels, spacing=spacing, background=None,
                                            periodic=True)

        return _sample_permeability(sample, k_samples)
    if kind == "cubic":
        return effective_permeability(build_tissue({"kind": "cubic", "nx": 1, "ny": 1, "nz": 1,
                                                    "periodic": True}), kappa=1.0), 0.0
    if kind == "brick":  # l = 1
        net = cuboid_tissue((2, 2, 2), brick_sides(1.0, aspect), periodic=True)
        return effective_permeability(net, kappa=1.0), 0.0
    raise ValueError(f"kind: expected one of {KINDS}, got {kind!r}")


def _run_field(mesh, K, scene, dim, rtol):
    from continuum.field import HydraulicField

    f = HydraulicField(mesh, E=_stiffness(scene, dim), tau=1.0, eps_star=scene["eps_star"],
                       K=K, k=scene["k"], psi_star=scene["psi_star"])
    # the direct solver on tetrahedra, not the network rule's AMG-CG above 3000 nodes:
    # level in CPU time on 4913 nodes (1.9-2.4 s against 2.6 s, the same 25 steps, loaded
    # machine), and a run on AMG-CG of 35937 nodes held 8 GB after 5 minutes
    res = f.simulate((0.0, scene["t_end"]), strain0=scene["strain0"], rtol=rtol,
                     t_eval=[scene["t_end"]], solver="ldl" if dim == 3 else "auto")
    return f, res


def continuum_reference(K, *, scene=SOFT_PATCH, dim=2, n=48, mesh=None, rtol=1e-8):
    """The continuum at ``t_end`` on two nested meshes, Richardson-extrapolated.

    Parameters
    ----------
    K : (dim, dim) array
        Permeability.
    n : int
        Grid cells per side of the coarse box mesh (the fine one has ``2 n``); in 3D with
        ``K`` along the axes, of the octant ``[0, X/2]^3`` the mirror-symmetric scene
        reduces to.
    mesh : skfem mesh, optional
        A coarse mesh of the outline instead of the box (refined once for the fine one).

    Returns
    -------
    dict
        ``probe(points) -> (p, g)``: extrapolated pressure and grown volume per reference
        volume at points ``(N, dim)``; ``err_p``/``err_g``: estimated errors of the
        extrapolated values (the coarse-fine difference over 3, a bound for the fine
        mesh's error); ``p_range``/``g_range``; ``n_nodes`` (fine); ``seconds``.
    """
    from skfem import Basis, ElementTetP1, ElementTriP1

    from continuum import meshes

    start = time.perf_counter()
    X = scene["side"]
    K = np.asarray(K, dtype=float)
    # 3D with K along the axes: the scene is mirror-symmetric about the mid-planes, so the
    # no-flux box solution is that of one octant [0, X/2]^3 (no flux on the mid-planes too)
    # reflected: 8 times fewer nodes for the same mesh size
    octant = (mesh is None and dim == 3
              and np.all(np.abs(K - np.diag(np.diag(K))) <= 1e-12 * np.abs(K).max()))
    if mesh is None:
        g = np.linspace(0.0, X / 2 if octant else X, n + 1)
        coarse = meshes.rectangle(g, g) if dim == 2 else meshes.box(g, g, g)
    else:
        coarse = mesh
    fine = coarse.refined()
    out = []
    for m in (coarse, fine):
        f, res = _run_field(m, K, scene, dim, rtol)
        basis = Basis(m, ElementTriP1() if dim == 2 else ElementTetP1())
        out.append((basis, res.pressure[-1], res.growth[-1], f))

    def probe_one(k, points):
        basis, p, g, _ = out[k]
        x = np.asarray(points, float)
        if octant:
            x = X / 2 - np.abs(x - X / 2)
        P = basis.probes(x.T)
        return P @ p, P @ g

    fb, fp, fg, ff = out[1]
    # refinement keeps the coarse vertices first: compare there (no point location, which
    # can put a vertex on a polygonal outline just outside the mesh by round-off)
    nc = out[0][3].n_nodes
    if not np.allclose(ff.x[:nc], out[0][3].x):
        raise RuntimeError("continuum_reference: the refined mesh does not start with the "
                           "coarse vertices (scikit-fem's refined() changed its numbering)")
    err_p = float(np.max(np.abs(fp[:nc] - out[0][1]))) / 3.0
    err_g = float(np.max(np.abs(fg[:nc] - out[0][2]))) / 3.0

    def probe(points):
        p1, g1 = probe_one(1, points)
        p0, g0 = probe_one(0, points)
        return (4.0 * p1 - p0) / 3.0, (4.0 * g1 - g0) / 3.0

    return dict(probe=probe, err_p=err_p, err_g=err_g,
                p_range=float(np.ptp(fp)), g_range=float(np.ptp(fg)),
                n_nodes=ff.n_nodes, seconds=time.perf_counter() - start)


def _run_tissue(net, scene, rtol):
    import cellnet

    l = float(np.mean(net.volume)) ** (1.0 / net.dim)
    tissue = cellnet.Tissue(net, E=_stiffness(scene, net.dim), tau=1.0,
                            eps_star=scene["eps_star"], kappa=1.0 / l, k=scene["k"],
                            psi_star=scene["psi_star"])
    res = tissue.simulate((0.0, scene["t_end"]), strain0=scene["strain0"], rtol=rtol,
                          t_eval=[scene["t_end"]])
    return l, res.pressure[-1], res.grown_volume[-1] / net.volume, res.stats


def compare_tissue(net, reference, *, scene=SOFT_PATCH, rtol=1e-8):
    """Errors of one tissue against a :func:`continuum_reference` (see the module notes)."""
    start = time.perf_counter()
    l, p, g, stats = _run_tissue(net, scene, rtol)
    pc, gc = reference["probe"](net.position)
    dp, dg = np.abs(p - pc), np.abs(g - gc)
    return dict(l=l, n_cells=net.n_cells,
                err_p=float(dp.max()) / reference["p_range"],
                err_p_rms=float(np.sqrt(np.mean(dp ** 2))) / reference["p_range"],
                err_g=float(dg.max()) / reference["g_range"],
                err_g_rms=float(np.sqrt(np.mean(dg ** 2))) / reference["g_range"],
                water_balance_error=stats["water_balance_error"],
                tissue_seconds=time.perf_counter() - start)


def field_validity_study(kind="rectangle", ratios=(1 / 2, 1 / 4, 1 / 8, 1 / 16), *,
                         aspect=4.0, seeds=(0,), isotropic=False, scene=None, n=48,
                         rtol=1e-8, hex_refinements=2, periodic=False,
                         pixels_per_cell=PIXELS_PER_CELL):
    """Tissue against continuum over cell sizes ``l/L_h`` in ``ratios`` (see the module).

    Parameters
    ----------
    kind : {"rectangle", "hex", "voronoi", "label_image", "cubic", "brick", "voronoi3d"}
        The last three are 3D (scene :data:`SOFT_PATCH_3D`).
    ratios : sequence of float
        ``l/L_h`` values (``L_h = 1``); bricks: :func:`brick_ratios`.
    aspect : float
        Cell elongation along x (rectangle, voronoi, label_image, brick, voronoi3d).
    seeds : sequence of int
        Tissue seeds (voronoi, label_image, voronoi3d); one row per seed and ratio.
    isotropic : bool
        Run the continuum with ``K = kappa l I`` instead of the cell problem's tensor.
    scene : dict, optional
        Overrides of :data:`SOFT_PATCH`.
    n : int
        Coarse continuum grid cells per side (box outlines).
    hex_refinements : int
        Refinements of the hex outline mesh (cut from the coarsest tissue) for the coarse
        continuum.
    periodic : bool
        Voronoi kinds: periodic tissues of the box instead of bounded ones. The scene is
        mirror-symmetric about the box's mid-planes, so with ``K`` along the axes the no-flux
        box continuum is also the periodic one (the stiffness extended evenly across the
        faces); no outer cells with cut walls.
    pixels_per_cell : float
        Label image: pixels per cell size ``l`` of the tissue's and the cell problem's
        images (:func:`stretched_voronoi_label_image`).

    Returns
    -------
    (rows, summary)
        ``rows``: one dict per tissue with ``kind``, ``l_over_Lh``, ``seed``, ``n_cells``,
        the errors of :func:`compare_tissue`, ``K`` (as a list), ``continuum_err_p``;
        ``summary``: ``order_err_p``, ``order_err_g`` (and the rms ones) fitted over the
        three finest ratios on the seed-mean errors, ``K``, ``K_spread`` (voronoi: over the
        periodic samples), ``anisotropy``, ``isotropic``.
    """
    from homogenisation.compare import fitted_order

    if kind not in KINDS:
        raise ValueError(f"kind: expected one of {KINDS}, got {kind!r}")
    if periodic and kind not in ("voronoi", "voronoi3d"):
        raise ValueError(f"periodic: only for the Voronoi kinds, not {kind!r}")
    dim = 3 if kind in KINDS_3D else 2
    sc = dict(SOFT_PATCH if dim == 2 else SOFT_PATCH_3D)
    if scene:
        unknown = set(scene) - set(sc)
        if unknown:
            raise ValueError(f"scene: unknown keys {sorted(unknown)}")
        sc.update(scene)
    if isotropic:  # kappa l I with kappa = 1/l: no cell problem to solve
        K, spread = np.eye(dim), 0.0
    else:
        K, spread = tissue_permeability(kind, aspect=aspect, pixels_per_cell=pixels_per_cell)
    ref_cache = {}
    rows = []
    for ratio in ratios:
        for seed in (seeds if kind in RANDOM_KINDS else (0,)):
            net = tissue_network(kind, ratio, scene=sc, aspect=aspect, seed=seed,
                                 periodic=periodic, pixels_per_cell=pixels_per_cell)
            # hex: the continuum runs on this tissue's own (jagged) outline, cut from its
            # cells and refined to about the mesh size of the coarsest tissue's
            key = ratio if kind == "hex" else "box"
            if key not in ref_cache:
                mesh = None
                if kind == "hex":
                    from continuum import meshes

                    r = max(0, hex_refinements - int(round(np.log2(max(ratios) / ratio))))
                    mesh, _ = meshes.from_cell_complex(net, refinements=r)
                ref_cache[key] = continuum_reference(K, scene=sc, dim=dim, n=n, mesh=mesh,
                                                     rtol=rtol)
            ref = ref_cache[key]
            row = dict(kind=kind, l_over_Lh=ratio, seed=seed, aspect=aspect,
                       isotropic=isotropic, periodic=periodic, dim=dim)
            row.update(compare_tissue(net, ref, scene=sc, rtol=rtol))
            row.update(K=np.asarray(K).tolist(), continuum_err_p=ref["err_p"] / ref["p_range"],
                       continuum_err_g=ref["err_g"] / ref["g_range"],
                       continuum_nodes=ref["n_nodes"])
            rows.append(row)
    summary = dict(kind=kind, dim=dim, periodic=periodic, aspect=aspect, isotropic=isotropic,
                   K=np.asarray(K).tolist(),
                   K_spread=spread, anisotropy=float(np.ptp(np.linalg.eigvalsh(K)) /
                                                    np.min(np.linalg.eigvalsh(K)) + 1.0))
    for key in ("err_p", "err_p_rms", "err_g", "err_g_rms"):
        means = [np.mean([r[key] for r in rows if r["l_over_Lh"] == ratio]) for ratio in ratios]
        summary[f"mean_{key}"] = [float(m) for m in means]
        summary[f"order_{key}"] = fitted_order(list(ratios), means, last=3)
        summary[f"order_last_{key}"] = fitted_order(list(ratios), means, last=2)
    summary["ratios"] = list(ratios)
    if len(seeds) > 1 and kind in RANDOM_KINDS:
        summary["seed_table"] = seed_statistics(rows)
        summary["floor_l_over_Lh"] = randomness_floor(summary["seed_table"])
    return rows, summary


def _in_study_units(network, mesh, scale):
    """The bounded ``network`` and its outline ``mesh`` with lengths multiplied by ``scale``
    and moved so that the outline's bounding box is centred in ``[0, X]^dim``; ``X`` (the
    box's largest side) is returned as the scene's ``side`` (the soft patch at its centre)."""
    import cellnet

    d = network.dim
    low, high = mesh.p.min(axis=1) * scale, mesh.p.max(axis=1) * scale
    side = float(np.max(high - low))
    shift = side / 2.0 - (low + high) / 2.0
    pos = network.position * scale
    outer = None if network.outer_area is None else network.outer_area * scale ** (d - 1)
    net = cellnet.CellNetwork(network.volume * scale ** d, pos + shift, network.edges,
                              network.wall_area * scale ** (d - 1), network.distance * scale,
                              outer)
    moved = type(mesh)(mesh.p * scale + shift[:, None], mesh.t)
    return net, moved, side


def tissue_field_study(network, ratios=(1 / 2, 1 / 4, 1 / 8), *, scene=None, refinements=1,
                       rtol=1e-8):
    """The soft-patch scene on a given tissue (a scene's, ``cellnet compare field --tissue``)
    against the continuum on the tissue's own outline, at cell sizes ``l/L_h`` in ``ratios``.

    The tissue keeps its shape; for each ratio its lengths are scaled so that its cell size
    ``l = (mean cell volume)^(1/dim)`` is ``ratio`` (``L_h = 1``) and it is centred in the
    scene's square (cube) of side ``X``, its outline's largest extent: the patch
    ``E = 1 - eta exp(-|x - c|^2 / (2 w^2))`` sits at its centre. The continuum runs on the
    mesh of the tissue's outline (:func:`continuum.meshes.from_cell_complex`, ``refinements``
    halvings, then one more for the Richardson pair) with ``K = kappa l I`` (``kappa = 1/l``:
    ``K = I``): a tissue of its own has no periodic sample for the cell problem, so this is
    the isotropic guess, exact for square and hexagonal cells, first order in the anisotropy
    for others. Errors as in :func:`field_validity_study`; one tissue gives no order (its size
    against ``L_h`` changes with the ratio as much as its cell size does).

    Parameters
    ----------
    network : cellnet.CellNetwork
        Bounded, 2D or 3D, carrying its cell complex (:attr:`cellnet.CellNetwork.geometry`;
        a label image with ``polygons=True``).
    ratios : sequence of float
    scene : dict, optional
        Overrides of :data:`SOFT_PATCH` (``side`` is the tissue's).
    refinements : int
    rtol : float

    Returns
    -------
    (rows, summary)
        As :func:`field_validity_study` (``kind = "tissue"``, ``K`` the identity).
    """
    from continuum import meshes

    if network.periodic or network.dim not in (2, 3):
        raise ValueError("network: expected a bounded 2D or 3D tissue (the continuum runs on "
                         f"its outline), got a {'periodic ' if network.periodic else ''}"
                         f"{network.dim}D one")
    if network.geometry is None:
        raise ValueError("network: carries no cell complex, so its outline cannot be meshed "
                         "(a label image: build it with polygons=True)")
    dim = network.dim
    sc = dict(SOFT_PATCH if dim == 2 else SOFT_PATCH_3D)
    if scene:
        unknown = set(scene) - set(sc) | ({"side"} & set(scene))
        if unknown:
            raise ValueError(f"scene: unknown keys {sorted(unknown)} (side is the tissue's)")
        sc.update(scene)
    mesh, _ = meshes.from_cell_complex(network, refinements=refinements)
    l0 = float(np.mean(network.volume)) ** (1.0 / dim)
    K = np.eye(dim)
    rows = []
    for ratio in ratios:
        net, moved, side = _in_study_units(network, mesh, ratio / l0)
        sc["side"] = side
        ref = continuum_reference(K, scene=sc, dim=dim, mesh=moved, rtol=rtol)
        row = dict(kind="tissue", l_over_Lh=ratio, seed=0, isotropic=True, dim=dim,
                   side_over_Lh=side)
        row.update(compare_tissue(net, ref, scene=sc, rtol=rtol))
        row.update(K=K.tolist(), continuum_err_p=ref["err_p"] / ref["p_range"],
                   continuum_err_g=ref["err_g"] / ref["g_range"],
                   continuum_nodes=ref["n_nodes"])
        rows.append(row)
    # one tissue at several l/L_h: its size against L_h changes too, so no order is fitted
    summary = dict(kind="tissue", dim=dim, periodic=False, aspect=None, isotropic=True,
                   K=K.tolist(), K_spread=0.0, anisotropy=1.0, ratios=list(ratios),
                   n_cells=int(network.n_cells),
                   side_over_Lh=[float(r["side_over_Lh"]) for r in rows])
    for key in ("err_p", "err_p_rms", "err_g", "err_g_rms"):
        summary[f"mean_{key}"] = [float(r[key]) for r in rows]
    return rows, summary


def _tissue_answer(s):
    """In words: the errors of one tissue at each ``l/L_h`` and its size in ``L_h``."""
    sizes = "; ".join(f"l/L_h = {r:.3g} (the tissue {x:.3g} L_h across): {p:.3g}, growth {g:.3g}"
                      for r, x, p, g in zip(s["ratios"], s["side_over_Lh"],
                                            s["mean_err_p_rms"], s["mean_err_g_rms"]))
    return (f"{s['study']} ({s['n_cells']} cells, {s['dim']}D) with K = kappa l I: RMS "
            f"pressure error relative to the continuum's range at {sizes}")


def run_tissue_field_study(out_dir, network, *, quick=False, name="tissue", **options):
    """:func:`tissue_field_study` into ``out_dir``: ``field_validity_tissue.csv`` and
    ``.json`` (rows, summary with the answer in words); quick: ``l/L_h = 1/2, 1/4``.

    Returns
    -------
    dict
        ``rows``, ``summaries`` (one), ``answers`` (the lines to print), ``files``.
    """
    import csv
    import json
    from pathlib import Path

    if quick:
        options.setdefault("ratios", (1 / 2, 1 / 4))
    rows, summary = tissue_field_study(network, **options)
    for row in rows:
        row["study"] = name
    summary["study"] = name
    summary["answer"] = _tissue_answer(summary)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "field_validity_tissue.csv"
    keys = ["study"] + [k for k in COLUMNS if k != "K"] + ["side_over_Lh", "K"]
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        for row in rows:
            w.writerow({k: (json.dumps(row[k]) if k == "K" else row.get(k)) for k in keys})
    json_path = out / "field_validity_tissue.json"
    json_path.write_text(json.dumps(dict(scene=SOFT_PATCH if summary["dim"] == 2 else
                                         SOFT_PATCH_3D, columns=dict(
                                             COLUMNS, side_over_Lh="side of the scene's "
                                             "square: the tissue's largest extent (L_h)"),
                                         summaries=[summary], answers=[summary["answer"]],
                                         rows=rows), indent=1, default=float))
    return dict(rows=rows, summaries=[summary], answers=[summary["answer"]],
                files=[path, json_path])


def seed_statistics(rows, keys=("err_p_rms", "err_p", "err_g_rms", "err_g"), level=0.95):
    """Mean and Student-t confidence interval of each error over the seeds, per ``l/L_h``.

    Returns one dict per ratio (coarse to fine) with ``l_over_Lh``, ``n_seeds``, ``n_cells``
    (mean) and for each key ``mean_<key>``, ``sd_<key>`` and ``ci_<key>``, the half-width
    ``t_{(1+level)/2, n-1} sd / sqrt(n)`` of the interval for the mean.
    """
    from scipy.stats import t as student

    table = []
    for ratio in sorted({r["l_over_Lh"] for r in rows}, reverse=True):
        sub = [r for r in rows if r["l_over_Lh"] == ratio]
        n = len(sub)
        row = dict(l_over_Lh=ratio, n_seeds=n,
                   n_cells=float(np.mean([r["n_cells"] for r in sub])))
        q = float(student.ppf(0.5 + level / 2, n - 1)) if n > 1 else float("nan")
        for key in keys:
            v = np.array([r[key] for r in sub])
            sd = float(np.std(v, ddof=1)) if n > 1 else float("nan")
            row.update({f"mean_{key}": float(v.mean()), f"sd_{key}": sd,
                        f"ci_{key}": q * sd / np.sqrt(n)})
        table.append(row)
    return table


def randomness_floor(table, key="err_p_rms"):
    """The coarsest ``l/L_h`` from which the mean error stops shrinking significantly: the
    first halving whose decrease is within the two 95 % intervals (``mean_coarse -
    mean_fine <= ci_coarse + ci_fine``); ``None`` while every step still shrinks it."""
    for coarse, fine in zip(table, table[1:]):
        drop = coarse[f"mean_{key}"] - fine[f"mean_{key}"]
        if drop <= coarse[f"ci_{key}"] + fine[f"ci_{key}"]:
            return coarse["l_over_Lh"]
    return None



# ------------------------------------------------------------------------------------------
# the whole study: tables and figures
# ------------------------------------------------------------------------------------------

#: What each stored column means.
COLUMNS = {
    "kind": "tissue: rectangle (a x b cells), hex, voronoi (bounded, stretched), label_image "
            "(the stretched Voronoi tissue as a segmented image), cubic (3D)",
    "l_over_Lh": "cell size l = (mean cell volume)^(1/dim) over L_h (-)",
    "seed": "tissue seed (voronoi, label_image)",
    "aspect": "cell elongation along x (rectangle, voronoi, label_image) (-)",
    "isotropic": "True: continuum with K = kappa l I instead of the cell problem's tensor",
    "l": "cell size (L_h)",
    "n_cells": "number of cells",
    "err_p": "max over cells |p_i - p(x_i)| / (range of p in the continuum) (-)",
    "err_p_rms": "RMS of the same (-)",
    "err_g": "max over cells |G_i/G0_i - g(x_i)| / (range of g) (-)",
    "err_g_rms": "RMS of the same (-)",
    "water_balance_error": "relative water balance of the tissue run (-)",
    "tissue_seconds": "run time of the tissue (s)",
    "K": "permeability tensor of the continuum (L_h^2/(tau E0))",
    "continuum_err_p": "estimated error of the continuum reference, relative (-)",
    "continuum_err_g": "the same for g (-)",
    "continuum_nodes": "nodes of the finer continuum mesh",
}

STUDIES = {
    # name: (kind, kwargs, ratios, quick ratios)
    "rectangle": ("rectangle", dict(aspect=4.0), (1 / 2, 1 / 4, 1 / 8, 1 / 16), (1 / 2, 1 / 4)),
    "rectangle-isotropic": ("rectangle", dict(aspect=4.0, isotropic=True),
                            (1 / 2, 1 / 4, 1 / 8, 1 / 16), (1 / 2, 1 / 4)),
    "hex": ("hex", {}, (1 / 2, 1 / 4, 1 / 8), (1 / 2, 1 / 4)),
    "voronoi": ("voronoi", dict(aspect=4.0, seeds=tuple(range(8))),
                (1 / 2, 1 / 4, 1 / 8, 1 / 16, 1 / 32), (1 / 2, 1 / 4)),
    "voronoi-isotropic": ("voronoi", dict(aspect=4.0, seeds=(0, 1, 2), isotropic=True),
                          (1 / 2, 1 / 4, 1 / 8, 1 / 16), (1 / 2, 1 / 4)),
    "label_image": ("label_image", dict(aspect=4.0, seeds=tuple(range(4))),
                    (1 / 2, 1 / 4, 1 / 8, 1 / 16), (1 / 2, 1 / 4)),
    "label_image-isotropic": ("label_image", dict(aspect=4.0, seeds=(0, 1), isotropic=True),
                              (1 / 2, 1 / 4, 1 / 8), (1 / 2, 1 / 4)),
}

#: The 3D studies (scene :data:`SOFT_PATCH_3D`, ``cellnet compare field --dim 3``).
STUDIES_3D = {
    "brick": ("brick", dict(aspect=4.0), brick_ratios((2, 4, 8)), brick_ratios((2, 4))),
    "brick-isotropic": ("brick", dict(aspect=4.0, isotropic=True), brick_ratios((2, 4, 8)),
                        brick_ratios((2, 4))),
    "voronoi3d": ("voronoi3d", dict(aspect=4.0, seeds=(0, 1)), (1 / 2, 1 / 4), (1 / 2,)),
    "voronoi3d-periodic": ("voronoi3d", dict(aspect=4.0, seeds=(0, 1), periodic=True),
                           (1 / 2, 1 / 4), (1 / 2,)),
    "voronoi3d-isotropic": ("voronoi3d", dict(aspect=4.0, seeds=(0, 1), isotropic=True),
                            (1 / 2, 1 / 4), (1 / 2,)),
}

#: Columns of the seed table (``field_voronoi_seeds.csv``; see :func:`seed_statistics`).
SEED_COLUMNS = ("study", "l_over_Lh", "n_seeds", "n_cells", "mean_err_p_rms", "ci_err_p_rms",
                "sd_err_p_rms", "mean_err_p", "ci_err_p", "mean_err_g_rms", "ci_err_g_rms",
                "mean_err_g", "ci_err_g")


def run_field_study(out_dir=".", quick=False, studies=None, n=None, dim=2, seeds=None):
    """Run the tissue-vs-field studies, write ``field_validity.csv``/``.json`` and figures
    (3D: ``field_validity_3d.*``), and for random tissues over several seeds the seed table
    ``field_voronoi_seeds.csv`` (``_3d``).

    Parameters
    ----------
    out_dir : str or path
        Output folder (created).
    quick : bool
        Fewer ratios and seeds and a coarser continuum (a smoke run of a minute or two).
    studies : sequence of str, optional
        Names from :data:`STUDIES` (2D) or :data:`STUDIES_3D` (default all of ``dim``).
    n : int, optional
        Coarse continuum grid cells per side (default 64, quick 24; 3D 10, quick 6).
    dim : {2, 3}
    seeds : int, optional
        Seeds of the random-tissue studies (default theirs: 8 for the 2D Voronoi study;
        quick at most 2).

    Returns
    -------
    dict
        ``rows``, ``summaries`` (one per study, with the fitted orders and the answer in
        words), ``answers`` (the lines to print), ``files``.
    """
    import csv
    import json
    from pathlib import Path

    if dim not in (2, 3):
        raise ValueError(f"dim: expected 2 or 3, got {dim!r}")
    table = STUDIES if dim == 2 else STUDIES_3D
    names = list(table) if studies is None else list(studies)
    for name in names:
        if name not in table:
            raise ValueError(f"studies: unknown {dim}D study {name!r} (available: "
                             f"{list(table)})")
    if seeds is not None and (isinstance(seeds, bool) or int(seeds) != seeds or seeds < 1):
        raise ValueError(f"seeds: expected an integer >= 1, got {seeds!r}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if n is None:
        n = (24 if quick else 64) if dim == 2 else (6 if quick else 12)
    n = int(n)
    rows, summaries = [], []
    for name in names:
        kind, kw, ratios, quick_ratios = table[name]
        kw = dict(kw)
        if "seeds" in kw:
            count = len(kw["seeds"]) if seeds is None else int(seeds)
            kw["seeds"] = tuple(range(min(count, 2) if quick else count))
        r, s = field_validity_study(kind, quick_ratios if quick else ratios, n=n,
                                    rtol=1e-8 if dim == 2 else 1e-6, **kw)
        for row in r:
            row["study"] = name
        s["study"] = name
        s["answer"] = _answer(s)
        rows += r
        summaries.append(s)
    answers = [s["answer"] for s in summaries] + _contrasts(summaries)
    suffix = "" if dim == 2 else "_3d"
    files = []
    seed_rows = [dict(t, study=s["study"]) for s in summaries for t in s.get("seed_table", [])]
    if seed_rows:
        path = out / f"field_voronoi_seeds{suffix}.csv"
        with open(path, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(SEED_COLUMNS), extrasaction="ignore")
            w.writeheader()
            for row in seed_rows:
                w.writerow({k: (f"{row[k]:.4g}" if isinstance(row[k], float) else row[k])
                            for k in SEED_COLUMNS})
        files.append(path)
    path = out / f"field_validity{suffix}.csv"
    keys = ["study"] + [k for k in COLUMNS if k != "K"] + ["K"]
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        for row in rows:
            w.writerow({k: (json.dumps(row[k]) if k == "K" else row.get(k)) for k in keys})
    files.append(path)
    path = out / f"field_validity{suffix}.json"
    path.write_text(json.dumps(dict(scene=SOFT_PATCH if dim == 2 else SOFT_PATCH_3D,
                                    columns=COLUMNS, summaries=summaries, answers=answers,
                                    rows=rows), indent=1, default=float))
    files.append(path)
    files += _figures(out, rows, summaries, suffix=suffix, picture=dim == 2)
    return dict(rows=rows, summaries=summaries, answers=answers, files=files)


def _contrasts(summaries):
    """In words: the error with ``K = kappa l I`` against the cell problem's ``K``."""
    lines = []
    by_name = {s["study"]: s for s in summaries}
    for name, s in by_name.items():
        iso = by_name.get(f"{name}-isotropic")
        if iso is None or s["isotropic"]:
            continue
        common = [r for r in s["ratios"] if r in iso["ratios"]]
        if not common:
            continue
        r = min(common)
        e = s["mean_err_p_rms"][s["ratios"].index(r)]
        ei = iso["mean_err_p_rms"][iso["ratios"].index(r)]
        lines.append(f"{name}: at l/L_h = {r:.3g} the RMS pressure error with K = kappa l I "
                     f"is {ei:.3g}, {ei / e:.1f} times the {e:.3g} with the cell problem's K "
                     f"(anisotropy {s['anisotropy']:.2f}): the anisotropic K is needed"
                     if ei > 1.5 * e else
                     f"{name}: at l/L_h = {r:.3g} K = kappa l I gives {ei:.3g} against {e:.3g}")
    return lines


def _answer(s):
    e = s["mean_err_p_rms"]
    shrink = "shrinks" if len(e) > 1 and e[-1] < 0.7 * e[0] else "does not shrink"
    K = "K = kappa l I (cell size only)" if s["isotropic"] else "the cell problem's K"
    if len(e) == 1:
        return (f"{s['study']} ({s.get('dim', 2)}D): with {K}, the RMS pressure error is "
                f"{e[0]:.3g} at l/L_h = {s['ratios'][0]:.3g} (one size: no order)")
    text = (f"{s['study']} ({s.get('dim', 2)}D): with {K}, the RMS pressure error {shrink} "
            f"from {e[0]:.3g} to {e[-1]:.3g} over l/L_h = {s['ratios'][0]:.3g} ... "
            f"{s['ratios'][-1]:.3g} (fitted order {s['order_err_p_rms']:.2f}, over the last "
            f"halving {s['order_last_err_p_rms']:.2f}; growth {s['order_err_g_rms']:.2f}, "
            f"{s['order_last_err_g_rms']:.2f})")
    table = s.get("seed_table")
    if table:
        cells = "; ".join(f"{t['l_over_Lh']:.3g}: {t['mean_err_p_rms']:.3g} +- "
                          f"{t['ci_err_p_rms']:.2g}" for t in table)
        floor = s.get("floor_l_over_Lh")
        text += (f". Over {table[0]['n_seeds']} seeds (mean +- 95 % interval) {cells}; "
                 + (f"below l/L_h = {floor:.3g} the decrease is within the 95 % intervals "
                    f"(the randomness floor, unless more seeds narrow the intervals)"
                    if floor is not None else
                    "it still shrinks at the finest size (no floor reached)"))
    return text


def _figures(out, rows, summaries, suffix="", picture=True):
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:  # plots are optional
        return []
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for s in summaries:
        for ax, key in zip(axes, ("mean_err_p_rms", "mean_err_g_rms")):
            ax.loglog(s["ratios"], s[key], "o-" if not s["isotropic"] else "s--",
                      label=s["study"])
    for ax, what in zip(axes, ("pressure", "growth")):
        r = np.array([1 / 2, 1 / 16])
        ax.loglog(r, 0.02 * (r / 0.5) ** 2, "k:", label="slope 2")
        ax.set_xlabel("l / L_h")
        ax.set_ylabel(f"RMS {what} error (relative to its range)")
        ax.legend(fontsize=7)
    fig.suptitle("tissue of cells vs continuum (soft patch, t = tau)")
    fig.tight_layout()
    path = out / f"field_validity_errors{suffix}.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    kinds = [STUDIES[s["study"]][0] for s in summaries if s.get("study") in STUDIES]
    kind = "rectangle" if "rectangle" in kinds or not kinds else kinds[0]
    return [path] + (_picture(out, kind=kind) if picture else [])


def _picture(out, l=0.25, kind="rectangle"):
    """The discrete tissue's pressure beside the continuum field: the tissue of the study's
    ``kind`` drawn as its cells (elongated rectangles as a grid; a label image's cells as
    their outlines, ``y`` downwards as the image shows them)."""
    import matplotlib.pyplot as plt

    scene = SOFT_PATCH
    K, _ = tissue_permeability(kind, aspect=4.0)
    net = tissue_network(kind, l, aspect=4.0)
    _, p, g, _ = _run_tissue(net, scene, 1e-7)
    from continuum import meshes

    grid = np.linspace(0.0, scene["side"], 49)
    f, res = _run_field(meshes.rectangle(grid, grid), K, scene, 2, 1e-7)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.4), sharey=True, constrained_layout=True)
    a, b = l * 2.0, l / 2.0
    nx, ny = int(round(scene["side"] / a)), int(round(scene["side"] / b))
    vmin = min(p.min(), res.pressure[-1].min())
    vmax = max(p.max(), res.pressure[-1].max())
    if kind == "rectangle":
        axes[0].pcolormesh(np.arange(nx + 1) * a, np.arange(ny + 1) * b, p.reshape(ny, nx),
                           vmin=vmin, vmax=vmax, shading="flat")
        axes[0].set_title(f"cells {a:g} x {b:g} (l/L_h = {l:g}): turgor at t = tau")
    else:  # the tissue's own cells (a label image's from its pixels)
        from cellnet.io.drawing import draw_tissue

        draw_tissue(net, p, ax=axes[0], vmin=vmin, vmax=vmax, colorbar=False,
                    linewidth=0.2)
        axes[0].set_title(f"{kind} cells (l/L_h = {l:g}): turgor at t = tau")
    tpc = axes[1].tripcolor(f.x[:, 0], f.x[:, 1], f.mesh.t.T, res.pressure[-1],
                            vmin=vmin, vmax=vmax, shading="gouraud")
    axes[1].set_title("continuum with the cell problem's K")
    for ax in axes:
        ax.set_aspect("equal")
        ax.set_xlabel("x (L_h)")
    axes[0].set_ylabel("y (L_h)")
    fig.colorbar(tpc, ax=axes, label="p (E0)")
    path = out / "field_validity_fields.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return [path]
