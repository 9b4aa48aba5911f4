"""Cell division in the vertex model: Errera's rule (the shortest cut through the centroid,
:func:`errera_cut`) and the tissue after the cut."""

from __future__ import annotations

import numpy as np

from . import _kernels as VK
from .result import LossOfStability
from .stepper import _instability, _newton
from .topology import _cell_centroids


# -- division (Errera's rule) -----------------------------------------------------------------
def _divide_cells(model, asm, y, osm, birth, cells, t):
    """Divide ``cells`` (indices in ``model``) one after the other; return the new tissue,
    its assembly, its consistent state (equilibrium re-solved), osmolytes and birth volumes.

    The state is first moved rigidly onto the output frame, which the new tissue then uses as
    its reference, so that the outputs stay continuous across the division.
    """
    y = y.copy()
    y[:2 * asm.nv] = asm.aligned(y).ravel()
    for i in cells:
        model, (X, p, V, L), osm, birth = _divide_cell(model, y, osm, birth, int(i))
        asm = model._setup(X, osm)
        y = asm.state(X, p, V, L)
    _newton(asm, y, tol=1e-11, max_iterations=50, t=t, where="equilibrium after division")
    problem = _instability(asm, y)
    if problem is not None:
        raise LossOfStability(f"after dividing cell(s) {list(map(int, cells))} at "
                              f"t={t:.6g}: {problem}")
    return model, asm, y, osm, birth


def _chord(P, c, theta):
    """Where the line through ``c`` in direction ``theta`` leaves the polygon ``P`` (ccw).

    Returns ``(length, (j_plus, lam_plus), (j_minus, lam_minus))``: the chord length and, on
    each side, the edge ``j`` (from ``P[j]`` to ``P[j+1]``) it crosses and the fraction along
    it; ``None`` when the line passes within ``1e-6`` of a vertex (a degenerate cut).
    """
    u = np.array([np.cos(theta), np.sin(theta)])
    Q = np.roll(P, -1, axis=0)
    E = Q - P
    # solve c + s u = P + lam E for (s, lam)
    det = E[:, 0] * u[1] - E[:, 1] * u[0]
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = P - c
        s = (E[:, 0] * rel[:, 1] - E[:, 1] * rel[:, 0]) / det
        lam = (u[0] * rel[:, 1] - u[1] * rel[:, 0]) / det
    ok = np.isfinite(s) & (lam >= 0.0) & (lam < 1.0)
    plus = np.flatnonzero(ok & (s > 0))
    minus = np.flatnonzero(ok & (s < 0))
    if plus.size == 0 or minus.size == 0:
        return None
    jp = plus[np.argmin(s[plus])]
    jm = minus[np.argmax(s[minus])]
    if min(lam[jp], 1 - lam[jp], lam[jm], 1 - lam[jm]) < 1e-6:
        return None
    return s[jp] - s[jm], (int(jp), float(lam[jp])), (int(jm), float(lam[jm]))


def errera_cut(P):
    """The shortest straight cut through the area centroid of the polygon ``P`` (ccw,
    ``(m, 2)``): ``(length, (j1, lam1), (j2, lam2))`` as :func:`_chord` (the cut runs from
    edge ``j2`` to edge ``j1``). Searched on 360 directions, then refined by golden section."""
    c = _cell_centroids(P, np.array([0, len(P)]), np.arange(len(P)))[0]
    thetas = np.linspace(0.0, np.pi, 360, endpoint=False)
    best = None
    for th in thetas:
        r = _chord(P, c, th)
        if r is not None and (best is None or r[0] < best[1][0]):
            best = (th, r)
    th0 = best[0]
    lo, hi = th0 - np.pi / 360, th0 + np.pi / 360
    g = (np.sqrt(5.0) - 1.0) / 2.0
    for _ in range(40):
        a, b = hi - g * (hi - lo), lo + g * (hi - lo)
        ra, rb = _chord(P, c, a), _chord(P, c, b)
        if ra is None or rb is None:
            break
        if ra[0] < rb[0]:
            hi = b
        else:
            lo = a
    r = _chord(P, c, 0.5 * (lo + hi))
    return r if r is not None and r[0] <= best[1][0] else best[1]


