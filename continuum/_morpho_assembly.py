r"""Discretisation of the poromorphoelastic field: Taylor-Hood P2/P1 with the growth tensor at
the quadrature points (for :mod:`continuum.morphoelastic`).

scikit-fem gives the bases (values and gradients of the P2 vector and P1 scalar functions at
the quadrature points, the element-to-degree-of-freedom maps, facet bases); the residual and the
exact Jacobian are summed here from the pointwise laws of :mod:`continuum._morpho_forms`, as
element arrays contracted with ``numpy.einsum`` and scattered into sparse matrices.

Unknowns ``y = (u~, p, w, G, e)``:

- ``u~``: the free displacement coefficients, ``u = P u~ + u_fix`` (``P`` drops the fixed
  components, keeps one coefficient for every rigid plate);
- ``p``: the turgor at the P1 nodes (mesh vertices);
- ``w``: the water content ``w_i = int phi_i J dX`` of every node without a Dirichlet water
  condition (differential);
- ``G``: the varying components of the growth tensor at every quadrature point (differential);
- ``e``: the water exchanged with the outside so far (differential, a ledger).

Equations ``M y' = F(y)`` (``M`` the identity on ``w, G, e``, zero on ``u~, p``):

- mechanics ``P^T [int P(F, G, p) : Grad v dX - int b . v dX - int t0 . v dA] = 0``;
- for a node with water content: ``int phi_i J dX - w_i = 0``; for a Dirichlet node
  ``p_i - p_b,i = 0``;
- water ``w_i' = -int Grad phi_i . q dX + int phi_i (J k (psi* - psi) + s) dX
  + int_Robin phi_i k_b (psi_b - psi) J |F^-T N| dA``, ``q = J F^-1 K F^-T Grad psi``;
- growth ``G' = L_G G`` at each point;
- ledger ``e' =`` the bulk and Robin terms of the nodes with water content plus the Darcy flux
  they receive from the Dirichlet nodes (so ``sum w - e`` is constant up to round-off).
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from . import _morpho_forms as mf
from . import _morpho_kernels as mk

__all__ = ["Discretisation"]

MODES = ("plane_strain", "axisymmetric", "3d")


def _coo(rows, cols, vals, shape):
    return sp.coo_matrix((np.ravel(vals), (np.ravel(rows), np.ravel(cols))), shape=shape).tocsr()


class Discretisation:
    """Bases, quadrature data and the assembly of ``F(y)`` and ``dF/dy``.

    Built by :class:`continuum.morphoelastic.MorphoelasticField`; the parameters are already
    validated and sampled (``params`` holds per-point arrays ``mu, lam, k, psi_star, D, Estar,
    K`` and nodal ``pi``).
    """

    def __init__(self, mesh, mode, intorder):
        import skfem

        self.mesh = mesh
        self.mode = mode
        self.dim = mesh.p.shape[0]
        if mode == "3d":
            eu = skfem.ElementVector(skfem.ElementTetP2())
            ep = skfem.ElementTetP1()
        else:
            eu = skfem.ElementVector(skfem.ElementTriP2())
            ep = skfem.ElementTriP1()
        self.eu, self.ep = eu, ep
        self.intorder = intorder
        self.bu = skfem.Basis(mesh, eu, intorder=intorder)
        self.bp = self.bu.with_element(ep)
        bu, bp = self.bu, self.bp
        self.n_el = mesh.t.shape[1]
        self.n_q = bu.X.shape[1]
        self.N = self.n_el * self.n_q
        self.n_u = bu.N
        self.n_p = bp.N
        self.n_ld = bu.element_dofs.shape[0]
        self.n_lp = bp.element_dofs.shape[0]
        self.udofs = np.ascontiguousarray(bu.element_dofs.T)   # (n_el, n_ld)
        self.pdofs = np.ascontiguousarray(bp.element_dofs.T)   # (n_el, n_lp)
        dim = self.dim
        # quadrature points and weights (axisymmetric: 2 pi R dR dZ)
        x = np.asarray(bu.global_coordinates())                      # (dim, n_el, n_q)
        self.xq = np.ascontiguousarray(x.reshape(dim, -1).T)   # (N, dim)
        w = np.asarray(bu.dx).reshape(-1)
        if mode == "axisymmetric":
            w = w * 2.0 * np.pi * self.xq[:, 0]
        self.w = w
        self.Bu, self.Vu, self.comp_local = self._vector_operators(bu, self.n_el, self.n_q)
        comp = np.empty(self.n_u, dtype=np.int64)
        comp[self.udofs] = self.comp_local[None, :]
        self.dof_comp = comp
        self.doflocs = np.ascontiguousarray(bu.doflocs.T)      # (n_u, dim)
        # P1 values and gradients at the points
        self.phi = np.stack([np.asarray(bp.basis[i][0]).reshape(-1) for i in range(self.n_lp)],
                            axis=1)                              # (N, n_lp)
        gphi = np.zeros((self.N, self.n_lp, 3))
        for i in range(self.n_lp):
            g = bp.basis[i][0].grad.reshape(dim, -1)
            gphi[:, i, :dim] = g.T
        self.gphi = gphi
        if mode == "plane_strain":
            self.f_comps = [(0, 0), (0, 1), (1, 0), (1, 1)]
            self.g_comps = [(0, 0), (0, 1), (1, 0), (1, 1), (2, 2)]
        elif mode == "axisymmetric":
            self.f_comps = [(0, 0), (0, 1), (1, 0), (1, 1), (2, 2)]
            self.g_comps = [(0, 0), (0, 1), (1, 0), (1, 1), (2, 2)]
        else:
            self.f_comps = [(i, j) for i in range(3) for j in range(3)]
            self.g_comps = list(self.f_comps)
        self.n_gc = len(self.g_comps)
        self._fc = np.array(self.f_comps, dtype=np.int64)
        self._gc = np.array(self.g_comps, dtype=np.int64)
        self._none = np.zeros((0, 2), dtype=np.int64)
        fi = np.array(self.f_comps)
        self.Bf = self.Bu[:, :, fi[:, 0], fi[:, 1]]            # (N, n_ld, n_fc)
        self.robin = []        # list of facet data dicts
        self.traction = []     # list of (facet data, t0 values)

    # ---------------------------------------------------------------- operators
    def _vector_operators(self, basis, n_el, n_q):
        """``B_a`` (N, n_ld, 3, 3): the displacement gradient of each local vector function,
        the hoop term ``phi/R`` in the axisymmetric mode; values (N, n_ld, dim); the component
        of each local function."""
        dim = self.dim
        n_ld = basis.element_dofs.shape[0]
        N = n_el * n_q
        B = np.zeros((N, n_ld, 3, 3))
        V = np.zeros((N, n_ld, dim))
        comp = np.empty(n_ld, dtype=np.int64)
        R = None
        if self.mode == "axisymmetric":
            R = np.asarray(basis.global_coordinates())[0].reshape(-1)
        for a in range(n_ld):
            f = basis.basis[a][0]
            val = np.asarray(f).reshape(dim, -1).T                     # (N, dim)
            grad = f.grad.reshape(dim, dim, -1)                  # (dim, dim, N)
            comp[a] = int(np.argmax(np.abs(val).sum(axis=0)))
            V[:, a] = val
            B[:, a, :dim, :dim] = np.moveaxis(grad, -1, 0)
            if R is not None and comp[a] == 0:
                B[:, a, 2, 2] = val[:, 0] / R
        return B, V, comp

    def facet_data(self, facets):
        """Facet quadrature data of the given boundary facets: weights, points, reference
        normals, the vector operators and P1 values, the element dof maps."""
        import skfem

        fb = skfem.FacetBasis(self.mesh, self.eu, facets=facets, intorder=self.intorder)
        fp = fb.with_element(self.ep)
        nf, nqf = fb.normals.shape[1], fb.normals.shape[2]
        B, V, comp = self._vector_operators(fb, nf, nqf)
        x = np.asarray(fb.global_coordinates()).reshape(self.dim, -1).T
        w = np.asarray(fb.dx).reshape(-1)
        if self.mode == "axisymmetric":
            w = w * 2.0 * np.pi * x[:, 0]
        normals = np.zeros((nf * nqf, 3))
        normals[:, :self.dim] = fb.normals.reshape(self.dim, -1).T
        n_lp = fp.element_dofs.shape[0]
        phi = np.stack([np.asarray(fp.basis[i][0]).reshape(-1) for i in range(n_lp)], axis=1)
        return dict(w=w, x=x, N=normals, B=B, V=V, comp=comp, nq=nqf,
                    udofs=np.ascontiguousarray(fb.element_dofs.T),
                    pdofs=np.ascontiguousarray(fp.element_dofs.T), phi=phi)

    # ---------------------------------------------------------------- kinematics
    def deformation(self, u, B=None, dofs=None, nq=None):
        """``F = 1 + sum_a u_a B_a`` at the points (N, 3, 3)."""
        if B is None:
            B, dofs, nq = self.Bu, self.udofs, self.n_q
        ue = u[dofs]                                             # (n_el, n_ld)
        ue = np.repeat(ue, nq, axis=0)                           # (N, n_ld)
        return mf.EYE + np.einsum("na,naij->nij", ue, B)

    def growth_tensor(self, g):
        """``G`` (N, 3, 3) from its varying components (N * n_gc,)."""
        G = np.zeros((self.N, 3, 3))
        gv = g.reshape(self.N, self.n_gc)
        for m, (i, j) in enumerate(self.g_comps):
            G[:, i, j] = gv[:, m]
        return G

    def growth_components(self, G):
        return np.stack([G[:, i, j] for (i, j) in self.g_comps], axis=1).reshape(-1)

    def p1_at_points(self, v):
        """A P1 nodal field at the quadrature points (N,)."""
        return np.einsum("na,na->n", v[np.repeat(self.pdofs, self.n_q, axis=0)], self.phi)

    # ---------------------------------------------------------------- element sums
    def _per_element(self, X):
        """Sum over the quadrature points of each element: (N, ...) -> (n_el, ...)."""
        return X.reshape((self.n_el, self.n_q) + X.shape[1:]).sum(axis=1)

    def water_content(self, u):
        """``W_i = int phi_i J dX`` for every P1 node and ``J`` at the points."""
        F = self.deformation(u)
        J = mf.det3(F)
        We = self._per_element((self.w * J)[:, None] * self.phi)
        return np.bincount(self.pdofs.ravel(), We.ravel(), minlength=self.n_p), J

    def evaluate(self, u, p, G, par, *, t=0.0, jacobian=True):
        """Residual pieces and their derivatives at ``(u, p, G)`` (full displacement).

        Returns a dict with the global vectors ``Ru`` (n_u), ``W`` (n_p), ``Rw`` (n_p; split
        in ``darcy`` and ``exchange``), ``rate`` (N * n_gc), ``J`` (N,), and, with
        ``jacobian``, sparse matrices ``Kuu, Kup, KuG, Bw (= dW/du), Dwu, Dwp, Xu, Xp (the
        exchange part), GGu, GGG``.
        """
        F = self.deformation(u)
        pq = self.p1_at_points(p)
        F = np.ascontiguousarray(F)
        P, dPdF, dPdp, dPdG, J = mk.piola(F, G, pq, par["mu"], par["lam"],
                                          self._gc if jacobian else self._none, jacobian)
        w = self.w
        Bu = self.Bu
        out = dict(J=J, F=F)
        # mechanics
        r_el = np.einsum("n,nij,naij->na", w, P, Bu)
        if par.get("body") is not None:
            b = par["body"](self.xq, t)
            r_el -= np.einsum("n,nd,nad->na", w, b, self.Vu)
        Ru = np.bincount(self.udofs.ravel(), self._per_element(r_el).ravel(),
                         minlength=self.n_u)
        for fd, t0 in self.traction:
            tv = t0(fd["x"], t)
            rt = -np.einsum("n,nd,nad->na", fd["w"], tv, fd["V"])
            rt = rt.reshape((-1, fd["nq"]) + rt.shape[1:]).sum(axis=1)
            Ru += np.bincount(fd["udofs"].ravel(), rt.ravel(), minlength=self.n_u)
        out["Ru"] = Ru
        # water content
        JFiT = -dPdp                                          # J F^-T
        Wel = self._per_element((w * J)[:, None] * self.phi)
        out["W"] = np.bincount(self.pdofs.ravel(), Wel.ravel(), minlength=self.n_p)
        # water fluxes
        pi_q = np.einsum("na,na->n", par["pi"][np.repeat(self.pdofs, self.n_q, axis=0)],
                         self.phi)
        psi_nodes = p - par["pi"]
        gpsi = np.einsum("na,nai->ni", psi_nodes[np.repeat(self.pdofs, self.n_q, axis=0)],
                         self.gphi)
        psi_q = pq - pi_q
        q, Q, dq, _ = mk.darcy_flux(F, par["K"], np.ascontiguousarray(gpsi), jacobian)
        src = J * par["k"] * (par["psi_star"] - psi_q)
        if par.get("source") is not None:
            src = src + par["source"](self.xq, t)
        darcy_el = self._per_element(-w[:, None] * np.einsum("nai,ni->na", self.gphi, q))
        ex_el = self._per_element((w * src)[:, None] * self.phi)
        out["darcy"] = np.bincount(self.pdofs.ravel(), darcy_el.ravel(), minlength=self.n_p)
        out["exchange"] = np.bincount(self.pdofs.ravel(), ex_el.ravel(), minlength=self.n_p)
        robin = []
        for fd, kb, psib in self.robin:
            Ff = self.deformation(u, fd["B"], fd["udofs"], fd["nq"])
            Finv, Jf = mf.inv3(Ff)
            nvec = np.einsum("nji,nj->ni", Finv, fd["N"])     # F^-T N
            s = np.linalg.norm(nvec, axis=1)
            pf = np.einsum("na,na->n", p[np.repeat(fd["pdofs"], fd["nq"], axis=0)], fd["phi"])
            pif = np.einsum("na,na->n", par["pi"][np.repeat(fd["pdofs"], fd["nq"], axis=0)],
                            fd["phi"])
            flux = kb * (psib - (pf - pif))                   # inward, per current area
            da = Jf * s
            rel = (fd["w"] * flux * da)[:, None] * fd["phi"]
            rel = rel.reshape((-1, fd["nq"]) + rel.shape[1:]).sum(axis=1)
            out["exchange"] += np.bincount(fd["pdofs"].ravel(), rel.ravel(),
                                           minlength=self.n_p)
            robin.append((fd, kb, flux, Jf, Finv, nvec, s))
        out["Rw"] = out["darcy"] + out["exchange"]
        # growth
        rate, dRF, dRG = mk.growth_rate(F, G, par["D"], par["Estar"], self._fc, self._gc,
                                        jacobian)
        gi = np.array(self.g_comps)
        out["rate"] = rate[:, gi[:, 0], gi[:, 1]].reshape(-1)
        if not jacobian:
            return out
        # ---------------- Jacobian blocks
        nu, npn, N, nq = self.n_u, self.n_p, self.N, self.n_q
        ud, pd = self.udofs, self.pdofs
        fi = np.array(self.f_comps)
        Bf = self.Bf
        # mechanics tangent, restricted to the varying components of F
        C = dPdF[:, fi[:, 0], fi[:, 1]][:, :, fi[:, 0], fi[:, 1]]  # (N, n_fc, n_fc)
        Kel = self._per_element(np.einsum("n,naf,nfg,nbg->nab", w, Bf, C, Bf, optimize=True))
        rows = np.repeat(ud[:, :, None], self.n_ld, axis=2)
        cols = np.repeat(ud[:, None, :], self.n_ld, axis=1)
        out["Kuu"] = _coo(rows, cols, Kel, (nu, nu))
        # dW/du (the constraint) and -its transpose in the mechanics
        JFiT_f = JFiT[:, fi[:, 0], fi[:, 1]]                     # (N, n_fc)
        dJ = np.einsum("nf,naf->na", JFiT_f, Bf)                  # dJ/du_a at the points
        Bel = self._per_element(np.einsum("n,ni,na->nia", w, self.phi, dJ))
        rows_pu = np.repeat(pd[:, :, None], self.n_ld, axis=2)
        cols_pu = np.repeat(ud[:, None, :], self.n_lp, axis=1)
        Bw = _coo(rows_pu, cols_pu, Bel, (npn, nu))
        out["Bw"] = Bw
        out["Kup"] = -Bw.T.tocsr()
        # dRu/dG
        # per point: rows the element's displacement functions, columns the G components
        out["KuG"] = np.einsum("n,nmij,naij->nam", w, dPdG, Bu, optimize=True)
        # water: Darcy part
        pdq = np.repeat(pd, nq, axis=0)
        dq_f = dq[:, :, fi[:, 0], fi[:, 1]]                       # (N, 3, n_fc)
        dqu = np.einsum("nif,naf->nia", dq_f, Bf)                 # (N, 3, n_ld)
        Del = self._per_element(-np.einsum("n,nji,nia->nja", w, self.gphi, dqu,
                                           optimize=True))
        Dwu = _coo(rows_pu, cols_pu, Del, (npn, nu))
        Qg = np.einsum("nij,nbj->nib", Q, self.gphi)              # (N, 3, n_lp)
        Dpel = self._per_element(-np.einsum("n,nai,nib->nab", w, self.gphi, Qg,
                                            optimize=True))
        rows_pp = np.repeat(pd[:, :, None], self.n_lp, axis=2)
        cols_pp = np.repeat(pd[:, None, :], self.n_lp, axis=1)
        Dwp = _coo(rows_pp, cols_pp, Dpel, (npn, npn))
        # exchange part (bulk + Robin)
        kk = par["k"] * (par["psi_star"] - psi_q)
        Xel = self._per_element(np.einsum("n,ni,na->nia", w * kk, self.phi, dJ))
        Xu = _coo(rows_pu, cols_pu, Xel, (npn, nu))
        Xpel = self._per_element(-np.einsum("n,na,nb->nab", w * J * par["k"], self.phi,
                                            self.phi))
        Xp = _coo(rows_pp, cols_pp, Xpel, (npn, npn))
        for fd, kb, flux, Jf, Finv, nvec, s in robin:
            nqf = fd["nq"]
            Bfac = fd["B"][:, :, fi[:, 0], fi[:, 1]]              # (Nf, n_ld, n_fc)
            # d(J s)/dF_kL = J s Finv_Lk - J (F^-1 n)_L n_k / s ... with n = F^-T N
            Fn = np.einsum("nab,nb->na", Finv, nvec)              # F^-1 n
            dda = (Jf * s)[:, None, None] * np.swapaxes(Finv, 1, 2) \
                - (Jf / s)[:, None, None] * np.einsum("nk,nL->nkL", nvec, Fn)
            dda_f = dda[:, fi[:, 0], fi[:, 1]]
            ddau = np.einsum("nf,naf->na", dda_f, Bfac)           # (Nf, n_ld)
            el = np.einsum("n,ni,na->nia", fd["w"] * flux, fd["phi"], ddau)
            el = el.reshape((-1, nqf) + el.shape[1:]).sum(axis=1)
            fpd, fud = fd["pdofs"], fd["udofs"]
            nlp, nld = fpd.shape[1], fud.shape[1]
            Xu = Xu + _coo(np.repeat(fpd[:, :, None], nld, axis=2),
                           np.repeat(fud[:, None, :], nlp, axis=1), el, (npn, nu))
            elp = -np.einsum("n,na,nb->nab", fd["w"] * kb * Jf * s, fd["phi"], fd["phi"])
            elp = elp.reshape((-1, nqf) + elp.shape[1:]).sum(axis=1)
            Xp = Xp + _coo(np.repeat(fpd[:, :, None], nlp, axis=2),
                           np.repeat(fpd[:, None, :], nlp, axis=1), elp, (npn, npn))
        out.update(Dwu=Dwu, Dwp=Dwp, Xu=Xu, Xp=Xp)
        # growth
        gsel = dRF[:, :, gi[:, 0], gi[:, 1]]                       # (N, n_fc, n_gc)
        out["GGu"] = np.einsum("nfm,naf->nma", gsel, Bf)            # (N, n_gc, n_ld)
        # (N, n_gc out, n_gc in): the 5x5 (2D) or 9x9 (3D) block of each point
        out["GGG"] = np.ascontiguousarray(np.swapaxes(dRG[:, :, gi[:, 0], gi[:, 1]], 1, 2))
        return out

    def scatter_u(self, per_point):
        """Sum a per-point array over the element's displacement functions (N, n_ld) into
        the global displacement vector (n_u)."""
        el = self._per_element(per_point)
        return np.bincount(self.udofs.ravel(), el.ravel(), minlength=self.n_u)

    def gather_u(self, u):
        """The element's displacement coefficients at each point (N, n_ld)."""
        return np.repeat(u[self.udofs], self.n_q, axis=0)

    def element_matrix(self, per_point):
        """Sum per-point (N, n_ld, n_ld) matrices into the global (n_u, n_u) sparse matrix."""
        el = self._per_element(per_point)
        ud = self.udofs
        rows = np.repeat(ud[:, :, None], self.n_ld, axis=2)
        cols = np.repeat(ud[:, None, :], self.n_ld, axis=1)
        return _coo(rows, cols, el, (self.n_u, self.n_u))
