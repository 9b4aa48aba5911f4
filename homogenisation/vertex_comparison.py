"""Where mechanical coupling changes the hydraulics: vertex model, network model, continuum.

The same honeycomb scene runs in three models:

* the vertex model (:class:`cellnet.VertexTissue`): walls shared and elastic, pressures the
  multipliers of the area constraints;
* the network model (:class:`cellnet.Tissue`) on the same lattice with the mapped parameters
  ``E = Y/(2 sqrt(3) a)``, ``tau = tau_w``, ``eps* = 2 e*`` (each cell its own grown volume);
* the continuum (the 1D competition problem of :mod:`homogenisation.compare`, exact, for the
  stiffness step across a strip);
* the poromorphoelastic continuum with mechanics (:class:`continuum.MorphoelasticField`,
  :func:`morphoelastic_run`, columns ``*_morphoelastic``) on the tissue's outline: the
  in-plane moduli of the pressurised honeycomb from the periodic cell problem
  (:func:`homogenisation.vertex_elasticity`: ``mu = G``, ``lam``, the prestretch ``alpha``,
  per unit ``Y``), the homogenised permeability ``K = kappa l`` of the periodic honeycomb
  (:func:`homogenisation.effective_permeability`), the growth law matched to the walls' to
  first order about the prestressed state, the vertex model's wall parameters on the
  triangles beside each wall. The field's conditions act on boundary parts only, so the free
  tissue's rigid motions are removed by clamping one outer facet far from the scene's feature
  (a free body with a pinned point or zero mean displacement and rotation is not offered);
  the clamp holds half a wall at its length, a local error in one cell.

``summary_words`` ends with a verdict: from which ``L_h/l`` the continuum with mechanics
(and, beside it, the network model) reproduces each scene's measure of the vertex model
within :data:`AGREEMENT` (:func:`agreement`).

Units: wall side ``a = 1`` (centre distance ``l = sqrt(3)``), ``Y = 1`` in the stiff tissue,
``tau = 1``. The network modulus is then ``E0 = 1/(2 sqrt(3))``; pressures are reported in
units of ``E0``. Water comes from a uniform bulk source ``k (psi* - psi)`` with
``k E0 tau = 1`` and ``psi* = 0.1 E0``; no water crosses the outer walls (their modulus is half
the inner one, which keeps a uniform free honeycomb regular). The hydraulic length is
``L_h = sqrt(K E0 tau)`` with the hexagonal lattice's ``K = kappa l``; ``L_h/l`` is set
through ``kappa``.

Scenes (each over ``t_end`` with outputs every ``tau/4``):

(a) *Stiffness step* in a strip of ``nx x ny`` cells: ``Y`` drops by ``eta`` for ``x > x_mid``.
    Measured: the pressure drop ``Delta p`` between the far quarters of the strip, and the
    width of the transition ``W = int (1 - phi) dx (x < 0) + int phi dx (x > 0)`` of the
    normalised profile ``phi = (p - p_soft)/(p_stiff - p_soft)`` (each model's own far
    values), in units of ``L_h``: a sum over cells weighted by their areas for the two cell
    models, a quadrature of the exact instantaneous profile for the continuum
    (``homogenisation.compare.instantaneous_continuum``; for its two exponentials
    ``W = (q_+/q_- + q_-/q_+)/(q_- + q_+)``). An integral measure is used because the
    interface of a honeycomb strip zigzags by half a cell spacing, so a slope at the step taken
    from the nearest cells is not a property of the profile at ``L_h/l`` of order one. The
    continuum's ``L_c = -Delta p/(2 p'(0))`` is listed beside it.
(b) *Soft patch*: the cells within ``r_patch`` of the centre have ``Y`` reduced by
    ``eta``. Measured: the relative area gain of the patch over ``t_end`` minus that of the
    far tissue (the patch's *excess growth*) in each model, and for isolated Lockhart cells
    (network with ``kappa = 0``).
(c) *Fast-growing region*: the cells within ``r_patch`` of the centre have ``tau`` divided by
    4 and no threshold. Measured: the relative area gain of each cell against its distance
    from the centre; the deepest deficit of the ring around the region relative to the far
    tissue (``inhibition``; negative: the neighbours grow less) and where it sits.
"""
from __future__ import annotations

import functools
import math
import time

import numpy as np

