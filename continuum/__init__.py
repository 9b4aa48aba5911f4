"""Continuum solvers of the hydromechanical field theory (paper Secs. 3-5).

Nondimensional as in the paper: time ``tau``, pressure ``E0``, length ``L_h = sqrt(K E0 tau)``.
Public names are imported lazily (``import continuum`` loads no solver until a name is used).
"""
from cellnet._lazy import lazy_exports

_PUBLIC = {
    # Sec. 3.2: hydraulic competition across a stiffness step (closed forms)
    "base_solution": "asymptotics",
    "competition_asymptotic": "asymptotics",
    "competition_pressure_gradient": "asymptotics",
    "competition_velocity_gradient": "asymptotics",
    "competition_no_flux": "asymptotics",
    "competition_small_k": "asymptotics",
    "pressure_drop": "asymptotics",
    "transition_length": "asymptotics",
    "velocity_gradient_jump": "asymptotics",
    "jump_amplification": "asymptotics",
    "hermite_function": "asymptotics",
    # Sec. 3: the dynamic rod
    "Rod": "rod",
    "RodResult": "rod",
    "step_stiffness": "rod",
    "exponential_stiffness": "rod",
    "hormone_concentration": "rod",
    "hormone_stiffness": "rod",
    # Sec. 4: the stem
    "Cylinder": "cylinder",
    "steady_map": "cylinder",
    # Sec. 3: steady self-similar solutions and tip growth (direct BVP solves)
    "self_similar": "steady",
    "tip_growth": "steady",
    # 2D/3D domains: the hydraulic continuum on triangle/tetrahedron meshes
    "HydraulicField": "field",
    "FieldResult": "field",
    "FieldSteadyState": "field",
    # Sec. 2: the poromorphoelastic field (finite strain, Taylor-Hood) on 2D/3D meshes
    "MorphoelasticField": "morphoelastic",
    "MorphoelasticResult": "morphoelastic",
    # Sec. 5: the hollow sphere
    "Sphere": "sphere",
    # Sec. 3.3: tip growth closed forms
    "tip_growth_asymptotic": "asymptotics",
    "tip_growth_large_k": "asymptotics",
}

__all__ = sorted(_PUBLIC)


__getattr__, __dir__ = lazy_exports('continuum', _PUBLIC, globals())
