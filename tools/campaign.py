"""A user's campaign against the whole package: bad inputs, extreme parameters, malformed
scenes, kill -9 (issue 12). Prints a table tried / ok / clear error / wrong / hang per part.

Run from the repository root::

    python tools/campaign.py                # every part
    python tools/campaign.py api extreme    # some parts
    python tools/campaign.py --list         # the cases, without running them
    python tools/campaign.py --details      # also each wrong or hanging case

How a case is judged
--------------------
* ``refuse`` cases (a bad argument, a malformed scene) must fail *clearly*: a ``ValueError``
  or ``TypeError`` (a model's own error class deriving from them) whose message contains the
  expected word (the parameter's name), or for the command line exit status 2 with the
  word on stderr. Accepted input, another exception type (``KeyError``,
  ``UnboundLocalError``, ...) or a message that does not name it is *wrong*.
* ``run`` cases (extreme but legal parameters) must either return a result whose arrays
  are all finite (and, where the model reports it, ``success``), which is *ok*, or stop
  with the model's integration error and a reason, which counts as a *clear error*; a
  non-finite result or a crash of another kind is *wrong*.
* Every case runs in a worker process with a time limit (``--timeout``, default 60 s): one
  that exceeds it is a *hang* (the worker is killed and replaced).
* ``check`` cases (issue 23's silent defects) are runs whose result must also pass a check
  (every output volume positive, a curved wall's area within 5 %, a tissue that grows 4x by
  division); a result that fails it is *wrong*, an error is judged as for a ``run`` case.
* The ``cli``, ``files`` and ``kill9`` parts drive the ``cellnet`` command in subprocesses;
  a ``files`` case is also *wrong* when the command changed a file it was given.
"""
from __future__ import annotations

import argparse
import math
import multiprocessing as mp
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
import traceback

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)


class Case:
    """One attempt: ``fn()`` is run; ``expect`` is ``("refuse", word)`` or ``("run",)``."""

    def __init__(self, part, label, fn, expect):
        self.part, self.label, self.fn, self.expect = part, label, fn, expect


# ------------------------------------------------------------------------------------------
# the API part: bad inputs to every public constructor and solver
# ------------------------------------------------------------------------------------------

BAD_NUMBERS = [("string", "1"), ("bool", True), ("None", None), ("nan", math.nan),
               ("list", [1.0, 2.0]), ("complex", 1 + 1j)]
BAD_POSITIVE = BAD_NUMBERS + [("zero", 0.0), ("negative", -1.0), ("inf", math.inf)]
BAD_INTEGERS = [("float", 10.5), ("string", "10"), ("bool", True), ("zero", 0),
                ("negative", -3), ("None", None)]


def _refuse(part, label, fn, word):
    return Case(part, label, fn, ("refuse", word))