def _divide_cell(model, y, osm, birth, i):
    """Split cell ``i`` of ``model`` (state ``y``) by :func:`errera_cut`.

    Returns ``(new_model, y_new, osm_new, birth_new)``. The cut adds two vertices on the
    walls it crosses, splitting each into two pieces that keep its parameters and share its
    rest length in proportion to their lengths (same strain); the new wall between the
    daughters gets the mean parameters of the mother's walls and the mean strain of them.
    Water (and conserved osmolytes) are shared in proportion to the daughters' areas, so the
    total is unchanged; the daughters' birth volumes are their volumes. The vertex positions
    are not moved: the caller re-solves the equilibrium.
    """
    from cellnet.tissues.geometry import CellComplex

    cx = model.complex
    nv, nc, nw = cx.n_vertices, cx.n_cells, cx.n_walls
    oP, oM, oV, oL = (int(v) for v in VK.offsets(nv, nc))
    X = y[:2 * nv].reshape(nv, 2)
    L = y[oL:]
    cyc = cx.cyc[cx.ptr[i]:cx.ptr[i + 1]]
    cw = cx.cyc_walls[cx.ptr[i]:cx.ptr[i + 1]]
    m = cyc.size
    P = X[cyc]
    _, (j1, lam1), (j2, lam2) = errera_cut(P)
    P1 = P[j1] + lam1 * (P[(j1 + 1) % m] - P[j1])
    P2 = P[j2] + lam2 * (P[(j2 + 1) % m] - P[j2])
    n1, n2 = nv, nv + 1
    d_a, d_b = i, nc  # daughter A keeps the label: it runs n1 -> cyc[j1+1] ... cyc[j2] -> n2
    in_a = np.zeros(m, dtype=bool)  # walls of the mother (by position) that go to A
    k = (j1 + 1) % m
    while k != j2:
        in_a[k] = True
        k = (k + 1) % m
    wv = [tuple(v) for v in cx.wall_vertices]
    wc = cx.wall_cells.copy()
    strain = np.empty(nw)
    VK.wall_strain(y, nv, nc, cx.wall_vertices, strain)
    Lw = L.copy()
    per_wall = dict(Y=model.Y.copy(), tau=model.tau.copy(), e_star=model.e_star.copy(),
                    kappa=model.kappa.copy())
    new_L, new_par, new_wv, new_wc = [], {key: [] for key in per_wall}, [], []

    def relabel(w, cell):
        wc[w] = np.where(wc[w] == i, cell, wc[w])

    for pos in range(m):
        w = cw[pos]
        if pos not in (j1, j2):
            relabel(w, d_a if in_a[pos] else d_b)
    for pos, nn, lam in ((j1, n1, lam1), (j2, n2, lam2)):
        w = cw[pos]
        a, b = wv[w]
        start = cyc[pos]  # the mother's walk along this wall goes start -> end
        frac = lam if a == start else 1.0 - lam  # fraction from a to the new vertex
        # A holds the half touching cyc[j1+1] (after n1) or cyc[j2] (before n2)
        a_side_vertex = cyc[(pos + 1) % m] if pos == j1 else cyc[pos]
        piece_a_cell = d_a if a == a_side_vertex else d_b   # the piece (a, nn)
        piece_b_cell = d_b if piece_a_cell == d_a else d_a  # the piece (nn, b)
        cells = wc[w].copy()
        wv[w] = (a, nn)
        Lw_w = L[w]
        Lw[w] = Lw_w * frac
        wc[w] = np.where(cells == i, piece_a_cell, cells)
        new_wv.append((nn, b))
        new_wc.append(np.where(cells == i, piece_b_cell, cells))
        new_L.append(Lw_w * (1.0 - frac))
        for key, arr in per_wall.items():
            new_par[key].append(arr[w])
    # the new wall, counter-clockwise around A: n2 -> n1
    outer = ~model.inner[cw]
    Yw = np.where(outer, per_wall["Y"][cw] / model.outer_wall_factor, per_wall["Y"][cw])
    new_wv.append((n2, n1))
    new_wc.append(np.array([d_a, d_b]))
    length = float(np.hypot(*(P2 - P1)))
    new_L.append(length / (1.0 + float(np.mean(strain[cw]))))
    new_par["Y"].append(float(np.mean(Yw)))
    new_par["tau"].append(float(1.0 / np.mean(1.0 / per_wall["tau"][cw])))
    new_par["e_star"].append(float(np.mean(per_wall["e_star"][cw])))
    new_par["kappa"].append(float(np.mean(per_wall["kappa"][cw])))
    X_new = np.vstack([X, P1, P2])
    complex_new = CellComplex(X_new, wv + new_wv, np.vstack([wc, np.array(new_wc)]), nc + 1)
    from .model import VertexTissue  # the model imports this module (through its run)

    child = VertexTissue.__new__(VertexTissue)
    per_cell = dict(kappa_outer=model.kappa_outer, psi_outer=model.psi_outer, k=model.k,
                    psi_star=model.psi_star, pi=model.pi)
    walls = {key: np.concatenate([per_wall[key], new_par[key]]) for key in per_wall}
    child._build(complex_new, osmolytes=model.osmolytes,
                 outer_wall_factor=model.outer_wall_factor,
                 per_wall=walls, per_cell={key: np.append(v, v[i]) for key, v in
                                          per_cell.items()})
    # state of the child: positions, pressures (the mother's for both), volumes, rest lengths
    A = child.volume
    V = y[oV:oV + nc]
    share = A[d_a] / (A[d_a] + A[d_b])
    V_new = np.append(V, 0.0)
    V_new[d_a], V_new[d_b] = V[i] * share, V[i] - V[i] * share
    osm_new = np.append(osm, 0.0)
    if model.osmolytes == "conserved":
        osm_new[d_a], osm_new[d_b] = osm[i] * share, osm[i] - osm[i] * share
    else:
        osm_new[d_b] = osm[i]
    birth_new = np.append(birth, 0.0)
    birth_new[d_a], birth_new[d_b] = V_new[d_a], V_new[d_b]
    p_new = np.append(y[oP:oP + nc], y[oP + i])
    L_new = np.concatenate([Lw, new_L])
    return child, (X_new, p_new, V_new, L_new), osm_new, birth_new