SQ3 = math.sqrt(3.0)
E0 = 1.0 / (2.0 * SQ3)   # network modulus of the stiff tissue (Y = 1, a = 1)
CENTRE = SQ3             # centre distance l of the honeycomb of side 1
STRAIN0 = 0.05           # initial wall strain (areal strain (1 + s)^2 - 1)
E_STAR = 0.01            # wall threshold (network eps* = 0.02)
PSI_STAR = 0.1 * E0      # bulk source potential
K_BULK = 1.0 / E0        # k E0 tau = 1


def kappa_for(lh_over_l):
    """``kappa`` giving ``L_h/l`` on the honeycomb (``K = kappa l``, ``L_h^2 = K E0 tau``)."""
    return (lh_over_l * CENTRE) ** 2 / (CENTRE * E0)


def _models(nx, ny, lh_over_l, *, Y_cell, tau_cell, e_star_cell):
    import cellnet
    from cellnet.vertex.model import VertexTissue

    net_geo = cellnet.hex_lattice(nx, ny, spacing=CENTRE)
    kappa = kappa_for(lh_over_l)
    vt = VertexTissue(net_geo, Y=Y_cell, tau=tau_cell, e_star=e_star_cell, kappa=kappa,
                         k=K_BULK, psi_star=PSI_STAR, outer_wall_factor=0.5)
    # the network's grown volumes are the vertex tissue's rest areas
    net = cellnet.hex_lattice(nx, ny, spacing=CENTRE / (1.0 + STRAIN0))
    mapped = dict(E=Y_cell / (2.0 * SQ3), tau=tau_cell, eps_star=2.0 * e_star_cell)
    tissue = cellnet.Tissue(net, kappa=kappa, k=K_BULK, psi_star=PSI_STAR, **mapped)
    isolated = cellnet.Tissue(net, kappa=0.0, k=K_BULK, psi_star=PSI_STAR, **mapped)
    return vt, tissue, isolated, net_geo.position


@functools.lru_cache(maxsize=4)
def continuum_moduli(strain0=STRAIN0):
    """The poromorphoelastic continuum of the honeycomb, per unit wall modulus ``Y``.

    :func:`homogenisation.vertex_elasticity` on the periodic honeycomb of side 1 with the
    scenes' wall prestrain: ``dict(mu, lam, alpha, pressure, bulk, shear)`` (moduli and turgor
    per unit ``Y``; they scale with ``Y`` at a given wall strain, ``alpha`` does not), and
    ``K_per_kappa``, the homogenised permeability of the periodic honeycomb per unit
    ``kappa`` (``homogenisation.effective_permeability``: ``l = sqrt(3)`` times ``I``).
    """
    import cellnet
    from homogenisation.permeability import effective_permeability
    from homogenisation.vertex_moduli import vertex_elasticity

    per = cellnet.hex_lattice(2, 2, spacing=CENTRE, periodic=True)
    r = vertex_elasticity(per, Y=1.0, strain0=strain0)
    return dict(mu=r.mu, lam=r.lam, alpha=r.alpha, pressure=r.pressure, bulk=r.bulk,
                shear=r.shear, K_per_kappa=effective_permeability(per, 1.0))


def _pin_facet(mesh, far_from):
    """The outer facet farthest from ``far_from`` (the scene's feature): the one part whose
    clamping removes the rigid motions of the free continuum."""
    bf = mesh.boundary_facets()
    mid = mesh.p[:, mesh.facets[:, bf]].mean(axis=1).T
    return bf[int(np.argmax(np.linalg.norm(mid - np.asarray(far_from), axis=1)))]


def _polygon_areas(geo, X):
    out = np.empty(geo.n_cells)
    for c, cyc in enumerate(geo.cell_vertices):
        y = X[cyc]
        out[c] = 0.5 * np.sum(y[:, 0] * np.roll(y[:, 1], -1) - y[:, 1] * np.roll(y[:, 0], -1))
    return out


