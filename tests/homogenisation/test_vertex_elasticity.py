"""The periodic cell problem of the vertex model: homogenised in-plane moduli
(homogenisation.vertex_moduli, public as homogenisation.vertex_elasticity)."""
import numpy as np
import pytest

import cellnet
from homogenisation import honeycomb_moduli, vertex_elasticity
from homogenisation.vertex_moduli import (_Period, _relax_drained, _relax_fixed_volumes,
                                          _solve_reference, _tangents, neo_hookean_parameters)

SQ3 = np.sqrt(3.0)


def _honeycomb(nx, ny, side):
    return cellnet.hex_lattice(nx, ny, spacing=SQ3 * side, periodic=True)


def _full(C):
    """Voigt (engineering shear) -> 4th-order tensor."""
    idx = {(0, 0): 0, (1, 1): 1, (0, 1): 2, (1, 0): 2}
    out = np.empty((2, 2, 2, 2))
    for (i, j), a in idx.items():
        for (k, l), b in idx.items():
            out[i, j, k, l] = C[a, b]
    return out


def _rotate(C, theta):
    c, s = np.cos(theta), np.sin(theta)
    R = np.array([[c, -s], [s, c]])
    Cf = np.einsum("ia,jb,kc,ld,abcd->ijkl", R, R, R, R, _full(C))
    return np.array([[Cf[0, 0, 0, 0], Cf[0, 0, 1, 1], Cf[0, 0, 0, 1]],
                     [Cf[1, 1, 0, 0], Cf[1, 1, 1, 1], Cf[1, 1, 0, 1]],
                     [Cf[0, 1, 0, 0], Cf[0, 1, 1, 1], Cf[0, 1, 0, 1]]])


@pytest.mark.parametrize("nx, ny, side, Y, s0", [(1, 2, 1.0, 1.0, 0.05), (4, 4, 1.0, 1.0, 0.2),
                                                  (3, 6, 0.7, 2.5, 0.02)])
def test_honeycomb_matches_the_closed_form(nx, ny, side, Y, s0):
    r = vertex_elasticity(_honeycomb(nx, ny, side), Y=Y, strain0=s0)
    h = honeycomb_moduli(Y, side, s0)
    assert r.pressure == pytest.approx(h["pressure"], rel=1e-12)
    assert np.allclose(r.stress, h["pressure"] * np.eye(2), rtol=0, atol=1e-12 * h["pressure"])
    assert r.bulk == pytest.approx(h["bulk"], rel=1e-11)
    assert r.shear == pytest.approx(h["shear"], rel=1e-11)
    assert r.shear_fixed_volumes == pytest.approx(h["shear"], rel=1e-11)
    C = np.array([[h["C11"], h["C12"], 0], [h["C12"], h["C11"], 0], [0, 0, h["C66"]]])
    scale = np.abs(C).max()
    assert np.abs(r.stiffness - C).max() < 1e-11 * scale
    assert np.abs(r.stiffness_fixed_volumes - C).max() < 1e-11 * scale
    assert r.anisotropy < 1e-12 and r.pressure_spread < 1e-10
    assert np.allclose(r.tension, Y * s0, rtol=1e-12)
    assert r.stats["total_stress"] < 1e-12


def test_honeycomb_closed_form_limits():
    # slack walls: a mechanism (no shear); small prestrain: G -> (3/2) p; K independent of it
    assert honeycomb_moduli(1.0, 1.0, 0.0)["shear"] == 0.0
    h = honeycomb_moduli(1.0, 1.0, 1e-6)
    assert h["shear"] / h["pressure"] == pytest.approx(1.5, rel=1e-5)
    assert honeycomb_moduli(3.0, 2.0, 0.3)["bulk"] == pytest.approx(3.0 / (4 * SQ3))
    # inextensible walls (k -> inf at fixed T): G -> sqrt(3) T / (2 a)
    T, a = 1e-3, 1.0
    Ybig = 1e9
    hh = honeycomb_moduli(Ybig, a, T / Ybig)
    assert hh["shear"] == pytest.approx(SQ3 * T / (2 * a), rel=1e-6)