def _api_cases():
    import cellnet
    import continuum
    import homogenisation

    cases = []

    def chain_tissue(**kw):
        return cellnet.Tissue(cellnet.chain(6), **kw)

    # Tissue parameters
    for name in ("E", "tau", "eps_star", "kappa", "k", "pi", "kappa_outer", "psi_star"):
        for kind, value in BAD_NUMBERS:
            if kind == "nan" or (kind == "list"):
                continue
            cases.append(_refuse("api: Tissue", f"{name}={kind}",
                                 lambda n=name, v=value: chain_tissue(**{n: v}), name))
    for name, value in [("E", 0.0), ("E", -1.0), ("tau", 0.0), ("k", -1.0), ("kappa", -1.0),
                        ("eps_star", -0.1), ("E", math.nan), ("E", [1.0, 2.0]),
                        ("E", np.ones(5)), ("kappa", np.ones(7)), ("growth", "exp"),
                        ("osmolytes", "x"), ("division", "yes"), ("E", lambda x: "a")]:
        cases.append(_refuse("api: Tissue", f"{name}={value!r}"[:40],
                             lambda n=name, v=value: chain_tissue(**{n: v}), name))
    cases.append(_refuse("api: Tissue", "network=list", lambda: cellnet.Tissue([1, 2]),
                         "network"))
    cases.append(_refuse("api: Tissue", "division on a lattice",
                         lambda: cellnet.Tissue(cellnet.square_lattice(2, 2), division=True),
                         "division"))
    cases.append(_refuse("api: Tissue", "closed steady_state",
                         lambda: chain_tissue().steady_state(), "exchange"))

    # simulate arguments
    sim_bad = [("t_span", (1.0, 0.0)), ("t_span", (0.0, math.inf)), ("t_span", "ab"),
               ("t_span", (0.0,)), ("t_eval", [2.0]), ("t_eval", [0.5, 0.1]),
               ("t_eval", []), ("t_eval", ["a"]), ("strain0", -1.0), ("strain0", "0.1"),
               ("strain0", np.ones(3))]
    for name, kind_value in [("rtol", v) for v in BAD_POSITIVE] + \
            [("atol", v) for v in BAD_POSITIVE] + \
            [("max_steps", v) for v in BAD_INTEGERS] + \
            [("first_step", v) for v in BAD_POSITIVE if v[0] != "None"] + \
            [("fixed_step", v) for v in BAD_POSITIVE if v[0] != "None"] + \
            [("checkpoint_steps", v) for v in BAD_INTEGERS]:
        kind, value = kind_value
        if name == "atol" and kind == "None":
            continue  # None is the documented default
        cases.append(_refuse("api: Tissue.simulate", f"{name}={kind}",
                             lambda n=name, v=value: chain_tissue().simulate((0, 1),
                                                                            **{n: v}), name))
    for name, value in sim_bad:
        def fn(n=name, v=value):
            if n == "t_span":
                return chain_tissue().simulate(v)
            return chain_tissue().simulate((0.0, 1.0), **{n: v})
        cases.append(_refuse("api: Tissue.simulate", f"{name}={value!r}"[:40], fn, name))
    cases.append(_refuse("api: Tissue.simulate", "restart=missing file",
                         lambda: chain_tissue().simulate((0, 1), restart="/nonexistent.h5"),
                         "restart"))
    for name, value in [("tol", -1.0), ("tol", 0.0), ("tol", "1"), ("max_iterations", 0),
                        ("max_iterations", 2.5), ("grown_volume", -np.ones(6)),
                        ("grown_volume", np.ones(3))]:
        cases.append(_refuse("api: Tissue.steady_state", f"{name}={value!r}"[:40],
                             lambda n=name, v=value: chain_tissue(k=1.0).steady_state(
                                 **{n: v}), name))

    # networks
    for fn_name, args, word in [("chain", (True,), "n"), ("chain", (0,), "n"),
                                ("chain", (2.5,), "n"), ("chain", ("3",), "n"),
                                ("chain", (3, "1"), "cell_length"),
                                ("chain", (3, -1.0), "cell_length"),
                                ("chain", (3, [1.0, 2.0]), "cell_length"),
                                ("square_lattice", (0, 3), "nx"),
                                ("square_lattice", (3, 3.5), "ny"),
                                ("square_lattice", (3, 3, "1"), "spacing"),
                                ("hex_lattice", (3, 3, 0.0), "spacing"),
                                ("cubic_lattice", (2, 2, True), "nz"),
                                ("voronoi_tissue", (0,), "n_cells"),
                                ("voronoi_tissue", (10.5,), "n_cells")]:
        cases.append(_refuse("api: networks", f"{fn_name}{args!r}"[:40],
                             lambda f=fn_name, a=args: getattr(cellnet, f)(*a), word))
    for label, kw, word in [("volume<0", dict(volume=[-1.0, 1.0]), "volume"),
                            ("edges out of range", dict(edges=[[0, 5]]), "edges"),
                            ("wall_area nan", dict(wall_area=[math.nan]), "wall_area"),
                            ("position shape", dict(position=[[0.0]]), "position"),
                            ("distance 0", dict(distance=[0.0]), "distance")]:
        base = dict(volume=[1.0, 1.0], position=[[0.0], [1.0]], edges=[[0, 1]],
                    wall_area=[1.0], distance=[1.0])
        base.update(kw)
        cases.append(_refuse("api: networks", f"CellNetwork {label}",
                             lambda b=base: cellnet.CellNetwork(**b), word))

    # Cylinder
    for name in ("A", "dtau"):
        for kind, value in BAD_NUMBERS:
            args = {"A": 1.0, "dtau": 0.5}
            args[name] = value
            if kind == "nan" or kind == "list":
                continue
            cases.append(_refuse("api: Cylinder", f"{name}={kind}",
                                 lambda a=args: continuum.Cylinder(a["A"], a["dtau"]), name))
    for name, value in [("p_a", "0.3"), ("mu", 0.0), ("lam", -1.0), ("alpha_star", True),
                        ("tau_r", 0.0), ("dtau", -1.0)]:
        cases.append(_refuse("api: Cylinder", f"{name}={value!r}",
                             lambda n=name, v=value: continuum.Cylinder(
                                 1.0, 0.5, **({n: v} if n != "dtau" else {})) if n != "dtau"
                             else continuum.Cylinder(1.0, v), name))
    for name, value in [("n_points", 0), ("n_points", 10.5), ("tol", -1.0), ("N", 1),
                        ("N", 16.5), ("max_N", True), ("guess", 3.0)]:
        cases.append(_refuse("api: Cylinder.steady", f"{name}={value!r}",
                             lambda n=name, v=value: continuum.Cylinder(1.0, 0.5).steady(
                                 **{n: v}), name))
    for name, value in [("N", 3), ("N", 12.0), ("rtol", "1e-6"),
                        ("atol", 0.0), ("method", "RK45"), ("initial", "x"),
                        ("t_span", (1.0, 0.0)), ("progress", 3)]:
        def fn(n=name, v=value):
            if n == "t_span":
                return continuum.Cylinder(1.0, 0.5).simulate(v, N=4)
            kw = {"N": 4}
            kw[n] = v
            return continuum.Cylinder(1.0, 0.5).simulate((0.0, 0.1), **kw)
        cases.append(_refuse("api: Cylinder.simulate", f"{name}={value!r}", fn, name))
    # the former nested path (scipy's solve_ivp) drifts from N = 20 on: refused there, while
    # the compiled Rodas4 DAE path (the default) takes any N
    for N in (100, 48):
        cases.append(_refuse("api: Cylinder.simulate", f"N={N} method='BDF'",
                             lambda N=N: continuum.Cylinder(1.0, 0.5).simulate(
                                 (0.0, 0.1), N=N, method="BDF"), "N"))

    # Sphere
    for name, value in [("A", "1"), ("A", True), ("B", 0.5), ("pi_a", -1.0), ("D", 0.0),
                        ("k_b", "x"), ("osmolytes", "none")]:
        def fn(n=name, v=value):
            kw = dict(A=1.0, B=2.0)
            kw[n] = v
            return continuum.Sphere(kw.pop("A"), kw.pop("B"), **kw)
        cases.append(_refuse("api: Sphere", f"{name}={value!r}", fn,
                             "B" if name == "B" else name))
    for name, value in [("N", 2), ("N", 10.5), ("rtol", "1"), ("initial", "x"),
                        ("t_span", (0.0, -1.0))]:
        def fn(n=name, v=value):
            s = continuum.Sphere(1.0, 2.0)
            if n == "t_span":
                return s.simulate(v)
            return s.simulate((0.0, 0.1), **{n: v})
        cases.append(_refuse("api: Sphere.simulate", f"{name}={value!r}", fn, name))

    # Rod
    for name, value in [("n_cells", 0), ("n_cells", 10.5), ("n_cells", True),
                        ("domain", (1.0, -1.0)), ("stiffness", -1.0), ("stiffness", "1"),
                        ("permeability", 0.0), ("k", -1.0), ("k", "1"), ("growth", "exp"),
                        ("left", "open"), ("hydraulics", "x"), ("eps_star", True)]:
        cases.append(_refuse("api: Rod", f"{name}={value!r}",
                             lambda n=name, v=value: continuum.Rod(n_cells=10, **{n: v})
                             if n != "n_cells" else continuum.Rod(n_cells=v), name))
    for name, value in [("rtol", "1e-6"), ("rtol", 2.0), ("atol", -1.0), ("max_steps", 10.5),
                        ("max_steps", 0), ("method", "euler"), ("strain0", "0.1"),
                        ("t_eval", [5.0]), ("fixed_step", 0.0), ("first_step", True)]:
        cases.append(_refuse("api: Rod.simulate", f"{name}={value!r}",
                             lambda n=name, v=value: continuum.Rod(n_cells=10).simulate(
                                 (0.0, 1.0), **{n: v}), name))

    # steady continuum solutions
    for name, value in [("k", -1.0), ("k", "1"), ("eps_star", True), ("tol", 0.0),
                        ("domain", (1.0, 0.0))]:
        def fn(n=name, v=value):
            kw = dict(k=1.0, p_star=0.1, eps_star=0.05)
            kw[n] = v
            return continuum.self_similar(continuum.step_stiffness(0.3), **kw)
        cases.append(_refuse("api: self_similar", f"{name}={value!r}", fn, name))
    for name, value in [("k", -1.0), ("eta", 1.5), ("sigma", -1.0), ("method", "x"),
                        ("p_star", "0.1")]:
        def fn(n=name, v=value):
            kw = dict(k=1.0, eta=0.3, sigma=1.0, eps_star=0.105, p_star=0.1)
            kw[n] = v
            return continuum.tip_growth(**kw)
        cases.append(_refuse("api: tip_growth", f"{name}={value!r}", fn, name))

    # homogenisation
    sq = cellnet.square_lattice(4, 4, periodic=True)
    for label, fn, word in [
            ("K string", lambda: homogenisation.hydromechanical_length("x", 1.0, 1.0), "K"),
            ("K negative", lambda: homogenisation.hydromechanical_length(-1.0, 1.0, 1.0), "K"),
            ("K non-symmetric tensor",
             lambda: homogenisation.hydromechanical_length([[1, 2], [0, 1]], 1.0, 1.0), "K"),
            ("K indefinite tensor",
             lambda: homogenisation.hydromechanical_length([[1, 2], [2, 1]], 1.0, 1.0), "K"),
            ("E zero", lambda: homogenisation.hydromechanical_length(1.0, 0.0, 1.0), "E"),
            ("tau nan", lambda: homogenisation.hydromechanical_length(1.0, 1.0, math.nan),
             "tau"),
            ("bounded network",
             lambda: homogenisation.effective_permeability(cellnet.square_lattice(3, 3)),
             "periodic"),
            ("kappa negative", lambda: homogenisation.effective_permeability(sq, -1.0),
             "kappa"),
            ("kappa wrong shape",
             lambda: homogenisation.effective_permeability(sq, np.ones(3)), "kappa"),
            ("measure on periodic",
             lambda: homogenisation.measure_permeability(sq), "network"),
            ("measure direction 5",
             lambda: homogenisation.measure_permeability(cellnet.square_lattice(4, 4),
                                                         direction=5), "direction"),
            ("lattice side 0", lambda: homogenisation.rectangular_lattice(0.0, 1.0), "a"),
            ("lattice side string", lambda: homogenisation.brick_lattice("2", 1.0), "length"),
            ("study unknown", lambda: homogenisation.run_validity_study("nope"), "name"),
            ("study unknown knob",
             lambda: homogenisation.run_validity_study("competition", hx=1), "params"),
            ("competition eta 1", lambda: homogenisation.compare.CompetitionScene(eta=1.0),
             "eta"),
            ("tissue study on a lattice of pi",
             lambda: homogenisation.compare.tissue_study(cellnet.Tissue(
                 cellnet.chain(4), pi=0.1, k=1.0)), "pi"),
            ("anisotropy of a vector", lambda: homogenisation.anisotropy([1.0, 2.0]), "K"),
            ("prefactor unknown lattice",
             lambda: homogenisation.prefactor_per_cell_size("kagome"), "name")]:
        cases.append(_refuse("api: homogenisation", label, fn, word))

    # the newer models, where present
    try:
        from cellnet.vertex import VertexTissue
    except ImportError:
        VertexTissue = None
    if VertexTissue is not None:
        hexnet = cellnet.hex_lattice(3, 3)
        for name, value in [("Y", 0.0), ("Y", "1"), ("tau", -1.0), ("kappa", True),
                            ("osmolytes", "x"), ("outer_wall_factor", 0.0)]:
            cases.append(_refuse("api: VertexTissue", f"{name}={value!r}",
                                 lambda n=name, v=value: VertexTissue(hexnet, **{n: v}), name))
        cases.append(_refuse("api: VertexTissue", "graph-only network",
                             lambda: VertexTissue(cellnet.chain(3)), "geometry"))
        for name, value in [("rtol", "1e-6"), ("max_steps", 10.5), ("t_span", (1.0, 0.0)),
                            ("strain0", "0.1")]:
            def fn(n=name, v=value):
                vt = VertexTissue(hexnet)
                if n == "t_span":
                    return vt.simulate(v)
                return vt.simulate((0.0, 0.1), **{n: v})
            cases.append(_refuse("api: VertexTissue.simulate", f"{name}={value!r}", fn, name))
    try:
        from continuum.field import HydraulicField
        from continuum.meshes import rectangle
    except ImportError:
        HydraulicField = None
    if HydraulicField is not None:
        for name, value in [("E", 0.0), ("E", "1"), ("K", -1.0), ("K", [[1, 2], [0, 1]]),
                            ("tau", True), ("growth", "x"), ("boundary", "open")]:
            cases.append(_refuse(
                "api: HydraulicField", f"{name}={value!r}",
                lambda n=name, v=value: HydraulicField(rectangle(np.linspace(0, 1, 5),
                                                                 np.linspace(0, 1, 5)),
                                                       **{n: v}), name))
        for name, value in [("rtol", "1e-6"), ("max_steps", 10.5), ("t_span", (1.0, 0.0))]:
            def fn(n=name, v=value):
                f = HydraulicField(rectangle(np.linspace(0, 1, 5), np.linspace(0, 1, 5)),
                                   k=1.0)
                if n == "t_span":
                    return f.simulate(v)
                return f.simulate((0.0, 0.1), **{n: v})
            cases.append(_refuse("api: HydraulicField.simulate", f"{name}={value!r}", fn,
                                 name))
    return cases