def morphoelastic_run(geo, lh_over_l, *, Y_cell, tau_cell, e_star_cell, t_eval, far_from,
                      rtol=1e-5, intorder=2, area_tol=1e-5, max_start_iterations=12,
                      fields="walls"):
    """The scene in the poromorphoelastic continuum (:class:`continuum.MorphoelasticField`).

    The mesh is the tissue's outline cut into triangles nested in the cells
    (:func:`continuum.meshes.from_cell_complex`: one triangle per wall, joining it to its
    cell's centre); each triangle takes its wall's parameters as the vertex model sets them
    from the cells' values (an inner wall the mean of its two cells' ``Y`` and ``e*`` and of
    their rates ``1/tau``), so the continuum sees the vertex model's parameter field:
    ``mu, lam = Y (mu, lam)_honeycomb`` (:func:`continuum_moduli`), ``K`` the homogenised
    permeability, bulk supply as in the cell models, no flux through the outline. Growth:
    the walls grow at ``(e - e*)/tau_w`` with the wall strain ``e = s0 + (1 + s0) eps`` under
    a small uniform strain ``eps`` of the prestressed honeycomb (prestrain ``s0``), the
    continuum at ``(E - E*)/tau`` with the Green strain of its elastic part
    ``E = (alpha^2 - 1)/2 + alpha^2 eps``; equal rates and equal sensitivities take
    ``tau = tau_w alpha^2/(1 + s0)`` and ``E* = (alpha^2 - 1)/2 - (s0 - e*) alpha^2/(1 + s0)``
    (the isotropic growth of a uniform tissue is then the vertex model's to first order in
    ``eps``; the ramp acts on the eigenvalues of ``E`` where the walls' acts on each wall). The initial growth tensor ``G_0 = diag(1/alpha, 1/alpha, 1)``
    makes the mesh the prestressed tissue; the initial turgor is found (Anderson iteration on
    the cells' turgor, each step one :meth:`~continuum.MorphoelasticField.initial_state`) so
    that every cell's area is the geometry's to ``area_tol``, as the vertex model starts.
    Rigid motions: one outer facet, the one farthest from ``far_from``, is clamped (the
    field's conditions act on boundary parts; see the module notes).

    ``fields="cells"`` gives every triangle its cell's values instead (the parameter field of
    the network model), to tell the shared walls' mechanics from the smearing of the
    parameters over the walls between unlike cells.

    Returns ``dict(area (n_t, n_cells), pressure (n_t, n_cells) at the cell centres,
    seconds, start_iterations, start_error, stats)``.
    """
    if fields not in ("walls", "cells"):
        raise ValueError(f"fields: expected 'walls' or 'cells', got {fields!r}")
    from continuum.meshes import from_cell_complex
    from continuum.morphoelastic import MorphoelasticField

    m = continuum_moduli()
    mesh, ecell = from_cell_complex(geo)
    mesh = mesh.with_boundaries({"pin": np.array([_pin_facet(mesh, far_from)])})
    Yc = np.broadcast_to(np.asarray(Y_cell, dtype=float), (geo.n_cells,))
    tc = np.broadcast_to(np.asarray(tau_cell, dtype=float), (geo.n_cells,))
    ec = np.broadcast_to(np.asarray(e_star_cell, dtype=float), (geo.n_cells,))
    ewall = np.concatenate([np.asarray(w) for w in geo.cell_walls])   # each fan triangle's wall
    wc = geo.wall_cells
    other = np.where(wc[:, 1] >= 0, wc[:, 1], wc[:, 0])

    def on_walls(v):
        if fields == "cells":
            return v[ecell]
        return (0.5 * (v[wc[:, 0]] + v[other]))[ewall]

    Ye, ee = on_walls(Yc), on_walls(ec)
    te = 1.0 / on_walls(1.0 / tc)
    a = m["alpha"]
    gain = a * a / (1.0 + STRAIN0)
    field = MorphoelasticField(
        mesh, mu=m["mu"] * Ye, lam=m["lam"] * Ye, tau=te * gain,
        e_star=0.5 * (a * a - 1.0) - (STRAIN0 - ee) * gain,
        K=kappa_for(lh_over_l) * m["K_per_kappa"], k=K_BULK, psi_star=PSI_STAR,
        mechanics={"pin": "fixed"}, intorder=intorder)
    G0 = np.diag([1.0 / a, 1.0 / a, 1.0])
    nn = mesh.p.shape[1]
    count = np.bincount(mesh.t.ravel(), minlength=nn)
    X = np.ascontiguousarray(mesh.p.T)
    A_ref = _polygon_areas(geo, X)

    def nodal(pc):   # each node the mean of its elements' cell turgor
        return np.bincount(mesh.t.ravel(), np.tile(pc[ecell], 3), minlength=nn) / count

    start = time.perf_counter()
    pc = m["pressure"] * Yc
    hist_p, hist_f = [], []
    err = np.inf
    its = 0
    for its in range(1, max_start_iterations + 1):
        y = field.initial_state(p0=nodal(pc), G0=G0)
        dev = _polygon_areas(geo, X + field.displacement_at(y, X)) / A_ref - 1.0
        err = float(np.max(np.abs(dev)))
        if err < area_tol:
            break
        f = -m["bulk"] * Yc * dev
        hist_p, hist_f = (hist_p + [pc.copy()])[-4:], (hist_f + [f])[-4:]
        if len(hist_p) > 1:   # Anderson mixing of the last iterates
            dF = np.stack([hist_f[i + 1] - hist_f[i] for i in range(len(hist_f) - 1)], 1)
            dP = np.stack([hist_p[i + 1] - hist_p[i] for i in range(len(hist_p) - 1)], 1)
            gamma = np.linalg.lstsq(dF, f, rcond=None)[0]
            pc = pc + f - (dP + dF) @ gamma
        else:
            pc = pc + f
    res = field.simulate((float(t_eval[0]), float(t_eval[-1])), t_eval=t_eval, rtol=rtol,
                         p0=nodal(pc), G0=G0)
    seconds = time.perf_counter() - start
    area = np.array([_polygon_areas(geo, X + u) for u in res.displacement])
    centre = geo.vertices.shape[0] + np.arange(geo.n_cells)   # the cells' centroid nodes
    return dict(area=area, pressure=res.pressure[:, centre], seconds=seconds,
                start_iterations=its, start_error=err, stats=res.stats)


