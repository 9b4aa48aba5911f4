"""The built-in scenes (``cellnet run NAME``; ``cellnet run --list`` lists them).

Each is a scene as a user would write it (validated when loaded); ``default`` is the chain
of the competition problem, and also the base values of every chain scene.
"""
from __future__ import annotations

DEFAULT_SCENE = {
    "name": "default",
    "description": "chain of 400 cells with a stiffness step (eta = 0.3) at its middle, "
                   "L_h = 10 cells, bulk water supply k = 1 (the competition problem of "
                   "paper Sec. 3.2, discretely)",
    "chain": {"n": 400, "cell_length": 1.0},
    "parameters": {"E": 1.0, "eta": 0.3, "step_position": 0.5, "tau": 1.0, "eps_star": 0.0,
                   "lh_over_l": 10.0, "k": 1.0, "psi_star": 0.05, "pi": 0.0,
                   "growth": "linear"},
    "run": {"t_end": 3.0, "n_output": 61, "rtol": 1e-6, "strain0": 0.025},
}

BUILTIN_SCENES = {
    "default": DEFAULT_SCENE,
    "chain-division": {
        "name": "chain-division", "model": "network",
        "description": "chain of 20 dividing cells fed from the bulk (k = 1, psi* = 0.4): "
                       "the cell count grows, the mean cell length stays put",
        "network": {"kind": "chain", "n": 20},
        "parameters": {"kappa": 5.0, "k": 1.0, "psi_star": 0.4},
        "physics": {"division": True},
        "run": {"t_end": 4.0, "n_output": 9, "strain0": 0.1},
    },
    "vertex-step": {
        "name": "vertex-step", "model": "vertex",
        "description": "vertex model: 12 x 6 hexagonal cells with shared elastic walls, the "
                       "wall modulus halving at x = 6, bulk supply (k = 1, psi* = 0.05): the "
                       "soft half swells, its walls pull on the stiff ones",
        "network": {"kind": "hex", "nx": 12, "ny": 6},
        "parameters": {"Y": {"type": "step", "axis": 0, "at": 6.0, "left": 1.0,
                             "right": 0.5},
                       "e_star": 0.01, "kappa": 1.0, "k": 1.0, "psi_star": 0.05},
        "physics": {"outer_wall_factor": 0.5},
        "run": {"t_end": 1.0, "n_output": 5, "strain0": 0.05},
    },
    "field-patch": {
        "name": "field-patch", "model": "field",
        "description": "hydraulic continuum on a 4 x 4 square (16 x 16 grid cells), the "
                       "stiffness halving for x > 2, bulk supply (k = 1, psi* = 0.15), "
                       "water flowing twice as easily along x as along y: the soft half "
                       "swells and draws water from the stiff one",
        "field": {"domain": "rectangle", "size": [4.0, 4.0], "cells": [16, 16]},
        "parameters": {"E": {"type": "step", "axis": 0, "at": 2.0, "left": 1.0,
                             "right": 0.5},
                       "tau": 1.0, "eps_star": 0.1, "k": 1.0, "psi_star": 0.15,
                       "K": [[2.0, 0.0], [0.0, 1.0]]},
        "run": {"t_end": 1.0, "n_output": 6, "strain0": 0.1},
    },
    "morpho-patch": {
        "name": "morpho-patch", "model": "morphoelastic",
        "description": "poromorphoelastic tissue in plane strain on a 4 x 4 square (288 "
                       "triangles, the quarter of a symmetric sheet: rollers on its left and "
                       "bottom sides), a soft patch (mu halved within radius 1.5 of the "
                       "corner), starting at turgor 0.1 and supplied from the bulk (k = 1, "
                       "psi* = 0.15): the whole sheet swells and grows, the soft patch "
                       "more, held back by the stiff rest",
        "morphoelastic": {"domain": "rectangle", "size": [4.0, 4.0], "cells": [12, 12],
                          "mechanics": {"left": "symmetry", "bottom": "symmetry"}},
        "parameters": {"mu": {"type": "disc", "centre": [0.0, 0.0], "radius": 1.5,
                              "inside": 0.5, "outside": 1.0},
                       "lam": 1.0, "tau": 1.0, "e_star": 0.01, "K": 1.0, "k": 1.0,
                       "psi_star": 0.15},
        "run": {"t_end": 1.0, "n_output": 6, "rtol": 1e-4, "p0": 0.1},
    },
    "lattice-rim": {
        "name": "lattice-rim", "model": "network",
        "description": "20 x 20 square lattice fed only through its rim (kappa_outer = 2, "
                       "psi_outer = 0.1), L_h ~ 2 cells: the rim grows, the core starves",
        "network": {"kind": "square", "nx": 20, "ny": 20},
        "parameters": {"kappa": 5.0, "eps_star": 0.02, "kappa_outer": 2.0,
                       "psi_outer": 0.1},
        "run": {"t_end": 2.0, "n_output": 11, "strain0": 0.03},
    },
    "voronoi": {
        "name": "voronoi", "model": "network",
        "description": "bounded Voronoi tissue of 150 cells (2 Lloyd iterations) with a "
                       "stiffness step at x = 6 and bulk supply: hydraulic competition in 2D",
        "network": {"kind": "voronoi", "n": 150, "box": [12.0, 12.0], "seed": 1,
                    "lloyd_iterations": 2},
        "parameters": {"E": {"type": "step", "axis": 0, "at": 6.0, "left": 1.0,
                             "right": 0.6},
                       "kappa": 10.0, "k": 1.0, "psi_star": 0.05},
        "run": {"t_end": 2.0, "n_output": 11, "strain0": 0.02},
    },
    "voronoi-3d": {
        "name": "voronoi-3d", "model": "network",
        "description": "bounded 3D Voronoi tissue of 200 cells (2 Lloyd iterations) in a 6 x 6 "
                       "x 6 box, stiffness step at x = 3, bulk supply",
        "network": {"kind": "voronoi", "n": 200, "box": [6.0, 6.0, 6.0], "seed": 1,
                    "lloyd_iterations": 2},
        "parameters": {"E": {"type": "step", "axis": 0, "at": 3.0, "left": 1.0,
                             "right": 0.6},
                       "kappa": 10.0, "k": 1.0, "psi_star": 0.05},
        "run": {"t_end": 1.0, "n_output": 6, "strain0": 0.02},
    },
    "meristem": {
        "name": "meristem", "model": "network",
        "description": "the shipped synthetic meristem-like label image (148 cells, um): "
                       "water supplied through the dome's outer wall, softer cells at the "
                       "summit",
        "network": {"kind": "label_image", "path": "builtin:meristem"},
        # the image is indexed (y, x) with y down (apex up as imshow shows it): the summit's
        # cells are those above y = 20 um from the top
        "parameters": {"E": {"type": "step", "axis": 1, "at": 20.0, "left": 0.6,
                             "right": 1.0},
                       "kappa": 2.0, "kappa_outer": 0.5, "psi_outer": 0.05},
        "run": {"t_end": 1.0, "n_output": 6, "strain0": 0.02},
    },
    "hex-gradient": {
        "name": "hex-gradient", "model": "network",
        "description": "16 x 16 hexagonal lattice, stiffness decaying exponentially along x, "
                       "random wall conductances, Green-strain growth",
        "network": {"kind": "hex", "nx": 16, "ny": 16},
        "parameters": {"E": {"type": "exponential", "axis": 0, "origin": 0.0, "base": 0.6,
                             "amplitude": 0.4, "length": 5.0},
                       "kappa": {"type": "random", "low": 2.0, "high": 6.0, "seed": 3},
                       "k": 1.0, "psi_star": 0.05},
        "physics": {"growth": "green"},
        "run": {"t_end": 1.0, "n_output": 6, "strain0": 0.02},
        "output": {"fields": ["pressure", "volume"]},
    },
    "rod-competition": {
        "name": "rod-competition", "model": "rod",
        "description": "continuum rod (Sec. 3.2) with a stiffness step f = 1 | 0.7 at S0 = 0, "
                       "k = 1, p* = 0.1, eps* = 0.1: the soft side loses water",
        "rod": {"domain": [-10.0, 10.0], "n_cells": 200},
        "parameters": {"stiffness": {"type": "step", "at": 0.0, "left": 1.0, "right": 0.7},
                       "k": 1.0, "p_star": 0.1, "eps_star": 0.1},
        "run": {"t_end": 3.0, "n_output": 11, "strain0": 0.1},
    },
    "cylinder-steady": {
        "name": "cylinder-steady", "model": "cylinder",
        "description": "steady growing stem (Sec. 4), A = 1, dtau = 0.5, p_a = 0.3, with a "
                       "small (A, dtau) map",
        "cylinder": {"A": 1.0, "dtau": 0.5, "p_a": 0.3},
        "map": {"A": [0.5, 1.0, 2.0, 4.0], "dtau": [0.0, 0.5, 1.0]},
    },
    "compare-competition": {
        "name": "compare-competition", "model": "comparison",
        "description": "discrete chain vs continuum on the competition problem (quick: "
                       "h = 1, 0.5, 0.25 L_h, eta = 0.3): errors and fitted orders",
        "comparison": {"study": "competition", "quick": True},
    },
    "compare-tip": {
        "name": "compare-tip", "model": "comparison",
        "description": "validity study, tip growth (Sec. 3.3): discrete chains vs the "
                       "continuum growth zone (quick: h = 1, 0.5, 0.25 L_h), errors in "
                       "Sigma, v_inf, p and fitted orders",
        "comparison": {"study": "tip", "quick": True},
    },
    "compare-disc": {
        "name": "compare-disc", "model": "comparison",
        "description": "validity study, 2D disc of cells fed at its rim vs the stem's "
                       "parabola (Sec. 4; quick: l/a = 1/4, 1/8, 1/16), errors and fitted "
                       "orders in l/a",
        "comparison": {"study": "disc", "quick": True},
    },
    "fig2-competition": {
        "name": "fig2-competition", "model": "self-similar",
        "description": "paper Fig. 2: steady hydraulic competition across a stiffness step "
                       "(eta = 0.3, p* = 0.15, eps* = 0.1) for k = 1, 3, 5, full solution "
                       "and first-order closed form (figure's values; full resolution, no "
                       "inset L_c(k) sweep)",
        "self-similar": {"k": [1.0, 3.0, 5.0], "eta": 0.3, "p_star": 0.15,
                         "eps_star": 0.1, "domain": [-20.0, 20.0]},
    },
    "fig3-tip-growth": {
        "name": "fig3-tip-growth", "model": "tip",
        "description": "paper Fig. 3: tip-like steady growth (eta = 0.5, sigma = 1, "
                       "eps* = 0.1, p* = 0.095) for k = 0.1, 1, 10, full and first order: "
                       "Sigma, v_inf and profiles (3 k instead of the inset's k sweep; "
                       "profiles on 401 points of [0, 8])",
        "tip": {"k": [0.1, 1.0, 10.0], "eta": 0.5, "sigma": 1.0, "eps_star": 0.1,
                "p_star": 0.095, "s_max": 8.0, "n_points": 401},
    },
    "fig5-cylinder-maps": {
        "name": "fig5-cylinder-maps", "model": "cylinder",
        "description": "paper Fig. 5: steady stem maps over A in [0.2, 8], dtau in [0, 4] "
                       "(p_a = 0.3, lam = mu = 1, alpha* = 1) on a 9 x 9 grid (the figure: "
                       "41 x 41), profiles of case 1 (A = 4, dtau = 0)",
        "cylinder": {"A": 4.0, "dtau": 0.0, "p_a": 0.3},
        "map": {"A": [0.2 + 0.975 * i for i in range(9)],
                "dtau": [0.5 * i for i in range(9)]},
    },
    "fig6-apparent-modulus": {
        "name": "fig6-apparent-modulus", "model": "cylinder",
        "description": "paper Fig. 6: apparent axial modulus M_z / M_z^0 of the residually "
                       "stressed stem over A in [0.2, 8], dtau in [0, 4] on a 9 x 9 grid "
                       "(the figure: 41 x 41; map/M_z_ratio), profiles of case 2 "
                       "(A = 1.5, dtau = 3)",
        "cylinder": {"A": 1.5, "dtau": 3.0, "p_a": 0.3},
        "map": {"A": [0.2 + 0.975 * i for i in range(9)],
                "dtau": [0.5 * i for i in range(9)]},
    },
    "fig7-dynamic-cylinder": {
        "name": "fig7-dynamic-cylinder", "model": "cylinder",
        "description": "paper Fig. 7: dynamic growth of the stem (A = 1, dtau = 1, "
                       "tau_r = tau_theta = 10), N = 12, t in [0, 60] at 601 output times "
                       "(the figure script's span and resolution)",
        "cylinder": {"A": 1.0, "dtau": 1.0, "dynamic": True, "t_end": 60.0,
                     "n_output": 601, "N": 12, "tau_r": 10.0, "tau_theta": 10.0},
    },
    "fig8b-sphere": {
        "name": "fig8b-sphere", "model": "sphere",
        "description": "paper Fig. 8(b): growing hollow sphere fed from its inner face "
                       "(A = 0.03, B = 0.1, pi_a = 0.2, k_b = 0.5, psi_a = psi_ev = 0), "
                       "N = 24 cells and t in [0, 80] at 81 output times (the figure "
                       "script's span and resolution)",
        "sphere": {"A": 0.03, "B": 0.1, "pi_a": 0.2, "psi_a": 0.0, "k_b": 0.5,
                   "psi_ev": 0.0, "alpha_star": 1.0, "lam": 1.0, "D": 1.0, "N": 24},
        "run": {"t_end": 80.0, "n_output": 81},
    },
}