# ------------------------------------------------------------------------------------------
# the extreme-parameter part: legal but hard runs
# ------------------------------------------------------------------------------------------

def _run(part, label, fn):
    return Case(part, label, fn, ("run",))


def _extreme_cases():
    import cellnet
    import continuum

    cases = []
    for lh in (1e-3, 1.0, 1e3):
        for k in (0.0, 1e-3, 1e4):
            for eta in (0.0, 0.99):
                def fn(lh=lh, k=k, eta=eta):
                    n = 40
                    E = np.where(np.arange(n) < n // 2, 1.0, 1.0 - eta)
                    t = cellnet.Tissue(cellnet.chain(n), E=E, kappa=lh ** 2, k=k,
                                       psi_star=0.05, eps_star=0.01)
                    return t.simulate((0.0, 2.0), strain0=0.03)
                cases.append(_run("extreme: chain", f"L_h/l={lh:g} k={k:g} eta={eta:g}", fn))
    for T in (1e3, 1e5, 1e300):
        cases.append(_run("extreme: chain", f"overflow t_end={T:g}",
                          lambda T=T: cellnet.Tissue(cellnet.chain(50), kappa=100.0, k=1.0,
                                                     psi_star=0.05).simulate((0, T),
                                                                             strain0=0.02)))
    cases.append(_run("extreme: chain", "psi* = -5 (cells collapse)",
                      lambda: cellnet.Tissue(cellnet.chain(20), k=1.0, psi_star=-5.0)
                      .simulate((0.0, 2.0))))
    cases.append(_run("extreme: chain", "1e5 cells",
                      lambda: cellnet.Tissue(cellnet.chain(100_000), kappa=100.0, k=1.0,
                                             psi_star=0.05).simulate((0.0, 1.0),
                                                                     t_eval=[0.0, 1.0])))
    cases.append(_run("extreme: chain", "tiny first step 1e-14",
                      lambda: cellnet.Tissue(cellnet.chain(10), k=1.0, psi_star=0.05)
                      .simulate((0.0, 1.0), first_step=1e-14)))
    cases.append(_run("extreme: chain", "max_steps=3",
                      lambda: cellnet.Tissue(cellnet.chain(10), k=1.0, psi_star=0.05)
                      .simulate((0.0, 1.0), max_steps=3)))
    cases.append(_run("extreme: chain", "division, 20 cells, 3 tau",
                      lambda: cellnet.Tissue(cellnet.chain(20), k=1.0, psi_star=0.4,
                                             division=True).simulate((0.0, 3.0))))
    for kind, net in [("square 60x60", lambda: cellnet.square_lattice(60, 60)),
                      ("voronoi 500", lambda: cellnet.voronoi_tissue(500, periodic=False)),
                      ("cubic 12^3", lambda: cellnet.cubic_lattice(12, 12, 12))]:
        for kappa in (1e-4, 1e4):
            cases.append(_run("extreme: network", f"{kind} kappa={kappa:g}",
                              lambda net=net, kappa=kappa: cellnet.Tissue(
                                  net(), kappa=kappa, kappa_outer=1.0, psi_outer=0.05)
                              .simulate((0.0, 2.0), strain0=0.02)))
    for h, k, eta in [(100.0, 1.0, 0.5), (1e-3, 1.0, 0.5), (1.0, 1e4, 0.99),
                      (1.0, 0.0, 0.99)]:
        def fn(h=h, k=k, eta=eta):
            L = 40 * h
            rod = continuum.Rod(domain=(-L / 2, L / 2), n_cells=40,
                                stiffness=continuum.step_stiffness(eta), k=k, p_star=0.05,
                                eps_star=0.01)
            return rod.simulate((0.0, 1.0), strain0=0.03)
        cases.append(_run("extreme: rod", f"h={h:g} k={k:g} eta={eta:g}", fn))
    for A, dtau in [(0.05, 0.0), (1.0, 0.5), (8.0, 3.0), (3.0, -0.9)]:
        cases.append(_run("extreme: cylinder", f"steady A={A:g} dtau={dtau:g}",
                          lambda A=A, dtau=dtau: continuum.Cylinder(A, dtau).steady()))
    for N in (4, 12, 19):
        cases.append(_run("extreme: cylinder", f"dynamic N={N}",
                          lambda N=N: continuum.Cylinder(1.0, 0.5).simulate((0.0, 1.0), N=N)))
    for A, B in [(1.0, 1.001), (1.0, 100.0)]:
        cases.append(_run("extreme: sphere", f"elastic steady A={A:g} B={B:g}",
                          lambda A=A, B=B: continuum.Sphere(A, B).elastic_steady()))
        cases.append(_run("extreme: sphere", f"growth A={A:g} B={B:g}, 2 tau",
                          lambda A=A, B=B: continuum.Sphere(A, B).simulate((0.0, 2.0), N=8)))
    try:
        from cellnet.vertex import VertexTissue
    except ImportError:
        VertexTissue = None
    if VertexTissue is not None:
        for kappa in (1e-3, 1e3):
            cases.append(_run("extreme: vertex", f"hex 6x6 kappa={kappa:g}",
                              lambda kappa=kappa: VertexTissue(
                                  cellnet.hex_lattice(6, 6), kappa=kappa, kappa_outer=1.0,
                                  psi_outer=0.05).simulate((0.0, 1.0))))
    try:
        from continuum.field import HydraulicField
        from continuum.meshes import rectangle
    except ImportError:
        HydraulicField = None
    if HydraulicField is not None:
        for K in (1e-4, 1e4):
            cases.append(_run("extreme: field", f"40x40 mesh K={K:g}",
                              lambda K=K: HydraulicField(
                                  rectangle(np.linspace(0, 1, 41), np.linspace(0, 1, 41)),
                                  K=K, k=1.0, psi_star=0.05).simulate((0.0, 1.0),
                                                                      strain0=0.02)))
    for k in (1e-3, 1e3):
        cases.append(_run("extreme: steady", f"self_similar k={k:g}",
                          lambda k=k: continuum.self_similar(continuum.step_stiffness(0.3),
                                                             k=k, p_star=0.1,
                                                             eps_star=0.05)))
        cases.append(_run("extreme: steady", f"tip_growth full k={k:g}",
                          lambda k=k: continuum.tip_growth(k=k, eta=0.3, sigma=1.0,
                                                           eps_star=0.105, p_star=0.1,
                                                           method="full")))
    return cases


# ------------------------------------------------------------------------------------------
# issue 23: silent defects, tracebacks and division on irregular tissues (in process)
# ------------------------------------------------------------------------------------------

def _check(part, label, fn, predicate, what):
    """A run whose result must also satisfy ``predicate`` (``what`` says what it checks)."""
    return Case(part, label, fn, ("check", predicate, what))


def _complex(X, cells):
    """A duck-typed 2D cell complex from vertex positions and counter-clockwise cycles."""
    from types import SimpleNamespace

    walls, wv, wc, cw = {}, [], [], []
    for i, cyc in enumerate(cells):
        ws = []
        for a, b in zip(cyc, cyc[1:] + cyc[:1]):
            key = tuple(sorted((a, b)))
            if key not in walls:
                walls[key] = len(wv)
                wv.append(list(key))
                wc.append([i, -1])
            else:
                wc[walls[key]][1] = i
            ws.append(walls[key])
        cw.append(ws)
    return SimpleNamespace(vertices=np.array(X, float), wall_vertices=np.array(wv),
                           wall_cells=np.array(wc), cell_vertices=[np.array(c) for c in cells],
                           cell_walls=[np.array(w) for w in cw], dim=2, periodic=False)


def _curved(kind, R):
    """``(labels, a, b, true shared wall)`` of a curved-wall label image."""
    n = int(4 * R)
    c = n / 2
    y, x = np.mgrid[:n, :n] + 0.5
    r = np.hypot(x - c, y - c)
    if kind == "disc":
        lab = np.full((n, n), 2)
        lab[np.hypot(x - 1.6 * R, y - 1.6 * R) < R] = 1
        return lab, 2 * np.pi * R
    if kind == "C-ring":
        lab = np.zeros((n, n), int)
        lab[r < 1.8 * R] = 2
        lab[r < R] = 1
        lab[(x > c) & (np.abs(y - c) < 0.2 * R) & (r >= R)] = 0
        return lab, 2 * np.pi * R - 2 * R * np.arcsin(0.2)
    if kind == "half-disc":
        lab = np.zeros((n, n), int)
        lab[y < c] = 2
        lab[(y < c) & (r < R)] = 1
        return lab, np.pi * R
    n = int(3.5 * R)
    z, y, x = np.mgrid[:n, :n, :n] + 0.5
    lab = np.full((n, n, n), 2)
    lab[np.sqrt((x - 1.5 * R) ** 2 + (y - 1.5 * R) ** 2 + (z - 1.5 * R) ** 2) < R] = 1
    return lab, 4 * np.pi * R ** 2


def _shared_wall(lab):
    import cellnet

    net = cellnet.from_label_image(lab)
    return float(net.wall_area[(net.edges[:, 0] == 0) & (net.edges[:, 1] == 1)].sum())


def _grid_mesh():
    from continuum.meshes import rectangle

    m = rectangle(np.linspace(0, 1, 5), np.linspace(0, 1, 5))
    return m.p.T.copy(), m.t.T.copy()


def _cracked_mesh():
    p, t = _grid_mesh()
    on_line = np.flatnonzero(p[:, 0] == 0.5)
    copy = {int(v): p.shape[0] + k for k, v in enumerate(on_line)}
    right = p[t].mean(axis=1)[:, 0] > 0.5
    t = t.copy()
    t[right] = [[copy.get(int(v), int(v)) for v in e] for e in t[right]]
    return np.vstack([p, p[on_line]]), t


def _issue23_cases():
    import cellnet
    from cellnet.vertex import VertexTissue
    from continuum.field import HydraulicField
    from continuum.meshes import as_mesh, rectangle, with_parts

    cases = []
    part = "issue23: silent defects"

    def positive(res):
        return all(np.all(np.asarray(v) > 0) for v in np.asarray(res.volume, dtype=object))

    for kind in ("chain", "network", "field"):
        def fn(kind=kind):
            if kind == "field":
                return HydraulicField(rectangle(np.linspace(0, 1, 6), np.linspace(0, 1, 6)),
                                      k=10.0, psi_star=-0.5).simulate((0.0, 10.0),
                                                                      fixed_step=1.0)
            net = cellnet.chain(10) if kind == "chain" else cellnet.square_lattice(4, 4)
            return cellnet.Tissue(net, k=10.0, psi_star=-0.5).simulate((0.0, 10.0),
                                                                      fixed_step=1.0)
        cases.append(_check(part, f"S5 {kind} fixed_step=1.0 outputs", fn, positive,
                            "every output volume > 0"))
    for kind, R in (("disc", 16), ("C-ring", 16), ("half-disc", 16), ("ball", 8)):
        lab, true = _curved(kind, R)
        cases.append(_check(part, f"S4 {kind} R={R} shared wall", lambda lab=lab:
                            _shared_wall(lab), lambda area, true=true:
                            abs(area / true - 1) < 0.05, f"within 5 % of {true:.4g}"))
    cases.append(_refuse(part, "S6 duplicated mesh vertices",
                         lambda: HydraulicField(_cracked_mesh()), "duplicates"))
    grid = rectangle(np.linspace(0, 1, 5), np.linspace(0, 1, 5))
    cases.append(_refuse(part, "S7 Dirichlet 0 and 1 at a corner",
                         lambda: HydraulicField(grid, boundary={
                             "left": ("dirichlet", 0.0), "bottom": ("dirichlet", 1.0)}),
                         "node"))

    def two_pieces():
        p, t = _grid_mesh()
        mesh = with_parts(as_mesh((np.vstack([p, p + [5.0, 0.0]]),
                                   np.vstack([t, t + p.shape[0]]))),
                          left=lambda x: x[0] < 1e-9)
        return HydraulicField(mesh, boundary={"left": ("dirichlet", 0.1)}).steady_state()
    cases.append(_refuse(part, "S8 steady state, a piece unanchored", two_pieces, "piece"))
    lab = np.zeros((6, 6), int)
    lab[3:] = 1
    lab[:3] = 2
    for value in ("1", True):
        cases.append(_refuse(part, f"S9 label image spacing={value!r}",
                             lambda v=value: cellnet.from_label_image(lab, spacing=v),
                             "spacing"))
        cases.append(_refuse(part, f"S9 field K={value!r}",
                             lambda v=value: HydraulicField(grid, K=v), "K"))
        cases.append(_refuse(part, f"S9 voronoi box=({value!r}, 1)",
                             lambda v=value: cellnet.voronoi_tissue(10, box=(v, 1.0)), "box"))

    part = "issue23: tracebacks"
    square = [[0, 0], [1, 0], [1, 1], [0, 1]]
    for label, X, cells, word in [
            ("vertex: zero-length wall", square + [[1, 0]], [[0, 1, 4, 2, 3]], "wall"),
            ("vertex: hinge at a shared vertex", square + [[2, 1], [2, 2], [1, 2]],
             [[0, 1, 2, 3], [2, 4, 5, 6]], "hinge"),
            ("vertex: cells in two pieces", square + [[3, 0], [4, 0], [4, 1], [3, 1]],
             [[0, 1, 2, 3], [4, 5, 6, 7]], "pieces"),
            ("vertex: unused vertex", square + [[5, 5]], [[0, 1, 2, 3]], "vertex")]:
        cases.append(_refuse(part, label, lambda X=X, cells=cells: VertexTissue(
            _complex(X, cells), k=1.0, psi_star=0.05).simulate((0.0, 0.1)), word))

    def last_unused():
        p, t = _grid_mesh()
        return HydraulicField((np.vstack([p, [[3.0, 3.0]]]), t), k=1.0).simulate((0.0, 0.1))
    cases.append(_refuse(part, "field: last node in no element", last_unused, "vertex"))

    def ring():
        n = 60
        y, x = np.mgrid[:n, :n] - n / 2 + 0.5
        r = np.hypot(x, y)
        lab = np.zeros((n, n), int)
        lab[r < 25] = 7
        lab[r < 12] = 3
        return cellnet.from_label_image(lab)
    cases.append(_refuse(part, "label image: disc inside a full ring", ring, "labelled"))
    cases.append(_refuse(part, "voronoi: generator on the box side",
                         lambda: cellnet.voronoi_tissue(None, points=[[0.0, 0.5], [0.5, 0.5],
                                                                      [0.7, 0.2]],
                                                        periodic=False), "points"))

    part = "issue23: division"
    for seed, lloyd in ((2, 0), (3, 0), (3, 2)):
        cases.append(_check(part, f"voronoi 12 cells seed {seed} lloyd {lloyd}, 10 tau",
                            lambda seed=seed, lloyd=lloyd: VertexTissue(
                                cellnet.voronoi_tissue(12, periodic=False, seed=seed,
                                                       lloyd_iterations=lloyd),
                                k=2.0, psi_star=0.3, tau=0.5, kappa=0.5, kappa_outer=0.2,
                                psi_outer=0.1, division=True).simulate(
                                    (0.0, 10.0), strain0=0.05, t_eval=[0.0, 5.0, 10.0]),
                            lambda res: res.n_cells[-1] >= 4 * 12, "grows 4x"))
    return cases


# ------------------------------------------------------------------------------------------
# the worker: runs cases by index in a child process, with a time limit per case
# ------------------------------------------------------------------------------------------

def _finite(obj, depth=0):
    """True when every float array or number reachable from a result is finite."""
    if depth > 2:
        return True
    if isinstance(obj, (float, np.floating)):
        return math.isfinite(obj)
    if isinstance(obj, np.ndarray):
        return obj.dtype.kind != "f" or bool(np.all(np.isfinite(obj)))
    if isinstance(obj, (list, tuple)) and obj and isinstance(obj[0], np.ndarray):
        return all(_finite(x, depth + 1) for x in obj)
    if hasattr(obj, "__dict__") and depth == 0:
        return all(_finite(v, depth + 1) for k, v in vars(obj).items()
                   if not k.startswith("_") and k != "stats")
    return True


def names(word, text):
    """True when ``text`` names ``word``: it occurs not preceded by a letter, digit or
    underscore (case-sensitive, so the parameter ``E`` is not found in "bad value")."""
    import re

    return re.search(rf"(?<![A-Za-z0-9_]){re.escape(word)}", text) is not None


def judge(case, outcome):
    """``(verdict, note)`` for a case and what happened: ``("returned", result)`` or
    ``("raised", exception)``."""
    kind, value = outcome
    if case.expect[0] == "refuse":
        word = case.expect[1]
        if kind == "returned":
            return "wrong", "accepted"
        if isinstance(value, (ValueError, TypeError)):
            text = str(value)
            if names(word, text):
                return "clear", text.splitlines()[0][:100]
            return "wrong", f"{type(value).__name__} not naming {word!r}: {text[:100]}"
        return "wrong", f"{type(value).__name__}: {str(value)[:100]}"
    if case.expect[0] == "check":  # a run that must also satisfy a predicate
        if kind == "returned":
            try:
                good = bool(case.expect[1](value))
            except Exception as exc:  # noqa: BLE001 - a result the check cannot read
                return "wrong", f"the check failed: {exc!r}"
            return ("ok", case.expect[2]) if good else ("wrong", f"not {case.expect[2]}")
        case = Case(case.part, case.label, case.fn, ("run",))  # an error: judged as a run
    # run cases
    if kind == "returned":
        message = str(getattr(value, "message", "") or "")
        if getattr(value, "success", True) is False and len(message) > 20:
            return "clear", f"success False: {message[:100]}"  # reported, with the reason
        ok = getattr(value, "success", True) and _finite(value)
        stats = getattr(value, "stats", None) or {}
        balance = stats.get("water_balance_error") if isinstance(stats, dict) else None
        if balance is not None and not (isinstance(balance, float) and math.isfinite(balance)):
            return "wrong", f"success with water_balance_error {balance}"
        return ("ok", "finite result") if ok else ("wrong", "non-finite result or success False")
    name = type(value).__name__
    if "Integration" in name or "LossOfStability" in name or (
            isinstance(value, (RuntimeError, ValueError)) and len(str(value)) > 20):
        return "clear", f"{name}: {str(value).splitlines()[0][:100]}"
    return "wrong", f"{name}: {str(value)[:100]}"


def _all_cases(parts):
    cases = []
    if "api" in parts:
        cases += _api_cases()
    if "extreme" in parts:
        cases += _extreme_cases()
    if "issue23" in parts:
        cases += _issue23_cases()
    return cases


def _worker(parts, conn):
    import warnings

    warnings.simplefilter("ignore")  # warnings are judged by the results, not printed here
    cases = _all_cases(parts)
    while True:
        i = conn.recv()
        if i is None:
            return
        try:
            result = cases[i].fn()
            outcome = ("returned", result)
        except BaseException as exc:  # noqa: BLE001 - every failure is judged
            outcome = ("raised", exc)
        verdict, note = judge(cases[i], outcome)
        conn.send((verdict, note))


def run_in_process(parts, timeout, progress=True):
    """Run every case of the in-process parts; returns ``[(case, verdict, note, seconds)]``."""
    cases = _all_cases(parts)
    ctx = mp.get_context("fork")
    results = []
    proc = conn = None

    def start():
        parent, child = ctx.Pipe()
        p = ctx.Process(target=_worker, args=(parts, child), daemon=True)
        p.start()
        return p, parent

    for i, case in enumerate(cases):
        if proc is None:
            proc, conn = start()
        tic = time.perf_counter()
        conn.send(i)
        if conn.poll(timeout):
            try:
                verdict, note = conn.recv()
            except EOFError:
                verdict, note = "wrong", "the worker died (crash)"
                proc = None
        else:
            verdict, note = "hang", f"no answer in {timeout:g} s"
            proc.kill()
            proc.join()
            proc = None
        if proc is not None and not proc.is_alive():
            verdict, note, proc = "wrong", "the worker died (crash)", None
        results.append((case, verdict, note, time.perf_counter() - tic))
        if progress and sys.stderr.isatty():
            print(f"\r{i + 1}/{len(cases)} cases", end="", file=sys.stderr, flush=True)
    if proc is not None:
        conn.send(None)
        proc.join(5)
    if progress and sys.stderr.isatty():
        print(file=sys.stderr)
    return results


# ------------------------------------------------------------------------------------------
# the command-line parts: malformed scenes and kill -9
# ------------------------------------------------------------------------------------------

def _cellnet(args, cwd, timeout, env=None):
    cmd = [sys.executable, "-m", "cellnet.app.cli"] + list(args)
    try:
        p = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout,
                           env=env)
        return p.returncode, p.stdout, p.stderr
    except subprocess.TimeoutExpired:
        return None, "", ""


