"""Continuum solvers of the hydromechanical field theory (paper Secs. 3-5)."""
