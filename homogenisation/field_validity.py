r"""Validity of the 2D/3D continuum: a tissue of cells against :class:`continuum.HydraulicField`.

The question a user asks of a real tissue: *does the continuum with the homogenised
permeability describe it at this ``l/L_h``?* Both models run on one scene and the error
norms of pressure and growth are reported against ``l/L_h``, with fitted orders.

Scene ``"soft-patch"`` (nondimensional: ``E0 = tau = 1``, lengths in ``L_h``)
-------------------------------------------------------------------------------
The square ``[0, X]^2`` (``X = 4``; 3D: the cube ``[0, X]^3``), closed outer walls (no flux in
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
- ``"cubic"``: 3D cubic cells (:func:`cellnet.cubic_lattice`), ``K = kappa l I``.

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
  ``K = kappa l I``: 0.11, 0.12, 0.12, no convergence.
"""
from __future__ import annotations

import time

import numpy as np

__all__ = ["SOFT_PATCH", "rectangle_tissue", "tissue_network", "tissue_permeability",
           "continuum_reference", "compare_tissue", "field_validity_study"]

#: The default scene (see the module docstring).
SOFT_PATCH = dict(side=4.0, eta=0.3, width=0.6, k=1.0, psi_star=0.15, eps_star=0.1,
                  strain0=0.15, t_end=1.0)
KINDS = ("rectangle", "hex", "voronoi", "cubic")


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


def tissue_network(kind, l, *, scene=SOFT_PATCH, aspect=4.0, seed=0):
    """The bounded tissue of ``kind`` with cell size ``l`` filling the scene's domain."""
    import cellnet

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
        return cellnet.hex_lattice(n, int(round(X / (s * np.sqrt(3) / 2))), spacing=s)
    if kind == "voronoi":
        r = np.sqrt(aspect)
        n = int(round(X * X / (l * l)))
        return cellnet.voronoi_tissue(n, box=(X / r, X * r), seed=seed, lloyd_iterations=2,
                                      periodic=False, affine=np.diag([r, 1.0 / r]))
    if kind == "cubic":
        n = int(round(X / l))
        return cellnet.cubic_lattice(n, n, n, spacing=X / n)
    raise ValueError(f"kind: expected one of {KINDS}, got {kind!r}")


def tissue_permeability(kind, *, aspect=4.0, k_samples=3):
    """``K / (kappa l)`` of the kind's periodic cell problem (dimensionless tensor).

    With ``kappa = 1/l`` this is ``K`` in the study's units. Voronoi: the mean over
    ``k_samples`` periodic tissues of 400 cells (and the spread as ``K_spread``).
    """
    import cellnet
    from homogenisation.lattices import rectangular_lattice
    from homogenisation.permeability import effective_permeability

    if kind == "rectangle":
        a, b = np.sqrt(aspect), 1.0 / np.sqrt(aspect)  # l = 1
        return effective_permeability(rectangular_lattice(a, b), kappa=1.0), 0.0
    if kind == "hex":
        s = (2.0 / np.sqrt(3.0)) ** 0.5
        K = effective_permeability(cellnet.hex_lattice(1, 2, spacing=s, periodic=True),
                                   kappa=1.0)
        return K, 0.0
    if kind == "voronoi":
        r = np.sqrt(aspect)
        Ks = []
        for seed in range(k_samples):
            net = cellnet.voronoi_tissue(400, box=(20.0 / r, 20.0 * r), seed=1000 + seed,
                                         lloyd_iterations=2, periodic=True,
                                         affine=np.diag([r, 1.0 / r]))
            l = float(np.mean(net.volume)) ** 0.5
            Ks.append(effective_permeability(net, kappa=1.0 / l))
        Ks = np.array(Ks)
        return Ks.mean(axis=0), float(np.max(np.abs(Ks - Ks.mean(axis=0))))
    if kind == "cubic":
        return effective_permeability(cellnet.cubic_lattice(1, 1, 1, periodic=True),
                                      kappa=1.0), 0.0
    raise ValueError(f"kind: expected one of {KINDS}, got {kind!r}")