def _run(vt, tissue, isolated, t_end, rtol):
    t_eval = np.linspace(0.0, t_end, int(round(4 * t_end)) + 1)
    start = time.perf_counter()
    rv = vt.simulate((0.0, t_end), strain0=STRAIN0, t_eval=t_eval, rtol=rtol)
    sec_v = time.perf_counter() - start
    eps_A0 = (1.0 + STRAIN0) ** 2 - 1.0
    rn = tissue.simulate((0.0, t_end), strain0=eps_A0, t_eval=t_eval, rtol=rtol)
    ri = isolated.simulate((0.0, t_end), strain0=eps_A0, t_eval=t_eval, rtol=rtol)
    return rv, rn, ri, sec_v


def stiffness_step(lh_over_l, *, nx=40, ny=4, eta=0.3, t_end=3.0, rtol=1e-6, mechanics=True):
    """Scene (a): ``(row, profiles)``, the row with the transition lengths (units ``L_h``)
    and the pressure drops (units ``E0``) of the models (``mechanics``: also the
    poromorphoelastic continuum, columns ``*_morphoelastic``)."""
    from homogenisation.compare import CompetitionScene, instantaneous_continuum

    x_mid = 0.5 * CENTRE * (nx + 0.5)

    def Y(m):
        return np.where(m[:, 0] > x_mid, 1.0 - eta, 1.0)

    import cellnet
    pos = cellnet.hex_lattice(nx, ny, spacing=CENTRE).position
    Yc = Y(pos)
    vt, tissue, isolated, pos = _models(nx, ny, lh_over_l, Y_cell=Yc, tau_cell=1.0,
                                        e_star_cell=E_STAR)
    rv, rn, _, sec = _run(vt, tissue, isolated, t_end, rtol)
    L_h = lh_over_l * CENTRE
    x = pos[:, 0] - x_mid
    far = 0.25 * (x.max() - x.min())

    def normalised(p, xs):  # 1 on the stiff far side, 0 on the soft far side
        lo, hi = p[xs > far].mean(), p[xs < -far].mean()
        return (p - lo) / (hi - lo), hi - lo

    def width(phi, xs, weights):  # integral of the departure from the far values
        dev = np.where(xs < 0, 1.0 - phi, phi)
        return float(np.sum(dev * weights))

    out = dict(lh_over_l=lh_over_l, seconds_vertex=sec)
    strip_width = float(vt.volume.sum()) / (x.max() - x.min() + CENTRE)
    profile = dict(x=x / L_h)
    finals = [("vertex", rv.pressure[-1], rv.volume[-1]),
              ("network", rn.pressure[-1], rn.volume[-1])]
    if mechanics:
        t_eval = np.linspace(0.0, t_end, int(round(4 * t_end)) + 1)
        rm = morphoelastic_run(cellnet.hex_lattice(nx, ny, spacing=CENTRE).geometry, lh_over_l,
                               Y_cell=Yc, tau_cell=1.0, e_star_cell=E_STAR, t_eval=t_eval,
                               far_from=(x_mid + nx * CENTRE, 0.5 * ny * 1.5))
        finals.append(("morphoelastic", rm["pressure"][-1], rm["area"][-1]))
        out["seconds_morphoelastic"] = rm["seconds"]
    for name, p_end, v_end in finals:
        phi, dP = normalised(p_end, x)
        # cell areas at the end, per unit strip width: the integral as a sum over cells
        out[f"W_{name}"] = width(phi, x, v_end / v_end.sum()
                                 * (x.max() - x.min() + CENTRE)) / L_h
        out[f"Delta_p_{name}"] = float(dP / E0)
        profile[f"p_{name}"] = phi
    scene = CompetitionScene(eta=eta, k=K_BULK * E0, p_star=PSI_STAR / E0,
                             eps_star=2.0 * E_STAR, half_length=0.5 * nx * CENTRE / L_h)
    s_grid = np.linspace(-scene.L, scene.L, 200001)
    cont = instantaneous_continuum(s_grid, scene)
    phi_c = (cont["p"] - cont["p"][-1]) / (cont["p"][0] - cont["p"][-1])
    dev = np.where(s_grid < 0, 1.0 - phi_c, phi_c)
    out["W_continuum"] = float(np.sum(0.5 * (dev[1:] + dev[:-1]) * np.diff(s_grid)))
    out["L_c_continuum"] = float(cont["L_c"])
    out["Delta_p_continuum"] = float(cont["Delta_p"])
    profile.update(s=s_grid, p_continuum=phi_c)
    return out, profile