MALFORMED_SCENES = [
    # (label, TOML text, the word the message must contain)
    ("unknown model", 'model = "nope"\n', "model"),
    ("unknown section", 'model = "chain"\n[chian]\nn = 4\n', "chian"),
    ("unknown key", 'model = "chain"\n[chain]\nn = 4\nm = 3\n', "m"),
    ("n string", 'model = "chain"\n[chain]\nn = "4"\n', "n"),
    ("n float", 'model = "chain"\n[chain]\nn = 4.5\n', "n"),
    ("n zero", 'model = "chain"\n[chain]\nn = 0\n', "n"),
    ("n bool", 'model = "chain"\n[chain]\nn = true\n', "n"),
    ("E negative", 'model = "chain"\n[parameters]\nE = -1.0\n', "E"),
    ("eta 1", 'model = "chain"\n[parameters]\neta = 1.0\n', "eta"),
    ("tau string", 'model = "chain"\n[parameters]\ntau = "x"\n', "tau"),
    ("t_end negative", 'model = "chain"\n[run]\nt_end = -1.0\n', "t_end"),
    ("t_end inf", 'model = "chain"\n[run]\nt_end = inf\n', "t_end"),
    ("rtol big", 'model = "chain"\n[run]\nrtol = 2.0\n', "rtol"),
    ("n_output 1", 'model = "chain"\n[run]\nn_output = 1\n', "n_output"),
    ("bad TOML", 'model = "chain"\n[chain\nn = 3\n', "line"),
    ("network kind", 'model = "network"\n[network]\nkind = "kagome"\n', "kind"),
    ("network field", 'model = "network"\n[network]\nkind = "square"\nnx = 3\nny = 3\n'
                      '[parameters]\nE = {type = "wave"}\n', "type"),
    ("rod n_cells", 'model = "rod"\n[rod]\nn_cells = -3\n', "n_cells"),
    ("cylinder N 3", 'model = "cylinder"\n[cylinder]\ndynamic = true\nN = 3\n', "N"),
    ("cylinder A 0", 'model = "cylinder"\n[cylinder]\nA = 0.0\n', "A"),
    ("sphere B<A", 'model = "sphere"\n[sphere]\nA = 2.0\nB = 1.0\n', "B"),
    ("fields unknown", 'model = "chain"\n[output]\nfields = ["volume", "colour"]\n',
     "colour"),
    ("huge chain", 'model = "chain"\n[chain]\nn = 1000000000\n', "memory"),
    ("huge lattice", 'model = "network"\n[network]\nkind = "square"\nnx = 100000\n'
                     'ny = 100000\n', "memory"),
    ("sweep of a string", 'model = "chain"\n[sweep]\n"parameters.E" = "x"\n', "sweep"),
]