def test_held_pressure_reference_state_is_the_honeycomb_at_that_turgor():
    # drained prestressed state: p given, the side follows from p = Y (a/L - 1)/(sqrt(3) a)
    Y, L = 1.0, 1.0 / 1.05
    p = 0.04
    a = 1.0 / (1.0 / L - SQ3 * p / Y)            # solve p sqrt(3) a = Y (a/L - 1)
    r = vertex_elasticity(_honeycomb(2, 2, 1.0), Y=Y, strain0=0.05, pressure=p)
    h = honeycomb_moduli(Y, a, a / L - 1.0)
    assert r.pressure == pytest.approx(p, rel=1e-12)
    assert r.cell_size == pytest.approx(np.sqrt(1.5 * SQ3) * a, rel=1e-12)
    assert r.shear == pytest.approx(h["shear"], rel=1e-10)
    assert r.bulk == pytest.approx(h["bulk"], rel=1e-10)


def _voronoi(seed, n=40):
    return cellnet.voronoi_tissue(n, seed=seed, lloyd_iterations=2, periodic=True)


def test_drained_stiffness_is_the_derivative_of_relaxed_states():
    """The linearised tangent against central differences of nonlinear relaxed states
    (vertices relaxed at the prescribed box, the cells at their pressures)."""
    geo = _voronoi(3).geometry
    per = _Period(geo)
    Y = np.full(per.nw, 1.0)
    L = geo.wall_areas() / 1.05
    x, B, p, _, _ = _solve_reference(per, geo.vertices, np.diag(geo.box), Y, L,
                                     geo.cell_volumes(), None, tol=1e-13, max_iterations=50)
    C, _, sig, _, _ = _tangents(per, x, B, Y, L, p)
    h = 1e-5
    for j, e in enumerate([np.diag([1.0, 0.0]), np.diag([0.0, 1.0]),
                           np.array([[0.0, 0.5], [0.5, 0.0]])]):
        out = []
        for sgn in (1, -1):
            Bs = (np.eye(2) + sgn * h * e) @ B
            xs = _relax_drained(per, x + sgn * h * (x - x[0]) @ e.T, Bs, Y, L, p)
            z = per.z(xs, Bs)
            d, l, T, g, H = per.walls(z, Y, L)
            s_ = np.einsum("wi,wj->ij", g, d) / np.linalg.det(Bs)
            out.append([s_[0, 0], s_[1, 1], s_[0, 1]])
        fd = (np.array(out[0]) - np.array(out[1])) / (2 * h)
        assert np.abs(fd - C[:, j]).max() < 1e-7 * np.abs(C).max()


def test_fixed_volume_stiffness_is_the_derivative_of_relaxed_states():
    """As above with every cell's share of the box held (nonlinear relaxation at
    ``V_c det(1 + h eps)``): the fixed-volume tangent, checked on all three strains."""
    geo = _voronoi(0).geometry
    per = _Period(geo)
    Y = np.full(per.nw, 1.0)
    L = geo.wall_areas() / 1.05
    V = geo.cell_volumes()
    x, B, p, _, _ = _solve_reference(per, geo.vertices, np.diag(geo.box), Y, L, V, None,
                                     tol=1e-13, max_iterations=50)
    _, C, _, _, A = _tangents(per, x, B, Y, L, p)
    h = 1e-5
    for j, e in enumerate([np.diag([1.0, 0.0]), np.diag([0.0, 1.0]),
                           np.array([[0.0, 0.5], [0.5, 0.0]])]):
        out = []
        for sgn in (1, -1):
            F = np.eye(2) + sgn * h * e
            Bs = F @ B
            xs, _ = _relax_fixed_volumes(per, x + (x - x[0]) @ (F - np.eye(2)).T, Bs, Y, L,
                                         A * np.linalg.det(F), p)
            d, l, T, g, H = per.walls(per.z(xs, Bs), Y, L)
            s_ = np.einsum("wi,wj->ij", g, d) / np.linalg.det(Bs)
            out.append([s_[0, 0], s_[1, 1], s_[0, 1]])
        fd = (np.array(out[0]) - np.array(out[1])) / (2 * h)
        assert np.abs(fd - C[:, j]).max() < 1e-7 * np.abs(C).max()
    # and it differs from the drained tangent on a disordered tissue
    C_d = _tangents(per, x, B, Y, L, p)[0]
    assert np.abs(C - C_d).max() > 1e-3 * np.abs(C).max()