def _scene_morphoelastic(n, lh_over_l, t_end, **cells):
    """:func:`morphoelastic_run` on the ``n x n`` honeycomb of scenes (b) and (c), the
    clamped facet at the corner farthest from the centre."""
    import cellnet

    net = cellnet.hex_lattice(n, n, spacing=CENTRE)
    t_eval = np.linspace(0.0, t_end, int(round(4 * t_end)) + 1)
    return morphoelastic_run(net.geometry, lh_over_l, t_eval=t_eval,
                             far_from=net.position.mean(axis=0), **cells)


def _radial(pos, nx, ny):
    c = pos.mean(axis=0)
    return np.hypot(*(pos - c).T)


def soft_patch(lh_over_l, *, n=14, eta=0.5, r_patch=2.2, t_end=2.0, rtol=1e-6, mechanics=True):
    """Scene (b): ``(row, extra)``, the row with the excess relative area gain of the patch
    in each model."""
    import cellnet
    pos = cellnet.hex_lattice(n, n, spacing=CENTRE).position
    r = _radial(pos, n, n) / CENTRE
    patch = r <= r_patch
    far = r >= min(r_patch + 3.0, r.max() - 1.0)
    Yc = np.where(patch, 1.0 - eta, 1.0)
    vt, tissue, isolated, _ = _models(n, n, lh_over_l, Y_cell=Yc, tau_cell=1.0,
                                      e_star_cell=E_STAR)
    rv, rn, ri, sec = _run(vt, tissue, isolated, t_end, rtol)
    out = dict(lh_over_l=lh_over_l, seconds_vertex=sec, patch_cells=int(patch.sum()))
    gains = {}
    runs = [("vertex", rv.volume), ("network", rn.volume), ("isolated", ri.volume)]
    if mechanics:
        rm = _scene_morphoelastic(n, lh_over_l, t_end, Y_cell=Yc, tau_cell=1.0,
                                  e_star_cell=E_STAR)
        runs.append(("morphoelastic", rm["area"]))
        out["seconds_morphoelastic"] = rm["seconds"]
    for name, volume in runs:
        gain = volume[-1] / volume[0] - 1.0
        gains[name] = gain
        out[f"excess_{name}"] = float(gain[patch].mean() - gain[far].mean())
        out[f"far_gain_{name}"] = float(gain[far].mean())
    return out, dict(result=rv, gains=gains, patch=patch)