def _cli_cases(tmp, timeout):
    results = []
    for label, text, word in MALFORMED_SCENES:
        path = os.path.join(tmp, "scene.toml")
        with open(path, "w") as fh:
            fh.write(text)
        tic = time.perf_counter()
        rc, out, err = _cellnet(["run", path, "-o", os.path.join(tmp, "o.h5")], tmp, timeout)
        case = Case("cli: malformed scenes", label, None, ("refuse", word))
        if rc is None:
            verdict, note = "hang", f"no exit in {timeout:g} s"
        elif rc == 2 and names(word, err + out):
            verdict, note = "clear", (err.strip().splitlines() or [""])[-1][:100]
        else:
            verdict, note = "wrong", f"exit {rc}: {(err.strip().splitlines() or [''])[-1][:100]}"
        results.append((case, verdict, note, time.perf_counter() - tic))
    # command-line arguments and output paths
    scene = os.path.join(tmp, "ok.toml")
    with open(scene, "w") as fh:
        fh.write('model = "chain"\n[chain]\nn = 20\n[run]\nt_end = 0.5\nn_output = 3\n')
    ro = os.path.join(tmp, "readonly")
    os.makedirs(ro, exist_ok=True)
    os.chmod(ro, 0o500)
    garbage = os.path.join(tmp, "garbage.h5")
    with open(garbage, "wb") as fh:
        fh.write(os.urandom(4096))
    plain = os.path.join(tmp, "plain.h5")
    _cellnet(["run", scene, "-o", plain, "-q"], tmp, timeout)
    read_only = [("-o in a read-only folder", ["run", scene, "-o", os.path.join(ro, "x.h5")],
                  "writ")] if os.geteuid() != 0 else []  # root writes into read-only folders
    for label, args, word in read_only + [
            ("-o an existing folder", ["run", scene, "-o", tmp], "folder"),
            ("--checkpoint-every 0", ["run", scene, "--checkpoint-every", "0"],
             "checkpoint-every"),
            ("--checkpoint-every for a rod",
             ["run", "rod-competition", "--checkpoint-every", "5"], "checkpoints"),
            ("compare --set of an unknown knob", ["compare", "competition", "-o", tmp,
                                                  "--set", "hx=1"], "unknown"),
            ("compare tissue without a tissue", ["compare", "tissue", "-o", tmp],
             "--tissue"),
            ("plot of a garbage file", ["plot", garbage], "cannot read"),
            ("-o in a missing folder", ["run", scene, "-o", os.path.join(tmp, "no", "x.h5")],
             "folder"),
            ("--restart a garbage file", ["run", "--restart", garbage], "checkpoint"),
            ("--restart a plain output", ["run", "--restart", plain], "checkpoint"),
            ("--restart a missing file", ["run", "--restart", os.path.join(tmp, "none.h5")],
             "restart"),
            ("unknown built-in", ["run", "no-such-scene"], "no-such-scene"),
            ("sweep of a comparison", ["sweep", "compare-competition"], "sweep"),
            ("compare unknown study", ["compare", "nope"], "nope")]:
        tic = time.perf_counter()
        rc, out, err = _cellnet(args, tmp, timeout)
        case = Case("cli: arguments and files", label, None, ("refuse", word))
        if rc is None:
            verdict, note = "hang", f"no exit in {timeout:g} s"
        elif rc == 2 and names(word, err + out):
            verdict, note = "clear", (err.strip().splitlines() or [""])[-1][:100]
        else:
            verdict, note = "wrong", f"exit {rc}: {(err.strip().splitlines() or [''])[-1][:100]}"
        results.append((case, verdict, note, time.perf_counter() - tic))
    os.chmod(ro, 0o700)
    # a run that leaves the finite floats must fail (exit 3), not report success
    over = os.path.join(tmp, "over.toml")
    with open(over, "w") as fh:
        fh.write('model = "chain"\n[chain]\nn = 50\n[run]\nt_end = 100000.0\n')
    tic = time.perf_counter()
    rc, out, err = _cellnet(["run", over, "-o", os.path.join(tmp, "over.h5"), "-q"], tmp,
                            timeout)
    case = Case("cli: arguments and files", "overflow t_end = 1e5", None, ("refuse", "t="))
    verdict = "hang" if rc is None else ("clear" if rc == 3 else "wrong")
    results.append((case, verdict, f"exit {rc}", time.perf_counter() - tic))
    return results


