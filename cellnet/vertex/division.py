"""Cell division in the vertex model: Errera's rule (the shortest cut through the centroid,
:func:`errera_cut`) and the tissue after the cut."""

from __future__ import annotations

import numpy as np

from . import _kernels as VK
from .result import LossOfStability
from .stepper import _instability, _newton
from .assembly import _corner_cross
from .topology import _as_complex, _cell_centroids


# -- division (Errera's rule) -----------------------------------------------------------------
#: the new wall's strain after a cut, as a fraction of the mean strain of the mother's walls,
#: is tried at 1, 1/2, 1/4, ... down to 2^-NEW_WALL_HALVINGS (see :func:`_divide_cells`)
NEW_WALL_HALVINGS = 12


def _divide_cells(model, asm, y, osm, birth, cells, t):
    """Divide ``cells`` (indices in ``model``); return the new tissue, its assembly, its
    consistent state (equilibrium re-solved), osmolytes and birth volumes.

    The state is first moved rigidly onto the output frame, which the new tissue then uses as
    its reference, so that the outputs stay continuous across the division, and brought to its
    equilibrium to round-off (a step ends with it to the integration tolerance only).

    The rule that keeps the tissue in tension: the cut adds two vertices on the walls it
    crosses and a new wall between them (:func:`_divide_cell`: the crossed walls' pieces keep
    their strain, water and osmolytes go to the daughters by their areas, exactly). A new
    vertex sits on a wall with a pressure jump across it, and the new wall pulls it along and
    off that wall: the equilibrium after the cut moves the new vertices, kinking the crossed
    walls, and the new wall's length changes with them. Tried in turn, until the equilibrium
    exists with every wall in tension and no cell folded:

    1. *mean strain* (all due cells at once): the new wall's rest length gives it the mean
       strain of the mother's walls at the cut, before the vertices move (the regular
       lattices divide so);
    2. *born in tension* (one cell at a time, each cut from the equilibrium of the previous
       one): the new wall's rest length is the one whose equilibrium (after the vertices have
       moved) gives it the strain ``s`` times the mean of the mother's walls, found by
       bracketing and bisection on the rest length (to 1 % of that strain), with ``s = 1,
       1/2, ... 2^-NEW_WALL_HALVINGS``: a smaller pull moves the new vertices less along
       the crossed walls, whose pieces would otherwise go slack.

    LossOfStability (the last try's reason) when none gives a tensile equilibrium. Water
    and osmolytes are the same in every try; only the new walls' rest lengths and the
    equilibrium positions depend on the rule.
    """
    y0 = y.copy()
    y0[:2 * asm.nv] = asm.aligned(y0).ravel()
    _newton(asm, y0, tol=1e-11, max_iterations=50, t=t, where="equilibrium before division")
    # rule 1
    m, a, z, o, b = model, asm, y0, osm, birth
    for i in cells:
        cx, params, (X, p, V, L), o, b, cut = _divide_cell(m, z, o, b, int(i))
        m = model._divided(cx, **params)
        a = m._setup(X, o)
        z = a.state(X, p, V, L)
    problem = _equilibrium_problem(a, z, t)
    if problem is None:
        return m, a, z, o, b
    # rule 2
    for k in range(NEW_WALL_HALVINGS + 1):
        m, a, z, o, b = model, asm, y0, osm, birth
        for i in cells:
            cx, params, (X, p, V, L), o, b, cut = _divide_cell(m, z, o, b, int(i))
            m = model._divided(cx, **params)
            a = m._setup(X, o)
            target = 0.5 ** k * _mean_mother_strain(L, X, cx, cut)
            z, problem = _born_in_tension(a, a.state(X, p, V, L), cut, target, t)
            if problem is not None:
                break
        if problem is None:
            return m, a, z, o, b
    raise LossOfStability(f"after dividing cell(s) {list(map(int, cells))} at t={t:.6g}: "
                          f"{problem} (with the new wall at the mother's walls' mean strain, "
                          f"and born in tension at 1 ... 2^-{NEW_WALL_HALVINGS} of it)")


def _equilibrium_problem(asm, z, t):
    """Solve the equilibrium in place; None if it exists in tension, else the reason."""
    try:
        _newton(asm, z, tol=1e-11, max_iterations=50, t=t, where="equilibrium after division")
    except LossOfStability as exc:
        return str(exc)
    return _instability(asm, z)


def _mean_mother_strain(L, X, cx, cut):
    """The strain the cut gave the new wall (the mean of the mother's walls, rule 1)."""
    w = cut[4]
    a, b = cx.wall_vertices[w]
    return float(np.hypot(*(X[b] - X[a])) / L[w] - 1.0)