def fast_region(lh_over_l, *, n=14, speed=4.0, r_patch=1.5, t_end=2.0, rtol=1e-6,
                mechanics=True):
    """Scene (c): ``(row, extra)``, the row with the inhibition of the neighbours and its
    range (units ``l``) in each model."""
    import cellnet
    pos = cellnet.hex_lattice(n, n, spacing=CENTRE).position
    r = _radial(pos, n, n) / CENTRE
    fast = r <= r_patch
    tau_c = np.where(fast, 1.0 / speed, 1.0)
    e_c = np.where(fast, 0.0, E_STAR)
    vt, tissue, isolated, _ = _models(n, n, lh_over_l, Y_cell=np.ones(n * n), tau_cell=tau_c,
                                      e_star_cell=e_c)
    rv, rn, ri, sec = _run(vt, tissue, isolated, t_end, rtol)
    out = dict(lh_over_l=lh_over_l, seconds_vertex=sec, fast_cells=int(fast.sum()))
    rels = {}
    far = r >= r.max() - 2.0
    ring = (~fast) & (r <= r_patch + 4.0)
    runs = [("vertex", rv.volume), ("network", rn.volume), ("isolated", ri.volume)]
    if mechanics:
        rm = _scene_morphoelastic(n, lh_over_l, t_end, Y_cell=1.0, tau_cell=tau_c,
                                  e_star_cell=e_c)
        runs.append(("morphoelastic", rm["area"]))
        out["seconds_morphoelastic"] = rm["seconds"]
    for name, volume in runs:
        gain = volume[-1] / volume[0] - 1.0
        rel = gain / gain[far].mean() - 1.0
        i = np.flatnonzero(ring)[np.argmin(rel[ring])]
        out[f"inhibition_{name}"] = float(rel[i])
        out[f"inhibition_distance_{name}"] = float(r[i])
        out[f"fast_gain_{name}"] = float(gain[fast].mean())
        # e-folding range of the deficit: deficit-weighted mean distance beyond the region
        d = np.where(-rel[~fast] > 1e-9, -rel[~fast], 0.0)  # round-off is no deficit
        out[f"inhibition_range_{name}"] = (float(np.sum(d * (r[~fast] - r_patch)) / d.sum())
                                           if d.sum() > 0 else 0.0)
        rels[name] = rel
    return out, dict(r=r, rel=rels, fast=fast)


def run_study(lh_values=(0.5, 1.0, 2.0), *, quick=False, out_dir=None, mechanics=True):
    """All three scenes for each ``L_h/l``.

    Returns ``dict(step=[...], patch=[...], fast=[...], files=[...])``: one row (dict of
    numbers, see the scene functions) per ``L_h/l``. With ``out_dir``, writes
    ``vertex_comparison_{step,patch,fast}.csv`` and ``vertex_comparison.png`` there (the
    profiles of the ``L_h/l = 1`` runs, or the first value when 1 is not among them).
    ``quick`` runs one ``L_h/l`` on smaller tissues over one ``tau``. ``mechanics``: also
    run the poromorphoelastic continuum (:func:`morphoelastic_run`) on every scene.
    """
    if quick:
        lh_values = lh_values[:1]
        kw_a, kw_bc = dict(nx=16, ny=2, t_end=1.0), dict(n=8, t_end=1.0)
    else:
        kw_a, kw_bc = {}, {}
    show = 1.0 if 1.0 in lh_values else lh_values[0]
    rows = dict(step=[], patch=[], fast=[])
    shown = {}
    for v in lh_values:
        for key, fn, kw in (("step", stiffness_step, kw_a), ("patch", soft_patch, kw_bc),
                            ("fast", fast_region, kw_bc)):
            row, extra = fn(v, mechanics=mechanics, **kw)
            rows[key].append(row)
            if v == show:
                shown[key] = extra
    files = []
    if out_dir is not None:
        import csv
        import os

        os.makedirs(out_dir, exist_ok=True)
        for key, table in rows.items():
            path = os.path.join(out_dir, f"vertex_comparison_{key}.csv")
            with open(path, "w", newline="") as f:
                w = csv.DictWriter(f, fieldnames=list(table[0]))
                w.writeheader()
                w.writerows(table)
            files.append(path)
        path = os.path.join(out_dir, "vertex_comparison.png")
        _figure(path, shown, show)
        files.append(path)
    rows["files"] = files
    return rows