def _files_cases(tmp, timeout):
    """issue 23: outputs that are inputs or files of another kind (refused with exit 2 and
    nothing changed), plot/export outputs in missing folders, damaged files named."""
    import h5py

    results = []
    net_scene = os.path.join(tmp, "net.toml")
    with open(net_scene, "w") as fh:
        fh.write('model = "network"\n[network]\nkind = "square"\nnx = 3\nny = 3\n'
                 '[parameters]\nk = 1.0\npsi_star = 0.05\n[run]\nt_end = 0.2\nn_output = 3\n')
    run = os.path.join(tmp, "net.h5")
    _cellnet(["run", net_scene, "-o", run, "-q", "--no-plot"], tmp, timeout)
    failing = os.path.join(tmp, "fail.toml")
    with open(failing, "w") as fh:
        fh.write('model = "chain"\n[chain]\nn = 20\n[parameters]\npsi_star = -5.0\nk = 1.0\n'
                 '[run]\nt_end = 3.0\nn_output = 7\n')
    _cellnet(["run", failing, "-o", os.path.join(tmp, "fail.h5"), "-q", "--no-plot",
              "--checkpoint-every", "2"], tmp, timeout)
    ckpt = os.path.join(tmp, "fail.ckpt.h5")
    bad_scene = os.path.join(tmp, "badscene.h5")
    shutil.copy(run, bad_scene)
    with h5py.File(bad_scene, "r+") as f:
        f.attrs["scene"] = "{not json"
    field_scene = os.path.join(tmp, "field.toml")
    with open(field_scene, "w") as fh:
        fh.write('model = "field"\n[field]\ndomain = "rectangle"\nsize = [2.0, 1.0]\n'
                 'cells = [4, 2]\n[run]\nt_end = 0.2\nn_output = 2\n')
    cracked = os.path.join(tmp, "cracked.h5")
    _cellnet(["run", field_scene, "-o", cracked, "-q", "--no-plot"], tmp, timeout)
    if os.path.exists(cracked):
        with h5py.File(cracked, "r+") as f:
            el = f["elements"][...]
            el[0, 0] = f["points"].shape[0] + 3
            f["elements"][...] = el
    images = {}
    for suffix in (".npz", ".npy", ".tif"):
        image = os.path.join(tmp, f"damaged{suffix}")
        with open(image, "wb") as fh:
            fh.write(bytes(range(256)) * 2)
        scene = os.path.join(tmp, f"img{suffix[1:]}.toml")
        with open(scene, "w") as fh:
            fh.write(f'model = "network"\n[network]\nkind = "label_image"\npath = "{image}"\n')
        images[suffix] = scene
    nopath = os.path.join(tmp, "nopath.toml")
    with open(nopath, "w") as fh:
        fh.write('model = "vertex"\n[network]\nkind = "label_image"\n')
    missing = os.path.join(tmp, "no", "x")
    cases = [
        ("S3 run -o its own scene", ["run", net_scene, "-o", net_scene], "scene", [net_scene]),
        ("S1 run --restart CKPT -o CKPT", ["run", "--restart", ckpt, "-o", ckpt],
         "checkpoint", [ckpt]),
        ("S2 export RUN --vtk -o RUN", ["export", run, "--vtk", "-o", run], "pvd", [run]),
        ("plot RUN -o RUN", ["plot", run, "-o", run], "figure", [run]),
        ("plot -o x.h5", ["plot", run, "-o", os.path.join(tmp, "x.h5")], "figure", []),
        ("plot -o in a missing folder", ["plot", run, "-o", missing + ".png"], "folder", []),
        ("export -o in a missing folder", ["export", run, "--vtk", "-o", missing + ".pvd"],
         "folder", []),
        ("run -o an existing scene of another run", ["run", net_scene, "-o", failing],
         "exists", [failing]),
        ("export of a stored scene that is not JSON", ["export", bad_scene, "--vtk"],
         "scene", []),
        ("S10 export of a field file whose elements point past its points",
         ["export", cracked, "--vtk"], "element", []),
        ("vertex label_image scene without a path", ["run", nopath], "network.path", []),
    ] + [(f"damaged {suffix} label image", ["run", scene, "-o", os.path.join(tmp, "i.h5")],
          f"damaged{suffix}", []) for suffix, scene in images.items()]
    for label, args, word, kept in cases:
        before = {}
        for path in kept:
            with open(path, "rb") as fh:
                before[path] = fh.read()
        tic = time.perf_counter()
        rc, out, err = _cellnet(args, tmp, timeout)
        case = Case("files: outputs and damaged files", label, None, ("refuse", word))
        changed = [p for p in kept if not os.path.exists(p) or open(p, "rb").read() != before[p]]
        if rc is None:
            verdict, note = "hang", f"no exit in {timeout:g} s"
        elif changed:
            verdict, note = "wrong", f"exit {rc}, destroyed {changed}"
        elif rc == 2 and names(word, err + out):
            verdict, note = "clear", (err.strip().splitlines() or [""])[-1][:100]
        else:
            verdict, note = "wrong", f"exit {rc}: {(err.strip().splitlines() or [''])[-1][:100]}"
        results.append((case, verdict, note, time.perf_counter() - tic))
    return results