def _run_field(mesh, K, scene, dim, rtol):
    from continuum.field import HydraulicField

    f = HydraulicField(mesh, E=_stiffness(scene, dim), tau=1.0, eps_star=scene["eps_star"],
                       K=K, k=scene["k"], psi_star=scene["psi_star"])
    res = f.simulate((0.0, scene["t_end"]), strain0=scene["strain0"], rtol=rtol,
                     t_eval=[scene["t_end"]])
    return f, res


def continuum_reference(K, *, scene=SOFT_PATCH, dim=2, n=48, mesh=None, rtol=1e-8):
    """The continuum at ``t_end`` on two nested meshes, Richardson-extrapolated.

    Parameters
    ----------
    K : (dim, dim) array
        Permeability.
    n : int
        Grid cells per side of the coarse box mesh (the fine one has ``2 n``).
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
    if mesh is None:
        g = np.linspace(0.0, X, n + 1)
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
        P = basis.probes(np.asarray(points, float).T)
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
                         rtol=1e-8, hex_refinements=2):
    """Tissue against continuum over cell sizes ``l/L_h`` in ``ratios`` (see the module).

    Parameters
    ----------
    kind : {"rectangle", "hex", "voronoi", "cubic"}
    ratios : sequence of float
        ``l/L_h`` values (``L_h = 1``).
    aspect : float
        Cell elongation along x (rectangle, voronoi).
    seeds : sequence of int
        Tissue seeds (voronoi); one row per seed and ratio.
    isotropic : bool
        Run the continuum with ``K = kappa l I`` instead of the cell problem's tensor.
    scene : dict, optional
        Overrides of :data:`SOFT_PATCH`.
    n : int
        Coarse continuum grid cells per side (box outlines).
    hex_refinements : int
        Refinements of the hex outline mesh (cut from the coarsest tissue) for the coarse
        continuum.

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
    sc = dict(SOFT_PATCH)
    if scene:
        unknown = set(scene) - set(sc)
        if unknown:
            raise ValueError(f"scene: unknown keys {sorted(unknown)}")
        sc.update(scene)
    dim = 3 if kind == "cubic" else 2
    K, spread = tissue_permeability(kind, aspect=aspect)
    if isotropic:
        K = np.eye(dim)  # kappa l I with kappa = 1/l
    ref_cache = {}
    rows = []
    for ratio in ratios:
        for seed in (seeds if kind == "voronoi" else (0,)):
            net = tissue_network(kind, ratio, scene=sc, aspect=aspect, seed=seed)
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
                       isotropic=isotropic)
            row.update(compare_tissue(net, ref, scene=sc, rtol=rtol))
            row.update(K=np.asarray(K).tolist(), continuum_err_p=ref["err_p"] / ref["p_range"],
                       continuum_err_g=ref["err_g"] / ref["g_range"],
                       continuum_nodes=ref["n_nodes"])
            rows.append(row)
    summary = dict(kind=kind, aspect=aspect, isotropic=isotropic, K=np.asarray(K).tolist(),
                   K_spread=spread, anisotropy=float(np.ptp(np.linalg.eigvalsh(K)) /
                                                    np.min(np.linalg.eigvalsh(K)) + 1.0))
    for key in ("err_p", "err_p_rms", "err_g", "err_g_rms"):
        means = [np.mean([r[key] for r in rows if r["l_over_Lh"] == ratio]) for ratio in ratios]
        summary[f"mean_{key}"] = [float(m) for m in means]
        summary[f"order_{key}"] = fitted_order(list(ratios), means, last=3)
    summary["ratios"] = list(ratios)
    return rows, summary



# ------------------------------------------------------------------------------------------
# the whole study: tables and figures
# ------------------------------------------------------------------------------------------

#: What each stored column means.
COLUMNS = {
    "kind": "tissue: rectangle (a x b cells), hex, voronoi (bounded, stretched), cubic (3D)",
    "l_over_Lh": "cell size l = (mean cell volume)^(1/dim) over L_h (-)",
    "seed": "tissue seed (voronoi)",
    "aspect": "cell elongation along x (rectangle, voronoi) (-)",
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
    "voronoi": ("voronoi", dict(aspect=4.0, seeds=(0, 1, 2)), (1 / 2, 1 / 4, 1 / 8, 1 / 16),
                (1 / 2, 1 / 4)),
    "voronoi-isotropic": ("voronoi", dict(aspect=4.0, seeds=(0, 1, 2), isotropic=True),
                          (1 / 2, 1 / 4, 1 / 8, 1 / 16), (1 / 2, 1 / 4)),
}