def test_stress_and_pressures_are_derivatives_of_the_energy():
    """Virial stress = (1/|box|) dH/dB B^T for the enthalpy H = W - p.A of relaxed states
    (drained, at a strained box), and each p_c = dW/dV_c of the relaxed energy at fixed
    rest lengths (held volumes, finite differences)."""
    geo = _voronoi(1).geometry
    per = _Period(geo)
    Y = np.full(per.nw, 1.0)
    L = geo.wall_areas() / 1.05
    V = geo.cell_volumes()
    x, B, p, _, _ = _solve_reference(per, geo.vertices, np.diag(geo.box), Y, L, V, None,
                                     tol=1e-13, max_iterations=50)
    # a strained (loaded) box: total stress no longer zero
    B1 = np.array([[1.01, 0.004], [0.0, 0.995]]) @ B
    x1 = _relax_drained(per, x, B1, Y, L, p)

    def enthalpy(Bm):
        xm = _relax_drained(per, x1, Bm, Y, L, p)
        z = per.z(xm, Bm)
        return per.energy(z, Y, L) - p @ per.areas(z)

    z1 = per.z(x1, B1)
    d, l, T, g, H = per.walls(z1, Y, L)
    A1 = per.areas(z1)
    area = np.linalg.det(B1)
    sigma = np.einsum("wi,wj->ij", g, d) / area - (p @ A1) / area * np.eye(2)
    h = 1e-6
    dH = np.empty((2, 2))
    for i in range(2):
        for k in range(2):
            E = np.zeros((2, 2))
            E[i, k] = h
            dH[i, k] = (enthalpy(B1 + E) - enthalpy(B1 - E)) / (2 * h)
    virial = dH @ B1.T / area
    assert np.abs(sigma).max() > 1e-3                      # loaded: a real check
    assert np.abs(virial - sigma).max() < 1e-7 * np.abs(sigma).max()
    # p_c = dW/dV_c: perturb one cell's volume (and the box's by the same area)
    c = 5
    hv = 1e-6 * V[c]
    W = []
    for sgn in (1, -1):
        Vs = V.copy()
        Vs[c] += sgn * hv
        xs, Bs, _, _, _ = _solve_reference(per, x, B, Y, L, Vs, None, tol=1e-13,
                                           max_iterations=50)
        W.append(per.energy(per.z(xs, Bs), Y, L))
    assert (W[0] - W[1]) / (2 * hv) == pytest.approx(p[c], rel=1e-6)


def test_rotating_the_box_rotates_the_stiffness():
    n = _voronoi(2)
    r0 = vertex_elasticity(n, Y=1.0, strain0=0.05)
    for theta in (0.4, 1.9):
        r = vertex_elasticity(n, Y=1.0, strain0=0.05, rotation=theta)
        C = _rotate(r0.stiffness, theta)
        assert np.abs(r.stiffness - C).max() < 1e-10 * np.abs(C).max()
        assert r.bulk == pytest.approx(r0.bulk, rel=1e-12)
        assert r.shear == pytest.approx(r0.shear, rel=1e-12)
        assert r.pressure == pytest.approx(r0.pressure, rel=1e-12)


def test_honeycomb_is_isotropic():
    n = _honeycomb(2, 4, 1.0)
    r0 = vertex_elasticity(n, Y=1.0, strain0=0.1)
    for theta in (0.3, np.pi / 7):
        r = vertex_elasticity(n, Y=1.0, strain0=0.1, rotation=theta)
        assert np.abs(r.stiffness - r0.stiffness).max() < 1e-12 * np.abs(r0.stiffness).max()
    C = r0.stiffness
    assert C[0, 0] - C[0, 1] == pytest.approx(2 * C[2, 2], rel=1e-12)