def _kill9_cases(tmp, timeout):
    """Kill a checkpointing run at several moments; the restart must finish bit for bit and
    no stale temporary file may stay behind."""
    import h5py

    results = []
    scene = os.path.join(tmp, "k.toml")
    with open(scene, "w") as fh:
        fh.write('model = "chain"\n[chain]\nn = 20000\n[run]\nt_end = 20.0\nn_output = 201\n'
                 'rtol = 1e-8\n')
    ref = os.path.join(tmp, "ref.h5")
    rc, _, err = _cellnet(["run", scene, "-o", ref, "-q"], tmp, timeout)
    if rc != 0:
        case = Case("kill -9", "reference run", None, ("run",))
        return [(case, "wrong", f"reference run failed: exit {rc} {err[-200:]}", 0.0)]
    with h5py.File(ref, "r") as f:
        ref_V = _first_volume(f)
    for delay in (0.5, 1.0, 2.0, 3.0, 4.0):
        out = os.path.join(tmp, f"k{delay}.h5")
        cmd = [sys.executable, "-m", "cellnet.app.cli", "run", scene, "-o", out, "-q",
               "--checkpoint-every", "20"]
        tic = time.perf_counter()
        p = subprocess.Popen(cmd, cwd=tmp, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
        time.sleep(delay)
        p.send_signal(signal.SIGKILL)
        p.wait()
        ckpt = [f for f in os.listdir(tmp) if f.startswith(f"k{delay}") and "ckpt" in f
                and f.endswith(".h5")]
        case = Case("kill -9", f"kill after {delay:g} s", None, ("run",))
        if not ckpt:
            rc, _, err = _cellnet(["run", scene, "-o", out, "-q"], tmp, timeout)
        else:
            rc, _, err = _cellnet(["run", "--restart", os.path.join(tmp, ckpt[0]), "-o", out,
                                   "-q"], tmp, timeout)
        stale = [f for f in os.listdir(tmp) if ".tmp" in f]
        if rc is None:
            verdict, note = "hang", "the restart did not finish"
        elif rc != 0:
            verdict, note = "wrong", f"restart exit {rc}: {err.strip()[-100:]}"
        else:
            with h5py.File(out, "r") as f:
                same = np.array_equal(_first_volume(f), ref_V)
            if not same:
                verdict, note = "wrong", "the continued run differs from the uninterrupted one"
            elif stale:
                verdict, note = "wrong", f"stale temporary files left: {stale}"
            else:
                verdict, note = "ok", ("restarted from " + ckpt[0]) if ckpt else "no checkpoint"
        results.append((case, verdict, note, time.perf_counter() - tic))
    return results


def _first_volume(f):
    found = []

    def visit(name, obj):
        if name.endswith("volume") and not name.endswith("grown_volume") and hasattr(obj,
                                                                                    "shape"):
            found.append(obj[()])
    f.visititems(visit)
    return found[0] if found else None


# ------------------------------------------------------------------------------------------
# report
# ------------------------------------------------------------------------------------------

def table(results):
    parts = []
    for case, *_ in results:
        if case.part not in parts:
            parts.append(case.part)
    rows = []
    for part in parts:
        sub = [r for r in results if r[0].part == part]
        count = {v: sum(1 for r in sub if r[1] == v) for v in ("ok", "clear", "wrong", "hang")}
        rows.append((part, len(sub), count["ok"], count["clear"], count["wrong"],
                     count["hang"]))
    total = tuple(sum(r[i] for r in rows) for i in range(1, 6))
    lines = [f"{'part':34s} {'tried':>6s} {'ok':>5s} {'clear':>6s} {'wrong':>6s} {'hang':>5s}"]
    lines += [f"{p:34s} {t:6d} {o:5d} {c:6d} {w:6d} {h:5d}" for p, t, o, c, w, h in rows]
    lines.append(f"{'total':34s} {total[0]:6d} {total[1]:5d} {total[2]:6d} {total[3]:6d} "
                 f"{total[4]:5d}")
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("parts", nargs="*",
                        default=["api", "extreme", "issue23", "cli", "files", "kill9"],
                        help="api, extreme, issue23, cli, files, kill9 (default: all)")
    parser.add_argument("--timeout", type=float, default=60.0,
                        help="seconds per case before it counts as a hang")
    parser.add_argument("--details", action="store_true",
                        help="list every wrong or hanging case with what happened")
    parser.add_argument("--all", action="store_true", help="list every case")
    parser.add_argument("--list", action="store_true", help="list the cases, run nothing")
    args = parser.parse_args(argv)
    unknown = set(args.parts) - {"api", "extreme", "issue23", "cli", "files", "kill9"}
    if unknown:
        parser.error(f"unknown part(s) {sorted(unknown)}")
    if args.list:
        for c in _all_cases(args.parts):
            print(f"{c.part:34s} {c.label}")
        return 0
    in_process = [p for p in args.parts if p in ("api", "extreme", "issue23")]
    results = run_in_process(in_process, args.timeout) if in_process else []
    tmp = tempfile.mkdtemp(prefix="cellnet-campaign-")
    try:
        if "cli" in args.parts:
            results += _cli_cases(tmp, args.timeout)
        if "files" in args.parts:
            results += _files_cases(tmp, args.timeout)
        if "kill9" in args.parts:
            results += _kill9_cases(tmp, max(args.timeout, 120.0))
    finally:
        for root, dirs, _ in os.walk(tmp):
            for d in dirs:
                os.chmod(os.path.join(root, d), 0o700)
        shutil.rmtree(tmp, ignore_errors=True)
    print(table(results))
    if args.details or args.all:
        print()
        for case, verdict, note, seconds in results:
            if args.all or verdict in ("wrong", "hang"):
                print(f"[{verdict:5s}] {case.part}: {case.label} ({seconds:.1f} s): {note}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
