"""Where mechanical coupling changes the hydraulics: vertex model, network model, continuum.

The same honeycomb scene runs in three models:

* the vertex model (:class:`cellnet.VertexTissue`): walls shared and elastic, pressures the
  multipliers of the area constraints;
* the network model (:class:`cellnet.Tissue`) on the same lattice with the mapped parameters
  ``E = Y/(2 sqrt(3) a)``, ``tau = tau_w``, ``eps* = 2 e*`` (each cell its own grown volume);
* the continuum (the 1D competition problem of :mod:`homogenisation.compare`, exact, for the
  stiffness step across a strip).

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


def _run(vt, tissue, isolated, t_end, rtol):
    t_eval = np.linspace(0.0, t_end, int(round(4 * t_end)) + 1)
    start = time.perf_counter()
    rv = vt.simulate((0.0, t_end), strain0=STRAIN0, t_eval=t_eval, rtol=rtol)
    sec_v = time.perf_counter() - start
    eps_A0 = (1.0 + STRAIN0) ** 2 - 1.0
    rn = tissue.simulate((0.0, t_end), strain0=eps_A0, t_eval=t_eval, rtol=rtol)
    ri = isolated.simulate((0.0, t_end), strain0=eps_A0, t_eval=t_eval, rtol=rtol)
    return rv, rn, ri, sec_v


def stiffness_step(lh_over_l, *, nx=40, ny=4, eta=0.3, t_end=3.0, rtol=1e-6):
    """Scene (a): ``(row, profiles)``, the row with the transition lengths (units ``L_h``)
    and the pressure drops (units ``E0``) of the three models."""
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
    for name, res in (("vertex", rv), ("network", rn)):
        phi, dP = normalised(res.pressure[-1], x)
        # cell areas at the end, per unit strip width: the integral as a sum over cells
        out[f"W_{name}"] = width(phi, x, res.volume[-1] / res.volume[-1].sum()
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


def _radial(pos, nx, ny):
    c = pos.mean(axis=0)
    return np.hypot(*(pos - c).T)


def soft_patch(lh_over_l, *, n=14, eta=0.5, r_patch=2.2, t_end=2.0, rtol=1e-6):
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
    for name, res in (("vertex", rv), ("network", rn), ("isolated", ri)):
        gain = res.volume[-1] / res.volume[0] - 1.0
        gains[name] = gain
        out[f"excess_{name}"] = float(gain[patch].mean() - gain[far].mean())
        out[f"far_gain_{name}"] = float(gain[far].mean())
    return out, dict(result=rv, gains=gains, patch=patch)


def fast_region(lh_over_l, *, n=14, speed=4.0, r_patch=1.5, t_end=2.0, rtol=1e-6):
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
    for name, res in (("vertex", rv), ("network", rn), ("isolated", ri)):
        gain = res.volume[-1] / res.volume[0] - 1.0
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


def run_study(lh_values=(0.5, 1.0, 2.0), *, quick=False, out_dir=None):
    """All three scenes for each ``L_h/l``.

    Returns ``dict(step=[...], patch=[...], fast=[...], files=[...])``: one row (dict of
    numbers, see the scene functions) per ``L_h/l``. With ``out_dir``, writes
    ``vertex_comparison_{step,patch,fast}.csv`` and ``vertex_comparison.png`` there (the
    profiles of the ``L_h/l = 1`` runs, or the first value when 1 is not among them).
    ``quick`` runs one ``L_h/l`` on smaller tissues over one ``tau``.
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
            row, extra = fn(v, **kw)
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
    for name, m in (("vertex", "o"), ("network", "s"), ("isolated", "x")):
        sel = ~c["fast"]
        ax.plot(c["r"][sel], c["rel"][name][sel], m, ms=3, mfc="none" if m == "s" else None,
                label=f"{name}")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("distance from the centre / l")
    ax.set_ylabel("area gain relative to far tissue - 1")
    ax.set_title("(c) around a fast-growing region")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def summary_words(rows):
    """The study's answer in plain words: one line per scene and ``L_h/l``."""
    lines = []
    for r in rows["step"]:
        lines.append(
            f"stiffness step, L_h/l = {r['lh_over_l']:g}: transition width "
            f"{r['W_vertex']:.2f} L_h (vertex), {r['W_network']:.2f} L_h (network), "
            f"{r['W_continuum']:.2f} L_h (continuum); pressure drop {r['Delta_p_vertex']:.4f}"
            f" / {r['Delta_p_network']:.4f} / {r['Delta_p_continuum']:.4f} E0")
    for r in rows["patch"]:
        ratio = r["excess_vertex"] / r["excess_network"]
        lines.append(
            f"soft patch, L_h/l = {r['lh_over_l']:g}: excess area gain "
            f"{r['excess_vertex']:.3f} (vertex) vs {r['excess_network']:.3f} (network) vs "
            f"{r['excess_isolated']:.3f} (isolated cells): shared walls make the patch grow "
            f"{100 * (1 - ratio):.0f} % less than the network model says")
    for r in rows["fast"]:
        lines.append(
            f"fast region, L_h/l = {r['lh_over_l']:g}: deepest deficit of the neighbours "
            f"{100 * r['inhibition_vertex']:.0f} % at {r['inhibition_distance_vertex']:.1f} "
            f"l (vertex) vs {100 * r['inhibition_network']:.0f} % at "
            f"{r['inhibition_distance_network']:.1f} l (network)")
    return lines


def validity_report(out_dir=".", quick=False, **params):
    """The study in the form of :func:`homogenisation.compare.run_validity_study`'s report
    (``name``, ``rows``, ``orders`` (none: nothing is fitted), ``files``, ``summary``), for
    ``cellnet compare vertex``; ``params``: ``lh_values``. Also writes
    ``vertex_comparison_summary.txt``."""
    import os

    rows = run_study(tuple(params.get("lh_values", (0.5, 1.0, 2.0))), quick=quick,
                     out_dir=out_dir)
    words = summary_words(rows)
    path = os.path.join(out_dir, "vertex_comparison_summary.txt")
    with open(path, "w") as f:
        f.write("\n".join(words) + "\n")
    flat = [dict(scene=key, **r) for key in ("step", "patch", "fast") for r in rows[key]]
    return dict(name="vertex", parameters=dict(quick=quick, **params), rows=flat, orders=[],
                files=rows["files"] + [path], summary=words, columns={})