def run_field_study(out_dir=".", quick=False, studies=None, n=None):
    """Run the tissue-vs-field studies, write ``field_validity.csv``/``.json`` and figures.

    Parameters
    ----------
    out_dir : str or path
        Output folder (created).
    quick : bool
        Two ratios per study and a coarser continuum (a smoke run of a minute or two).
    studies : sequence of str, optional
        Names from :data:`STUDIES` (default all).
    n : int, optional
        Coarse continuum grid cells per side (default 64, quick 24).

    Returns
    -------
    dict
        ``rows``, ``summaries`` (one per study, with the fitted orders and the answer in
        words), ``files``.
    """
    import csv
    import json
    from pathlib import Path

    names = list(STUDIES) if studies is None else list(studies)
    for name in names:
        if name not in STUDIES:
            raise ValueError(f"studies: unknown study {name!r} (available: {list(STUDIES)})")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    n = (24 if quick else 64) if n is None else int(n)
    rows, summaries = [], []
    for name in names:
        kind, kw, ratios, quick_ratios = STUDIES[name]
        r, s = field_validity_study(kind, quick_ratios if quick else ratios, n=n, **kw)
        for row in r:
            row["study"] = name
        s["study"] = name
        s["answer"] = _answer(s)
        rows += r
        summaries.append(s)
    files = []
    path = out / "field_validity.csv"
    keys = ["study"] + [k for k in COLUMNS if k != "K"] + ["K"]
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        for row in rows:
            w.writerow({k: (json.dumps(row[k]) if k == "K" else row.get(k)) for k in keys})
    files.append(path)
    path = out / "field_validity.json"
    path.write_text(json.dumps(dict(scene=SOFT_PATCH, columns=COLUMNS, summaries=summaries,
                                    rows=rows), indent=1, default=float))
    files.append(path)
    files += _figures(out, rows, summaries)
    return dict(rows=rows, summaries=summaries, files=files)


def _answer(s):
    e = s["mean_err_p_rms"]
    shrink = "shrinks" if len(e) > 1 and e[-1] < 0.7 * e[0] else "does not shrink"
    K = "K = kappa l I (cell size only)" if s["isotropic"] else "the cell problem's K"
    return (f"{s['study']}: with {K}, the RMS pressure error {shrink} from {e[0]:.3g} to "
            f"{e[-1]:.3g} over l/L_h = {s['ratios'][0]:.3g} ... {s['ratios'][-1]:.3g} "
            f"(fitted order {s['order_err_p_rms']:.2f}; growth {s['order_err_g_rms']:.2f})")


def _figures(out, rows, summaries):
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
    path = out / "field_validity_errors.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return [path] + _picture(out)


def _picture(out, l=0.25):
    """The discrete tissue's pressure beside the continuum field (elongated rectangles)."""
    import matplotlib.pyplot as plt

    scene = SOFT_PATCH
    K, _ = tissue_permeability("rectangle", aspect=4.0)
    net = tissue_network("rectangle", l, aspect=4.0)
    _, p, g, _ = _run_tissue(net, scene, 1e-7)
    from continuum import meshes

    grid = np.linspace(0.0, scene["side"], 49)
    f, res = _run_field(meshes.rectangle(grid, grid), K, scene, 2, 1e-7)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.4), sharey=True)
    a, b = l * 2.0, l / 2.0
    nx, ny = int(round(scene["side"] / a)), int(round(scene["side"] / b))
    vmin = min(p.min(), res.pressure[-1].min())
    vmax = max(p.max(), res.pressure[-1].max())
    axes[0].pcolormesh(np.arange(nx + 1) * a, np.arange(ny + 1) * b, p.reshape(ny, nx),
                       vmin=vmin, vmax=vmax, shading="flat")
    axes[0].set_title(f"cells {a:g} x {b:g} (l/L_h = {l:g}): turgor at t = tau")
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