def _born_in_tension(asm, z, cut, target, t):
    """Rule 2 of :func:`_divide_cells` for one cut: ``(state, None)`` with the new wall's
    rest length chosen so that its strain at the equilibrium is ``target`` (within 1 %),
    every wall in tension; ``(None, reason)`` when no such equilibrium was found. The
    equilibrium strain grows as the rest length shrinks; the rest length is bracketed from
    the one that gives the target at the cut's geometry, by factors ``1 + target`` up or
    down (a pressure jump across a crossed wall can stretch the new wall even at the cut's
    length), then bisected."""
    w = cut[4]
    oL = asm.oL
    a, b = asm.args[2][w]
    X = z[:2 * asm.nv].reshape(-1, 2)
    slack = float(np.hypot(*(X[b] - X[a])))
    e = np.empty(asm.nw)

    def solve(L):
        zz = z.copy()
        zz[oL + w] = L
        problem = _equilibrium_problem_any(asm, zz, t)
        if problem is not None and not problem.startswith("slack"):
            return None, None, problem
        VK.wall_strain(zz, asm.nv, asm.nc, asm.args[2], e)
        return zz, float(e[w]), problem

    # bracket [lo, hi] of rest lengths with the strain above / below the target, stepping by
    # factors 1 + target from the rest length that gives it before the vertices move
    L = slack / (1.0 + target)
    zz, ew, last = solve(L)
    if zz is None:
        return None, last
    up = ew >= target
    lo, hi = (L, None) if up else (None, L)
    for _ in range(30):
        L = L * (1.0 + target) if up else L / (1.0 + target)
        zz, ew, problem = solve(L)
        if up and (zz is None or ew < target):
            hi = L
            break
        if not up and zz is not None and ew >= target:
            lo = L
            break
        if zz is None:
            return None, problem
        if up:
            lo = L
        else:
            hi = L
    if lo is None or hi is None:
        return None, last or "no rest length gives the new wall its strain"
    for _ in range(40):  # bisect: the strain falls as the rest length grows
        zz, ew, problem = solve(lo)
        if zz is not None and ew - target <= 0.01 * target and problem is None:
            return zz, None
        mid = 0.5 * (lo + hi)
        zm, em, _ = solve(mid)
        if zm is not None and em >= target:
            lo = mid
        else:
            hi = mid
    zz, ew, problem = solve(lo)
    return (zz, None) if zz is not None and problem is None else (None, problem or last)


def _equilibrium_problem_any(asm, z, t):
    """As :func:`_equilibrium_problem`, but a slack wall other than the cause of a failed
    solve is reported as ``"slack: ..."`` (the bracketing goes on through such states)."""
    try:
        _newton(asm, z, tol=1e-11, max_iterations=50, t=t, where="equilibrium after division")
    except LossOfStability as exc:
        return str(exc)
    problem = _instability(asm, z)
    return None if problem is None else "slack: " + problem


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


def _divide_cell(model, y, osm, birth, i, new_wall_strain=1.0):
    """Split cell ``i`` of ``model`` (state ``y``) by :func:`errera_cut`.

    Returns ``(complex, params, (X, p, V, L), osm_new, birth_new, cut)``: the divided
    complex, its per-wall and per-cell parameters (``model._divided(complex, **params)`` is
    the divided tissue), its state and ``cut = (w1, w1b, w2, w2b, w_new, n1, n2)``: the two
    pieces of each crossed wall, the new wall and the two new vertices. The cut adds
    two vertices on the walls it crosses, splitting each into two pieces that keep its
    parameters and share its rest length in proportion to their lengths (same strain); the
    new wall between the daughters gets the mean parameters of the mother's walls and
    ``new_wall_strain`` times their mean strain. Water (and conserved osmolytes) are shared in
    proportion to the daughters' areas, so the total is unchanged; the daughters' birth
    volumes are their volumes. The vertex positions are not moved: the caller re-solves the
    equilibrium.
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
    new_L.append(length / (1.0 + new_wall_strain * float(np.mean(strain[cw]))))
    new_par["Y"].append(float(np.mean(Yw)))
    new_par["tau"].append(float(1.0 / np.mean(1.0 / per_wall["tau"][cw])))
    new_par["e_star"].append(float(np.mean(per_wall["e_star"][cw])))
    new_par["kappa"].append(float(np.mean(per_wall["kappa"][cw])))
    X_new = np.vstack([X, P1, P2])
    complex_new = CellComplex(X_new, wv + new_wv, np.vstack([wc, np.array(new_wc)]), nc + 1)
    per_cell = dict(kappa_outer=model.kappa_outer, psi_outer=model.psi_outer, k=model.k,
                    psi_star=model.psi_star, pi=model.pi)
    params = dict(per_wall={key: np.concatenate([per_wall[key], new_par[key]])
                            for key in per_wall},
                  per_cell={key: np.append(v, v[i]) for key, v in per_cell.items()})
    # checked as any complex (a zero-length piece or a hinge is named); the areas as the
    # model computes them, bit for bit
    complex_new = _as_complex(complex_new)
    A = np.bincount(np.repeat(np.arange(nc + 1), np.diff(complex_new.ptr)),
                    _corner_cross(complex_new.vertices, complex_new.ptr, complex_new.cyc),
                    minlength=nc + 1) * 0.5
    # state of the child: positions, pressures (the mother's for both), volumes, rest lengths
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
    cut = (int(cw[j1]), nw, int(cw[j2]), nw + 1, nw + 2, n1, n2)
    return complex_new, params, (X_new, p_new, V_new, L_new), osm_new, birth_new, cut