def _figure(path, shown, lh):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    a = shown["step"]
    ax = axes[0]
    ax.plot(a["s"], a["p_continuum"], "k-", label="continuum (exact, instantaneous)")
    ax.plot(a["x"], a["p_network"], "s", ms=3, mfc="none", label="network model")
    ax.plot(a["x"], a["p_vertex"], "o", ms=3, label="vertex model")
    if "p_morphoelastic" in a:
        ax.plot(a["x"], a["p_morphoelastic"], "^", ms=3, mfc="none",
                label="continuum with mechanics")
    ax.set_xlabel("x / L_h (step at 0)")
    ax.set_ylabel("(p - p_soft) / (p_stiff - p_soft)")
    ax.set_title(f"(a) stiffness step, L_h/l = {lh:g}")
    ax.legend(fontsize=8)
    b = shown["patch"]
    ax = axes[1]
    res = b["result"]
    gain = b["gains"]["vertex"]
    pc = PolyCollection(res.polygons(-1), array=gain, cmap="viridis", edgecolors="k",
                        linewidths=0.3)
    ax.add_collection(pc)
    ax.autoscale_view()
    ax.set_aspect("equal")
    ax.set_axis_off()
    fig.colorbar(pc, ax=ax, shrink=0.8, label="relative area gain (vertex model)")
    ax.set_title("(b) soft patch: deformed cells at t_end")
    c = shown["fast"]
    ax = axes[2]
    for name, m in (("vertex", "o"), ("network", "s"), ("isolated", "x"),
                    ("morphoelastic", "^")):
        if name not in c["rel"]:
            continue
        sel = ~c["fast"]
        ax.plot(c["r"][sel], c["rel"][name][sel], m, ms=3,
                mfc="none" if m in "s^" else None,
                label="continuum with mechanics" if name == "morphoelastic" else name)
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("distance from the centre / l")
    ax.set_ylabel("area gain relative to far tissue - 1")
    ax.set_title("(c) around a fast-growing region")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


#: relative distance from the vertex model within which a model "reproduces" it
AGREEMENT = 0.15

#: the measure of each scene that the verdict compares (scene, column stem, what it is)
MEASURES = (("step", "W", "transition width"), ("patch", "excess", "excess growth of the patch"),
            ("fast", "inhibition", "deficit of the neighbours"))


def _distance(row, stem, model):
    ref = row[f"{stem}_vertex"]
    return abs(row[f"{stem}_{model}"] - ref) / abs(ref) if ref else np.inf


def agreement(rows, tolerance=AGREEMENT):
    """Where the cell network and the continuum with mechanics reproduce the vertex model.

    For each scene's measure (:data:`MEASURES`) and ``L_h/l``, the relative distance
    ``|m - m_vertex|/|m_vertex|`` of the network model and (when run) of the
    poromorphoelastic continuum. Returns ``dict(distances={model: {scene: [(lh, d), ...]}},
    within={model: [the L_h/l at which every scene is within tolerance]},
    from_lh={model: the smallest L_h/l from which every scene is within tolerance at it and
    at every larger L_h/l studied, or None}, tolerance)``.
    """
    models = ["network"] + (["morphoelastic"] if rows["patch"] and
                            "excess_morphoelastic" in rows["patch"][0] else [])
    dist, from_lh, within = {}, {}, {}
    for model in models:
        dist[model] = {key: [(r["lh_over_l"], _distance(r, stem, model)) for r in rows[key]]
                       for key, stem, _ in MEASURES}
        lhs = sorted({lh for key in dist[model] for lh, _ in dist[model][key]})
        ok = {lh: all(d <= tolerance for key in dist[model] for l2, d in dist[model][key]
                      if l2 == lh) for lh in lhs}
        within[model] = [lh for lh in lhs if ok[lh]]
        start = None
        for lh in reversed(lhs):
            if not ok[lh]:
                break
            start = lh
        from_lh[model] = start
    return dict(distances=dist, from_lh=from_lh, within=within, tolerance=tolerance)