def test_voronoi_moduli_over_seeds():
    """Lloyd-relaxed periodic Voronoi tissues (40 cells, 4 seeds): nearly isotropic, the
    fixed-volume shear stiffer than the drained one, moduli in units of p and l within a few
    per cent of each other across seeds (measured, mean +- std over seeds 0-3, strain0 = 0.05:
    drained G/p 1.69 +- 0.08, K/p 9.73 +- 0.05, fixed-volume G/p 2.16 +- 0.11, pressures
    spread 21 % over the cells; 100 cells: 1.70 +- 0.02, 9.69 +- 0.04, 2.24 +- 0.16; the
    honeycomb at the same wall strain: 1.45, 10.0)."""
    rows = []
    for seed in range(4):
        r = vertex_elasticity(_voronoi(seed), Y=1.0, strain0=0.05)
        assert r.anisotropy < 0.1
        assert r.shear_fixed_volumes > r.shear > 0
        assert r.stats["total_stress"] < 1e-10
        assert np.isfinite(r.mu) and r.lam > 0
        rows.append([r.shear / r.pressure, r.bulk / r.pressure,
                     r.shear_fixed_volumes / r.pressure])
    rows = np.array(rows)
    mean, spread = rows.mean(axis=0), rows.std(axis=0, ddof=1)
    assert np.all(spread / mean < 0.1)
    # the disordered tissue against the honeycomb at the same wall strain
    h = honeycomb_moduli(1.0, 1.0, 0.05)
    assert 1.0 < mean[0] / (h["shear"] / h["pressure"]) < 1.5
    assert 0.85 < mean[1] / (h["bulk"] / h["pressure"]) < 1.1


def test_neo_hookean_parameters_reproduce_the_moduli_in_the_continuum():
    """The matched (mu, lam, alpha) in the continuum's own stress function: turgor p0 at
    A = alpha 1 and the incremental moduli K, G (central differences)."""
    from continuum._morpho_forms import cauchy_stress

    r = vertex_elasticity(_honeycomb(2, 2, 1.0), Y=1.0, strain0=0.05)
    mu, lam, alpha = r.mu, r.lam, r.alpha
    assert (mu, lam, alpha) == neo_hookean_parameters(r.bulk, r.shear, r.pressure)
    G0 = np.diag([1 / alpha, 1 / alpha, 1.0])[None]

    def Ts(eps):
        F = np.eye(3)[None].copy()
        F[0, :2, :2] += eps
        T, *_ = cauchy_stress(F, G0, np.zeros(1), np.array([mu]), np.array([lam]))
        return T[0, :2, :2]

    assert np.allclose(Ts(np.zeros((2, 2))), r.pressure * np.eye(2), rtol=1e-12)
    h = 1e-6
    for j, e in enumerate([np.diag([1.0, 0.0]), np.diag([0.0, 1.0]),
                           np.array([[0.0, 0.5], [0.5, 0.0]])]):
        ds = (Ts(h * e) - Ts(-h * e)) / (2 * h)
        col = np.array([ds[0, 0], ds[1, 1], ds[0, 1]])
        assert np.abs(col - r.stiffness[:, j]).max() < 1e-6 * np.abs(r.stiffness).max()


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="periodic"):
        vertex_elasticity(cellnet.hex_lattice(3, 3), Y=1.0, strain0=0.05)
    with pytest.raises(ValueError, match="2D"):
        vertex_elasticity(cellnet.cubic_lattice(2, 2, 2, periodic=True), Y=1.0)
    with pytest.raises(ValueError, match="Y"):
        vertex_elasticity(_honeycomb(1, 2, 1.0), Y=-1.0)
    with pytest.raises(ValueError, match="strain0"):
        vertex_elasticity(_honeycomb(1, 2, 1.0), Y=1.0, strain0=-2.0)
    with pytest.raises(ValueError, match="pressure"):
        vertex_elasticity(_honeycomb(1, 2, 1.0), Y=1.0, pressure=-0.1)
    with pytest.raises(ValueError, match="wall .* not in tension"):
        vertex_elasticity(_honeycomb(1, 2, 1.0), Y=1.0, strain0=-0.05)