def summary_words(rows):
    """The study's answer in plain words: one line per scene and ``L_h/l``, and (when the
    continuum with mechanics was run) a last line saying whether and from which ``L_h/l``
    it reproduces what shared walls do (within :data:`AGREEMENT` on every scene)."""
    lines = []
    mech = bool(rows["patch"]) and "excess_morphoelastic" in rows["patch"][0]
    for r in rows["step"]:
        extra = (f", {r['W_morphoelastic']:.2f} L_h (continuum with mechanics)" if mech
                 else "")
        lines.append(
            f"stiffness step, L_h/l = {r['lh_over_l']:g}: transition width "
            f"{r['W_vertex']:.2f} L_h (vertex), {r['W_network']:.2f} L_h (network), "
            f"{r['W_continuum']:.2f} L_h (continuum){extra}; pressure drop "
            f"{r['Delta_p_vertex']:.4f} / {r['Delta_p_network']:.4f} / "
            f"{r['Delta_p_continuum']:.4f}"
            + (f" / {r['Delta_p_morphoelastic']:.4f}" if mech else "") + " E0")
    for r in rows["patch"]:
        ratio = r["excess_vertex"] / r["excess_network"]
        extra = (f" vs {r['excess_morphoelastic']:.3f} (continuum with mechanics)" if mech
                 else "")
        lines.append(
            f"soft patch, L_h/l = {r['lh_over_l']:g}: excess area gain "
            f"{r['excess_vertex']:.3f} (vertex) vs {r['excess_network']:.3f} (network) vs "
            f"{r['excess_isolated']:.3f} (isolated cells){extra}: shared walls (their "
            f"mechanics, and the mean of two cells' moduli that a wall between them carries) "
            f"make the patch grow {100 * (1 - ratio):.0f} % less than the network model says")
    for r in rows["fast"]:
        extra = (f" vs {100 * r['inhibition_morphoelastic']:.0f} % at "
                 f"{r['inhibition_distance_morphoelastic']:.1f} l (continuum with mechanics)"
                 if mech else "")
        lines.append(
            f"fast region, L_h/l = {r['lh_over_l']:g}: deepest deficit of the neighbours "
            f"{100 * r['inhibition_vertex']:.0f} % at {r['inhibition_distance_vertex']:.1f} "
            f"l (vertex) vs {100 * r['inhibition_network']:.0f} % at "
            f"{r['inhibition_distance_network']:.1f} l (network){extra}")
    if mech:
        a = agreement(rows)
        tol = 100 * a["tolerance"]

        def failures(model):
            out = []
            for key, _, name in MEASURES:
                bad = [(lh, d) for lh, d in a["distances"][model][key] if d > a["tolerance"]]
                if bad:
                    out.append(f"{name} " + ", ".join(f"{100 * d:.0f} % at {lh:g}"
                                                      for lh, d in bad))
            return "; ".join(out)

        def verdict(model):
            lh, ok = a["from_lh"][model], a["within"][model]
            if lh is not None:
                where = f"from L_h/l = {lh:g} on"
            elif ok:
                where = "at L_h/l = " + ", ".join(f"{v:g}" for v in ok) + " only"
            else:
                where = "at no L_h/l studied"
            bad = failures(model)
            return where + (f" (off: {bad})" if bad else "")

        lines.append(
            f"verdict: the continuum with mechanics (moduli of the periodic honeycomb, "
            f"homogenised K) reproduces the vertex model within {tol:.0f} % on all three "
            f"scenes {verdict('morphoelastic')}; the network model does {verdict('network')}")
    return lines


def validity_report(out_dir=".", quick=False, **params):
    """The study in the form of :func:`homogenisation.compare.run_validity_study`'s report
    (``name``, ``rows``, ``orders`` (none: nothing is fitted), ``files``, ``summary``), for
    ``cellnet compare vertex``; ``params``: ``lh_values``, ``mechanics`` (default true: the
    poromorphoelastic continuum as a fourth column). Also writes
    ``vertex_comparison_summary.txt``."""
    import os

    rows = run_study(tuple(params.get("lh_values", (0.5, 1.0, 2.0))), quick=quick,
                     out_dir=out_dir, mechanics=bool(params.get("mechanics", True)))
    words = summary_words(rows)
    path = os.path.join(out_dir, "vertex_comparison_summary.txt")
    with open(path, "w") as f:
        f.write("\n".join(words) + "\n")
    flat = [dict(scene=key, **r) for key in ("step", "patch", "fast") for r in rows[key]]
    return dict(name="vertex", parameters=dict(quick=quick, **params), rows=flat, orders=[],
                files=rows["files"] + [path], summary=words, columns={})
